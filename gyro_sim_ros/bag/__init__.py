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
"""

from gyro_sim_ros.bag.mcap_storage import DEFAULT_COMPRESSION, PRESETS
from gyro_sim_ros.bag.plot import plot_replay, replay_series
from gyro_sim_ros.bag.record import record_scenario
from gyro_sim_ros.bag.replay import INPUT_TYPES, replay_bag
from gyro_sim_ros.bag.scenario_bag import record_scenario_bag
from gyro_sim_ros.bag.summary import ReplaySummary
from gyro_sim_ros.bag.topics import IMU_TOPIC, MESSAGE_TYPES, OUTPUT_TOPICS, START_NS, TRUTH_TOPIC

__all__ = [
    "record_scenario", "record_scenario_bag", "replay_bag", "PRESETS", "DEFAULT_COMPRESSION",
    "plot_replay", "replay_series", "ReplaySummary",
    "START_NS", "MESSAGE_TYPES", "INPUT_TYPES", "TRUTH_TOPIC", "IMU_TOPIC", "OUTPUT_TOPICS",
]
