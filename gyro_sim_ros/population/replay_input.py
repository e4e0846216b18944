"""A bag's base motion as the fleet sees it: decoded and estimated once per process (``population replay``).

What a device's triad does in ``bag replay`` depends on the bag alone up to the triad: the
decoders, the node's :class:`~gyro_sim_ros.pipeline.InputPipeline` (model time, resets,
skips) and its motion estimator hand the triad a sequence of calls, (re)start at model time
t0, then ``update_rows(t, motion)`` input after input, that is the same for every device.
:func:`replay_input` runs that input path once, with an :class:`InputRecorder` in the
triad's place (the same stamp checks as ``GyroFleet.update_rows``, so the pipeline counts
and skips exactly what it would with a fleet), and keeps the calls as :class:`Segment` s
(one per (re)start: its start time, its inputs' stamps and motions as a
:class:`~gyro_sim_ros.physics.motion.MotionBlock`) with the input counts of the rows
(``inputs``, ``rejected_inputs``, ``resets``).

A chunk then builds its fleet at each segment's start and steps it through the segment in
blocks of inputs with ``GyroFleet.update_block`` (one compiled call per block for every
device), which is the loop of ``update_rows`` bit for bit: the readings of the per-input
path. The result is cached per process (a Dask worker keeps it across its chunks), keyed by
the bag's path and its files' names, sizes and modification times (:func:`bag_stamp`), the
topic and the output rate.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gyro_sim_ros.bag._rosbag2 import bag_reader, messages
from gyro_sim_ros.bag.replay import ReplayInput, advance_input, pipeline_of
from gyro_sim_ros.bag.summary import ReplayTally
from gyro_sim_ros.physics.motion import BaseMotion, MotionBlock
from gyro_sim_ros.sensor.fleet import checked_input

MOTION_FIELDS = dataclasses.fields(MotionBlock)
STACKED_MOTIONS = 10_000
"""The recorder stacks its motions into a MotionBlock every this many (~15 floats each, not ~1 kB objects)."""
CACHED_INPUTS = 2
"""Bags (or topics) whose replay input a process keeps."""


def _bag_files(path: Path) -> list[Path]:
    return [path] if path.is_file() else sorted(f for f in path.iterdir() if f.is_file())


def bag_identity(path: Path) -> str:
    """SHA-256 of a bag's content: every file of the folder (metadata.yaml, the .mcap), or the bare file.

    The run identity of ``population replay`` (``run.json``: a resume over another bag, or
    the same bag re-recorded or truncated at the same path, is refused). Reads the whole bag
    once (~1 s per GB).
    """
    digest = hashlib.sha256()
    for file in _bag_files(Path(path)):
        digest.update(f"{file.name} {file.stat().st_size}\n".encode())
        with file.open("rb") as stream:
            for block in iter(lambda: stream.read(1 << 20), b""):
                digest.update(block)
    return digest.hexdigest()


def bag_stamp(path: Path) -> tuple:
    """Return the names, sizes and modification times [ns] of a bag's files: the per-process cache key.

    Cheap (no read), so a worker checks it for every chunk; a bag re-recorded or cut at the
    same path changes it.
    """
    stats = [(f.name, f.stat()) for f in _bag_files(Path(path))]
    return tuple((name, stat.st_size, stat.st_mtime_ns) for name, stat in stats)


@dataclass(frozen=True)
class Segment:
    """The triad's calls from one (re)start: built at ``start_s``, then ``update_rows`` of each input.

    Attributes
    ----------
    start_s : float
        Model time of the (re)start [s] (the triad's ``start_time_s``).
    stamps_s : ndarray (N,)
        Model times of the inputs it is advanced to [s], in order.
    motions : MotionBlock
        The motion each input holds from its stamp on.
    """

    start_s: float
    stamps_s: np.ndarray
    motions: MotionBlock

    def blocks(self, size: int):
        """Yield (stamps_s, MotionBlock) of consecutive inputs, ``size`` at a time."""
        for at in range(0, len(self.stamps_s), size):
            rows = slice(at, at + size)
            yield self.stamps_s[rows], MotionBlock(*(getattr(self.motions, f.name)[rows] for f in MOTION_FIELDS))


@dataclass(frozen=True)
class ReplayInputs:
    """A bag's input path once (module docstring): the segments and the rows' input counts."""

    segments: tuple[Segment, ...]
    inputs: int
    rejected_inputs: int
    resets: int


class InputRecorder:
    """Stands in for the fleet in the node's pipeline: keeps its calls, makes no readings.

    ``update_rows`` refuses what ``GyroFleet.update_rows`` refuses (InputError: a stamp that
    is not finite or before its time, a motion that is not a BaseMotion), so the pipeline
    counts the same rejections.
    """

    def __init__(self, start_time_s: float) -> None:
        self.start_s = float(start_time_s)
        self.time_s = self.start_s
        self.stamps: list[float] = []
        self.motions: list[BaseMotion] = []
        self.stacked: list[MotionBlock] = []

    def update_rows(self, stamp_s: float, motion: BaseMotion) -> tuple[list, list, list]:
        stamp = checked_input(stamp_s, motion, self.time_s)
        self.stamps.append(stamp)
        self.motions.append(motion)
        if len(self.motions) == STACKED_MOTIONS:
            self.stacked.append(MotionBlock.from_motions(self.motions))
            self.motions = []
        self.time_s = max(stamp, self.time_s)
        return [], [], []

    def segment(self) -> Segment:
        """Return the calls kept as a :class:`Segment`."""
        blocks = [*self.stacked, MotionBlock.from_motions(self.motions)]
        motions = MotionBlock(*(np.concatenate([getattr(b, f.name) for b in blocks]) for f in MOTION_FIELDS))
        return Segment(self.start_s, np.array(self.stamps, dtype=float), motions)


def record_inputs(bag: str, topic: str, output_rate_hz: float) -> ReplayInputs:
    """Run ``bag``'s input ``topic`` through the node's pipeline once; return what the triad gets."""
    recorders: list[InputRecorder] = []

    def make_recorder(start_time_s: float) -> InputRecorder:
        recorders.append(InputRecorder(start_time_s))
        return recorders[-1]
    pipeline = pipeline_of(make_recorder, output_rate_hz)
    inputs, rejected = run_bag(bag, topic, pipeline)
    return ReplayInputs(tuple(r.segment() for r in recorders if r.stamps), inputs, rejected, pipeline.resets)


def run_bag(bag: str, topic: str, pipeline, on_advance=None) -> tuple[int, int]:
    """Feed ``bag``'s input ``topic`` through ``pipeline`` as ``bag replay`` does; return (inputs, rejected).

    ``on_advance`` (optional) gets each advance of the triad (its stamps and readings);
    ``rejected`` counts the decoders' and the estimator's rejections.
    """
    tally = ReplayTally()
    with bag_reader(bag) as reader:
        source = ReplayInput.resolve(reader, Path(bag), topic)
        for _, log_ns, data in messages(reader, source.connections, source.path):
            tally.count_input(log_ns)
            advance = advance_input(source, pipeline, data, log_ns, tally)
            if advance is not None and on_advance is not None:
                on_advance(advance)
    return tally.inputs, sum(tally.rejected.values()) + sum(pipeline.estimator.counts.values())


@functools.lru_cache(maxsize=CACHED_INPUTS)
def _cached_inputs(bag: str, stamp: tuple, topic: str, output_rate_hz: float) -> ReplayInputs:
    return record_inputs(bag, topic, output_rate_hz)


def replay_input(bag: str, topic: str, output_rate_hz: float) -> ReplayInputs:
    """Return :func:`record_inputs` of the bag, cached in this process by its path and :func:`bag_stamp`."""
    path = str(Path(bag).resolve())
    return _cached_inputs(path, bag_stamp(Path(path)), topic, float(output_rate_hz))


__all__ = ["CACHED_INPUTS", "STACKED_MOTIONS", "InputRecorder", "ReplayInputs", "Segment", "bag_identity", "bag_stamp",
           "record_inputs", "replay_input", "run_bag"]
