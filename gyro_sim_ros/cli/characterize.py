"""``gyro-sim characterize``: datasheet characterisation of the emulated sensor triad."""

from __future__ import annotations

import argparse
from pathlib import Path

from gyro_sim_ros.cli.arguments import add_sensor_preset, output_folder, seed
from gyro_sim_ros.devices.cli import add_device_argument, device_of


def cmd_characterize(args: argparse.Namespace) -> int:
    """Datasheet characterisation of the emulated gyroscope triad (table + PNGs)."""
    from gyro_sim_ros.sensor.characterize import characterize
    device = device_of(args)
    characterize(args.preset, Path(args.out), seed=args.seed, quick=args.quick,
                 config=None if device is None else device.sensor,
                 label=None if device is None else f"device {device.name}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``characterize`` (the cli package contract)."""
    char = subparsers.add_parser(
        "characterize", help="datasheet characterisation of the emulated sensor triad",
        description="Scale factor, nonlinearity, bandwidth, Allan deviation (ARW, bias "
                    "instability), cross-axis, g- and V x omega sensitivity; table + PNGs.")
    add_sensor_preset(char)
    add_device_argument(char)
    char.add_argument("--out", type=output_folder, default="out/sensor",
                      help="output folder for the PNGs (default out/sensor)")
    char.add_argument("--seed", type=seed, default=0, help="random seed (default 0)")
    char.add_argument("--quick", action="store_true", help="short records (< 30 s)")
    char.set_defaults(handler=cmd_characterize)


__all__ = ["register", "cmd_characterize"]
