"""``gyro-sim``: the command line (console scripts ``gyro-sim`` and ``gyro_sim``).

Command groups
--------------
Each command group is a module listed in :data:`COMMAND_GROUPS`; :func:`build_parser`
imports them in that order (which is the order of ``gyro-sim --help``) and lets each
add its subcommands.

The contract a command-group module follows:

* it exposes ``register(subparsers: argparse._SubParsersAction) -> None``, which adds
  its subcommand(s) to ``subparsers`` (``subparsers.add_parser(...)``; a group with
  actions, such as ``bag replay``, adds its own nested subparsers with
  ``dest="action", required=True``);
* every runnable (leaf) parser sets its handler with
  ``parser.set_defaults(handler=cmd_x)``, where ``cmd_x(args: argparse.Namespace) -> int``
  returns the exit code (0 on success) and prints its results on stdout;
* bad input is an argparse usage error (argument types in :mod:`gyro_sim_ros.cli.arguments`
  raise ``argparse.ArgumentTypeError``) or a :class:`~gyro_sim_ros.errors.GyroSimError`
  raised by the handler: :func:`main` prints ``gyro-sim: error: <message>`` on stderr and
  returns 2, no traceback;
* heavy or optional imports (scipy, the physics solvers, matplotlib, rosbags, dask, rclpy)
  happen inside the handler, so that ``gyro-sim --help`` and the other commands do not pay
  for them; the module level holds only what the options need (test/test_cli_imports.py).

Adding a group is one line: its module path in :data:`COMMAND_GROUPS` (a module may
live anywhere in the package, e.g. ``gyro_sim_ros.paper.cli``).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from types import ModuleType
from typing import Sequence

from gyro_sim_ros.errors import GyroSimError

DESCRIPTION = ("``gyro-sim``: the command line of the physics core (frequencies, modes, "
               "simulation, figures),\nthe sensor characterisation, the motion scenarios and "
               "bag replay.")

COMMAND_GROUPS = (
    "gyro_sim_ros.cli.physics",         # frequency, modes, simulate
    "gyro_sim_ros.paper.cli",           # figures, paper, budget
    "gyro_sim_ros.cli.demo",            # demo
    "gyro_sim_ros.cli.characterize",    # characterize
    "gyro_sim_ros.cli.scenario",        # scenario list | record
    "gyro_sim_ros.cli.bag",             # bag record | replay | play
    "gyro_sim_ros.cli.warmup",          # warmup (numba kernel cache)
    "gyro_sim_ros.devices.cli",         # device fit | show | list | characterize
    "gyro_sim_ros.population.cli",      # population sample
)
"""Modules that each expose ``register(subparsers)`` (see the module docstring)."""


def command_groups() -> list[ModuleType]:
    """Import the :data:`COMMAND_GROUPS` modules."""
    return [importlib.import_module(name) for name in COMMAND_GROUPS]


def build_parser() -> argparse.ArgumentParser:
    """Build the ``gyro-sim`` argument parser: the root, then each command group's subcommands."""
    parser = argparse.ArgumentParser(prog="gyro-sim", description=DESCRIPTION)
    subparsers = parser.add_subparsers(dest="command", required=True)
    for group in command_groups():
        group.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``gyro-sim``: parse ``argv`` and run the chosen command's handler.

    Returns
    -------
    int
        The handler's exit code; 2 for a :class:`GyroSimError` or an ``OSError`` (a file
        that cannot be written; message on stderr);
        0 when stdout is closed early (``gyro-sim ... | head``); 130 when interrupted
        (Ctrl-C, or SIGTERM during a recording). Usage errors exit 2
        through argparse (``SystemExit``).
    """
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except GyroSimError as exc:
        print(f"gyro-sim: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0
    except OSError as exc:           # an output the handler could not write (disk full, permissions)
        print(f"gyro-sim: error: {exc.filename or 'output'}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:        # Ctrl-C / SIGTERM; a recording has finalized its bag
        print("gyro-sim: interrupted", file=sys.stderr)
        return 130


__all__ = ["COMMAND_GROUPS", "build_parser", "command_groups", "main"]
