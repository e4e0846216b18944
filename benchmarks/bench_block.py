"""Block stepping: CPU time per input of ``update_block`` against the loop of ``update_rows``.

1. **triad**: ``GyroTriad.update_rows`` called once per input vs ``GyroTriad.update_block`` of
   the same inputs in one call (``--seconds`` of 1 kHz changing motion after a 1.5 s lock-in),
   CPU microseconds per input (``time.process_time``, median of 3 runs) and their ratio;
2. **fleet**: ``GyroFleet.update_rows`` per input vs ``GyroFleet.update_block``, CPU
   microseconds per device-step for D sampled devices (D = 1, 8, 32).

The machine's load (``os.getloadavg``) is printed with the figures: on a shared machine they
are pessimistic. Both paths give the same readings bit for bit (test/test_sensor_block.py).

Run: ``PYTHONPATH=$PWD .venv/bin/python benchmarks/bench_block.py [--seconds S] [--sizes 1 8 32]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np


def _load() -> str:
    return "load average %.2f %.2f %.2f" % os.getloadavg()


def _inputs(t0: float, n: int):
    """Return N inputs at 1 kHz from t0 of a changing rotation and specific force (a new operator every input)."""
    from gyro_sim_ros.physics.motion import BaseMotion, MotionBlock
    stamps = t0 + np.arange(1, n + 1) * 1e-3
    motions = []
    for t in stamps:
        phase = 2 * np.pi * 3.0 * t + np.array([0.0, 2.0, 4.0])
        motions.append(BaseMotion(angular_velocity=0.4 * np.sin(phase),
                                  angular_acceleration=0.4 * 2 * np.pi * 3.0 * np.cos(phase),
                                  acceleration=0.3 * np.cos(phase), gravity=np.array([0.0, 0.0, -9.81])))
    return stamps, motions, MotionBlock.from_motions(motions)


def _loop_cpu(stepper, stamps, motions) -> float:
    start = time.process_time()
    for t, m in zip(stamps, motions, strict=True):
        stepper.update_rows(t, m)
    return time.process_time() - start


def _block_cpu(stepper, stamps, block) -> float:
    start = time.process_time()
    stepper.update_block(stamps, block)
    return time.process_time() - start


def _median_pair(make, n: int, lock_in: int, runs: int) -> tuple[float, float]:
    """Median CPU seconds of (the update_rows loop, update_block) over ``runs`` fresh steppers."""
    loops, blocks = [], []
    for _ in range(runs):
        looped, blocked = make(), make()
        stamps, motions, block = _inputs(0.0, lock_in)
        for stepper in (looped, blocked):
            stepper.update_block(stamps, block)                  # the lock-in, and the kernels loaded
        stamps, motions, block = _inputs(lock_in * 1e-3, n)
        loops.append(_loop_cpu(looped, stamps, motions))
        blocks.append(_block_cpu(blocked, stamps, block))
    return statistics.median(loops), statistics.median(blocks)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="seconds of 1 kHz input of the triad runs")
    parser.add_argument("--fleet-seconds", type=float, default=0.5, help="seconds of input of the fleet runs")
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 8, 32], help="fleet sizes D")
    parser.add_argument("--runs", type=int, default=3, help="runs per figure (the median is printed)")
    args = parser.parse_args()

    from gyro_sim_ros.population.sampling import sample_device
    from gyro_sim_ros.population.tolerances import load_tolerances
    from gyro_sim_ros.sensor import GyroTriad, SensorConfig, calibrate
    from gyro_sim_ros.sensor.fleet import GyroFleet, nominal_calibration

    nominal = SensorConfig()
    calibration = calibrate(nominal)
    n = int(round(args.seconds * 1000))
    print(f"triad, {n} inputs of 1 kHz changing motion, CPU us per input (median of {args.runs}; {_load()})")
    loop, block = _median_pair(lambda: GyroTriad(nominal, seed=1, calibration=calibration), n, 1500, args.runs)
    print(f"  update_rows loop {loop / n * 1e6:7.1f}   update_block {block / n * 1e6:7.1f}   "
          f"ratio {loop / block:4.2f}x")

    tolerances = load_tolerances("surface_micromachined", nominal)
    top = max(args.sizes)
    configs = [nominal] + [sample_device(tolerances, nominal, 1, i)[0] for i in range(1, top)]
    calibrations = [calibration] + [nominal_calibration(calibration, c) for c in configs[1:]]
    n = int(round(args.fleet_seconds * 1000))
    print(f"\nfleet of D sampled devices, {n} inputs, CPU us per device-step (median of {args.runs}; {_load()})")
    print(f"  {'D':>4} {'update_rows loop':>17} {'update_block':>13} {'ratio':>6}")
    for size in args.sizes:
        def make(size=size):
            return GyroFleet.build(configs[:size], list(range(size)), 0.0, calibrations[:size])
        loop, block = _median_pair(make, n, 400, args.runs)
        print(f"  {size:>4} {loop / n / size * 1e6:17.1f} {block / n / size * 1e6:13.1f} {loop / block:5.2f}x")
    print(f"({_load()})")


if __name__ == "__main__":
    main()
