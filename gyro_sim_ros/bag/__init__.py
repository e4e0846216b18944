"""Scenario bags: record a motion scenario as a rosbag2, replay a rosbag2 through the gyro.

No rclpy and no running ROS system: bags are written and read with the ``rosbags``
library (the node's parameter defaults come from ``ros/parameters.py`` and the CDR
codecs from ``ros/cdr/``, which need only the pip-installed message packages).
Reference: docs/BAGS.md.

One job per module:

``record``
    :func:`record_scenario`: a scenario as a rosbag2 folder (mcap).
``replay``
    :func:`replay_bag`: a bag's base motion through gyro_node's pipeline into a new bag.
``scenario_bag``
    :func:`record_scenario_bag`: a scenario, its truth and the node's outputs in one bag.
``mcap_storage``
    The MCAP chunk-compression presets and the storage the writers use.
``recover``
    Reading the complete chunks of a truncated MCAP file.
``summary``
    :class:`ReplaySummary`: what a replay did (and the tally that builds it).
``play_schedule``, ``play_plan``, ``play_report``
    ``bag play``'s pure side: when each message and /clock tick goes out, what is played
    with which QoS, what a play did.
``plot``
    :func:`plot_replay`: true vs emulated rate of a replay output.
``topics``
    The topic, type and frame names they all agree on.
``_rosbag2``
    Internals they share: opening and reading a folder, choosing the input topic,
    writing a new folder; every failure an InputError with a half-written bag removed.

The live publisher of ``bag play`` needs rclpy: :mod:`gyro_sim_ros.ros.bag_player`, running
a ``play_plan`` on a ``play_schedule``.

The façade's names are imported on first use (PEP 562 ``__getattr__``): the CLI imports
``bag.mcap_storage`` and ``bag.topics`` for its options, which must not pull in the
replay's pipeline (scipy, numba) with this package.
"""

import importlib

#: Where each name of the façade lives (a module of this package).
EXPORTS = {
    "record_scenario": "record", "record_scenario_bag": "scenario_bag", "replay_bag": "replay",
    "INPUT_TYPES": "replay", "PRESETS": "mcap_storage", "DEFAULT_COMPRESSION": "mcap_storage",
    "plot_replay": "plot", "replay_series": "plot", "ReplaySummary": "summary",
    "START_NS": "topics", "MESSAGE_TYPES": "topics", "TRUTH_TOPIC": "topics", "IMU_TOPIC": "topics",
    "OUTPUT_TOPICS": "topics",
}

__all__ = list(EXPORTS)


def __getattr__(name: str):
    """Import a façade name from its module on first use (then it is a plain attribute)."""
    if name not in EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{EXPORTS[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(EXPORTS))
