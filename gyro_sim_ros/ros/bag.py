"""Scenario bags: record a motion scenario as a rosbag2, replay a rosbag2 through the gyro.

No rclpy and no running ROS system: bags are written and read with the ``rosbags``
library (the node's parameter defaults come from ``ros/parameters.py``, which needs
only the pip-installed message packages). README "Scenario bags".

Recording (:func:`record_scenario`)
-----------------------------------
A rosbag2 folder (``metadata.yaml`` version 9 and one ``.mcap``, storage ``mcap``)
with the samples of a :mod:`gyro_sim_ros.scenarios` scenario, serialized by
``rosbags``' own CDR serializer (independent of :mod:`gyro_sim_ros.ros.cdr`):

* the base motion on ``topic`` (default ``/base_motion``), as
  ``geometry_msgs/msg/TwistStamped`` (twist = body (V, omega)),
  ``sensor_msgs/msg/Imu`` (angular velocity, linear acceleration = the specific
  force, orientation body -> level world; all covariances zero, which REP 145 /
  the message comment read as "covariance unknown", the data being present: the
  values are exact, no noise figure applies) or ``nav_msgs/msg/Odometry``
  (``header.frame_id`` ``odom`` = the level world frame, ``child_frame_id`` the
  body frame, pose orientation from the scenario, position the trapezoidal
  integral of the world-frame velocity R(q) V from (0, 0, 0) at the first sample,
  twist (V, omega) in the body frame, covariances zero);
* the truth ``/scenario/angular_acceleration`` (``geometry_msgs/msg/Vector3Stamped``,
  body frame [rad/s^2]).

Sample k is stamped ``start_ns + round(k * 1e9 / rate_hz)`` (exact integer
nanoseconds; ``start_ns`` defaults to :data:`START_NS`, 1 700 000 000 s after
the epoch, 2023-11-14T22:13:20Z) and logged at that same time. Every connection
offers a sensor publisher's QoS: reliable, volatile, keep last 10.

Replay (:func:`replay_bag`)
---------------------------
Any rosbag2 folder (mcap or sqlite3 storage) that ``rosbags`` reads. The input
topic's raw CDR bytes go through the decoders of :mod:`gyro_sim_ros.ros.cdr`,
the node's :class:`~gyro_sim_ros.input_motion.MotionEstimator` and a
:class:`~gyro_sim_ros.sensor.GyroTriad`, under the node's time rules with the
node's default parameters (:class:`gyro_sim_ros.pipeline.InputPipeline`, the
same object the node runs): model time from the header
stamps (Twist: the bag log time, as the node stamps a Twist on arrival), origin
= first accepted stamp - 1 s, a reset on a jump back of more than
``time_jump_reset_s``, a skip of steps longer than ``max_step_s``. The output
bag (same storage format) holds the input topic copied through (same type,
bytes and log times) and, stamped at each reading's ODR instant and logged at the
log time of the input that produced it (as a recording of the live node would have
them, so a bag whose header stamps are not on its log clock still plays in step):

* ``/imu/data_raw`` (``sensor_msgs/msg/Imu``, frame ``imu_link``): the emulated
  rate, covariance diag(rate_variance_rad2_s2), orientation and linear
  acceleration unreported (covariance[0] = -1, REP 145), only once all three
  drive loops are locked (the node's default, ``publish_unlocked`` false);
* ``/gyro/true_rate``, ``/gyro/in_phase``, ``/gyro/quadrature``
  (``geometry_msgs/msg/Vector3Stamped``, ``imu_link``): at every reading.

Outputs are serialized by the node's encoders (:mod:`gyro_sim_ros.ros.cdr`);
a non-finite reading is dropped (counted), so no NaN is written. Messages are
written in log-time order (a bounded reorder buffer) except across a time-jump
reset, where the stamps themselves go back.

The calibration (the ~2 s virtual rate table) runs once per process and device
configuration (:func:`gyro_sim_ros.sensor.calibrate` caches it in memory), or
is passed in.
"""

from __future__ import annotations

import itertools
import math
import re
import shutil
import warnings
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from gyro_sim_ros.errors import InputError, ParameterError
from gyro_sim_ros.input_motion import Rejection, quaternion_to_matrix
from gyro_sim_ros.pipeline import MODEL_T0_NS, InputPipeline, estimator_from_parameters, rows_finite
from gyro_sim_ros.ros.cdr import (ImuEncoder, Vector3StampedEncoder, decode_imu,
                                  decode_odometry, decode_twist, decode_twist_stamped)

__all__ = [
    "START_NS", "MESSAGE_TYPES", "INPUT_TYPES", "TRUTH_TOPIC", "OUTPUT_TOPICS",
    "record_scenario", "replay_bag", "plot_replay", "ReplaySummary",
]

START_NS = 1_700_000_000 * 1_000_000_000
"""Default stamp of the first recorded sample [ns since the epoch] (2023-11-14T22:13:20Z)."""

MESSAGE_TYPES = {
    "twist_stamped": "geometry_msgs/msg/TwistStamped",
    "imu": "sensor_msgs/msg/Imu",
    "odometry": "nav_msgs/msg/Odometry",
}
"""Recordable message types: ``message_type`` name -> ROS 2 type."""

INPUT_TYPES = {       # ROS 2 type -> CDR decoder of gyro_sim_ros.ros.cdr (None: Twist)
    "geometry_msgs/msg/TwistStamped": decode_twist_stamped,
    "geometry_msgs/msg/Twist": None,
    "sensor_msgs/msg/Imu": decode_imu,
    "nav_msgs/msg/Odometry": decode_odometry,
}
"""Replayable input types (the node's ``input_type`` choices)."""

TRUTH_TOPIC = "/scenario/angular_acceleration"
IMU_TOPIC = "/imu/data_raw"
OUTPUT_TOPICS = {
    IMU_TOPIC: "sensor_msgs/msg/Imu",
    "/gyro/true_rate": "geometry_msgs/msg/Vector3Stamped",
    "/gyro/in_phase": "geometry_msgs/msg/Vector3Stamped",
    "/gyro/quadrature": "geometry_msgs/msg/Vector3Stamped",
}
"""Topics :func:`replay_bag` writes besides the input topic."""

OUTPUT_FRAME_ID = "imu_link"
ODOM_FRAME_ID = "odom"
CONVERSION_ERROR = "conversion_error"
PROCESSING_ERROR = "processing_error"
_NS = 1_000_000_000
_VECTOR3STAMPED = "geometry_msgs/msg/Vector3Stamped"


# --------------------------------------------------------------------------- #
# rosbags plumbing
# --------------------------------------------------------------------------- #
def _typestore():
    """The rosbags type store of ROS 2 Jazzy (built once)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        from rosbags.typesys import Stores, get_typestore
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


_TYPESTORE = None


def _qos(depth: int):
    """A reliable, volatile, keep-last ``depth`` publisher's QoS (what a sensor offers)."""
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                    QosReliability, QosTime)
    zero = QosTime(0, 0)        # rmw "unspecified": the default (infinite) deadline etc.
    return Qos(QosHistory.KEEP_LAST, depth, QosReliability.RELIABLE, QosDurability.VOLATILE,
               zero, zero, QosLiveliness.AUTOMATIC, zero, False)


def _prepare_out_dir(out_dir: object) -> Path:
    """``out_dir`` as a Path that does not exist (an existing empty folder is removed,
    parents are created).

    Raises
    ------
    InputError
        ``out_dir`` exists and is a file or a non-empty folder, or cannot be created.
    """
    path = Path(out_dir)
    if path.exists() or path.is_symlink():
        if not path.is_dir():
            raise InputError(f"output {str(path)!r} exists and is not a folder")
        if any(path.iterdir()):
            raise InputError(f"output folder {str(path)!r} exists and is not empty; "
                             f"choose a new folder (rosbag2 writes a whole folder)")
        path.rmdir()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the parent folder of {str(path)!r}: {exc}") from None
    return path


def _open_writer(path: Path, storage: str):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.errors import WriterError
    plugin = StoragePlugin.SQLITE3 if storage == "sqlite3" else StoragePlugin.MCAP
    writer = Writer(path, version=9, storage_plugin=plugin)
    try:
        writer.open()
    except (WriterError, OSError) as exc:
        raise InputError(f"cannot write the bag {str(path)!r}: {exc}") from None
    return writer


def _discard(writer, path: Path, exc: BaseException):
    """Abort ``writer``, remove the half-written bag ``path`` and re-raise ``exc`` (a write
    error -- disk full, permissions -- as InputError)."""
    from rosbags.rosbag2.errors import WriterError
    writer.abort()
    shutil.rmtree(path, ignore_errors=True)
    if isinstance(exc, (WriterError, OSError)):
        raise InputError(f"cannot write the bag {str(path)!r}: {exc}") from None
    raise exc


def _stamp_grid(k: int, rate: Fraction) -> int:
    """round(k * 1e9 / rate) [ns], exact in integers (the rate's float value as a fraction)."""
    return round(Fraction(k * _NS) / rate)


# --------------------------------------------------------------------------- #
# Recording
# --------------------------------------------------------------------------- #
#: A fully qualified ROS 2 topic name (the rcl rules: '/'-separated tokens of alphanumerics
#: and '_', no token starting with a digit, no '__', no empty token or trailing '/').
_TOPIC_NAME = re.compile(r"(?:/(?!\d)(?!\w*__)\w+)+", re.ASCII)


def _check_record_args(rate_hz, duration_s, message_type, frame_id, topic, start_ns) -> None:
    if isinstance(rate_hz, bool) or not isinstance(rate_hz, (int, float)) \
            or not math.isfinite(rate_hz) or rate_hz <= 0:
        raise InputError(f"rate_hz must be a finite number > 0, got {rate_hz!r}")
    if duration_s is not None and (isinstance(duration_s, bool)
                                   or not isinstance(duration_s, (int, float))
                                   or not math.isfinite(duration_s) or duration_s <= 0):
        raise InputError(f"duration_s must be a finite number > 0 or None, got {duration_s!r}")
    if message_type not in MESSAGE_TYPES:
        raise InputError(f"message_type {message_type!r} is not one of "
                         f"{', '.join(MESSAGE_TYPES)}")
    if not isinstance(frame_id, str) or not frame_id or frame_id.startswith("/") \
            or any(c.isspace() or c == "\0" for c in frame_id):
        raise InputError(f"frame_id must be a non-empty frame id without a leading '/', "
                         f"spaces or NUL, got {frame_id!r}")
    if not isinstance(topic, str) or not _TOPIC_NAME.fullmatch(topic):
        raise InputError(f"topic must be an absolute ROS topic name such as '/base_motion' "
                         f"(tokens of letters, digits and '_', not starting with a digit, "
                         f"separated by single '/'), got {topic!r}")
    if isinstance(start_ns, bool) or not isinstance(start_ns, int) or not 0 < start_ns < 2**62:
        raise InputError(f"start_ns must be a positive integer [ns], got {start_ns!r}")


def _scenario_messages(states, message_type: str, frame_id: str, stamps):
    """(base-motion message, truth message) per state, as rosbags message objects."""
    T = _typestore().types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    Vector3, Quaternion = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
    Twist = T["geometry_msgs/msg/Twist"]
    zeros9, zeros36 = np.zeros(9), np.zeros(36)
    position = np.zeros(3)
    previous = None                        # (t, world velocity) of the previous state
    for state, ns in zip(states, stamps):
        sec, nanosec = divmod(ns, _NS)
        stamp = Time(sec=sec, nanosec=nanosec)
        w = Vector3(*(float(c) for c in state.angular_velocity))
        v = Vector3(*(float(c) for c in state.linear_velocity))
        q = Quaternion(*(float(c) for c in state.orientation))
        if message_type == "twist_stamped":
            msg = T["geometry_msgs/msg/TwistStamped"](
                header=Header(stamp=stamp, frame_id=frame_id), twist=Twist(linear=v, angular=w))
        elif message_type == "imu":
            msg = T["sensor_msgs/msg/Imu"](
                header=Header(stamp=stamp, frame_id=frame_id), orientation=q,
                orientation_covariance=zeros9, angular_velocity=w,
                angular_velocity_covariance=zeros9,
                linear_acceleration=Vector3(*(float(c) for c in state.specific_force)),
                linear_acceleration_covariance=zeros9)
        else:
            world_v = quaternion_to_matrix(state.orientation) @ np.asarray(
                state.linear_velocity, dtype=float)
            if previous is not None:
                position = position + 0.5 * (ns - previous[0]) / _NS * (world_v + previous[1])
            previous = (ns, world_v)
            msg = T["nav_msgs/msg/Odometry"](
                header=Header(stamp=stamp, frame_id=ODOM_FRAME_ID), child_frame_id=frame_id,
                pose=T["geometry_msgs/msg/PoseWithCovariance"](
                    pose=T["geometry_msgs/msg/Pose"](
                        position=T["geometry_msgs/msg/Point"](*(float(c) for c in position)),
                        orientation=q),
                    covariance=zeros36),
                twist=T["geometry_msgs/msg/TwistWithCovariance"](
                    twist=Twist(linear=v, angular=w), covariance=zeros36))
        truth = T[_VECTOR3STAMPED](
            header=Header(stamp=stamp, frame_id=frame_id),
            vector=Vector3(*(float(c) for c in state.angular_acceleration)))
        yield ns, msg, truth


def record_scenario(name: str, out_dir: object, rate_hz: float = 1000.0,
                    duration_s: float | None = None, message_type: str = "twist_stamped",
                    frame_id: str = "base_link", topic: str = "/base_motion",
                    start_ns: int = START_NS) -> Path:
    """Record scenario ``name`` as a rosbag2 folder (mcap, metadata version 9).

    Parameters
    ----------
    name : str
        A :func:`gyro_sim_ros.scenarios.scenario_names` entry.
    out_dir : path
        The bag folder to create (must not exist or be empty; parents are created).
    rate_hz : float
        Sample rate [Hz].
    duration_s : float or None
        Length [s]; None: the scenario's own duration.
    message_type : str
        ``twist_stamped``, ``imu`` or ``odometry`` (:data:`MESSAGE_TYPES`).
    frame_id : str
        Body frame (TwistStamped / Imu header, Odometry child frame, truth header).
    topic : str
        Absolute topic of the base motion.
    start_ns : int
        Stamp and log time of the first sample [ns since the epoch].

    Returns
    -------
    Path
        ``out_dir``, holding ``metadata.yaml`` and ``<folder name>.mcap``.

    Raises
    ------
    InputError
        Unknown scenario, a bad argument, an existing non-empty ``out_dir`` or a
        write error.
    """
    from gyro_sim_ros import scenarios
    _check_record_args(rate_hz, duration_s, message_type, frame_id, topic, start_ns)
    scenario = scenarios.get_scenario(name)
    states = scenarios.iter_scenario(scenario, float(rate_hz), duration_s)  # t_k = k / rate
    rate = Fraction(float(rate_hz))
    stamps = (start_ns + _stamp_grid(k, rate) for k in itertools.count())
    path = _prepare_out_dir(out_dir)
    store = _typestore()
    msgtype = MESSAGE_TYPES[message_type]
    writer = _open_writer(path, "mcap")
    try:
        qos = [_qos(10)]
        conn = writer.add_connection(topic, msgtype, typestore=store, offered_qos_profiles=qos)
        truth_conn = writer.add_connection(TRUTH_TOPIC, _VECTOR3STAMPED, typestore=store,
                                           offered_qos_profiles=qos)
        for ns, msg, truth in _scenario_messages(states, message_type, frame_id, stamps):
            writer.write(conn, ns, store.serialize_cdr(msg, msgtype))
            writer.write(truth_conn, ns, store.serialize_cdr(truth, _VECTOR3STAMPED))
        writer.close()
    except BaseException as exc:
        _discard(writer, path, exc)
    return path


# --------------------------------------------------------------------------- #
# Reading
# --------------------------------------------------------------------------- #
def _bag_error(path: Path, exc: BaseException) -> InputError:
    reason = str(exc) or type(exc).__name__
    return InputError(f"cannot read the bag {str(path)!r}: {reason}")


def _open_reader(in_dir: object):
    """An open rosbags Reader of the rosbag2 folder ``in_dir``.

    Raises
    ------
    InputError
        Missing path, no or bad metadata.yaml, missing or corrupt storage file.
    """
    from rosbags.rosbag2 import Reader
    path = Path(in_dir)
    if not path.exists():
        raise InputError(f"cannot read the bag {str(path)!r}: no such file or folder")
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        raise InputError(f"cannot read the bag {str(path)!r}: not a rosbag2 folder "
                         f"(no metadata.yaml)")
    try:
        reader = Reader(path)
        reader.open()
    except Exception as exc:     # rosbags' ReaderError, and whatever corrupt files raise
        raise _bag_error(path, exc) from None
    return reader


def _storage_of(reader) -> str:
    """'sqlite3' if every storage file of ``reader`` is sqlite3, else 'mcap'."""
    from rosbags.rosbag2.storage_sqlite3 import Sqlite3Reader
    storage = reader.storage
    parts = getattr(storage, "storages", None) or [storage]
    return "sqlite3" if all(isinstance(s, Sqlite3Reader) for s in parts) else "mcap"


def _select_topic(reader, topic: str | None, path: Path) -> tuple[str, str, list]:
    """(topic, ROS type, its connections) of the input."""
    supported: dict[str, set] = {}
    for conn in reader.connections:
        if conn.msgtype in INPUT_TYPES:
            supported.setdefault(conn.topic, set()).add(conn.msgtype)
    listing = ", ".join(f"{t} ({'/'.join(sorted(m))})" for t, m in sorted(supported.items()))
    kinds = ", ".join(INPUT_TYPES)
    if topic is None:
        if not supported:
            present = ", ".join(sorted({f"{c.topic} ({c.msgtype})" for c in reader.connections}))
            raise InputError(f"bag {str(path)!r} has no topic of a supported input type "
                             f"({kinds}); it has: {present or 'no topics'}")
        if len(supported) > 1:
            raise InputError(f"bag {str(path)!r} has several input topics: {listing}; "
                             f"choose one (topic / --topic)")
        topic = next(iter(supported))
    elif topic not in supported:
        present = {c.topic: c.msgtype for c in reader.connections}
        if topic in present:
            raise InputError(f"topic {topic!r} of bag {str(path)!r} has type "
                             f"{present[topic]}, not a supported input type ({kinds})")
        raise InputError(f"bag {str(path)!r} has no topic {topic!r}; input topics: "
                         f"{listing or 'none'}")
    types = supported[topic]
    if len(types) > 1:
        raise InputError(f"topic {topic!r} of bag {str(path)!r} carries several types: "
                         f"{', '.join(sorted(types))}")
    msgtype = next(iter(types))
    conns = [c for c in reader.connections if c.topic == topic and c.msgtype == msgtype]
    return topic, msgtype, conns


def _messages(reader, conns, path: Path) -> Iterator[tuple]:
    """(connection, log time, raw bytes) in log-time order; read errors -> InputError."""
    try:
        iterator = iter(reader.messages(connections=conns))
    except Exception as exc:
        raise _bag_error(path, exc) from None
    while True:
        try:
            item = next(iterator)
        except StopIteration:
            return
        except Exception as exc:  # corrupt chunk, truncated file, bad index
            raise _bag_error(path, exc) from None
        yield item


# --------------------------------------------------------------------------- #
# Replay
# --------------------------------------------------------------------------- #
@dataclass(frozen=True)
class ReplaySummary:
    """What :func:`replay_bag` did.

    Attributes
    ----------
    input_path, output_path : str
    topic, msgtype : str
        The input topic and its ROS 2 type.
    inputs : int
        Messages read from the input topic.
    accepted : int
        Inputs the estimator accepted (given to the triad).
    rejected : dict
        Rejected inputs by reason: the estimator's reasons (``non_finite``,
        ``out_of_order``, ``duplicate_stamp``, ...), ``conversion_error``
        (malformed CDR) and ``processing_error``; only reasons that occurred.
    readings : int
        Triad readings (ODR samples) produced.
    outputs : int
        ``/imu/data_raw`` messages written (readings with every drive locked).
    unlocked : int
        Readings not published on ``/imu/data_raw`` because a drive was not locked.
    non_finite : int
        Readings dropped because a value was not finite (none written anywhere).
    saturated, large_deflection : int
        Readings flagged saturated / large deflection on some axis.
    resets, slips : int
        Time-jump resets and skipped input pauses (the node's rules).
    skipped_s : float
        Model time skipped by the slips [s].
    first_stamp_ns, last_stamp_ns : int or None
        Stamps of the first and last ``/imu/data_raw`` message.
    input_first_ns, input_last_ns : int or None
        Log times of the first and last input message.
    rms_error_rad_s : tuple of 3 floats, or None
        Per axis RMS of emulated minus true rate over the published readings
        (all drive loops locked) [rad/s]; None if there were none.
    rate_std_rad_s : tuple of 3 floats
        sqrt of the triad's ``rate_variance_rad2_s2`` (the published covariance).
    output_rate_hz : float
        The triad's output data rate [Hz].
    """

    input_path: str
    output_path: str
    topic: str
    msgtype: str
    inputs: int
    accepted: int
    rejected: dict
    readings: int
    outputs: int
    unlocked: int
    non_finite: int
    saturated: int
    large_deflection: int
    resets: int
    slips: int
    skipped_s: float
    first_stamp_ns: int | None
    last_stamp_ns: int | None
    input_first_ns: int | None
    input_last_ns: int | None
    rms_error_rad_s: tuple | None
    rate_std_rad_s: tuple
    output_rate_hz: float

    def lines(self) -> list[str]:
        """The summary as text lines (what ``gyro-sim bag replay`` prints)."""
        def span(a, b):
            return "-" if a is None else f"{a} .. {b} ns ({(b - a) / _NS:.3f} s)"
        rejected = ", ".join(f"{k} {v}" for k, v in sorted(self.rejected.items())) or "none"
        rms = ("-" if self.rms_error_rad_s is None else
               " ".join(f"{v:.3e}" for v in self.rms_error_rad_s))
        return [
            f"input:      {self.input_path} {self.topic} ({self.msgtype})",
            f"output:     {self.output_path}",
            f"inputs:     {self.inputs} read, {self.accepted} accepted, rejected: {rejected}",
            f"input span: {span(self.input_first_ns, self.input_last_ns)}",
            f"readings:   {self.readings} at {self.output_rate_hz:g} Hz; {IMU_TOPIC}: "
            f"{self.outputs} (drive not locked: {self.unlocked}, non-finite dropped: "
            f"{self.non_finite})",
            f"imu span:   {span(self.first_stamp_ns, self.last_stamp_ns)}",
            f"flags:      saturated {self.saturated}, large deflection {self.large_deflection}, "
            f"resets {self.resets}, skips {self.slips} ({self.skipped_s:.3f} s)",
            f"rms error:  {rms} rad/s (x y z, emulated - true, drive locked)",
            f"rate std:   {' '.join(f'{v:.3e}' for v in self.rate_std_rad_s)} rad/s "
            f"(published covariance)",
        ]


def _node_default(name: str):
    """Default of gyro_node parameter ``name`` (the node's own declaration)."""
    from gyro_sim_ros.ros import parameters as P      # rcl_interfaces messages, no rclpy
    return P.SPECS[name].default


def _pipeline(config, calibration, seed: int) -> InputPipeline:
    """gyro_node's input pipeline (model time, estimator, triad: gyro_sim_ros/pipeline.py)
    with the node's default estimator limits and time thresholds."""
    from gyro_sim_ros.sensor import GyroTriad
    estimator = estimator_from_parameters(_node_default)

    def make_triad(start_time_s: float):
        return GyroTriad(config, seed=seed, start_time_s=start_time_s, calibration=calibration)
    return InputPipeline(estimator, make_triad, float(config.electronics.output_rate_hz),
                         float(_node_default("max_step_s")),
                         int(round(float(_node_default("time_jump_reset_s")) * 1e9)))


def replay_bag(in_dir: object, out_dir: object, topic: str | None = None,
               preset: str = "table3", seed: int = 0, config=None, calibration=None,
               progress: Callable[[int, int], None] | None = None) -> ReplaySummary:
    """Run the emulated gyro triad on a bag's base motion and write the outputs as a bag.

    Parameters
    ----------
    in_dir : path
        A rosbag2 folder (mcap or sqlite3; with its metadata.yaml).
    out_dir : path
        The output bag folder (must not exist or be empty); same storage as the input.
    topic : str or None
        The input topic; None: the bag's only topic of a supported type
        (:data:`INPUT_TYPES`).
    preset : str
        ``SensorConfig.preset`` name (ignored if ``config`` is given).
    seed : int
        Noise seed of the triad (as the node's ``seed``).
    config : SensorConfig or None
        The device; default ``SensorConfig.preset(preset)``.
    calibration : Calibration or None
        The factory calibration of ``config``; None: :func:`calibrate` (a few
        seconds, cached per process and configuration).
    progress : callable or None
        Called as ``progress(done, total)`` (input messages) every 1000 inputs
        and at the end.

    Returns
    -------
    ReplaySummary

    Raises
    ------
    InputError
        Unreadable / missing / corrupt bag, no or ambiguous input topic, an
        existing non-empty ``out_dir``, a write error.
    ParameterError
        Unknown preset, or a calibration of another configuration.
    """
    from gyro_sim_ros.sensor import SensorConfig, calibrate
    from gyro_sim_ros.sensor.triad import LargeDeflectionWarning

    in_path = Path(in_dir)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed must be an integer >= 0, got {seed!r}")
    if config is None:
        config = SensorConfig.preset(preset)
    if calibration is not None and not calibration.matches(config):
        raise ParameterError("calibration was made for a different device/drive/electronics "
                             "config")

    reader = _open_reader(in_path)
    try:
        topic, msgtype, conns = _select_topic(reader, topic, in_path)
        storage = _storage_of(reader)
        total = sum(c.msgcount for c in conns)
        out_path = _prepare_out_dir(out_dir)
        if calibration is None:     # after the input checks: it takes a few seconds
            calibration = calibrate(config)
        pipeline = _pipeline(config, calibration, int(seed))
        probe = pipeline.spare = pipeline.make_triad(MODEL_T0_NS / 1e9)   # also the first triad
        variance = np.asarray(probe.rate_variance_rad2_s2, dtype=float).reshape(3)
        if not np.all(np.isfinite(variance)) or np.any(variance < 0):
            raise ParameterError(f"triad rate variance is not finite/non-negative: {variance}")
        imu_encoder = ImuEncoder(OUTPUT_FRAME_ID, np.diag(variance).reshape(9).tolist(), None)
        vector3 = Vector3StampedEncoder(OUTPUT_FRAME_ID)
        writer = _open_writer(out_path, storage)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", LargeDeflectionWarning)   # counted instead
                summary = _replay(reader, conns, in_path, out_path, topic, msgtype, total,
                                  pipeline, imu_encoder, vector3, writer, progress, variance)
            writer.close()
        except BaseException as exc:
            _discard(writer, out_path, exc)
    finally:
        reader.close()
    return summary


def _replay(reader, conns, in_path, out_path, topic, msgtype, total, pipeline,
            imu_encoder, vector3, writer, progress, variance) -> ReplaySummary:
    """The replay loop of :func:`replay_bag` (see the module docstring)."""
    store = _typestore()
    decode = INPUT_TYPES[msgtype]
    write = writer.write
    in_conns = {}
    for conn in conns:                      # the input topic, copied through as it is
        qos = list(getattr(conn.ext, "offered_qos_profiles", []) or [])
        in_conns[conn.id] = writer.add_connection(topic, msgtype, typestore=store,
                                                  offered_qos_profiles=qos)
    out_qos = [_qos(50)]                    # the node's publishers: reliable, depth 50
    out_conns = {name: writer.add_connection(name, kind, typestore=store,
                                             offered_qos_profiles=out_qos)
                 for name, kind in OUTPUT_TOPICS.items()}
    c_imu, c_true = out_conns[IMU_TOPIC], out_conns["/gyro/true_rate"]
    c_in_phase, c_quad = out_conns["/gyro/in_phase"], out_conns["/gyro/quadrature"]

    inputs = 0
    rejected: dict[str, int] = {}
    readings = outputs = unlocked = non_finite = saturated = large = 0
    first_out = last_out = None
    first_in = last_in = None
    sq = [0.0, 0.0, 0.0]
    for conn, log_ns, data in _messages(reader, conns, in_path):
        inputs += 1
        if first_in is None:
            first_in = log_ns
        last_in = log_ns
        write(in_conns[conn.id], log_ns, data)
        try:
            if decode is None:              # Twist: no header, stamped on arrival (log time)
                ns, raw = log_ns, decode_twist(data, 0.0)
            else:
                ns, raw = decode(data)
        except Exception:                   # malformed CDR: dropped and counted (as the node)
            rejected[CONVERSION_ERROR] = rejected.get(CONVERSION_ERROR, 0) + 1
            result = None
        else:
            try:
                result = pipeline.push(raw, ns)
            except Exception:               # never let one message end the replay (as the node)
                rejected[PROCESSING_ERROR] = rejected.get(PROCESSING_ERROR, 0) + 1
                result = None
        # outputs: stamped at their ODR instants, logged when their input was (as a recording
        # of the live node would have them), so the file stays in log-time order
        if result is not None and not isinstance(result, Rejection):  # rejections: counts below
            for stamp_s, fields, (ready, sat, big) in zip(result.stamps, result.floats,
                                                          result.flags):
                readings += 1
                saturated += True in sat
                large += True in big
                if not rows_finite(fields):
                    non_finite += 1
                    continue
                ns_out = pipeline.stamp_ns(stamp_s)
                if ns_out < 0:
                    continue
                sec, nanosec = divmod(ns_out, _NS)
                rate, in_phase, quadrature, true_rate = fields[0], fields[1], fields[2], fields[3]
                if False not in ready:
                    write(c_imu, log_ns, imu_encoder.encode(sec, nanosec, *rate))
                    outputs += 1
                    if first_out is None:
                        first_out = ns_out
                    last_out = ns_out
                    for i in range(3):
                        d = rate[i] - true_rate[i]
                        sq[i] += d * d
                else:
                    unlocked += 1
                write(c_true, log_ns, vector3.encode(sec, nanosec, *true_rate))
                write(c_in_phase, log_ns, vector3.encode(sec, nanosec, *in_phase))
                write(c_quad, log_ns, vector3.encode(sec, nanosec, *quadrature))
        if progress is not None and inputs % 1000 == 0:
            progress(inputs, total)
    if progress is not None:
        progress(inputs, total)
    for reason, n in pipeline.estimator.counts.items():      # the estimator's reasons
        if n:
            rejected[reason.value] = n
    rms = None if outputs == 0 else tuple(math.sqrt(s / outputs) for s in sq)
    return ReplaySummary(
        input_path=str(in_path), output_path=str(out_path), topic=topic, msgtype=msgtype,
        inputs=inputs, accepted=pipeline.estimator.accepted,
        rejected=dict(sorted(rejected.items())),
        readings=readings, outputs=outputs, unlocked=unlocked, non_finite=non_finite,
        saturated=saturated, large_deflection=large, resets=pipeline.resets,
        slips=pipeline.skips, skipped_s=pipeline.skipped_ns / 1e9,
        first_stamp_ns=first_out, last_stamp_ns=last_out, input_first_ns=first_in,
        input_last_ns=last_in, rms_error_rad_s=rms,
        rate_std_rad_s=tuple(float(math.sqrt(v)) for v in variance),
        output_rate_hz=pipeline.output_rate_hz)


# --------------------------------------------------------------------------- #
# Plot
# --------------------------------------------------------------------------- #
def replay_series(bag_dir: object) -> dict[str, np.ndarray]:
    """Arrays of a :func:`replay_bag` output: ``true_ns`` (N,), ``true`` (N, 3) from
    /gyro/true_rate; ``imu_ns`` (M,), ``imu`` (M, 3) from /imu/data_raw [ns, rad/s]."""
    path = Path(bag_dir)
    reader = _open_reader(path)
    store = _typestore()
    series: dict[str, list] = {"/gyro/true_rate": [], IMU_TOPIC: []}
    try:
        conns = [c for c in reader.connections if c.topic in series]
        missing = set(series) - {c.topic for c in conns}
        if missing:
            raise InputError(f"bag {str(path)!r} is not a replay output: no "
                             f"{', '.join(sorted(missing))}")
        for conn, _, data in _messages(reader, conns, path):
            msg = store.deserialize_cdr(data, conn.msgtype)
            v = msg.angular_velocity if conn.topic == IMU_TOPIC else msg.vector
            ns = msg.header.stamp.sec * _NS + msg.header.stamp.nanosec
            series[conn.topic].append((ns, v.x, v.y, v.z))
    finally:
        reader.close()

    def split(rows):
        a = np.array(rows, dtype=object).reshape(-1, 4)
        return a[:, 0].astype(np.int64), a[:, 1:].astype(float)
    true_ns, true = split(series["/gyro/true_rate"])
    imu_ns, imu = split(series[IMU_TOPIC])
    return {"true_ns": true_ns, "true": true, "imu_ns": imu_ns, "imu": imu}


def plot_replay(bag_dir: object, png: object, title: str | None = None) -> Path:
    """PNG of a :func:`replay_bag` output: per axis the true and the emulated rate
    [rad/s] over time, and the error emulated - true [rad/s] (Agg backend).

    Raises
    ------
    InputError
        Not a readable replay output, or the PNG cannot be written.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    s = replay_series(bag_dir)
    if len(s["true_ns"]) == 0:
        raise InputError(f"bag {str(bag_dir)!r} has no readings to plot")
    t0 = int(s["true_ns"][0])
    t_true = (s["true_ns"] - t0) / 1e9
    t_imu = (s["imu_ns"] - t0) / 1e9
    index = {int(ns): i for i, ns in enumerate(s["true_ns"])}
    match = np.array([index.get(int(ns), -1) for ns in s["imu_ns"]], dtype=int)
    ok = match >= 0
    error = s["imu"][ok] - s["true"][match[ok]]

    fig = Figure(figsize=(11, 8.5))
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 2, sharex=True)
    for i, axis in enumerate("xyz"):
        ax = axes[i, 0]
        ax.plot(t_imu, s["imu"][:, i], label=f"emulated ({IMU_TOPIC})", color="tab:blue",
                lw=0.7, alpha=0.8)
        ax.plot(t_true, s["true"][:, i], label="true", color="k", lw=1.2, zorder=3)
        ax.set_ylabel(f"rate {axis} [rad/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
        ax = axes[i, 1]
        ax.plot(t_imu[ok], error[:, i], color="tab:red", lw=0.7)
        ax.set_ylabel(f"error {axis} [rad/s]")
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel(f"time since the first reading [s] (t0 = {t0} ns)")
    axes[0, 0].set_title("true vs emulated angular rate")
    axes[0, 1].set_title("emulated - true")
    fig.suptitle(title or f"replay {Path(bag_dir).name}")
    fig.tight_layout()
    out = Path(png)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, dpi=110)
    except OSError as exc:
        raise InputError(f"cannot write the plot {str(out)!r}: {exc}") from None
    return out
