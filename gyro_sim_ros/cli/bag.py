"""``gyro-sim bag record | replay | play``: rosbag2 tools (docs/BAGS.md).

Each command is a ``_register_<action>`` called from :func:`register`, its handler
importing its module of :mod:`gyro_sim_ros.bag` (or, for the live publisher, of
:mod:`gyro_sim_ros.ros`) when it runs. Ctrl-C and SIGTERM during ``bag record`` or ``bag
replay`` finalize the bag written so far; the command exits 130 saying so.
"""

from __future__ import annotations

import argparse
import sys

from gyro_sim_ros.bag.mcap_storage import DEFAULT_COMPRESSION, PRESETS
from gyro_sim_ros.bag.topics import MESSAGE_TYPES
from gyro_sim_ros.cli.arguments import add_sensor_preset, number, positive_float, seed
from gyro_sim_ros.cli.progress import progress_bar
from gyro_sim_ros.devices.cli import add_device_argument, device_of

#: Exit code of a command ended by Ctrl-C / SIGTERM (128 + SIGINT, the shell convention).
EXIT_INTERRUPTED = 130


def _print_summary(summary) -> None:
    for line in summary.lines():
        print(line)


def _interrupted(out: str) -> int:
    from pathlib import Path
    state = "finalized" if (Path(out) / "metadata.yaml").is_file() else "not written"
    print(f"gyro-sim: interrupted; bag {out!r} {state}", file=sys.stderr)
    return EXIT_INTERRUPTED


def cmd_bag_record(args: argparse.Namespace) -> int:
    """Record a scenario, its truth and the emulated gyro's outputs as one bag."""
    from gyro_sim_ros.bag import record_scenario_bag
    device = device_of(args)
    try:
        with progress_bar("record", "msg") as update:
            summary = record_scenario_bag(args.scenario, args.out, duration_s=args.duration,
                                          seed=args.seed, message_type=args.message_type,
                                          compression=args.compression, preset=args.preset,
                                          progress=update, scenario_seed=args.scenario_seed,
                                          config=None if device is None else device.sensor)
    except KeyboardInterrupt:
        return _interrupted(args.out)
    _print_summary(summary)
    return 0


def cmd_bag_replay(args: argparse.Namespace) -> int:
    """Replay a bag's base motion through the emulated triad into a new bag.

    Prints the summary (and writes the plot).
    """
    from gyro_sim_ros.bag import plot_replay, replay_bag
    from gyro_sim_ros.bag.plot import check_plot_suffix
    if args.plot:
        check_plot_suffix(args.plot, "--plot")      # before the replay, not after it
    device = device_of(args)
    try:
        with progress_bar("replay", "msg") as update:
            summary = replay_bag(args.bag, args.out, topic=args.topic, preset=args.preset,
                                 seed=args.seed, progress=update, compression=args.compression,
                                 strict=args.strict, config=None if device is None else device.sensor,
                                 finalize_on_interrupt=True)
    except KeyboardInterrupt:
        return _interrupted(args.out)
    _print_summary(summary)
    if args.plot:
        print(f"plot:       {plot_replay(args.out, args.plot)}")
    return 0


def cmd_bag_play(args: argparse.Namespace) -> int:
    """Publish a bag's messages live over DDS with their timing and QoS (and /clock)."""
    from gyro_sim_ros.bag.play_plan import describe, opened_plan
    from gyro_sim_ros.bag.play_schedule import PlayOptions
    options = PlayOptions(rate=args.rate, start_offset_s=args.start_offset, loop=args.loop,
                          topics=None if args.topics is None else tuple(args.topics),
                          clock_hz=args.clock)
    with opened_plan(args.bag, options, strict=args.strict) as (plan, recovery):
        from gyro_sim_ros.ros.bag_player import play_plan  # rclpy only once the bag is good
        if recovery is not None:
            print(f"truncated:  {recovery.line()}", flush=True)
        for line in describe(plan):
            print(line, flush=True)
        with progress_bar("play", "msg") as update:
            report = play_plan(plan, options, wait_for_subscribers=args.wait_for_subscribers,
                               progress=update)
    _print_summary(report)
    if not report.finished:
        print("gyro-sim: interrupted; play stopped", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0


def _add_compression(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--compression", choices=list(PRESETS), default=DEFAULT_COMPRESSION,
                        help=f"MCAP chunk compression (default {DEFAULT_COMPRESSION}; presets "
                             f"after rosbag2's; chunk CRCs always)")


def _add_strict(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--strict", action="store_true",
                        help="refuse a truncated bag (default: use its complete chunks and "
                             "say how many messages were recovered)")


def _register_record(actions: argparse._SubParsersAction) -> None:
    rec = actions.add_parser("record", help="scenario + truth + emulated outputs in one bag",
                             description="Write one rosbag2 folder with a scenario's base "
                                         "motion (as gyro_node receives it), its truth "
                                         "/scenario/angular_acceleration and everything gyro_node "
                                         "publishes for it (/imu/data_raw, /gyro/true_rate, "
                                         "/gyro/in_phase, /gyro/quadrature), faster than real "
                                         "time. Ctrl-C / SIGTERM finalize the bag so far.")
    rec.add_argument("scenario", help="scenario name (gyro-sim scenario list) or a scenario YAML file")
    rec.add_argument("--out", required=True, help="bag folder to create (new or empty)")
    rec.add_argument("--duration", type=positive_float, default=None,
                     help="length [s] (default: the scenario's)")
    rec.add_argument("--seed", type=seed, default=0, help="noise seed (default 0)")
    rec.add_argument("--scenario-seed", type=seed, default=None,
                     help="base seed of the scenario's random terms (default: the file's)")
    rec.add_argument("--message-type", choices=list(MESSAGE_TYPES), default="twist_stamped",
                     help="base-motion message type (default twist_stamped)")
    _add_compression(rec)
    add_sensor_preset(rec)
    add_device_argument(rec)
    rec.set_defaults(handler=cmd_bag_record)


def _register_replay(actions: argparse._SubParsersAction) -> None:
    rep = actions.add_parser("replay", help="run the triad on a bag's base motion, write a bag",
                             description="Decode the input topic (TwistStamped, Twist, Imu or "
                                         "Odometry) as gyro_node does and write a new bag with "
                                         "the input copied through, /imu/data_raw (once the drive "
                                         "is locked), /gyro/true_rate, /gyro/in_phase, "
                                         "/gyro/quadrature. Calibrates the device first (a few "
                                         "seconds). A truncated MCAP (a killed recorder) is "
                                         "replayed up to its last complete chunk. Ctrl-C / "
                                         "SIGTERM finalize the bag so far.")
    rep.add_argument("bag", help="input rosbag2 folder (mcap or sqlite3), or a .mcap file")
    rep.add_argument("--out", required=True, help="output bag folder to create (new or empty)")
    rep.add_argument("--topic", default=None,
                     help="input topic (default: the bag's only topic of a supported type)")
    add_sensor_preset(rep)
    add_device_argument(rep)
    rep.add_argument("--seed", type=seed, default=0, help="noise seed (default 0)")
    rep.add_argument("--plot", default=None, metavar="PNG",
                     help="also write a PNG: true vs emulated rate and the error per axis")
    _add_compression(rep)
    _add_strict(rep)
    rep.set_defaults(handler=cmd_bag_replay)


def _non_negative_seconds(text: str) -> float:
    return number(text, float, lambda v: v >= 0 and v < float("inf"), "finite and >= 0")


def _register_play(actions: argparse._SubParsersAction) -> None:
    play = actions.add_parser("play", help="publish a bag live over DDS (timing, QoS, /clock)",
                              description="Publish a rosbag2 folder's messages live over DDS "
                                          "(rclpy, the stored CDR bytes) at their log times "
                                          "scaled by --rate, each topic with the QoS recorded "
                                          "in the bag, and /clock for use_sim_time (--clock). "
                                          "No rosbag2 needed. A truncated MCAP is played up "
                                          "to its last complete chunk. Ctrl-C / SIGTERM stop "
                                          "it (exit 130).")
    play.add_argument("bag", help="rosbag2 folder (mcap or sqlite3), or a .mcap file")
    play.add_argument("--rate", type=positive_float, default=1.0,
                      help="playback speed factor (default 1.0; 2 plays twice as fast)")
    play.add_argument("--clock", type=positive_float, nargs="?", const=100.0, default=None,
                      metavar="HZ", help="publish /clock (the bag time, scaled by the rate) at "
                                         "HZ of wall time (default 100 Hz when given alone)")
    play.add_argument("--loop", action="store_true",
                      help="play again from the start (offset) after the end, until stopped")
    play.add_argument("--topics", nargs="+", default=None, metavar="T",
                      help="play only these topics (default: all)")
    play.add_argument("--start-offset", type=_non_negative_seconds, default=0.0, metavar="S",
                      help="start S seconds into the bag (default 0)")
    play.add_argument("--wait-for-subscribers", action="store_true",
                      help="start only once every played topic (and /clock) has a subscriber")
    _add_strict(play)
    play.set_defaults(handler=cmd_bag_play)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``bag record``, ``bag replay`` and ``bag play`` (the cli package contract)."""
    bag = subparsers.add_parser("bag", help="rosbag2 tools: record, replay, play",
                                description="The emulated gyro triad on rosbag2 folders.")
    actions = bag.add_subparsers(dest="action", required=True)
    _register_record(actions)
    _register_replay(actions)
    _register_play(actions)


__all__ = ["register", "cmd_bag_record", "cmd_bag_replay", "cmd_bag_play", "EXIT_INTERRUPTED"]
