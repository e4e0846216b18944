"""Record a motion scenario as a rosbag2 folder (``gyro-sim scenario record``; docs/BAGS.md).

The folder holds ``metadata.yaml`` (version 9) and one ``.mcap`` (storage ``mcap``)
with the samples of a :mod:`gyro_sim_ros.scenarios` scenario, serialized by
``rosbags``' own CDR serializer (independent of :mod:`gyro_sim_ros.ros.cdr`, which
the replay decodes them with):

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
nanoseconds; ``start_ns`` defaults to :data:`~gyro_sim_ros.bag.topics.START_NS`,
2023-11-14T22:13:20Z) and logged at that same time. Every connection offers a
sensor publisher's QoS: reliable, volatile, keep last 10.
"""

from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Callable, Iterable, Iterator

import numpy as np

from gyro_sim_ros.bag._rosbag2 import (
    bag_writer,
    prepare_out_dir,
    sensor_qos,
    typestore,
)
from gyro_sim_ros.bag.batched_writes import BatchedWriter
from gyro_sim_ros.bag.interrupts import deferred_interrupts
from gyro_sim_ros.bag.mcap_storage import DEFAULT_COMPRESSION, preset
from gyro_sim_ros.bag.topics import MESSAGE_TYPES, NS_PER_S, ODOM_FRAME_ID, START_NS, TRUTH_TOPIC, VECTOR3STAMPED
from gyro_sim_ros.errors import InputError
from gyro_sim_ros.motion_input import quaternion_to_matrix

#: A fully qualified ROS 2 topic name (the rcl rules: '/'-separated tokens of alphanumerics
#: and '_', no token starting with a digit, no '__', no empty token or trailing '/').
_TOPIC_NAME = re.compile(r"(?:/(?!\d)(?!\w*__)\w+)+", re.ASCII)

#: Depth of the recorded connections' offered QoS (a sensor publisher's).
RECORD_QOS_DEPTH = 10


# --------------------------------------------------------------------------- #
# Arguments
# --------------------------------------------------------------------------- #
def _is_positive_number(value: object) -> bool:
    return (not isinstance(value, bool) and isinstance(value, (int, float))
            and math.isfinite(value) and value > 0)


def _check_frame_id(frame_id: object) -> None:
    if not isinstance(frame_id, str) or not frame_id or frame_id.startswith("/") \
            or any(c.isspace() or c == "\0" for c in frame_id):
        raise InputError(f"frame_id must be a non-empty frame id without a leading '/', "
                         f"spaces or NUL, got {frame_id!r}")


def _check_topic(topic: object) -> None:
    if not isinstance(topic, str) or not _TOPIC_NAME.fullmatch(topic):
        raise InputError(f"topic must be an absolute ROS topic name such as '/base_motion' "
                         f"(tokens of letters, digits and '_', not starting with a digit, "
                         f"separated by single '/'), got {topic!r}")


def _check_scenario_seed(seed: object) -> None:
    from gyro_sim_ros.scenarios.definition import MAX_SEED
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)
                             or not 0 <= seed <= MAX_SEED):
        raise InputError(f"scenario_seed must be None or an integer in [0, {MAX_SEED}], "
                         f"got {seed!r}")


def _check_record_args(rate_hz, duration_s, message_type, frame_id, topic, start_ns) -> None:
    if not _is_positive_number(rate_hz):
        raise InputError(f"rate_hz must be a finite number > 0, got {rate_hz!r}")
    if duration_s is not None and not _is_positive_number(duration_s):
        raise InputError(f"duration_s must be a finite number > 0 or None, got {duration_s!r}")
    if message_type not in MESSAGE_TYPES:
        raise InputError(f"message_type {message_type!r} is not one of "
                         f"{', '.join(MESSAGE_TYPES)}")
    _check_frame_id(frame_id)
    _check_topic(topic)
    if isinstance(start_ns, bool) or not isinstance(start_ns, int) or not 0 < start_ns < 2**62:
        raise InputError(f"start_ns must be a positive integer [ns], got {start_ns!r}")


# --------------------------------------------------------------------------- #
# Messages
# --------------------------------------------------------------------------- #
def stamp_grid(k: int, rate: Fraction) -> int:
    """Return round(k * 1e9 / rate) [ns], exact in integers (the rate's float value as a fraction).

    ``round`` of the exact quotient, ties to even, as ``round(Fraction(k * 1e9) / rate)``
    (in integers: that costs ~10x less per sample).
    """
    return stamps_grid(k, 1, rate)[0]


def stamps_grid(k0: int, count: int, rate: Fraction) -> list[int]:
    """Return :func:`stamp_grid` of k = k0 .. k0 + count - 1 [ns]."""
    numerator, scale = rate.numerator, NS_PER_S * rate.denominator
    stamps = []
    for k in range(k0, k0 + count):
        quotient, remainder = divmod(k * scale, numerator)
        twice = 2 * remainder
        if twice > numerator or (twice == numerator and quotient & 1):
            quotient += 1
        stamps.append(quotient)
    return stamps


def _vector3(values: Iterable[float]):
    return typestore().types["geometry_msgs/msg/Vector3"](*(float(c) for c in values))


def _twist(state):
    return typestore().types["geometry_msgs/msg/Twist"](
        linear=_vector3(state.linear_velocity), angular=_vector3(state.angular_velocity))


def _quaternion(state):
    return typestore().types["geometry_msgs/msg/Quaternion"](
        *(float(c) for c in state.orientation))


def _twist_stamped_message(state, header, position):
    return typestore().types["geometry_msgs/msg/TwistStamped"](header=header, twist=_twist(state))


def _imu_message(state, header, position):
    zeros9 = np.zeros(9)                   # data present, covariance unknown (REP 145)
    return typestore().types["sensor_msgs/msg/Imu"](
        header=header, orientation=_quaternion(state), orientation_covariance=zeros9,
        angular_velocity=_vector3(state.angular_velocity), angular_velocity_covariance=zeros9,
        linear_acceleration=_vector3(state.specific_force),
        linear_acceleration_covariance=zeros9)


def _odometry_message(state, header, position):
    types = typestore().types
    zeros36 = np.zeros(36)
    odom_header = types["std_msgs/msg/Header"](stamp=header.stamp, frame_id=ODOM_FRAME_ID)
    pose = types["geometry_msgs/msg/Pose"](
        position=types["geometry_msgs/msg/Point"](*(float(c) for c in position)),
        orientation=_quaternion(state))
    return types["nav_msgs/msg/Odometry"](
        header=odom_header, child_frame_id=header.frame_id,
        pose=types["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=zeros36),
        twist=types["geometry_msgs/msg/TwistWithCovariance"](twist=_twist(state),
                                                              covariance=zeros36))


_MESSAGE_BUILDERS = {
    "twist_stamped": _twist_stamped_message,
    "imu": _imu_message,
    "odometry": _odometry_message,
}


class WorldPosition:
    """Trapezoidal integral of the world-frame velocity R(q) V [m]: the Odometry position.

    (0, 0, 0) at the first sample.
    """

    def __init__(self) -> None:
        self.position = np.zeros(3)
        self._previous: tuple[int, np.ndarray] | None = None   # (stamp, world velocity)

    def advance(self, state, ns: int) -> np.ndarray:
        """Return the position at ``state``, stamped ``ns`` (stamps increase) [m]."""
        world_v = quaternion_to_matrix(state.orientation) @ np.asarray(
            state.linear_velocity, dtype=float)
        if self._previous is not None:
            previous_ns, previous_v = self._previous
            self.position = self.position + 0.5 * (ns - previous_ns) / NS_PER_S * (
                world_v + previous_v)
        self._previous = (ns, world_v)
        return self.position


#: The state fields a base-motion message carries, in the order of its template's values
#: (Odometry: the position first).
TEMPLATE_FIELDS = {
    "twist_stamped": ("linear_velocity", "angular_velocity"),
    "imu": ("orientation", "angular_velocity", "specific_force"),
    "odometry": ("orientation", "linear_velocity", "angular_velocity"),
}
_FIELD_SIZES = {"orientation": 4}


def _state_of(message_type: str, values) -> tuple:
    """Return (a state-like object, position) holding ``values`` as :data:`TEMPLATE_FIELDS` orders them."""
    from types import SimpleNamespace
    at, position = 0, None
    if message_type == "odometry":
        at, position = 3, values[:3]
    fields = {}
    for name in TEMPLATE_FIELDS[message_type]:
        size = _FIELD_SIZES.get(name, 3)
        fields[name] = values[at:at + size]
        at += size
    return SimpleNamespace(**fields), position


def motion_template(message_type: str, frame_id: str):
    """Return the :class:`~gyro_sim_ros.bag.cdr_templates.TemplateEncoder` of the base-motion message.

    Its values: the :data:`TEMPLATE_FIELDS` of ``message_type`` in order (Odometry: the
    position first); the bytes of ``serialize_cdr`` of the message :data:`_MESSAGE_BUILDERS`
    builds.
    """
    from gyro_sim_ros.bag.cdr_templates import TemplateEncoder
    types = typestore().types
    build_message = _MESSAGE_BUILDERS[message_type]
    names = TEMPLATE_FIELDS[message_type]

    def build(sec, nanosec, values):
        header = types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](
            sec=sec, nanosec=nanosec), frame_id=frame_id)
        state, position = _state_of(message_type, values)
        return build_message(state, header, position)
    n_values = sum(_FIELD_SIZES.get(name, 3) for name in names) + (3 if message_type == "odometry" else 0)
    return TemplateEncoder(build, MESSAGE_TYPES[message_type], n_values)


def _motion_encoder(message_type: str, frame_id: str):
    """Return ``encode(state, ns, position) -> bytes``: the base-motion message's CDR, fast."""
    template = motion_template(message_type, frame_id)
    names = TEMPLATE_FIELDS[message_type]

    def encode(state, ns: int, position) -> bytes:
        values = [] if position is None else list(position)
        for name in names:
            values += getattr(state, name)
        sec, nanosec = divmod(ns, NS_PER_S)
        return template.encode(sec, nanosec, values)
    return encode


def truth_template(frame_id: str):
    """Return the TemplateEncoder of the truth Vector3Stamped (values: the angular acceleration)."""
    from gyro_sim_ros.bag.cdr_templates import TemplateEncoder
    types = typestore().types

    def build(sec, nanosec, values):
        header = types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](
            sec=sec, nanosec=nanosec), frame_id=frame_id)
        return types[VECTOR3STAMPED](header=header, vector=_vector3(values))
    return TemplateEncoder(build, VECTOR3STAMPED, 3)


def _truth_encoder(frame_id: str):
    """Return ``encode(state, ns) -> bytes``: the truth Vector3Stamped's CDR, fast."""
    template = truth_template(frame_id)

    def encode(state, ns: int) -> bytes:
        sec, nanosec = divmod(ns, NS_PER_S)
        return template.encode(sec, nanosec, state.angular_acceleration)
    return encode


# --------------------------------------------------------------------------- #
# Recording
# --------------------------------------------------------------------------- #
def record_scenario(name: str, out_dir: object, rate_hz: float = 1000.0,
                    duration_s: float | None = None, message_type: str = "twist_stamped",
                    frame_id: str = "base_link", topic: str = "/base_motion",
                    start_ns: int = START_NS, compression: str = DEFAULT_COMPRESSION,
                    progress: Callable[[float], None] | None = None,
                    scenario_seed: int | None = None) -> Path:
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
        ``twist_stamped``, ``imu`` or ``odometry`` (:data:`~gyro_sim_ros.bag.topics.MESSAGE_TYPES`).
    frame_id : str
        Body frame (TwistStamped / Imu header, Odometry child frame, truth header).
    topic : str
        Absolute topic of the base motion.
    start_ns : int
        Stamp and log time of the first sample [ns since the epoch].
    compression : str
        MCAP chunk compression preset (:data:`gyro_sim_ros.bag.mcap_storage.PRESETS`).
    progress : callable or None
        Called as ``progress(fraction)`` every 1000 samples and at the end.
    scenario_seed : int or None
        Replaces the scenario file's ``seed`` (the base of its random terms' seeds,
        docs/SCENARIOS.md); None: the file's.

    Ctrl-C or SIGTERM (in the main thread) finalizes the bag with the messages written so
    far, between two messages, and is re-raised as a KeyboardInterrupt
    (:mod:`gyro_sim_ros.bag.interrupts`).

    Returns
    -------
    Path
        ``out_dir``, holding ``metadata.yaml`` and ``<folder name>.mcap``.

    Raises
    ------
    InputError
        Unknown scenario, a bad argument, an existing non-empty ``out_dir`` or a
        write error (the half-written folder is removed).
    """
    samples = serialized_samples(name, rate_hz, duration_s, message_type, frame_id, topic,
                                 start_ns, scenario_seed)
    preset(compression)
    path = prepare_out_dir(out_dir)
    with deferred_interrupts(), bag_writer(path, "mcap", compression,
                                              finalize_on_interrupt=True) as writer:
        _write_scenario(writer, samples, progress)
    return path


@dataclass(frozen=True)
class SerializedSamples:
    """A scenario's samples as CDR bytes, ready to write or to replay.

    Attributes
    ----------
    topic, msgtype : str
        The base-motion topic and its ROS 2 type (the truth is on :data:`TRUTH_TOPIC`).
    total : int
        About how many samples there are (for progress fractions).
    samples : iterator of (int, bytes, bytes)
        (stamp = log time [ns], base-motion message, truth message).
    """

    topic: str
    msgtype: str
    total: int
    samples: Iterator[tuple]


def serialized_samples(name: str, rate_hz: float = 1000.0, duration_s: float | None = None,
                       message_type: str = "twist_stamped", frame_id: str = "base_link",
                       topic: str = "/base_motion", start_ns: int = START_NS,
                       scenario_seed: int | None = None) -> SerializedSamples:
    """Return scenario ``name``'s samples serialized as :func:`record_scenario` writes them.

    Same arguments and checks as :func:`record_scenario`.
    """
    from gyro_sim_ros import scenarios
    scenario = checked_scenario(name, rate_hz, duration_s, message_type, frame_id, topic,
                                start_ns, scenario_seed)
    states = scenarios.iter_scenario(scenario, float(rate_hz), duration_s)  # t_k = k / rate
    rate = Fraction(float(rate_hz))
    stamps = (start_ns + stamp_grid(k, rate) for k in itertools.count())
    msgtype = MESSAGE_TYPES[message_type]
    length_s = scenario.duration_s if duration_s is None else duration_s
    encode_motion = _motion_encoder(message_type, frame_id)
    encode_truth = _truth_encoder(frame_id)

    def serialize() -> Iterator[tuple]:
        odometry = WorldPosition() if message_type == "odometry" else None
        for state, ns in zip(states, stamps, strict=False):     # stamps: unbounded
            position = None if odometry is None else odometry.advance(state, ns)
            yield ns, encode_motion(state, ns, position), encode_truth(state, ns)
    return SerializedSamples(topic, msgtype, max(1, int(length_s * float(rate_hz)) + 1),
                             serialize())


def checked_scenario(name: str, rate_hz: float, duration_s: float | None, message_type: str,
                     frame_id: str, topic: str, start_ns: int, scenario_seed: int | None):
    """Check :func:`record_scenario`'s arguments; return the scenario (InputError otherwise)."""
    from gyro_sim_ros import scenarios
    _check_record_args(rate_hz, duration_s, message_type, frame_id, topic, start_ns)
    _check_scenario_seed(scenario_seed)
    return scenarios.get_scenario(name, seed=scenario_seed)


def _write_scenario(writer, samples: SerializedSamples,
                    progress: Callable[[float], None] | None = None) -> None:
    """Add the motion and truth connections to ``writer`` and write ``samples``."""
    store = typestore()
    qos = [sensor_qos(RECORD_QOS_DEPTH)]
    motion = writer.add_connection(samples.topic, samples.msgtype, typestore=store,
                                   offered_qos_profiles=qos)
    truth = writer.add_connection(TRUTH_TOPIC, VECTOR3STAMPED, typestore=store,
                                  offered_qos_profiles=qos)
    batches = BatchedWriter(writer)      # flushed between samples: an interrupt never splits a pair
    for k, (ns, motion_cdr, truth_cdr) in enumerate(samples.samples, start=1):
        batches.flush_if_full()
        batches.write(motion, ns, motion_cdr)
        batches.write(truth, ns, truth_cdr)
        if progress is not None and k % 1000 == 0:
            progress(min(1.0, k / samples.total))
    batches.flush()
    if progress is not None:
        progress(1.0)


__all__ = ["record_scenario", "stamp_grid", "serialized_samples", "SerializedSamples",
           "RECORD_QOS_DEPTH", "TEMPLATE_FIELDS", "stamps_grid", "WorldPosition", "checked_scenario",
           "motion_template", "truth_template"]
