"""argparse types and options shared by the ``gyro-sim`` command groups.

Each type returns the parsed value or raises ``argparse.ArgumentTypeError``, which
argparse turns into a usage error (exit 2, the option named in the message).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Callable

import numpy as np

from gyro_sim_ros.physics.parameters import PRESETS

MAX_RANGE_POINTS = 1_000_000
"""Most values a ``start:stop:step`` range may give."""

SENSOR_PRESETS = ("table3", "table3_matched", "table3_ideal")
"""``SensorConfig.preset`` names offered by ``--preset`` of the sensor commands."""


def number(text: str, cast: type, accept: Callable[[float], bool],
           requirement: str) -> float | int:
    """Parse ``text`` with ``cast`` and check ``accept(value)``, as an argparse type."""
    try:
        value = cast(text)
    except ValueError:
        kind = "an integer" if cast.__name__ == "int" else "a number"
        raise argparse.ArgumentTypeError(f"not {kind}: {text!r}") from None
    if not accept(value):
        raise argparse.ArgumentTypeError(f"must be {requirement}: {text!r}")
    return value


def finite_float(text: str) -> float:
    """Parse a finite number."""
    return number(text, float, np.isfinite, "finite")


def positive_int(text: str) -> int:
    """Parse an integer >= 1."""
    return number(text, int, lambda v: v >= 1, ">= 1")


def positive_float(text: str) -> float:
    """Parse a finite number > 0."""
    return number(text, float, lambda v: np.isfinite(v) and v > 0, "finite and > 0")


def seed(text: str) -> int:
    """Parse a noise seed: an integer in [0, 2**31)."""
    return number(text, int, lambda v: 0 <= v < 2**31, "an integer in [0, 2**31)")


def output_folder(text: str) -> str:
    """Parse an output folder: new, or an existing folder; not a file, nor below one.

    Checked when the arguments are parsed, so a command does not compute for minutes and
    then fail to write.
    """
    path = Path(text)
    try:
        for part in (path, *path.parents):
            if part.exists():
                if not part.is_dir():
                    where = "" if part == path else f" ({str(part)!r} is a file)"
                    raise argparse.ArgumentTypeError(f"{text!r} is not a folder{where}")
                break
    except OSError as error:            # e.g. a parent folder without search permission
        raise argparse.ArgumentTypeError(f"{text!r}: {error.strerror or error}") from None
    return text


def parse_range(text: str) -> np.ndarray:
    """'start:stop:step' (stop included), 'a,b,c' or a single number -> array (finite, capped)."""
    try:
        if ":" in text:
            start, stop, step = (float(part) for part in text.split(":"))
            if not all(np.isfinite((start, stop, step))) or step <= 0 or stop < start:
                raise ValueError
            count = int(np.floor((stop - start) / step + 1e-9)) + 1
            if count > MAX_RANGE_POINTS:
                raise argparse.ArgumentTypeError(
                    f"{text!r} gives {count} points; at most {MAX_RANGE_POINTS} are allowed")
            return start + step * np.arange(count)
        values = np.array([float(part) for part in text.split(",")])
        if not np.all(np.isfinite(values)):
            raise ValueError
        return values
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected finite start:stop:step (step > 0), a,b,c or a number; got {text!r}") from None


def add_beam_preset(parser: argparse.ArgumentParser) -> None:
    """``--preset``: the beam parameters (physics.parameters.PRESETS), default table3."""
    parser.add_argument("--preset", choices=sorted(PRESETS), default="table3",
                        help="beam parameters: Table 1 (rotor comparison) or Table 3 (microgyroscope)")


def add_sensor_preset(parser: argparse.ArgumentParser) -> None:
    """``--preset``: the sensor preset (:data:`SENSOR_PRESETS`), default table3."""
    parser.add_argument("--preset", choices=list(SENSOR_PRESETS), default="table3",
                        help="sensor preset (default table3)")


__all__ = ["MAX_RANGE_POINTS", "SENSOR_PRESETS", "number", "finite_float", "positive_int",
           "positive_float", "seed", "output_folder", "parse_range", "add_beam_preset", "add_sensor_preset"]
