"""The scenario catalogue: the built-in scenario files and a user's own.

The built-in scenarios are the YAML files of ``config/scenarios/`` (docs/SCENARIOS.md
lists them), installed to ``share/gyro_sim_ros/config/scenarios``. They are found in
the install prefix of the running interpreter, then the ament prefixes
(``AMENT_PREFIX_PATH``), then the source tree. :func:`get_scenario` takes a built-in
name or the path of any scenario file, so a user's scenario needs no Python.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

from gyro_sim_ros.errors import InputError
from gyro_sim_ros.scenarios.definition import load_scenario_file
from gyro_sim_ros.scenarios.scenario import Scenario
from gyro_sim_ros.shared_files import config_directory

_SUFFIXES = (".yaml", ".yml")


def builtin_directory() -> Path:
    """Return the folder holding the built-in scenario files (``shared_files.config_directory``).

    Raises
    ------
    InputError
        If no installed or source copy is found.
    """
    return config_directory("scenarios")


@functools.cache
def _builtin_files() -> dict[str, Path]:
    return {path.stem: path for path in sorted(builtin_directory().glob("*.yaml"))}


@functools.cache
def _builtin(name: str, seed: int | None) -> Scenario:
    return load_scenario_file(_builtin_files()[name], seed)


def scenario_names() -> list[str]:
    """Return the names of the built-in scenarios, sorted."""
    return sorted(_builtin_files())


def is_scenario_path(name_or_path: str) -> bool:
    """Whether ``name_or_path`` names a file rather than a built-in scenario."""
    return (os.sep in name_or_path or "/" in name_or_path
            or name_or_path.endswith(_SUFFIXES))


def get_scenario(name_or_path: str | os.PathLike, seed: int | None = None) -> Scenario:
    """Return the built-in scenario ``name_or_path``, or the scenario in that file.

    Parameters
    ----------
    name_or_path : str or path
        A built-in name (:func:`scenario_names`), or a path to a scenario file (one
        with a directory part or ending in .yaml / .yml).
    seed : int, optional
        Replaces the file's ``seed`` (the base of its random terms' seeds).

    Raises
    ------
    InputError
        For an unknown name (the message lists the known ones) or a bad file (the
        message names the file, the key and the reason).
    """
    if isinstance(name_or_path, os.PathLike):
        return load_scenario_file(name_or_path, seed)
    if not isinstance(name_or_path, str):
        raise InputError(f"unknown scenario {name_or_path!r}; known: "
                         f"{', '.join(scenario_names())}")
    if is_scenario_path(name_or_path):
        return load_scenario_file(name_or_path, seed)
    if name_or_path not in _builtin_files():
        raise InputError(f"unknown scenario {name_or_path!r}; known: "
                         f"{', '.join(scenario_names())} (or give the path of a .yaml file)")
    return _builtin(name_or_path, seed)


__all__ = ["builtin_directory", "get_scenario", "is_scenario_path", "scenario_names"]
