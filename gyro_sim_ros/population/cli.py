"""``gyro-sim population sample | characterize | replay``: device populations (docs/POPULATIONS.md)."""

from __future__ import annotations

import argparse
import os

from gyro_sim_ros.cli.arguments import add_sensor_preset, number, output_folder, positive_int, seed
from gyro_sim_ros.devices.cli import add_device_argument, sensor_of
from gyro_sim_ros.population.replay_cli import register_replay

DEFAULT_TOLERANCES = "surface_micromachined"


def non_negative_int(text: str) -> int:
    """Parse an integer >= 0 (``--workers 0``: in this process, no Dask)."""
    return number(text, int, lambda v: v >= 0, ">= 0")


def cmd_population_sample(args: argparse.Namespace) -> int:
    """Sample the devices; write OUT/devices.csv and OUT/devices_summary.csv; print the summary."""
    from gyro_sim_ros.population.commands import sample_population
    from gyro_sim_ros.population.runner import PopulationInterruptedError
    from gyro_sim_ros.population.tolerances import load_tolerances
    nominal = nominal_of(args)
    tolerances = load_tolerances(args.tolerances, nominal)
    try:
        rows = sample_population(tolerances, nominal, args.n, args.seed, args.out, workers=args.workers,
                                 scheduler=args.scheduler, chunk_size=args.chunk_size,
                                 progress=not args.no_progress)
    except PopulationInterruptedError as stop:
        print(stop)
        return 130
    print(f"{len(rows)} devices ({tolerances.name}, seed {args.seed}) -> {args.out}/devices.csv")
    for name in ("f_drive_hz", "f_sense_hz", "split_hz"):
        values = [r[name] for r in rows]
        mean = sum(values) / len(values)
        print(f"  {name:<10} mean {mean:12.6g}  min {min(values):12.6g}  max {max(values):12.6g}")
    return 0


def nominal_of(args: argparse.Namespace):
    """Return the nominal device: ``--device FILE``'s, else ``--preset``'s SensorConfig."""
    return sensor_of(args)[0]


def add_tolerances_option(parser: argparse.ArgumentParser) -> None:
    """--tolerances (every population command that samples devices)."""
    parser.add_argument("--tolerances", default=DEFAULT_TOLERANCES,
                        help=f"built-in tolerance set name or a .yaml path (default {DEFAULT_TOLERANCES})")


def add_runner_options(parser: argparse.ArgumentParser) -> None:
    """--out, --workers, --scheduler, --chunk-size, --no-progress (every population command)."""
    parser.add_argument("--out", type=output_folder, required=True,
                        help="output folder (reused to resume an interrupted run)")
    parser.add_argument("--workers", type=non_negative_int, default=os.cpu_count() or 1,
                        help="worker processes of the local Dask cluster (default: the CPU count); "
                             "0 = in this process, without Dask")
    parser.add_argument("--scheduler", default=None,
                        help="address of an existing Dask scheduler (tcp://host:8786) instead of a local cluster")
    parser.add_argument("--chunk-size", type=positive_int, default=None,
                        help="devices per task (default 64, fewer when the run has under 256 devices per "
                             "worker: 4 tasks per worker; results do not depend on it)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def _register_sample(actions: argparse._SubParsersAction) -> None:
    sample = actions.add_parser("sample", help="sample N devices from a tolerance set (CSV table)",
                                description="Each device i is drawn from SeedSequence([seed, i]) alone: "
                                            "the table is the same whatever --workers / --chunk-size.")
    sample.add_argument("--n", type=positive_int, required=True, help="number of devices")
    sample.add_argument("--seed", type=seed, default=0, help="population seed (default 0)")
    add_tolerances_option(sample)
    add_device_argument(sample)
    add_sensor_preset(sample)
    add_runner_options(sample)
    sample.set_defaults(handler=cmd_population_sample)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``population sample``, ``characterize`` and ``replay`` (the cli package contract)."""
    population = subparsers.add_parser("population", help="device populations from fabrication tolerances",
                                       description="Sampled devices over fabrication tolerances, run in "
                                                   "chunks on Dask (docs/POPULATIONS.md).")
    actions = population.add_subparsers(dest="action", required=True)
    _register_sample(actions)
    from gyro_sim_ros.population.characterize_cli import add_characterize_parser
    add_characterize_parser(actions, DEFAULT_TOLERANCES, add_runner_options)
    register_replay(actions, lambda parser: (add_tolerances_option(parser), add_runner_options(parser)), nominal_of)


__all__ = ["register", "cmd_population_sample", "add_runner_options", "add_tolerances_option", "nominal_of"]
