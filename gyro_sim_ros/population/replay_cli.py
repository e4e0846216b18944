"""``gyro-sim population replay BAG``: the argument parser and handler (docs/POPULATIONS.md)."""

from __future__ import annotations

import argparse
import functools
import math

from gyro_sim_ros.cli.arguments import add_sensor_preset, number, positive_int, seed
from gyro_sim_ros.devices.cli import add_device_argument

CALIBRATION_CHOICES = ("nominal", "factory")
"""``population.replay.CALIBRATIONS`` (not imported here: building the parser stays light; a test checks)."""


def cmd_population_replay(args: argparse.Namespace, nominal_of) -> int:
    """Replay the bag through N sampled devices; write OUT/replay.csv, its summary, the PNGs and bags.

    ``nominal_of(args)``: the nominal device (``population.cli``: ``--device`` or ``--preset``).
    """
    from gyro_sim_ros.population.replay import replay_population
    from gyro_sim_ros.population.runner import PopulationInterruptedError
    from gyro_sim_ros.population.tolerances import load_tolerances
    nominal = nominal_of(args)
    tolerances = load_tolerances(args.tolerances, nominal)
    try:
        rows = replay_population(args.bag, tolerances, nominal, args.n, args.seed, args.out, topic=args.topic,
                                 bags=args.bags, workers=args.workers, scheduler=args.scheduler,
                                 chunk_size=args.chunk_size, progress=not args.no_progress,
                                 calibration_mode=args.calibration, notify=print)
    except PopulationInterruptedError as stop:
        print(stop)
        return 130
    print(f"{len(rows)} devices over {args.bag} ({tolerances.name}, seed {args.seed}, {args.calibration} "
          f"calibration) -> {args.out}/replay.csv")
    for name in ("rms_x_rad_s", "rms_y_rad_s", "rms_z_rad_s", "sf_error_x_ppm", "lock_time_s"):
        values = [r[name] for r in rows if math.isfinite(r[name])]
        if values:
            print(f"  {name:<16} mean {sum(values) / len(values):12.6g}  min {min(values):12.6g}  "
                  f"max {max(values):12.6g}  ({len(rows) - len(values)} NaN)")
    return 0


def register_replay(actions: argparse._SubParsersAction, add_common, nominal_of) -> None:
    """Add ``population replay`` to the population group.

    ``add_common(parser)`` adds the group's shared options, ``nominal_of(args)`` returns the
    nominal device (both ``population.cli``'s, passed in: no import cycle).
    """
    replay = actions.add_parser(
        "replay", help="every sampled device over a bag's base motion (error statistics, CSV + PNG)",
        description="The bag's input topic through gyro_node's input path (as 'bag replay') into a batched "
                    "fleet of N devices, each with the nominal device's calibration (or, with --calibration "
                    "factory, its own); per device and axis "
                    "the rate error's bias, RMS, max and scale-factor error against the input's rate.")
    replay.add_argument("bag", help="input rosbag2 folder (mcap or sqlite3)")
    replay.add_argument("--n", type=positive_int, required=True, help="number of devices")
    replay.add_argument("--seed", type=seed, default=0, help="population seed (default 0)")
    replay.add_argument("--topic", default=None, help="input topic (default: the bag's only supported one)")
    replay.add_argument("--bags", type=lambda text: number(text, int, lambda v: v >= 0, ">= 0"), default=0,
                        metavar="K", help="also write the output bags of devices 0..K-1 to OUT/bags/ (default 0)")
    replay.add_argument("--calibration", choices=CALIBRATION_CHOICES, default="nominal",
                        help="nominal (default): the nominal device's calibration on every device, as a user who "
                             "skips per-unit calibration gets; factory: each device calibrated on its own virtual "
                             "rate table (as population characterize's factory figures; one rate table per device, "
                             "~1-4 s each on 2 loaded cores)")
    add_common(replay)
    add_device_argument(replay)
    add_sensor_preset(replay)
    replay.set_defaults(handler=functools.partial(cmd_population_replay, nominal_of=nominal_of))


__all__ = ["CALIBRATION_CHOICES", "cmd_population_replay", "register_replay"]
