"""Replay a rosbag2 folder's base motion through the emulated gyro into a new bag.

``gyro-sim bag replay``; docs/BAGS.md. Any rosbag2 folder (mcap or sqlite3 storage) that ``rosbags`` reads. The input
topic's raw CDR bytes go through the decoders of :mod:`gyro_sim_ros.ros.cdr`,
the node's :class:`~gyro_sim_ros.motion_input.MotionEstimator` and a
:class:`~gyro_sim_ros.sensor.GyroTriad`, under the node's time rules with the
node's default parameters (:class:`gyro_sim_ros.pipeline.InputPipeline`, the
same object the node runs): model time from the header stamps (Twist: the bag
log time, as the node stamps a Twist on arrival), origin = first accepted stamp
- 1 s, a reset on a jump back of more than ``time_jump_reset_s``, a skip of
steps longer than ``max_step_s``.

The output bag (same storage format) holds the input topic copied through (same
type, bytes and log times) and the node's outputs, each stamped at its reading's
ODR instant and logged at the log time of the input that produced it (as a
recording of the live node would have them). So the output is in log-time order
whenever the input is, even when the header stamps are not on the log clock:

* ``/imu/data_raw`` (``sensor_msgs/msg/Imu``, frame ``imu_link``): the emulated
  rate, covariance diag(rate_variance_rad2_s2), orientation and linear
  acceleration unreported (covariance[0] = -1, REP 145), only once all three
  drive loops are locked (the node's default, ``publish_unlocked`` false);
* ``/gyro/true_rate``, ``/gyro/in_phase``, ``/gyro/quadrature``
  (``geometry_msgs/msg/Vector3Stamped``, ``imu_link``): at every reading.

Outputs are serialized by the node's encoders (:mod:`gyro_sim_ros.ros.cdr`); a
non-finite reading is dropped (counted), so no NaN is written; an input that
does not decode or that the pipeline raises on is counted and skipped.

The calibration (the ~2 s virtual rate table) runs once per process and device
configuration (:func:`gyro_sim_ros.sensor.calibrate` caches it in memory), or
is passed in.
"""

from __future__ import annotations

import warnings
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from gyro_sim_ros.bag import mcap_storage
from gyro_sim_ros.bag._rosbag2 import (
    bag_reader,
    bag_writer,
    messages,
    prepare_out_dir,
    recovery_of,
    select_topic,
    sensor_qos,
    storage_of,
    typestore,
)
from gyro_sim_ros.bag.batched_writes import BatchedWriter
from gyro_sim_ros.bag.interrupts import deferred_interrupts
from gyro_sim_ros.bag.mcap_storage import DEFAULT_COMPRESSION
from gyro_sim_ros.bag.summary import CONVERSION_ERROR, PROCESSING_ERROR, ReplaySummary, ReplayTally
from gyro_sim_ros.bag.topics import (
    IMU_TOPIC,
    IN_PHASE_TOPIC,
    NS_PER_S,
    OUTPUT_FRAME_ID,
    OUTPUT_TOPICS,
    QUADRATURE_TOPIC,
    TRUE_RATE_TOPIC,
)
from gyro_sim_ros.errors import InputError, ParameterError
from gyro_sim_ros.motion_input import RawSample, Rejection
from gyro_sim_ros.pipeline import MODEL_T0_NS, Advance, InputPipeline, estimator_from_parameters, rows_finite
from gyro_sim_ros.ros.cdr import (
    ImuEncoder,
    Vector3StampedEncoder,
    decode_imu,
    decode_odometry,
    decode_twist,
    decode_twist_stamped,
)

INPUT_TYPES = {       # ROS 2 type -> CDR decoder of gyro_sim_ros.ros.cdr (None: Twist)
    "geometry_msgs/msg/TwistStamped": decode_twist_stamped,
    "geometry_msgs/msg/Twist": None,
    "sensor_msgs/msg/Imu": decode_imu,
    "nav_msgs/msg/Odometry": decode_odometry,
}
"""Replayable input types (the node's ``input_type`` choices)."""

#: Depth of the outputs' offered QoS (the node's publishers: reliable, depth 50).
_OUTPUT_QOS_DEPTH = 50

#: Progress is reported every this many input messages.
_PROGRESS_EVERY = 1000


# --------------------------------------------------------------------------- #
# The node's pipeline
# --------------------------------------------------------------------------- #
def node_default(name: str):
    """Return the default of gyro_node parameter ``name`` (the node's own declaration)."""
    from gyro_sim_ros.ros import parameters  # rcl_interfaces messages, no rclpy
    return parameters.SPECS[name].default


def node_pipeline(config, calibration, seed: int) -> InputPipeline:
    """Build gyro_node's input pipeline with the node's default parameters.

    Model time, estimator and triad (gyro_sim_ros/pipeline.py), with the node's default
    estimator limits and time thresholds.
    """
    from gyro_sim_ros.sensor import GyroTriad

    def make_triad(start_time_s: float):
        return GyroTriad(config, seed=seed, start_time_s=start_time_s, calibration=calibration)
    return pipeline_of(make_triad, config.electronics.output_rate_hz)


def pipeline_of(make_triad: Callable[[float], object], output_rate_hz: float) -> InputPipeline:
    """Build gyro_node's input pipeline (default parameters) around ``make_triad``.

    ``make_triad(start_time_s)``: a ``GyroTriad``, or anything with its ``update_rows`` (a
    ``GyroFleet``: ``gyro-sim population replay``).
    """
    return InputPipeline(estimator_from_parameters(node_default), make_triad, float(output_rate_hz),
                         float(node_default("max_step_s")),
                         int(round(float(node_default("time_jump_reset_s")) * 1e9)))


def published_variance(pipeline: InputPipeline) -> np.ndarray:
    """Return the per-axis rate variance [rad^2/s^2] the outputs publish.

    It comes from the first triad, built here and left as the pipeline's spare, so it is
    the one that runs.
    """
    probe = pipeline.spare = pipeline.make_triad(MODEL_T0_NS / 1e9)
    variance = np.asarray(probe.rate_variance_rad2_s2, dtype=float).reshape(3)
    if not np.all(np.isfinite(variance)) or np.any(variance < 0):
        raise ParameterError(f"triad rate variance is not finite/non-negative: {variance}")
    return variance


# --------------------------------------------------------------------------- #
# The two ends of a replay
# --------------------------------------------------------------------------- #
Decode = Callable[[bytes, int], tuple[int, RawSample]]


def _decoder(msgtype: str) -> Decode:
    """Return ``decode(data, log_ns) -> (stamp_ns, RawSample)`` for input type ``msgtype``."""
    decode = INPUT_TYPES[msgtype]
    if decode is None:          # Twist: no header, stamped on arrival (the log time)
        return lambda data, log_ns: (log_ns, decode_twist(data, 0.0))
    return lambda data, log_ns: decode(data)


@dataclass(frozen=True)
class ReplayInput:
    """The input topic of a replay (resolved in an open reader, or a scenario's)."""

    path: Path
    topic: str
    msgtype: str
    connections: list
    storage: str
    message_count: int
    decode: Decode
    others: list                 # the other topics' connections, copied through (or none)

    @classmethod
    def resolve(cls, reader, path: Path, topic: str | None,
                copy_others: bool = False) -> ReplayInput:
        # a bag with the emulator's outputs (e.g. from bag record): its /imu/data_raw is one of them
        emulated = TRUE_RATE_TOPIC in {c.topic for c in reader.connections}
        topic, msgtype, conns = select_topic(reader, topic, path, INPUT_TYPES,
                                             not_chosen=OUTPUT_TOPICS if emulated else ())
        ids = {c.id for c in conns}
        others = [c for c in reader.connections
                  if copy_others and c.id not in ids and c.topic not in OUTPUT_TOPICS]
        return cls(path, topic, msgtype, conns, storage_of(reader),
                   sum(c.msgcount for c in conns), _decoder(msgtype), others)

    @classmethod
    def of_connections(cls, path: Path, connections: list, others: list,
                       message_count: int) -> ReplayInput:
        """Return the input of ``connections`` (one topic and type), written to mcap."""
        first = connections[0]
        return cls(path, first.topic, first.msgtype, list(connections), "mcap",
                   message_count, _decoder(first.msgtype), list(others))


@dataclass(frozen=True)
class ReplayOutput:
    """The output bag of a replay: its connections and the node's encoders."""

    writer: BatchedWriter        # flushed between input messages: a batch holds whole samples
    copies: dict                 # input connection id -> its copy in the output
    connections: dict            # output topic -> connection
    imu_encoder: ImuEncoder
    vector3_encoder: Vector3StampedEncoder

    @classmethod
    def open(cls, writer, source: ReplayInput, rate_variance: np.ndarray) -> ReplayOutput:
        store = typestore()
        copies = {}
        for conn in source.connections + source.others:     # copied through as they are
            qos = list(getattr(conn.ext, "offered_qos_profiles", []) or [])
            copies[conn.id] = writer.add_connection(conn.topic, conn.msgtype,
                                                    typestore=store, offered_qos_profiles=qos)
        out_qos = [sensor_qos(_OUTPUT_QOS_DEPTH)]
        connections = {name: writer.add_connection(name, kind, typestore=store,
                                                   offered_qos_profiles=out_qos)
                       for name, kind in OUTPUT_TOPICS.items()}
        covariance = np.diag(rate_variance).reshape(9).tolist()
        return cls(BatchedWriter(writer), copies, connections,
                   ImuEncoder(OUTPUT_FRAME_ID, covariance, None), Vector3StampedEncoder(OUTPUT_FRAME_ID))

    def copy_input(self, conn, log_ns: int, data: bytes) -> None:
        """Write an input message to its copy, unchanged."""
        self.writer.write(self.copies[conn.id], log_ns, data)

    def write_reading(self, log_ns: int, stamp_ns: int, fields: list, locked: bool) -> None:
        """Write one reading (rows rate, in-phase, quadrature, true rate).

        Stamped ``stamp_ns``, logged at ``log_ns``; ``/imu/data_raw`` only if ``locked``.
        """
        sec, nanosec = divmod(stamp_ns, NS_PER_S)
        rate, in_phase, quadrature, true_rate = fields[0], fields[1], fields[2], fields[3]
        write, out, vector3 = self.writer.write, self.connections, self.vector3_encoder
        if locked:
            write(out[IMU_TOPIC], log_ns, self.imu_encoder.encode(sec, nanosec, *rate))
        write(out[TRUE_RATE_TOPIC], log_ns, vector3.encode(sec, nanosec, *true_rate))
        write(out[IN_PHASE_TOPIC], log_ns, vector3.encode(sec, nanosec, *in_phase))
        write(out[QUADRATURE_TOPIC], log_ns, vector3.encode(sec, nanosec, *quadrature))


# --------------------------------------------------------------------------- #
# Replay
# --------------------------------------------------------------------------- #
def check_replay_args(seed, preset: str, config, calibration):
    """Check the replay arguments; return the device config (``config`` or the preset's)."""
    from gyro_sim_ros.sensor import SensorConfig
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed must be an integer >= 0, got {seed!r}")
    if config is None:
        config = SensorConfig.preset(preset)
    if calibration is not None and not calibration.matches(config):
        raise ParameterError("calibration was made for a different device/drive/electronics "
                             "config")
    return config


def replay_bag(in_dir: object, out_dir: object, topic: str | None = None,
               preset: str = "table3", seed: int = 0, config=None, calibration=None,
               progress: Callable[[int, int], None] | None = None,
               compression: str = DEFAULT_COMPRESSION, strict: bool = False,
               copy_others: bool = False, finalize_on_interrupt: bool = False) -> ReplaySummary:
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
    compression : str
        MCAP chunk compression of the output (:data:`gyro_sim_ros.bag.mcap_storage.PRESETS`).
    strict : bool
        Refuse a truncated input (default: replay its complete chunks, and say so in the
        summary's ``recovery``).
    copy_others : bool
        Also copy every other topic of the input (e.g. the scenario truth) through.
    finalize_on_interrupt : bool
        On Ctrl-C / SIGTERM keep the output written so far, finalized (what ``gyro-sim bag
        replay`` asks for): the signals are noted and raised between two batches of whole
        samples (:mod:`gyro_sim_ros.bag.interrupts`), so the bag ends after an input's
        readings and its metadata counts what it holds. Default: the output is removed. The
        interrupt is re-raised either way.

    Returns
    -------
    ReplaySummary

    Raises
    ------
    InputError
        Unreadable / missing / corrupt bag, no or ambiguous input topic, an
        existing non-empty ``out_dir``, a write error (the half-written output is
        removed).
    ParameterError
        Unknown preset, or a calibration of another configuration.
    """
    from gyro_sim_ros.sensor import calibrate
    config = check_replay_args(seed, preset, config, calibration)
    check_compression(compression)
    with bag_reader(in_dir, strict) as reader:
        source = ReplayInput.resolve(reader, Path(in_dir), topic, copy_others)
        out_path = prepare_out_dir(out_dir)
        if calibration is None:     # after the input checks: it takes a few seconds
            calibration = calibrate(config)
        stream = messages(reader, source.connections + source.others, source.path)
        return replay_messages(source, stream, out_path, config, calibration, int(seed),
                               progress, compression, finalize_on_interrupt,
                               recovery_of(reader))


def replay_messages(source: ReplayInput, stream, out_path: Path, config, calibration,
                    seed: int, progress: Callable[[int, int], None] | None = None,
                    compression: str = DEFAULT_COMPRESSION,
                    finalize_on_interrupt: bool = False, recovery=None) -> ReplaySummary:
    """Replay ``stream`` (connection, log time [ns], CDR bytes) of ``source`` into ``out_path``.

    The part of :func:`replay_bag` after the input is open (also what ``benchmarks/bench_bags.py``
    times on serialized samples); ``out_path`` comes from ``prepare_out_dir``, ``calibration``
    is that of ``config``. ``recovery`` (of a truncated input) goes into the summary.
    """
    pipeline = node_pipeline(config, calibration, seed)
    variance = published_variance(pipeline)
    interrupts = deferred_interrupts() if finalize_on_interrupt else nullcontext()
    with interrupts, bag_writer(out_path, source.storage, compression, finalize_on_interrupt) as writer:
        sink = ReplayOutput.open(writer, source, variance)
        tally = _run(stream, source, sink, pipeline, progress)
    return tally.summary(str(source.path), str(out_path), source.topic, source.msgtype,
                         pipeline, variance, recovery)


def check_compression(name: str) -> None:
    """Raise InputError unless ``name`` is a compression preset."""
    mcap_storage.preset(name)


def _run(stream, source: ReplayInput, sink: ReplayOutput, pipeline: InputPipeline,
         progress: Callable[[int, int], None] | None) -> ReplayTally:
    """Run every input message: copy it through, push it, write its readings."""
    from gyro_sim_ros.sensor.triad import LargeDeflectionWarning
    tally = ReplayTally()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LargeDeflectionWarning)   # counted instead
        others = {c.id for c in source.others}
        for conn, log_ns, data in stream:
            if conn.id in others:
                sink.copy_input(conn, log_ns, data)
                continue
            # a batch ends before an input: it holds whole samples (input, its readings, the
            # other topics after it, e.g. a scenario's truth)
            sink.writer.flush_if_full()
            sink.copy_input(conn, log_ns, data)
            tally.count_input(log_ns)
            advance = advance_input(source, pipeline, data, log_ns, tally)
            if advance is not None:
                _write_readings(advance, log_ns, pipeline, sink, tally)
            if progress is not None and tally.inputs % _PROGRESS_EVERY == 0:
                progress(tally.inputs, source.message_count)
    sink.writer.flush()
    if progress is not None:
        progress(tally.inputs, source.message_count)
    return tally


def advance_input(source: ReplayInput, pipeline: InputPipeline, data: bytes, log_ns: int,
                  tally: ReplayTally) -> Advance | None:
    """Decode one input and push it: the triad's advance, or None if it was rejected.

    Rejections are counted here (decoding, processing errors) or by the estimator. As in
    the node, no single message can end the replay.
    """
    decoded = decode_input(source, data, log_ns, tally)
    return None if decoded is None else push_input(pipeline, decoded[1], decoded[0], tally)


def decode_input(source: ReplayInput, data: bytes, log_ns: int,
                 tally: ReplayTally) -> tuple[int, RawSample] | None:
    """Return (stamp [ns], RawSample) of one input, or None (counted) if it does not decode."""
    try:
        return source.decode(data, log_ns)
    except Exception:               # malformed CDR
        tally.reject(CONVERSION_ERROR)
        return None


def push_input(pipeline: InputPipeline, raw: RawSample, ns: int,
               tally: ReplayTally) -> Advance | None:
    """Push one decoded input: the advance, or None if rejected (or it raised: counted)."""
    try:
        result = pipeline.push(raw, ns)
    except Exception:
        tally.reject(PROCESSING_ERROR)
        return None
    return None if isinstance(result, Rejection) else result


def _write_readings(advance: Advance, log_ns: int, pipeline: InputPipeline,
                    sink: ReplayOutput, tally: ReplayTally) -> None:
    """Write the readings of one advance, stamped at their ODR instants.

    They are logged at the input's log time, so the file stays in log-time order.
    """
    for stamp_s, fields, flags in zip(advance.stamps, advance.floats, advance.flags, strict=True):
        write_reading(sink, tally, log_ns, pipeline.stamp_ns(stamp_s), fields, flags)


def write_reading(sink: ReplayOutput, tally: ReplayTally, log_ns: int, stamp_ns: int,
                  fields: list, flags: list) -> None:
    """Count one reading and write it, unless it is not finite or stamped before the epoch.

    ``fields`` and ``flags``: a reading's rows of ``GyroTriad.update_rows``; ``stamp_ns`` its
    stamp on the input clock (:meth:`InputPipeline.stamp_ns`), logged at ``log_ns``.
    """
    ready, saturated, large = flags
    tally.count_reading(saturated, large)
    if not rows_finite(fields):
        tally.non_finite += 1
        return
    if stamp_ns < 0:
        return
    locked = False not in ready
    sink.write_reading(log_ns, stamp_ns, fields, locked)
    if locked:
        tally.count_published(stamp_ns, fields[0], fields[3])
    else:
        tally.unlocked += 1


__all__ = ["INPUT_TYPES", "replay_bag", "replay_messages", "ReplayInput", "check_compression",
           "check_replay_args", "node_default", "node_pipeline", "pipeline_of", "advance_input",
           "ReplayOutput", "published_variance", "write_reading", "decode_input", "push_input"]
