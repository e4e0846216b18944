"""Population replay throughput: device-seconds of replay per wall second (issue 13).

Three parts, all in one run, on one recorded bag (the ``coning`` scenario, IMU messages at
1 kHz, ``--duration`` s):

1. **single triad** (the baseline): ``bag replay`` of the nominal device (``replay_bag``:
   decode, pipeline, one ``GyroTriad``, the output bag written), and the same device as a
   fleet of one through ``population replay``'s path, in blocks and per input (no bag written);
2. **batched**: ``population replay`` of ``--devices`` sampled devices in this process
   (``--workers 0``, one chunk = one ``GyroFleet``), in blocks of inputs (the default) and per
   input (the reference, ``block_inputs=0``), interleaved ``--repeat`` times, with their ratio;
   the fixed tail every run has (its two PNGs, made in the client after the chunks); then on a
   1-worker and a 2-worker ``distributed.LocalCluster`` (started before the clock, kernels
   loaded and the bag's input recorded on each worker by a small run first), ``--devices``
   devices in 2 and in 8 chunks; the ratio to the single triad and the 1 -> 2 worker scaling,
   of the whole run and without the fixed tail, are printed;
3. **batch-size curve** (``GyroFleet.update_rows`` alone, 1 kHz changing motion): CPU
   microseconds per device-step for fleets of D devices, for D copies of the nominal device
   (every step in the batched kernel) and for D sampled devices, the latter also through
   ``GyroFleet.update_block`` (all inputs in one compiled call), with the share of sampled
   device-steps that fell to the numpy engine (near-resonant steps, docs/POPULATIONS.md).

Targets (issue 13): ~170 device-s/s (10 000 devices x 60 s of a 1 kHz bag in <= 1 h on 2
cores), >= 1.8x from 1 to 2 workers. The machine's load (``os.getloadavg``) is printed with
the figures: on a shared machine they are pessimistic.

Run: ``PYTHONPATH=$PWD .venv/bin/python benchmarks/bench_population.py [--quick]``
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import tempfile
import time
from pathlib import Path

import numpy as np


def _load() -> str:
    return "load average %.2f %.2f %.2f" % os.getloadavg()


def _timed(function, *args, **kwargs) -> tuple[float, float, object]:
    wall, cpu = time.perf_counter(), time.process_time()
    result = function(*args, **kwargs)
    return time.perf_counter() - wall, time.process_time() - cpu, result


def _batch_curve(nominal, tolerances, calibration, sizes, steps) -> None:
    from gyro_sim_ros.physics.motion import BaseMotion, MotionBlock
    from gyro_sim_ros.population.sampling import sample_device
    from gyro_sim_ros.sensor.fleet import GyroFleet, nominal_calibration
    top = max(sizes)
    sampled = [sample_device(tolerances, nominal, 1, i)[0] for i in range(top)]
    sets = {"nominal copies": [nominal] * top, "sampled": sampled, "sampled, block": sampled}
    motions = []
    for j in range(steps + 20):
        t = 1.0 + (j + 1) * 1e-3
        motions.append((t, BaseMotion(angular_velocity=0.3 * np.sin(2 * np.pi * 2 * t + np.array([0.0, 2.0, 4.0])))))
    stamps = np.array([t for t, _ in motions[20:]])
    block = MotionBlock.from_motions([m for _, m in motions[20:]])
    warm = GyroFleet.build([nominal], [0], 1.0, [calibration])        # the block kernel loaded before the clock
    warm.update_block(stamps[:2], MotionBlock.from_motions([m for _, m in motions[20:22]]))
    print(f"\nbatch-size curve: CPU us per device-step of GyroFleet.update_rows, and of GyroFleet.update_block "
          f"(\"block\": all {steps} inputs in one call) ({steps} steps of 1 ms; {_load()})")
    print(f"  {'D':>4} " + " ".join(f"{name:>16}" for name in sets) + "   sampled steps in numpy")
    for size in sizes:
        figures = []
        share = 0.0
        for name, configs in sets.items():
            fleet = GyroFleet.build(configs[:size], list(range(size)), 1.0,
                                    [nominal_calibration(calibration, c) for c in configs[:size]])
            for t, motion in motions[:20]:
                fleet.update_rows(t, motion)
            before = fleet.unbatched_substeps.sum()
            cpu = time.process_time()
            if name.endswith("block"):
                fleet.update_block(stamps, block)
            else:
                for t, motion in motions[20:]:
                    fleet.update_rows(t, motion)
            figures.append((time.process_time() - cpu) / steps / size * 1e6)
            if name == "sampled":
                share = (fleet.unbatched_substeps.sum() - before) / (steps * size)
        print(f"  {size:>4} " + " ".join(f"{v:16.1f}" for v in figures) + f"   {share:6.1%}")


def _cluster(source, tolerances, nominal, calibration, n, duration, single, tail, root) -> float:
    """Time 1- and 2-worker LocalClusters, in 2 chunks and in 8; print rates and scalings; return the best rate."""
    from distributed import LocalCluster

    from gyro_sim_ros.population.replay import replay_population
    rates = {}
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                          scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}, silence_logs=40) as cluster:
            address = cluster.scheduler_address
            # kernels loaded and the bag's input recorded on every worker before the clock
            replay_population(source, tolerances, nominal, 2 * workers, 1, root / f"warm{workers}",
                              calibration=calibration, scheduler=address, chunk_size=1)
            for chunks in (2, 8):
                wall, _, _ = _timed(replay_population, source, tolerances, nominal, n, 1,
                                    root / f"cluster{workers}-{chunks}", calibration=calibration,
                                    scheduler=address, chunk_size=-(-n // chunks))
                rates[workers, chunks] = (n * duration / wall, n * duration / max(wall - tail, 1e-9))
                print(f"batched, {workers}-worker LocalCluster, {n} devices in {chunks} chunks: "
                      f"{rates[workers, chunks][0]:7.2f} device-s/s (wall {wall:.2f} s; "
                      f"{rates[workers, chunks][1]:.2f} without the tail): "
                      f"{rates[workers, chunks][0] / single:.2f}x the single triad; {_load()}")
    for chunks in (2, 8):
        whole, compute = (rates[2, chunks][k] / rates[1, chunks][k] for k in (0, 1))
        print(f"scaling 1 -> 2 workers, {chunks} chunks: {whole:.2f}x, {compute:.2f}x without the fixed tail "
              f"(target >= 1.8x)")
    return max(r[0] for r in rates.values())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--devices", type=int, default=32, help="devices of the batched runs (default 32)")
    parser.add_argument("--duration", type=float, default=2.0, help="bag length [s] (default 2)")
    parser.add_argument("--quick", action="store_true", help="8 devices, a 1 s bag, no cluster, short curve")
    parser.add_argument("--no-cluster", action="store_true", help="skip the LocalCluster runs")
    parser.add_argument("--repeat", type=int, default=1, help="interleaved repeats of blocks / per input (default 1)")
    args = parser.parse_args()
    if args.quick:
        args.devices, args.duration, args.no_cluster = 8, 1.0, True
    from gyro_sim_ros import bag
    from gyro_sim_ros.population.replay import BLOCK_INPUTS, ReplayJob, replay_population, replay_rows
    from gyro_sim_ros.population.replay_plots import plot_replay
    from gyro_sim_ros.population.tolerances import load_tolerances
    from gyro_sim_ros.sensor import SensorConfig, calibrate
    nominal = SensorConfig.preset("table3")
    tolerances = load_tolerances("surface_micromachined", nominal)
    calibration = calibrate(nominal)
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        source = bag.record_scenario("coning", root / "in", duration_s=args.duration, message_type="imu")
        print(f"bag: coning, {args.duration} s of IMU messages at 1 kHz; {os.cpu_count()} CPUs; {_load()}")
        # warm the kernels (compile or load from the numba cache) outside the clocks
        replay_population(source, tolerances, nominal, 2, 1, root / "warm", calibration=calibration)
        wall, cpu, _ = _timed(bag.replay_bag, source, root / "single", seed=0, config=nominal, calibration=calibration)
        single = args.duration / wall
        print(f"single triad, bag replay (writes its bag): {single:7.2f} device-s/s (wall {wall:.2f} s, "
              f"cpu {cpu:.2f} s)")
        job = ReplayJob(str(source), "/base_motion", tolerances, nominal, calibration, 1)
        reference = dataclasses.replace(job, block_inputs=0)
        for label, one in (("in blocks", job), ("per input", reference)):
            wall, cpu, _ = _timed(replay_rows, one, range(1))
            print(f"single device, population path {label} (fleet of 1): {args.duration / wall:7.2f} device-s/s")
        n = args.devices
        rates, cpus = {}, {}
        for repeat in range(args.repeat):               # interleaved: the same load on both
            for label, block_inputs in (("blocks", BLOCK_INPUTS), ("per input", 0)):
                wall, cpu, rows = _timed(replay_population, source, tolerances, nominal, n, 1,
                                         root / f"one-{label}-{repeat}", calibration=calibration, chunk_size=n,
                                         block_inputs=block_inputs)
                rates.setdefault(label, []).append(n * args.duration / wall)
                cpus.setdefault(label, []).append(cpu)
                print(f"batched, one process, {n} devices in one fleet, {label}: {rates[label][-1]:7.2f} device-s/s "
                      f"(wall {wall:.2f} s, cpu {cpu:.2f} s): {rates[label][-1] / single:.2f}x the single triad; "
                      f"{_load()}")
        batched = float(np.median(rates["blocks"]))
        print(f"blocks against per input (median of {args.repeat}): "
              f"{batched / float(np.median(rates['per input'])):.2f}x in wall time, "
              f"{float(np.median(cpus['per input'])) / float(np.median(cpus['blocks'])):.2f}x in CPU time")
        (root / "tail").mkdir()
        tail, _, _ = _timed(plot_replay, rows, root / "tail", "tail")
        print(f"fixed tail of every run (the two PNGs; not parallel): {tail:.2f} s")
        for label, values in rates.items():
            wall = n * args.duration / float(np.median(values))
            print(f"batched, one process, {label}, without the tail: {n * args.duration / max(wall - tail, 1e-9):7.2f} "
                  f"device-s/s")
        best = batched
        if not args.no_cluster:
            best = max(best, _cluster(source, tolerances, nominal, calibration, n, args.duration, single, tail,
                                      root))
        print(f"target ~170 device-s/s: {'met' if best >= 170 else 'NOT met'} ({best:.1f}); 10 000 devices x 60 s "
              f"would take {10000 * 60 / best / 3600:.1f} h at this rate")
        sizes = (1, 4, 16) if args.quick else (1, 2, 4, 8, 16, 32, 64)
        _batch_curve(nominal, tolerances, calibration, sizes, 100 if args.quick else 300)


if __name__ == "__main__":
    main()
