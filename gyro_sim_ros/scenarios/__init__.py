"""Named base-motion scenarios for cross-axis testing of the gyro triad.

Scenarios are data: one YAML file each (docs/SCENARIOS.md). The catalogue
(:func:`scenario_names`, :func:`get_scenario`, which takes a built-in name or the
path of a user's file; :mod:`~gyro_sim_ros.scenarios.catalogue`), the file format
and its checks (:mod:`~gyro_sim_ros.scenarios.definition`), the primitives a file
is written with (:mod:`~gyro_sim_ros.scenarios.primitives`, the PSD random
vibration in :mod:`~gyro_sim_ros.scenarios.vibration`) and the machinery under them:

* :mod:`~gyro_sim_ros.scenarios.scenario`: :class:`Scenario` (a named body-frame
  profile of omega(t) and V(t)) and its sampling on a time grid
  (:func:`sample_scenario`, :func:`iter_scenario`, :class:`ScenarioState`);
* :mod:`~gyro_sim_ros.scenarios.jets`: first-order jets, so that a profile
  evaluated once also gives its exact time derivatives;
* :mod:`~gyro_sim_ros.scenarios.shapes`: raised-cosine steps, windows and pulses
  (C1) and a C2 step, the switching shapes profiles are built from;
* :mod:`~gyro_sim_ros.scenarios.attitude`: the orientation integrated from the
  body rate (:func:`integrate_orientation`).

Nothing here imports rclpy.
"""

from gyro_sim_ros.scenarios.attitude import integrate_orientation
from gyro_sim_ros.scenarios.catalogue import builtin_directory, get_scenario, scenario_names
from gyro_sim_ros.scenarios.definition import load_scenario_file, scenario_from_mapping
from gyro_sim_ros.scenarios.scenario import (
                                             DOMAINS,
                                             MAX_DURATION_S,
                                             MAX_RATE_HZ,
                                             Profile,
                                             Scenario,
                                             ScenarioState,
                                             StateBlock,
                                             iter_scenario,
                                             iter_state_blocks,
                                             sample_scenario,
)
from gyro_sim_ros.scenarios.shapes import raised_cosine_window
from gyro_sim_ros.scenarios.vibration import RandomVibration

__all__ = [
    "DOMAINS",
    "MAX_DURATION_S",
    "MAX_RATE_HZ",
    "Profile",
    "RandomVibration",
    "Scenario",
    "ScenarioState",
    "StateBlock",
    "iter_state_blocks",
    "builtin_directory",
    "get_scenario",
    "integrate_orientation",
    "iter_scenario",
    "load_scenario_file",
    "raised_cosine_window",
    "sample_scenario",
    "scenario_from_mapping",
    "scenario_names",
]
