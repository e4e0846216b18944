"""The motion estimator over a block of plain samples: :meth:`PlainBlocks.push_plain`.

What :meth:`MotionEstimator.push <gyro_sim_ros.motion_input.estimator.MotionEstimator.push>`
does sample by sample, for the leading samples of a :class:`SampleBlock` that pass its screen
(``_plainly_valid``: in range, a unit quaternion, the expected frame, spaced by at least
``min_spacing_s``), on the block's arrays, with no RawSample, BaseMotion or MotionSample per
sample. The same floating-point operations in the same order (numpy's elementwise operations
are IEEE double, as Python's float operators; no sums that numpy would reorder), so the
motions, counts and state afterwards are those of pushing the samples one by one, bit for bit
(``test_block_estimator.py``). Only the derivative low-pass is a recurrence: ``itertools.accumulate`` on floats.

Anything else (the first sample whose screen fails, a sample whose fields the state does not
fit, a mounting that is not the identity) is left to :meth:`MotionEstimator.push`, the one
implementation of the rules.
"""

from __future__ import annotations

from itertools import accumulate

import numpy as np

from gyro_sim_ros.motion_input.frames import (
    QUATERNION_NORM_TOLERANCE,
    WORLD_GRAVITY_M_S2,
    gravity_in_body_floats,
)
from gyro_sim_ros.motion_input.samples import SampleBlock
from gyro_sim_ros.motion_input.settings import GravityMode
from gyro_sim_ros.physics.motion import MotionBlock

_ZERO3 = (0.0, 0.0, 0.0)


def _norms(rows: np.ndarray) -> np.ndarray:
    """sqrt(x*x + y*y + z*z (+ w*w)) of every row, summed left to right as the float path does."""
    total = rows[:, 0] * rows[:, 0] + rows[:, 1] * rows[:, 1]
    for c in range(2, rows.shape[1]):
        total = total + rows[:, c] * rows[:, c]
    return np.sqrt(total)


def _prefix(ok: np.ndarray) -> int:
    """Return the number of leading True values of ``ok``."""
    return len(ok) if ok.all() else int(np.argmin(ok))


def _differences(previous: tuple, rows: np.ndarray, dt: np.ndarray, limit: float):
    """Return the difference quotients of ``rows`` (``previous`` before the first), clipped to ``limit``.

    As ``estimator._filtered``'s first half, per row; returns (quotients, clipped).
    """
    before = np.concatenate([np.array(previous, dtype=float).reshape(1, 3), rows[:-1]])
    d = (rows - before) / dt[:, None]
    norm = _norms(d)
    clipped = norm > limit
    if clipped.any():
        d[clipped] = d[clipped] * (limit / norm[clipped])[:, None]
    return d, clipped


def _step(state: float, quotient_and_alpha: tuple) -> float:
    d, alpha = quotient_and_alpha
    return state + alpha * (d - state)


def _low_pass(state: tuple, d: np.ndarray, alpha: np.ndarray, restarted: np.ndarray) -> np.ndarray:
    """``y_k = y_{k-1} + alpha_k (d_k - y_{k-1})`` row by row from ``state``; zero at a restart.

    Per component and per stretch between restarts (``itertools.accumulate``: the recurrence
    in C but for the step itself); returns the (n, 3) rows.
    """
    n = len(alpha)
    out = np.zeros((n, 3))
    cuts = np.flatnonzero(restarted).tolist()
    stretches = [(0, cuts[0] if cuts else n, False)] + [
        (at + 1, end, True) for at, end in zip(cuts, (cuts + [n])[1:], strict=True)]
    alphas = alpha.tolist()
    for c in range(3):
        column = d[:, c].tolist()
        for lo, hi, from_zero in stretches:
            if lo < hi:
                steps = zip(column[lo:hi], alphas[lo:hi], strict=True)
                out[lo:hi, c] = list(accumulate(steps, _step, initial=0.0 if from_zero else state[c]))[1:]
    return out


class PlainBlocks:
    """:meth:`push_plain`, a mixin of MotionEstimator (it works on the estimator's own state)."""

    def push_plain(self, stamps_s: np.ndarray, block: SampleBlock, start: int) -> tuple[int, MotionBlock | None]:
        """Push the leading plain samples of ``block[start:start + len(stamps_s)]``.

        Parameters
        ----------
        stamps_s : ndarray (n,)
            The samples' stamps [s] (as ``push``'s ``stamp_s``).
        block : SampleBlock
        start : int
            The first sample's row in ``block``.

        Returns
        -------
        taken : int
            How many samples were pushed (each accepted, as ``push`` would): the samples before
            the first that is not plain; that one is the caller's to ``push``.
        motions : MotionBlock or None
            Their motions (None if none was taken).
        """
        n = self._plain_count(stamps_s, block, start)
        if n == 0:
            return 0, None
        rows = slice(start, start + n)
        stamps = stamps_s[:n]
        w = block.angular_velocity[rows]
        v = None if block.specific_force is not None else block.linear_velocity[rows]
        last = self.last_stamp_s
        before = np.concatenate([[stamps[0] if last is None else last], stamps[:-1]])
        dt = stamps - before
        restarted = dt > self._lim[4]
        if last is None:
            restarted[0] = True
            dt[0] = 1.0                              # a placeholder: the row is restarted
        alpha = dt / (dt + self._tau_s)
        _, max_accel, _, max_force, _, _ = self._lim
        d_w, clipped = _differences(w[0] if last is None else self._last_w, w, dt, max_accel)
        w_dot = _low_pass(self._w_dot, d_w, alpha, restarted)
        velocity, gravity = self._plain_velocity_and_gravity(block, rows, n)
        if v is None:
            acceleration = block.specific_force[rows]
        else:
            d_v, clipped_v = _differences(v[0] if last is None else self._last_v, v, dt, max_force)
            clipped = clipped | clipped_v
            acceleration = _low_pass(self._v_dot, d_v, alpha, restarted)
        fields = (velocity, acceleration, w, w_dot, gravity)
        # push's defensive check (cannot fail within finite limits): a row that is not finite
        # ends the run, and push rejects it
        n = _prefix(np.logical_and.reduce([np.isfinite(f).all(axis=1) for f in fields]))
        if n == 0:
            return 0, None
        motions = MotionBlock(*(f[:n] for f in fields))
        self._commit_plain(stamps[:n], restarted[:n], clipped[:n], motions, v is not None)
        return n, motions

    def _plain_count(self, stamps: np.ndarray, block: SampleBlock, start: int) -> int:
        """How many leading samples pass ``_plainly_valid`` and fit the state (the rest: ``push``)."""
        if not self._mounting.is_identity or len(stamps) == 0:
            return 0
        last = self.last_stamp_s
        twist = block.specific_force is None
        if twist and (block.linear_velocity is None or last is not None and self._last_v is None):
            return 0                        # no velocity to difference: push knows what to do
        expected, frame = self.expected_frame_id, block.frame_id
        if not (expected is None or frame is None or frame.lstrip("/") == expected):
            return 0
        rows = slice(start, start + len(stamps))
        max_rate, _, max_speed, max_force, _, min_spacing = self._lim
        ok = (0.0 < stamps) & (stamps < np.inf) & (_norms(block.angular_velocity[rows]) <= max_rate)
        if block.linear_velocity is not None:
            ok &= _norms(block.linear_velocity[rows]) <= max_speed
        if block.specific_force is not None:
            ok &= _norms(block.specific_force[rows]) <= max_force
        if block.orientation is not None:
            ok &= np.abs(_norms(block.orientation[rows]) - 1.0) <= QUATERNION_NORM_TOLERANCE
        spacing = np.diff(stamps, prepend=-np.inf if last is None else last)
        ok &= spacing >= min_spacing
        return _prefix(ok)

    def _plain_velocity_and_gravity(self, block: SampleBlock, rows: slice, n: int):
        """``_velocity_and_gravity``'s V of the output and gravity, (n, 3) each."""
        if block.specific_force is not None:
            return np.zeros((n, 3)), np.zeros((n, 3))
        v = block.linear_velocity[rows]
        if block.orientation is not None:
            gravity = [gravity_in_body_floats(q) for q in block.orientation[rows].tolist()]
        elif self.gravity_mode is GravityMode.ORIENTATION_ELSE_LEVEL:
            gravity = [WORLD_GRAVITY_M_S2] * n
        else:
            gravity = [_ZERO3] * n
        return v, np.array(gravity, dtype=float).reshape(-1, 3)

    def _commit_plain(self, stamps: np.ndarray, restarted: np.ndarray, clipped: np.ndarray,
                      motions: MotionBlock, differenced_v: bool) -> None:
        """Do ``_accept``'s commit for the whole run, from its last sample."""
        n = len(stamps)
        gaps = int(np.count_nonzero(restarted))
        if self.last_stamp_s is None:
            gaps -= 1                                 # the first sample: no gap
        self.gap_count += gaps
        self.saturated += int(np.count_nonzero(clipped & ~restarted))
        self.accepted += n
        self.last_stamp_s = float(stamps[-1])
        self._last_w = tuple(motions.angular_velocity[-1].tolist())
        self._w_dot = tuple(motions.angular_acceleration[-1].tolist())
        if differenced_v:
            self._last_v = tuple(motions.velocity[-1].tolist())
            self._v_dot = tuple(motions.acceleration[-1].tolist())
        else:
            self._last_v, self._v_dot = None, _ZERO3


__all__ = ["PlainBlocks"]
