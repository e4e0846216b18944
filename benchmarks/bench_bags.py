"""``bag record`` speed and bag size per simulated minute, against the per-input path it replaced.

In the same run, for one scenario (default ``yaw_at_speed``, 60 s, TwistStamped at 1 kHz):

- ``bag record`` (:func:`gyro_sim_ros.bag.record_scenario_bag`: the block path, the bag
  written by a second process) with every compression preset: simulated seconds per wall
  second, the CPU of the main process and of the writer process per 1 ms input, and the bag's
  bytes per simulated minute;
- baseline: the per-input path ``bag record`` was before the block path (the scenario's
  serialized samples straight into the replay loop, ``replay_messages``, one process: what
  ``scenario record`` + ``bag replay`` do), same scenario, ``zstd_fast``; the ratio is block
  path / baseline;
- the floor: ``GyroTriad.update_rows`` alone on the motions of the scenario (the physics
  kernel and its Python wrapper): no bag record of these inputs can be faster in one process,
  and the verdict on the >= 20x target is printed next to it.

The calibration is made (or loaded from the cache) once before timing, as in a second run
of the command. Run: ``AMENT_PREFIX_PATH=$PWD/.venv .venv/bin/python
benchmarks/bench_bags.py [--scenario S] [--duration S]`` (about 1-3 min). Figures on a shared
machine vary with the other load: the 1-minute load average is printed next to each.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import tempfile
import time
from pathlib import Path

from gyro_sim_ros.bag.topics import TRUTH_TOPIC, VECTOR3STAMPED


def _folder_bytes(folder: Path) -> int:
    return sum(f.stat().st_size for f in folder.iterdir())


def _load() -> str:
    return f"load {os.getloadavg()[0]:.1f}"


def _timed(run) -> tuple[float, float, float]:
    """Run ``run()``; return (wall s, CPU s of this process, CPU s of its ended children)."""
    def children() -> float:
        usage = resource.getrusage(resource.RUSAGE_CHILDREN)
        return usage.ru_utime + usage.ru_stime
    wall, cpu, child = time.perf_counter(), time.process_time(), children()
    run()
    return time.perf_counter() - wall, time.process_time() - cpu, children() - child


def _per_input_record(scenario: str, out: Path, duration: float, config, calibration) -> None:
    """``bag record`` as it was before the block path: per input, in one process."""
    from gyro_sim_ros.bag.record import serialized_samples
    from gyro_sim_ros.bag.replay import ReplayInput, replay_messages
    from gyro_sim_ros.bag.scenario_bag import scenario_connection
    samples = serialized_samples(scenario, 1000.0, duration)
    motion = scenario_connection(1, samples.topic, samples.msgtype)
    truth = scenario_connection(2, TRUTH_TOPIC, VECTOR3STAMPED)
    source = ReplayInput.of_connections(Path(scenario), [motion], [truth], samples.total)

    def stream():
        for ns, motion_cdr, truth_cdr in samples.samples:
            yield motion, ns, motion_cdr
            yield truth, ns, truth_cdr
    replay_messages(source, stream(), out, config, calibration, 0, compression="zstd_fast")


def _triad_floor(scenario: str, duration: float, config, calibration) -> tuple:
    """Time ``GyroTriad.update_rows`` alone on the motions the node's pipeline makes of the scenario."""
    from gyro_sim_ros.bag.record import serialized_samples
    from gyro_sim_ros.bag.replay import node_pipeline
    from gyro_sim_ros.pipeline import MODEL_T0_NS
    from gyro_sim_ros.ros.cdr import decode_twist_stamped
    from gyro_sim_ros.sensor import GyroTriad
    pipeline = node_pipeline(config, calibration, 0)
    pipeline.spare = pipeline.make_triad(MODEL_T0_NS / 1e9)
    motions = []
    for _, message, _ in serialized_samples(scenario, 1000.0, duration).samples:
        ns, raw = decode_twist_stamped(message)
        pipeline.push(raw, ns)
        motions.append((pipeline.last_model_t, pipeline.held_motion))
    triad = GyroTriad(config, seed=0, start_time_s=MODEL_T0_NS / 1e9, calibration=calibration)

    def update_all():
        for model_t, motion in motions:
            triad.update_rows(model_t, motion)
    return _timed(update_all)


def main() -> None:
    """Run the benchmark and print its table."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenario", default="yaw_at_speed")
    parser.add_argument("--duration", type=float, default=60.0)
    parser.add_argument("--no-baseline", action="store_true", help="skip the (slow) baseline")
    args = parser.parse_args()
    from gyro_sim_ros import bag
    from gyro_sim_ros.sensor import SensorConfig, calibrate
    config = SensorConfig.preset("table3")
    calibration = calibrate(config)
    bag.record_scenario_bag(args.scenario, Path(tempfile.mkdtemp()) / "warm", duration_s=0.5,
                            config=config, calibration=calibration)    # compile the kernels
    root = Path(tempfile.mkdtemp(prefix="bench_bags_"))
    d = args.duration
    inputs = d * 1000
    try:
        print(f"scenario {args.scenario}, {d:g} s simulated at 1 kHz, 2 cores ({_load()} at the start)")
        print(f"{'path':<38} {'wall s':>7} {'x real time':>11} {'main CPU':>9} {'writer CPU':>10}"
              f" {'MB/sim min':>10}  load")

        def line(label, timing, size=None):
            wall, cpu, child = timing
            size_text = "" if size is None else f"{size * 60.0 / d / 1e6:10.2f}"
            print(f"{label:<38} {wall:7.2f} {d / wall:10.2f}x {cpu / inputs * 1e6:6.0f} us "
                  f"{child / inputs * 1e6:7.0f} us {size_text:>10}  {_load()}")
            return d / wall
        speeds = {}
        for name in bag.PRESETS:
            out = root / f"rec_{name}"
            timing = _timed(lambda out=out, name=name: bag.record_scenario_bag(
                args.scenario, out, duration_s=d, config=config, calibration=calibration,
                compression=name))
            speeds[name] = line(f"bag record, --compression {name}", timing, _folder_bytes(out))
        print("(CPU per 1 ms input; writer = the second process that encodes and writes the bag)")
        if not args.no_baseline:
            base = line("baseline: per-input path, zstd_fast", _timed(
                lambda: _per_input_record(args.scenario, root / "base", d, config, calibration)))
            print(f"ratio block path / baseline (wall, zstd_fast): {speeds['zstd_fast'] / base:.2f}x")
        floor = line("floor: GyroTriad.update_rows alone", _triad_floor(args.scenario, d, config,
                                                                          calibration))
        target = 20.0
        verdict = "met" if speeds["zstd_fast"] >= target else "NOT met"
        print(f"target >= {target:g}x real time (wall, zstd_fast): {verdict} "
              f"({speeds['zstd_fast']:.1f}x); the triad alone allows {floor:.1f}x here ({_load()})")
    finally:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
