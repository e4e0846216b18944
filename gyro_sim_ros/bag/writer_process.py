"""The one-step record's bag written by a second process: CDR encoding, MCAP, compression.

``gyro-sim bag record`` computes the physics in the main process and hands each block of
inputs (:class:`Block`: the inputs, the readings as arrays) through a pipe to a
child process, which encodes the inputs and the outputs, tallies the readings and writes the bag
(:class:`~gyro_sim_ros.bag.replay.ReplayOutput`, the replay's own writer and encoders, in the
replay's message order). On the 2-core machine the physics runs on one core and the writing on
the other (docs/PERFORMANCE.md, "Bags").

Lifetime and signals (:class:`WriterProcess`, a context manager):

* the child ignores SIGINT and SIGTERM (a Ctrl-C reaches the whole process group): the main
  process notes them (:mod:`gyro_sim_ros.bag.interrupts`), stops between two blocks, and the
  child finalizes the bag with every block sent so far (whole samples) before the interrupt is
  re-raised;
* any other error in the main process aborts the child, which removes the half-written bag;
  an error in the child (a write error: :class:`~gyro_sim_ros.errors.InputError`) is raised in
  the main process at its next block, the bag removed;
* the child finalizes the bag and exits when the pipe closes (the main process killed), and
  is joined (at worst killed) on every way out of the ``with`` block: no orphan process.

Blocks go down a one-way pipe whose kernel buffer is raised to hold several blocks
(:data:`PIPE_BYTES`, Linux ``F_SETPIPE_SZ``; the default 64 KiB holds less than one): the
main process hands a block over without waiting for the child to be in ``recv``, and waits
only when the child is that far behind. The child's answer (done, aborted, an error) comes
back on a second pipe.
"""

from __future__ import annotations

import fcntl
import multiprocessing
import signal
from pathlib import Path
from typing import Callable, NamedTuple

import numpy as np

from gyro_sim_ros.bag._rosbag2 import bag_writer
from gyro_sim_ros.bag.cdr_templates import TemplateEncoder
from gyro_sim_ros.bag.message_frames import TopicRows, frames_of_topics
from gyro_sim_ros.bag.replay import ReplayInput, ReplayOutput
from gyro_sim_ros.bag.summary import ReplayTally
from gyro_sim_ros.bag.topics import IMU_TOPIC, IN_PHASE_TOPIC, NS_PER_S, QUADRATURE_TOPIC, TRUE_RATE_TOPIC
from gyro_sim_ros.errors import InputError

#: How long the main process waits for the child to finish the bag [s].
_JOIN_TIMEOUT_S = 120.0
_ABORT = "abort"
#: Kernel buffer asked for the block pipe [bytes]: ~6 blocks of 500 inputs (170 KB each); the
#: unprivileged maximum of a default Linux (``/proc/sys/fs/pipe-max-size``).
PIPE_BYTES = 1 << 20


class Block(NamedTuple):
    """Consecutive inputs of a one-step record and the readings they produced.

    Attributes
    ----------
    inputs : object
        The N inputs, for the writer's ``encode_inputs`` (an
        :class:`~gyro_sim_ros.bag.scenario_blocks.InputBlock`).
    ends : ndarray of int (N,)
        Input i produced readings ``ends[i-1]:ends[i]`` (``ends[-1]`` = R).
    stamps_ns : ndarray of int64 (R,)
        The readings' stamps on the input clock [ns].
    floats : ndarray (R, 6, 3)
        Their float rows (``GyroTriad.update_rows``: rate, in-phase, quadrature, true rate,
        drive and sense amplitudes).
    flags : ndarray of bool (R, 3, 3)
        Their flag rows (drive ready, saturated, large deflection).
    """

    inputs: object
    ends: np.ndarray
    stamps_ns: np.ndarray
    floats: np.ndarray
    flags: np.ndarray


class OutputTemplates(NamedTuple):
    """The node's output encoders of a :class:`ReplayOutput` as templates (``encode_many``)."""

    imu: TemplateEncoder
    vector3: TemplateEncoder

    @classmethod
    def of(cls, sink: ReplayOutput) -> OutputTemplates:
        """Return the templates of ``sink``'s Imu and Vector3Stamped encoders (finite values)."""
        return cls(TemplateEncoder.of_encoder(sink.imu_encoder.encode, 3),
                   TemplateEncoder.of_encoder(sink.vector3_encoder.encode, 3))


class BlockPlaces(NamedTuple):
    """Where each message of a block goes in the replay's order (input, its readings, truth).

    Attributes
    ----------
    motion, truth : ndarray of int (N,)
        Positions of each input's base-motion copy and truth copy.
    reading_input : ndarray of int (W,)
        The input of each written reading.
    imu : ndarray of int (L,)
        Positions of the locked written readings' ``/imu/data_raw``.
    true_rate : ndarray of int (W,)
        Positions of each written reading's true rate; its in-phase and quadrature follow.
    """

    motion: np.ndarray
    truth: np.ndarray
    reading_input: np.ndarray
    imu: np.ndarray
    true_rate: np.ndarray


def block_places(ends: np.ndarray, chosen: np.ndarray, lock: np.ndarray) -> BlockPlaces:
    """Return the message positions of a block: inputs ``ends`` (:class:`Block`), readings ``chosen`` written.

    Input i's messages: its base-motion copy, then for each of its written readings
    (``chosen``, increasing; ``lock`` of each) ``/imu/data_raw`` if locked, true rate,
    in-phase, quadrature, then its truth copy. So a reading j of input i starts after the
    2 i copies of the earlier inputs, input i's base motion and the messages of the written
    readings before it (all of earlier or the same input).
    """
    n_inputs = len(ends)
    per_reading = 3 + lock.astype(np.int64)
    before = np.zeros(len(chosen) + 1, dtype=np.int64)
    np.cumsum(per_reading, out=before[1:])
    reading_input = np.searchsorted(ends, chosen, side="right")
    first = 2 * reading_input + before[:-1] + 1
    reading_messages = before[np.searchsorted(reading_input, np.arange(n_inputs + 1), side="left")]
    doubled = 2 * np.arange(n_inputs)
    return BlockPlaces(doubled + reading_messages[:-1], doubled + reading_messages[1:] + 1,
                       reading_input, first[lock], first + lock)


def write_block(sink: ReplayOutput, tally: ReplayTally, motion_conn, truth_conn, block: Block,
                encode_inputs: Callable, templates: OutputTemplates) -> None:
    """Write ``block`` as the replay loop writes its inputs: input, its readings, then the truth.

    ``encode_inputs(block.inputs)`` -> (log times [ns], base-motion CDR, truth CDR) of the N
    inputs (CDR as uint8 rows). The readings are counted and written as
    :func:`~gyro_sim_ros.bag.replay.write_reading` does one by one (a reading not finite or
    stamped before the epoch is not written, ``/imu/data_raw`` only if locked; the squared
    error summed in the same order), as block operations: each topic's messages encoded as
    one array, framed as one :class:`~gyro_sim_ros.bag.message_frames.MessageFrames` in the
    replay's order (:func:`block_places`); ``test_bag_blocks.py`` compares the two.
    """
    log_times, motion, truth = encode_inputs(block.inputs)
    written, locked = tally.count_block(block.floats, block.flags, block.stamps_ns)
    chosen = np.flatnonzero(written)
    sec, nanosec = np.divmod(block.stamps_ns[chosen], NS_PER_S)
    rows = block.floats[chosen]
    lock = locked[chosen]
    places = block_places(np.asarray(block.ends), chosen, lock)
    log_ns = np.asarray(log_times, dtype=np.int64)
    reading_log_ns = log_ns[places.reading_input]
    out = sink.connections
    parts = [TopicRows(sink.copies[motion_conn.id].id, places.motion, log_ns, motion),
             TopicRows(out[IMU_TOPIC].id, places.imu, reading_log_ns[lock],
                       templates.imu.encode_rows(sec[lock], nanosec[lock], rows[lock, 0]))]
    for after, (topic, k) in enumerate(((TRUE_RATE_TOPIC, 3), (IN_PHASE_TOPIC, 1), (QUADRATURE_TOPIC, 2))):
        parts.append(TopicRows(out[topic].id, places.true_rate + after, reading_log_ns,
                               templates.vector3.encode_rows(sec, nanosec, rows[:, k])))
    parts.append(TopicRows(sink.copies[truth_conn.id].id, places.truth, log_ns, truth))
    sink.writer.write_frames(frames_of_topics(parts))


class _AbortError(Exception):
    """The main process gave up: the bag is removed."""


def _child(conn, answer, parent_ends: tuple, out_path: Path, source: ReplayInput, variance: np.ndarray,
           compression: str, encode_inputs: Callable) -> None:
    """Write the blocks received on ``conn`` until the end (None), an abort or EOF; answer on ``answer``."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    for end in parent_ends:     # forked with them: else the pipe never ends when the main process dies
        end.close()
    tally = ReplayTally()
    try:
        with bag_writer(out_path, source.storage, compression) as writer:
            sink = ReplayOutput.open(writer, source, variance)
            templates = OutputTemplates.of(sink)
            motion_conn, truth_conn = source.connections[0], source.others[0]
            while True:
                try:
                    block = conn.recv()
                except EOFError:            # the main process is gone: keep what it sent
                    break
                if block is None:
                    break
                if block == _ABORT:
                    raise _AbortError()
                write_block(sink, tally, motion_conn, truth_conn, block, encode_inputs, templates)
        result = ("done", tally)
    except _AbortError:
        result = ("aborted", None)
    except BaseException as exc:            # reported to the main process, which raises it
        result = ("error", exc if isinstance(exc, InputError) else
                  RuntimeError(f"bag writer process: {type(exc).__name__}: {exc}"))
    try:
        answer.send(result)
    except OSError:
        pass
    conn.close()
    answer.close()


def _raise_pipe_buffer(conn) -> None:
    """Ask for a :data:`PIPE_BYTES` kernel buffer on ``conn``'s pipe (kept as it is where refused)."""
    try:
        fcntl.fcntl(conn.fileno(), fcntl.F_SETPIPE_SZ, PIPE_BYTES)
    except (AttributeError, OSError):       # not Linux, or above this system's pipe-max-size
        pass


class WriterProcess:
    """A child process writing a one-step record's bag from :class:`Block` s (module docstring).

    Parameters
    ----------
    out_path : Path
        The bag folder (from ``prepare_out_dir``).
    source : ReplayInput
        The scenario's input (one motion connection, the truth its one other).
    variance : ndarray (3,)
        The published rate variance (the Imu covariance).
    compression : str
        MCAP chunk compression preset.
    encode_inputs : callable
        ``encode_inputs(block.inputs)`` -> (log times, base-motion CDR, truth CDR), run in
        the child (a forked copy: it may keep state from block to block).
    """

    def __init__(self, out_path: Path, source: ReplayInput, variance: np.ndarray,
                 compression: str, encode_inputs: Callable) -> None:
        context = multiprocessing.get_context("fork")      # the modules are loaded already
        child_blocks, self.conn = context.Pipe(duplex=False)
        self.answers, child_answer = context.Pipe(duplex=False)
        _raise_pipe_buffer(self.conn)
        self.process = context.Process(target=_child, name="gyro-sim-bag-writer", daemon=True,
                                       args=(child_blocks, child_answer, (self.conn, self.answers), out_path,
                                             source, variance, compression, encode_inputs))
        self.process.start()
        child_blocks.close()
        child_answer.close()

    def send(self, block: Block) -> None:
        """Hand ``block`` to the child; raise its error if it stopped."""
        if self.answers.poll():
            self._raise_result()
        try:
            self.conn.send(block)
        except OSError:                     # the child is gone
            self._raise_result()

    def finish(self) -> ReplayTally:
        """Let the child finalize the bag; return the tally of the readings it wrote."""
        return self._end(None)

    def abort(self) -> None:
        """Let the child remove the bag."""
        self._end(_ABORT)

    def _end(self, message) -> ReplayTally | None:
        try:
            self.conn.send(message)
        except OSError:
            pass
        try:
            return self._raise_result()
        finally:
            self.close()

    def _raise_result(self) -> ReplayTally | None:
        """Return the child's tally (done, aborted: None), or raise its error."""
        if not self.answers.poll(_JOIN_TIMEOUT_S):
            raise InputError("the bag writer process did not answer")
        try:
            kind, value = self.answers.recv()
        except EOFError:
            raise InputError("the bag writer process ended without finishing the bag") from None
        if kind == "error":
            raise value
        return value

    def close(self) -> None:
        """Join the child (terminate, then kill it, if it does not end)."""
        self.conn.close()
        self.answers.close()
        self.process.join(_JOIN_TIMEOUT_S)
        if self.process.is_alive():
            self.process.terminate()
            self.process.join(5.0)
        if self.process.is_alive():
            self.process.kill()
            self.process.join()

    def __enter__(self) -> WriterProcess:
        return self

    def __exit__(self, kind, exc, traceback) -> None:
        """On an interrupt finalize the bag, on another error remove it; always join the child."""
        if kind is None:
            self.close()                    # finished already, or nothing to finish
        elif issubclass(kind, KeyboardInterrupt):
            self.finish()
        elif self.process.is_alive():
            try:
                self.abort()
            except Exception:               # the first error is the one to raise
                self.close()
        else:
            self.close()


__all__ = ["Block", "BlockPlaces", "OutputTemplates", "WriterProcess", "block_places", "write_block"]
