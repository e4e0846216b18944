"""Where the package's shipped data files are: ``config/<kind>/`` (scenarios, devices, tolerances).

``setup.py`` installs them to ``share/gyro_sim_ros/config/<kind>`` of the prefix. They are looked
for, in this order, under this interpreter's prefix (a ``pip install`` into a venv puts them
there, and ``.venv/bin/gyro-sim`` runs without ``AMENT_PREFIX_PATH``), under every prefix of
``AMENT_PREFIX_PATH`` (a colcon workspace or a ROS install), then in the source tree.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from gyro_sim_ros.errors import InputError

PACKAGE_SHARE = Path("share") / "gyro_sim_ros"


def config_candidates(kind: str) -> list[Path]:
    """Return the folders where ``config/<kind>`` may be, in the order they are tried."""
    prefixes = [sys.prefix, *os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)]
    candidates = [Path(prefix) / PACKAGE_SHARE / "config" / kind for prefix in prefixes if prefix]
    candidates.append(Path(__file__).resolve().parents[1] / "config" / kind)
    return list(dict.fromkeys(candidates))


def config_directory(kind: str) -> Path:
    """Return the first folder of :func:`config_candidates` that holds ``*.yaml`` files.

    Raises
    ------
    InputError
        If none does (the package's data files are not installed).
    """
    candidates = config_candidates(kind)
    for folder in candidates:
        if folder.is_dir() and any(folder.glob("*.yaml")):
            return folder
    raise InputError(f"the shipped {kind} files are not installed (looked in "
                     + ", ".join(str(c) for c in candidates) + ")")


__all__ = ["PACKAGE_SHARE", "config_candidates", "config_directory"]
