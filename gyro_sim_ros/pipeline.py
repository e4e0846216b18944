"""From input samples to triad readings: model time, the motion estimator and the triad.

The per-input rules of the emulator, shared by the live node (``ros/node.py``) and the
offline bag replay (``gyro-sim bag replay``), with no ROS dependency:

* **model time** = (stamp - origin) / 1e9 s, the origin set at the first accepted sample
  so that it is at ``MODEL_T0_NS`` (1 s; the triad is powered on then);
* a stamp more than ``jump_ns`` before the last accepted one (a bag looping, a simulation
  restarting) **resets** the estimator and drops the triad: the next sample starts afresh;
* a step longer than ``max_step_s`` (an input pause, or the node falling behind) is
  **skipped**: the origin moves on so that model time advances by one mean input period
  (``period_ema``, else one output period), and the estimator takes no derivative across it;
* each accepted sample holds its motion from its stamp on (the triad integrates the
  previous motion up to it, then holds this one): ``GyroTriad.update_rows``.

Output stamps are ``origin + round(model time * 1e9)`` ns (:meth:`InputPipeline.stamp_ns`),
i.e. on the input's own clock.
"""

from __future__ import annotations

import dataclasses
from typing import Callable, NamedTuple

import numpy as np

from gyro_sim_ros.motion_input import (
    GravityMode,
    MotionEstimator,
    MotionLimits,
    Mounting,
    RawSample,
    Rejection,
    SampleBlock,
)
from gyro_sim_ros.physics.motion import BaseMotion

#: Model time of the first sample after a start or a reset [ns].
MODEL_T0_NS = 1_000_000_000


def limits_from_parameters(get: Callable[[str], object]) -> MotionLimits:
    """Return the estimator's limits from gyro_node's ``limits.<field>`` parameters.

    ``get(name)`` returns a parameter's value: the node's own, or the declared defaults offline.
    """
    return MotionLimits(**{f.name: float(get("limits." + f.name))
                           for f in dataclasses.fields(MotionLimits)})


def estimator_from_parameters(get: Callable[[str], object],
                              mounting: Mounting | None = None) -> MotionEstimator:
    """Build the MotionEstimator of gyro_node's parameters.

    They are the limits (:func:`limits_from_parameters`), ``input_frame_id``,
    ``derivative_cutoff_hz`` and ``assume_level_gravity``.
    """
    frame = get("input_frame_id")
    return MotionEstimator(
        limits=limits_from_parameters(get), mounting=mounting, expected_frame_id=frame or None,
        derivative_cutoff_hz=float(get("derivative_cutoff_hz")),
        gravity_mode=GravityMode.from_assume_level(bool(get("assume_level_gravity"))))


def rows_finite(fields: list) -> bool:
    """Tell whether every value of a reading's float rows (``GyroTriad.update_rows``) is finite.

    The check before anything is published or written (0 * x is 0 unless x is NaN/Inf).
    """
    total = 0.0
    for a, b, c in fields:
        total += 0.0 * a + 0.0 * b + 0.0 * c
    return total == 0.0


class Advance(NamedTuple):
    """An accepted sample: the triad's readings over the step it ended.

    The lists of ``GyroTriad.update_rows`` and what the caller needs to publish them.
    """

    stamps: list
    floats: list
    flags: list
    model_t: float
    #: The motion held over the step (the previous sample's), None after a (re)start.
    held_motion: BaseMotion | None
    #: The triad was (re)built for this sample.
    new_triad: bool


class InputPipeline:
    """Input samples -> readings, with the rules in the module docstring.

    Parameters
    ----------
    estimator : MotionEstimator
        Kept (and reset) here; its limits may be changed by the owner at any time.
    make_triad : callable
        ``make_triad(start_time_s)`` -> a triad powered on then (``GyroTriad`` or the same API).
        A triad built ahead for model time ``MODEL_T0_NS`` can be left in :attr:`spare`.
    output_rate_hz : float
        The triad's output data rate (the skip step before any input period is known).
    max_step_s, jump_ns : float, int
        The skip and reset thresholds (may be changed between samples).
    on_reset, on_skip : callable or None
        Told ``why`` (str) of a reset, and the skipped nanoseconds of a skip (for logs).
    """

    def __init__(self, estimator: MotionEstimator, make_triad: Callable[[float], object],
                 output_rate_hz: float, max_step_s: float, jump_ns: int,
                 on_reset: Callable[[str], None] | None = None,
                 on_skip: Callable[[int], None] | None = None) -> None:
        self.estimator = estimator
        self.make_triad = make_triad
        self.output_rate_hz = float(output_rate_hz)
        self.max_step_s = float(max_step_s)
        self.jump_ns = int(jump_ns)
        self.on_reset = on_reset
        self.on_skip = on_skip
        self.triad = None
        #: A triad powered on at MODEL_T0_NS, built ahead by the owner (construction takes
        #: ~0.2 s, too long for the input path): the next (re)start takes it.
        self.spare = None
        self.origin_ns: int | None = None
        self.last_accepted_ns: int | None = None
        self.last_model_t: float | None = None
        self.held_motion: BaseMotion | None = None
        #: Exponential mean of the accepted input period [s] (0 until known).
        self.period_ema = 0.0
        self.resets = 0
        self.skips = 0
        self.skipped_ns = 0

    def reset(self, why: str) -> None:
        """Forget the estimator's state and the triad: the next sample starts afresh."""
        self.resets += 1
        if self.on_reset is not None:
            self.on_reset(why)
        self.estimator.reset()
        self.triad = None
        self.held_motion = None
        self.last_accepted_ns = None
        self.last_model_t = None

    def model_time(self, ns: int) -> float:
        """Return the model time [s] of stamp ``ns``, resetting on a jump back.

        0 for ns <= 0, which the estimator rejects as a missing stamp.
        """
        if ns <= 0:
            return 0.0
        if self.last_accepted_ns is None:
            self.origin_ns = ns - MODEL_T0_NS
        elif ns < self.last_accepted_ns - self.jump_ns:
            self.reset(f"time jumped back by {(self.last_accepted_ns - ns) / 1e9:.3f} s")
            self.origin_ns = ns - MODEL_T0_NS
        return (ns - self.origin_ns) / 1e9

    def _start_triad(self, model_t: float):
        """Return the triad for a (re)start at ``model_t``.

        The spare if it fits (a start is always at MODEL_T0_NS), else a new one; the spare is
        used up either way.
        """
        spare, self.spare = self.spare, None
        if spare is not None and model_t == MODEL_T0_NS / 1e9:
            return spare
        return self.make_triad(model_t)

    def stamp_ns(self, model_t: float) -> int:
        """Return the input-clock stamp [ns] of model time ``model_t``."""
        return self.origin_ns + int(round(model_t * 1e9))

    def plain_time(self, ns: int) -> float | None:
        """Return the model time [s] of stamp ``ns`` if it is the plain case, else None.

        Plain: the triad runs and ``ns`` (> 0) neither jumps back (a reset) nor steps further
        than ``max_step_s`` (a skip), so :meth:`push` does only the estimator and the triad step.
        No state changes.
        """
        last_ns = self.last_accepted_ns
        if self.triad is None or last_ns is None or ns <= 0 or ns < last_ns - self.jump_ns:
            return None
        model_t = (ns - self.origin_ns) / 1e9
        return None if model_t - self.last_model_t > self.max_step_s else model_t

    def push(self, raw: RawSample, ns: int) -> Advance | Rejection:
        """Take one input sample stamped ``ns``.

        Returns a :class:`Rejection` (state unchanged but for a reset the stamp caused), or the
        :class:`Advance` of the triad to it.
        """
        model_t = self.plain_time(ns)
        if model_t is None:
            return self._push_general(raw, ns)
        result = self.estimator.push(raw, stamp_s=model_t)
        if type(result) is Rejection:
            return result
        self._note_period(model_t)
        held = self.held_motion
        stamps, floats, flags = self.triad.update_rows(model_t, result.motion)
        self._commit(ns, model_t, result.motion)
        return Advance(stamps, floats, flags, model_t, held, False)

    def _push_general(self, raw: RawSample, ns: int) -> Advance | Rejection:
        """Do :meth:`push` for a start, a reset, a skip or a stamp <= 0."""
        model_t = self.model_time(ns)
        last_t = self.last_model_t
        skip_ns = 0
        if last_t is not None and model_t - last_t > self.max_step_s:
            period = self.period_ema
            step = period if 0.0 < period <= self.max_step_s else 1.0 / self.output_rate_hz
            skip_ns = int(round((model_t - last_t - step) * 1e9))
            model_t = (ns - (self.origin_ns + skip_ns)) / 1e9
            self.estimator.reset()          # no derivative across the skipped span
        result = self.estimator.push(raw, stamp_s=model_t)
        if type(result) is Rejection:
            if skip_ns and last_t is not None:
                # the state was reset for nothing: make the next sample start afresh too
                self.estimator.last_stamp_s = None
            return result
        if skip_ns:
            self.origin_ns += skip_ns
            self.skips += 1
            self.skipped_ns += skip_ns
            if self.on_skip is not None:
                self.on_skip(skip_ns)
        self._note_period(model_t)
        motion = result.motion
        new_triad = self.triad is None
        if new_triad:
            self.triad = self._start_triad(model_t)
        held = self.held_motion
        stamps, floats, flags = self.triad.update_rows(model_t, motion)
        self._commit(ns, model_t, motion)
        return Advance(stamps, floats, flags, model_t, held, new_triad)

    def _note_period(self, model_t: float) -> None:
        """Take the step to accepted model time ``model_t`` into :attr:`period_ema`."""
        last_t = self.last_model_t
        if last_t is not None:
            dt = model_t - last_t
            self.period_ema = dt if self.period_ema == 0.0 else \
                self.period_ema + 0.01 * (dt - self.period_ema)

    def _commit(self, ns: int, model_t: float, motion: BaseMotion) -> None:
        """Remember the accepted sample (stamp ``ns``, model time, motion) once the triad has it."""
        self.held_motion = motion
        self.last_accepted_ns = ns
        self.last_model_t = model_t

    def push_block(self, samples: SampleBlock,
                   push_one: Callable[[RawSample, int], Advance | None] | None = None) -> BlockAdvance:
        """Take a block of input samples: the readings of :meth:`push` of each, in one result.

        Parameters
        ----------
        samples : SampleBlock
            The samples and their stamps [ns]; a sample that did not decode (``raw(i)`` None)
            makes no readings.
        push_one : callable or None
            ``push_one(raw, ns)`` -> an Advance, or None (rejected, failed): how a sample that
            is not the plain case is pushed; default :meth:`push`.

        Runs of plain samples (:meth:`plain_time`'s and the estimator's screens:
        ``MotionEstimator.push_plain``) go through the estimator on the block's arrays and to
        the triad at once (``update_block``: the same readings as ``update_rows`` per sample);
        any other sample ends the run and goes through ``push_one``. So the readings, stamps,
        counts and the state afterwards are those of pushing the samples one by one; a plain
        sample cannot make the triad raise (its model time is past the triad's, the estimator
        having accepted it), so a run never stops half-way.

        Returns
        -------
        BlockAdvance
        """
        push_one = push_one or self._push_or_none
        counts = [0] * len(samples)
        parts: list[tuple] = []
        ns_all = np.array(samples.ns, dtype=np.int64)
        i = 0
        while i < len(samples):
            model_t = self._plain_times(ns_all[i:])
            taken, motions = self.estimator.push_plain(model_t, samples, i)
            if taken:
                stamps, floats, flags, ends = self.triad.update_block(model_t[:taken], motions)
                parts.append((self._stamps_ns(stamps), floats, flags))
                counts[i:i + taken] = np.diff(ends, prepend=0).tolist()
                run_t = model_t[:taken].tolist()
                for t in run_t:
                    self._note_period(t)
                    self.last_model_t = t
                self._commit(samples.ns[i + taken - 1], run_t[-1], motions.motion(taken - 1))
                i += taken
            if i < len(samples):            # not plain: the per-sample way
                raw = samples.raw(i)
                advance = None if raw is None else push_one(raw, samples.ns[i])
                if advance is not None and advance.stamps:
                    parts.append((self._stamps_ns(advance.stamps), np.array(advance.floats, dtype=float),
                                  np.array(advance.flags, dtype=bool)))
                    counts[i] = len(advance.stamps)
                i += 1
        return BlockAdvance.of(parts, counts)

    def _plain_times(self, ns: np.ndarray) -> np.ndarray:
        """Return the model times [s] of the leading stamps ``ns`` that :meth:`plain_time` finds plain.

        Each judged as if the ones before it were accepted (the estimator's screen decides).
        """
        last_ns = self.last_accepted_ns
        if self.triad is None or last_ns is None or len(ns) == 0:
            return np.zeros(0)
        model_t = (ns - self.origin_ns) / 1e9
        before_ns = np.concatenate([[last_ns], ns[:-1]])
        before_t = np.concatenate([[self.last_model_t], model_t[:-1]])
        ok = (ns > 0) & ~(ns < before_ns - self.jump_ns) & ~(model_t - before_t > self.max_step_s)
        return model_t if ok.all() else model_t[:int(np.argmin(ok))]

    def _push_or_none(self, raw: RawSample, ns: int) -> Advance | None:
        result = self.push(raw, ns)
        return None if type(result) is Rejection else result

    def _stamps_ns(self, stamps_s) -> np.ndarray:
        """:meth:`stamp_ns` of every stamp [s] (round half to even, as Python's ``round``)."""
        return self.origin_ns + np.rint(np.asarray(stamps_s, dtype=float) * 1e9).astype(np.int64)


class BlockAdvance(NamedTuple):
    """The readings of a block of samples (:meth:`InputPipeline.push_block`)."""

    #: The readings' stamps on the input clock (:meth:`InputPipeline.stamp_ns`) (R,) [ns].
    stamps_ns: np.ndarray
    #: Their float rows (R, 6, 3) and flag rows (R, 3, 3), as ``GyroTriad.update_block``'s.
    floats: np.ndarray
    flags: np.ndarray
    #: Sample i made readings ``ends[i-1]:ends[i]`` (N,).
    ends: np.ndarray

    @classmethod
    def of(cls, parts: list, counts: list) -> BlockAdvance:
        """Join the (stamps_ns, floats, flags) parts, in sample order, made by ``counts`` per sample."""
        if not parts:
            parts = [(np.zeros(0, np.int64), np.zeros((0, 6, 3)), np.zeros((0, 3, 3), bool))]
        return cls(np.concatenate([p[0] for p in parts]),
                   np.concatenate([np.reshape(p[1], (-1, 6, 3)) for p in parts]),
                   np.concatenate([np.reshape(p[2], (-1, 3, 3)) for p in parts]),
                   np.cumsum(np.array(counts, dtype=np.int64)))


__all__ = ["Advance", "BlockAdvance", "InputPipeline", "MODEL_T0_NS", "estimator_from_parameters",
           "limits_from_parameters", "rows_finite"]
