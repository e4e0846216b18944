"""One high-Q device (drive Q above ~1050: near-resonant steps once locked): cost of ``update_rows``.

The nominal ``table3`` device with its drive and sense quality factors set to ``--q``
(default 1200), the nominal calibration, fed 1 kHz changing motion: CPU microseconds per
``GyroTriad.update_rows`` call after the drive has locked, and the share of sub-steps a
fleet of that one device ran outside the batched kernel (``GyroFleet.unbatched_substeps``):
near-resonant steps run in the compiled exprel branch (``physics/_exprel_kernel.py``), so it
should be 0; docs/PERFORMANCE.md has the figures. The load
(``os.getloadavg``) is printed with them: on a shared machine they are pessimistic.

Run: ``PYTHONPATH=$PWD .venv/bin/python benchmarks/bench_near_resonant.py [--q 1200] [--steps 2000]``
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--q", type=float, default=1200.0, help="drive and sense quality factor (default 1200)")
    parser.add_argument("--steps", type=int, default=2000, help="timed 1 ms inputs (default 2000)")
    parser.add_argument("--settle", type=float, default=0.5, help="seconds of input before the clock (default 0.5)")
    args = parser.parse_args()
    from gyro_sim_ros.physics.motion import BaseMotion
    from gyro_sim_ros.sensor import SensorConfig, calibrate
    from gyro_sim_ros.sensor.fleet import GyroFleet, nominal_calibration
    from gyro_sim_ros.sensor.triad import GyroTriad
    nominal = SensorConfig.preset("table3")
    device = dataclasses.replace(nominal.device, quality_factor_drive=args.q, quality_factor_sense=args.q)
    config = dataclasses.replace(nominal, device=device)
    calibration = nominal_calibration(calibrate(nominal), config)
    settle = int(round(args.settle * 1000))

    def motion(j: int) -> tuple[float, BaseMotion]:
        t = 1.0 + (j + 1) * 1e-3
        return t, BaseMotion(angular_velocity=0.3 * np.sin(2 * np.pi * 2 * t + np.array([0.0, 2.0, 4.0])))

    triad = GyroTriad(config, seed=0, start_time_s=1.0, calibration=calibration)
    fleet = GyroFleet.build([config], [0], 1.0, [calibration])
    for j in range(settle):
        triad.update_rows(*motion(j))
        fleet.update_rows(*motion(j))
    before = int(fleet.unbatched_substeps.sum())
    cpu = time.process_time()
    for j in range(settle, settle + args.steps):
        triad.update_rows(*motion(j))
    per_call = (time.process_time() - cpu) / args.steps * 1e6
    for j in range(settle, settle + args.steps):
        fleet.update_rows(*motion(j))
    share = (int(fleet.unbatched_substeps.sum()) - before) / args.steps
    load = "load average %.2f %.2f %.2f" % os.getloadavg()
    print(f"Q {args.q:g}: GyroTriad.update_rows {per_call:8.1f} CPU us per 1 kHz input "
          f"(after {args.settle:g} s); fleet of 1: {share:.2f} unbatched sub-steps per input; {load}")


if __name__ == "__main__":
    main()
