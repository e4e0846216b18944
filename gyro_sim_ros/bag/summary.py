"""What a replay did: the running tally and the summary ``gyro-sim bag replay`` prints."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from gyro_sim_ros.bag.topics import IMU_TOPIC, NS_PER_S

CONVERSION_ERROR = "conversion_error"
"""Rejection reason of an input whose CDR bytes do not decode."""

PROCESSING_ERROR = "processing_error"
"""Rejection reason of an input the pipeline raised on (the replay goes on, as the node)."""


@dataclass(frozen=True)
class ReplaySummary:
    """What :func:`~gyro_sim_ros.bag.replay_bag` did.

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
    resets, skips : int
        Time-jump resets and skipped input pauses (the node's rules,
        :class:`gyro_sim_ros.pipeline.InputPipeline`).
    skipped_s : float
        Model time skipped by the skips [s].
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
    recovery : Recovery or None
        What was recovered of a truncated input (:mod:`gyro_sim_ros.bag.recover`); None
        if the input was whole.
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
    skips: int
    skipped_s: float
    first_stamp_ns: int | None
    last_stamp_ns: int | None
    input_first_ns: int | None
    input_last_ns: int | None
    rms_error_rad_s: tuple | None
    rate_std_rad_s: tuple
    output_rate_hz: float
    recovery: object = None

    def lines(self) -> list[str]:
        """Return the summary as text lines (what ``gyro-sim bag replay`` prints)."""
        rejected = ", ".join(f"{k} {v}" for k, v in sorted(self.rejected.items())) or "none"
        rms = ("-" if self.rms_error_rad_s is None else
               " ".join(f"{v:.3e}" for v in self.rms_error_rad_s))
        recovered = [] if self.recovery is None else [f"truncated:  {self.recovery.line()}"]
        return recovered + [
            f"input:      {self.input_path} {self.topic} ({self.msgtype})",
            f"output:     {self.output_path}",
            f"inputs:     {self.inputs} read, {self.accepted} accepted, rejected: {rejected}",
            f"input span: {_span(self.input_first_ns, self.input_last_ns)}",
            f"readings:   {self.readings} at {self.output_rate_hz:g} Hz; {IMU_TOPIC}: "
            f"{self.outputs} (drive not locked: {self.unlocked}, non-finite dropped: "
            f"{self.non_finite})",
            f"imu span:   {_span(self.first_stamp_ns, self.last_stamp_ns)}",
            f"flags:      saturated {self.saturated}, large deflection {self.large_deflection}, "
            f"resets {self.resets}, skips {self.skips} ({self.skipped_s:.3f} s)",
            f"rms error:  {rms} rad/s (x y z, emulated - true, drive locked)",
            f"rate std:   {' '.join(f'{v:.3e}' for v in self.rate_std_rad_s)} rad/s "
            f"(published covariance)",
        ]


def _span(first_ns: int | None, last_ns: int | None) -> str:
    if first_ns is None:
        return "-"
    return f"{first_ns} .. {last_ns} ns ({(last_ns - first_ns) / NS_PER_S:.3f} s)"


@dataclass
class ReplayTally:
    """The running counts of a replay, turned into a :class:`ReplaySummary` at the end."""

    inputs: int = 0
    rejected: dict = field(default_factory=dict)
    readings: int = 0
    outputs: int = 0
    unlocked: int = 0
    non_finite: int = 0
    saturated: int = 0
    large_deflection: int = 0
    first_stamp_ns: int | None = None
    last_stamp_ns: int | None = None
    input_first_ns: int | None = None
    input_last_ns: int | None = None
    #: Per axis sum of (emulated - true)^2 over the published readings [rad^2/s^2].
    squared_error: list = field(default_factory=lambda: [0.0, 0.0, 0.0])

    def count_input(self, log_ns: int) -> None:
        """Count an input message logged at ``log_ns``."""
        self.inputs += 1
        if self.input_first_ns is None:
            self.input_first_ns = log_ns
        self.input_last_ns = log_ns

    def count_inputs(self, log_ns: list) -> None:
        """Count input messages logged at ``log_ns`` (in order): :meth:`count_input` of each."""
        if log_ns:
            self.inputs += len(log_ns)
            if self.input_first_ns is None:
                self.input_first_ns = log_ns[0]
            self.input_last_ns = log_ns[-1]

    def reject(self, reason: str) -> None:
        """Count an input dropped for ``reason`` before the estimator saw it."""
        self.rejected[reason] = self.rejected.get(reason, 0) + 1

    def count_reading(self, saturated: tuple, large_deflection: tuple) -> None:
        """Count a triad reading and its per-axis flags."""
        self.readings += 1
        self.saturated += True in saturated
        self.large_deflection += True in large_deflection

    def count_published(self, stamp_ns: int, rate, true_rate) -> None:
        """Count a reading written on ``/imu/data_raw`` (drive locked) [ns, rad/s]."""
        self.outputs += 1
        if self.first_stamp_ns is None:
            self.first_stamp_ns = stamp_ns
        self.last_stamp_ns = stamp_ns
        for i in range(3):
            d = rate[i] - true_rate[i]
            self.squared_error[i] += d * d

    def count_block(self, floats: np.ndarray, flags: np.ndarray, stamps_ns: np.ndarray) -> tuple:
        """Count a block of readings (R, 6, 3), (R, 3, 3), (R,) as the replay counts them one by one.

        What the replay's per-reading loop does with :meth:`count_reading`, its finiteness and
        stamp checks and :meth:`count_published`, as array operations (the squared error summed
        in the same order); returns (written, locked) per reading: written = finite and not
        stamped before the epoch, locked = drive ready on every axis.
        """
        self.readings += len(stamps_ns)
        self.saturated += int(np.count_nonzero(flags[:, 1].any(axis=1)))
        self.large_deflection += int(np.count_nonzero(flags[:, 2].any(axis=1)))
        finite = np.isfinite(floats).all(axis=(1, 2))
        self.non_finite += int(len(stamps_ns) - np.count_nonzero(finite))
        written = finite & (stamps_ns >= 0)
        locked = flags[:, 0].all(axis=1)
        self.unlocked += int(np.count_nonzero(written & ~locked))
        published = np.flatnonzero(written & locked)
        if len(published):
            self.outputs += len(published)
            if self.first_stamp_ns is None:
                self.first_stamp_ns = int(stamps_ns[published[0]])
            self.last_stamp_ns = int(stamps_ns[published[-1]])
            error = floats[published, 0] - floats[published, 3]             # (P, 3)
            for i in range(3):          # add.accumulate sums left to right, as += per reading
                terms = np.concatenate(([self.squared_error[i]], error[:, i] * error[:, i]))
                self.squared_error[i] = float(np.add.accumulate(terms)[-1])
        return written, locked

    def take_readings(self, other: ReplayTally) -> None:
        """Take the reading counts of ``other``, keeping this tally's input counts.

        ``other`` counted only readings (the one of :mod:`~gyro_sim_ros.bag.writer_process`).
        """
        for name in ("readings", "outputs", "unlocked", "non_finite", "saturated",
                     "large_deflection", "first_stamp_ns", "last_stamp_ns", "squared_error"):
            setattr(self, name, getattr(other, name))

    def summary(self, input_path: str, output_path: str, topic: str, msgtype: str,
                pipeline, rate_variance, recovery=None) -> ReplaySummary:
        """Return the :class:`ReplaySummary` of the tally and the replay's ``pipeline``.

        ``pipeline`` is the replay's :class:`~gyro_sim_ros.pipeline.InputPipeline`, whose
        triad published the per-axis ``rate_variance`` [rad^2/s^2].
        """
        rejected = dict(self.rejected)
        for reason, n in pipeline.estimator.counts.items():      # the estimator's reasons
            if n:
                rejected[reason.value] = n
        rms = (None if self.outputs == 0 else
               tuple(math.sqrt(s / self.outputs) for s in self.squared_error))
        return ReplaySummary(
            input_path=input_path, output_path=output_path, topic=topic, msgtype=msgtype,
            inputs=self.inputs, accepted=pipeline.estimator.accepted,
            rejected=dict(sorted(rejected.items())), readings=self.readings,
            outputs=self.outputs, unlocked=self.unlocked, non_finite=self.non_finite,
            saturated=self.saturated, large_deflection=self.large_deflection,
            resets=pipeline.resets, skips=pipeline.skips,
            skipped_s=pipeline.skipped_ns / 1e9, first_stamp_ns=self.first_stamp_ns,
            last_stamp_ns=self.last_stamp_ns, input_first_ns=self.input_first_ns,
            input_last_ns=self.input_last_ns, rms_error_rad_s=rms,
            rate_std_rad_s=tuple(float(math.sqrt(v)) for v in rate_variance),
            output_rate_hz=pipeline.output_rate_hz, recovery=recovery)


__all__ = ["ReplaySummary", "ReplayTally", "CONVERSION_ERROR", "PROCESSING_ERROR"]
