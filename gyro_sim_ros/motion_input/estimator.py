"""Raw input samples in, IMU-frame :class:`~gyro_sim_ros.physics.motion.BaseMotion` out.

A :class:`MotionEstimator` checks each :class:`~gyro_sim_ros.motion_input.samples.RawSample`,
estimates what the message lacks and returns the base motion of the IMU for the
beam model (through the :class:`~gyro_sim_ros.motion_input.frames.Mounting`, whose
frames and rigid-body relations :mod:`gyro_sim_ros.motion_input.frames` describes),
or a :class:`~gyro_sim_ros.motion_input.samples.Rejection` that says why the sample
was dropped. :meth:`MotionEstimator.push` never raises.

What the messages lack and how it is estimated
----------------------------------------------
* **omega_dot** and, for twist inputs, **dV/dt** come from successive samples:
  the finite difference ``(x_k - x_{k-1}) / dt_k`` over the *real* stamp
  spacing ``dt_k``, smoothed by a first-order low-pass
  ``y_k = y_{k-1} + alpha_k (d_k - y_{k-1})`` with
  ``alpha_k = dt_k / (dt_k + 1/(2 pi f_c))`` (``f_c = derivative_cutoff_hz``;
  ``inf`` disables smoothing). The first sample, and the first after a gap
  longer than ``max_gap_s``, start the filter afresh with zero derivatives (no
  differencing across a gap). A constant input therefore gives exactly zero, a
  ramp ``a t`` converges to ``a``. The difference is a derivative at the
  mid-point of the interval, so the estimate lags by ``dt/2`` plus the filter's
  ``1/(2 pi f_c)``. Each raw difference is clipped in norm (keeping its
  direction) to ``max_angular_accel_rad_s2`` resp. ``max_specific_force_m_s2``;
  a clipped step is accepted and counted in :attr:`MotionEstimator.saturated`
  (rejecting it would reject every later sample too, since the step stays in
  the history).
* **Gravity** (B components) for twist-type inputs: if the sample carries an
  orientation (Odometry pose, Imu orientation with orientation_covariance[0] !=
  -1) ``g_B = R(q)^T (0, 0, -9.80665)``, i.e. the orientation is taken relative
  to a gravity-aligned z-up world frame (REP 105 odom/map). Without orientation
  :class:`GravityMode` decides: vehicle level ``(0, 0, -9.80665)`` (the default,
  parameter ``assume_level_gravity`` true) or zero gravity.
* **Imu input** already carries the specific force (REP 145 accelerometers
  include gravity): the sample becomes V = 0, dV/dt = f, g = 0 before the
  mounting transform, so exactly f (plus lever-arm terms) reaches the beam and
  the orientation is not used. An Imu without linear acceleration
  (linear_acceleration_covariance[0] == -1) is treated like a stationary twist
  input: V = 0, dV/dt = 0 and gravity from the gravity model.

Robustness (each a :class:`~gyro_sim_ros.motion_input.samples.RejectReason`, counted in
:attr:`MotionEstimator.counts`). Checks run in this order; a rejected sample leaves
the estimator's state untouched:

* ``MISSING_DATA``: no angular velocity (Imu angular_velocity_covariance[0] == -1).
* ``NON_FINITE``: NaN/Inf in the stamp or any vector.
* ``ABSURD_MAGNITUDE``: |omega| > max_angular_rate_rad_s, |V| > max_speed_m_s
  or |f| > max_specific_force_m_s2 (Euclidean norms of the raw input).
* ``INVALID_ORIENTATION``: a quaternion whose norm is off 1 by more than 1 %.
* ``MISSING_STAMP``: stamp <= 0 (a zero header stamp, or node time 0 before
  /clock arrived under sim time).
* ``FRAME_MISMATCH``: frame_id differs from ``expected_frame_id`` (leading
  '/' ignored; samples without a header, frame_id None, are not checked).
* ``DUPLICATE_STAMP`` (dt == 0), ``OUT_OF_ORDER`` (dt < 0), ``FLOOD``
  (0 < dt < min_spacing_s), all relative to the last *accepted* stamp. After
  a deliberate time jump backwards (bag loop, sim reset) call
  :meth:`MotionEstimator.reset`.

Gaps longer than ``max_gap_s`` are accepted but restart the derivative filter
(:attr:`MotionEstimator.gap_count`, :attr:`MotionSample.restarted`);
:meth:`MotionEstimator.is_stale` tells the node that input has stopped.

The per-sample path (:meth:`MotionEstimator.push`, ~10 µs CPU on the shared 2-core VM,
docs/PERFORMANCE.md) works on tuples of Python floats; only the result becomes arrays
(``BaseMotion.from_finite``). A sample first meets one screen on the same expressions as the
checks (a NaN or Inf fails every norm comparison); one it does not pass goes through the
ordered checks, which name the reason.
"""

from __future__ import annotations

import math

from gyro_sim_ros.errors import ParameterError
from gyro_sim_ros.motion_input.block_estimator import PlainBlocks
from gyro_sim_ros.motion_input.frames import (
    QUATERNION_NORM_TOLERANCE,
    WORLD_GRAVITY_M_S2,
    Mounting,
    Vector3,
    gravity_in_body_floats,
)
from gyro_sim_ros.motion_input.samples import MotionSample, RawSample, Rejection, RejectReason
from gyro_sim_ros.motion_input.settings import GravityMode, MotionLimits
from gyro_sim_ros.physics.motion import BaseMotion
from gyro_sim_ros.physics.validation import real_scalar

_ZERO3 = (0.0, 0.0, 0.0)
_isfinite = math.isfinite
_sqrt = math.sqrt
_INF = math.inf


# --------------------------------------------------------------------------- #
# Float helpers of the per-sample path
# --------------------------------------------------------------------------- #
def _normalise_frame(frame_id: str) -> str:
    return frame_id.lstrip("/")


def _finite3(v: tuple) -> bool:
    return _isfinite(v[0]) and _isfinite(v[1]) and _isfinite(v[2])


def _norm3(v: tuple) -> float:
    # sqrt of the sum of squares, as np.linalg.norm (so |x| near 1e154 and
    # beyond overflows to inf as it does there).
    x, y, z = v
    return _sqrt(x * x + y * y + z * z)


def _filtered(state: Vector3, previous: Vector3, current: Vector3, dt: float, alpha: float,
              limit: float) -> tuple[Vector3, bool]:
    """One low-pass step on the difference quotient clipped in norm to ``limit``."""
    d0 = (current[0] - previous[0]) / dt
    d1 = (current[1] - previous[1]) / dt
    d2 = (current[2] - previous[2]) / dt
    norm = _sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    clipped = norm > limit
    if clipped:
        k = limit / norm
        d0, d1, d2 = d0 * k, d1 * k, d2 * k
    s0, s1, s2 = state
    return (s0 + alpha * (d0 - s0), s1 + alpha * (d1 - s1), s2 + alpha * (d2 - s2)), clipped


def _non_finite(s: RawSample, stamp: float) -> Rejection | None:
    """NON_FINITE if the stamp or a vector of ``s`` (angular velocity present) has NaN/Inf."""
    if not _isfinite(stamp):
        return Rejection(RejectReason.NON_FINITE, f"stamp {stamp!r}")
    w, v, f, q = s.angular_velocity, s.linear_velocity, s.specific_force, s.orientation
    if not _finite3(w):
        return Rejection(RejectReason.NON_FINITE, f"angular_velocity {list(w)}")
    if v is not None and not _finite3(v):
        return Rejection(RejectReason.NON_FINITE, f"linear_velocity {list(v)}")
    if f is not None and not _finite3(f):
        return Rejection(RejectReason.NON_FINITE, f"specific_force {list(f)}")
    if q is not None and not (_finite3(q) and _isfinite(q[3])):
        return Rejection(RejectReason.NON_FINITE, f"orientation {list(q)}")
    return None


# --------------------------------------------------------------------------- #
# Estimator
# --------------------------------------------------------------------------- #
class MotionEstimator(PlainBlocks):
    """Validate raw samples and turn them into IMU-frame :class:`BaseMotion`.

    Parameters
    ----------
    limits : MotionLimits
    mounting : Mounting
        IMU relative to the input frame.
    expected_frame_id : str or None
        Frame every headed sample must carry; None accepts any.
    derivative_cutoff_hz : float
        Cut-off f_c of the derivative low-pass (> 0; ``math.inf``: no smoothing).
    gravity_mode : GravityMode
        Gravity for twist-type samples without orientation.

    ``limits`` and ``mounting`` may be replaced at run time (the new values
    apply from the next sample). Statistics: :attr:`counts` (rejections by
    reason), :attr:`accepted`, :attr:`gap_count`, :attr:`saturated` (clipped
    derivative estimates), :attr:`last_stamp_s` (setting it to None makes the
    next sample start afresh, like :meth:`reset`). :meth:`push_plain` pushes a block's
    plain samples at once (:mod:`~gyro_sim_ros.motion_input.block_estimator`).
    """

    def __init__(self, limits: MotionLimits | None = None, mounting: Mounting | None = None,
                 expected_frame_id: str | None = None, derivative_cutoff_hz: float = 20.0,
                 gravity_mode: GravityMode = GravityMode.ORIENTATION_ELSE_LEVEL) -> None:
        self.limits = MotionLimits() if limits is None else limits
        self.mounting = Mounting() if mounting is None else mounting
        if expected_frame_id is not None and not isinstance(expected_frame_id, str):
            raise ParameterError(
                f"expected_frame_id must be a str or None, got {expected_frame_id!r}")
        self.expected_frame_id = (None if expected_frame_id is None
                                  else _normalise_frame(expected_frame_id))
        cutoff = real_scalar("derivative_cutoff_hz", derivative_cutoff_hz,
                             positive=True, allow_inf=True)
        self.derivative_cutoff_hz = cutoff
        self._tau_s = 0.0 if math.isinf(cutoff) else 1.0 / (2.0 * math.pi * cutoff)
        if not isinstance(gravity_mode, GravityMode):
            raise ParameterError(f"gravity_mode must be a GravityMode, got {gravity_mode!r}")
        self.gravity_mode = gravity_mode
        self._counts = dict.fromkeys(RejectReason, 0)
        self.accepted = 0
        self.gap_count = 0
        self.saturated = 0
        self.last_stamp_s: float | None = None
        self.reset()

    # -- configuration --------------------------------------------------------
    @property
    def limits(self) -> MotionLimits:
        """The plausibility limits and timing guards (replaceable at run time)."""
        return self._limits

    @limits.setter
    def limits(self, limits: MotionLimits) -> None:
        if not isinstance(limits, MotionLimits):
            raise ParameterError(f"limits must be a MotionLimits, got {limits!r}")
        self._limits = limits
        self._lim = (limits.max_angular_rate_rad_s, limits.max_angular_accel_rad_s2,
                     limits.max_speed_m_s, limits.max_specific_force_m_s2,
                     limits.max_gap_s, limits.min_spacing_s)

    @property
    def mounting(self) -> Mounting:
        """The IMU mounting on the input frame (replaceable at run time)."""
        return self._mounting

    @mounting.setter
    def mounting(self, mounting: Mounting) -> None:
        if not isinstance(mounting, Mounting):
            raise ParameterError(f"mounting must be a Mounting, got {mounting!r}")
        self._mounting = mounting

    # -- statistics ---------------------------------------------------------
    @property
    def counts(self) -> dict[RejectReason, int]:
        """Rejections so far by reason (every reason present; a copy)."""
        return dict(self._counts)

    @property
    def rejected(self) -> int:
        """Total number of rejected samples."""
        return sum(self._counts.values())

    def is_stale(self, now_s: float) -> bool:
        """Tell whether input has stopped.

        True if nothing was accepted yet or the last accepted stamp is more than
        ``max_gap_s`` before ``now_s`` (same time base as the stamps).
        """
        if self.last_stamp_s is None:
            return True
        return not (now_s - self.last_stamp_s <= self.limits.max_gap_s)

    def reset(self) -> None:
        """Forget the sample history (the next sample starts afresh); keeps the counts.

        For deliberate time jumps backwards (a looping bag, a simulator reset).
        """
        self.last_stamp_s = None
        self._last_w: Vector3 | None = None
        self._last_v: Vector3 | None = None
        self._w_dot: Vector3 = _ZERO3
        self._v_dot: Vector3 = _ZERO3

    # -- main entry ---------------------------------------------------------
    def push(self, sample: RawSample, stamp_s: float | None = None) -> MotionSample | Rejection:
        """Check ``sample`` and return the IMU's base motion or a :class:`Rejection`.

        ``stamp_s``, if given, is used instead of ``sample.stamp_s`` (as if the
        sample had been built with it: ``push(s, stamp_s=t)`` equals
        ``push(dataclasses.replace(s, stamp_s=t))``, without the copy); a
        ``stamp_s`` that is not a real number is a MISSING_STAMP rejection.

        Never raises for any :class:`RawSample`; a rejection leaves the state as it was.
        """
        if stamp_s is None:
            stamp = sample.stamp_s if isinstance(sample, RawSample) else None
        elif type(stamp_s) is float:
            stamp = stamp_s
        else:
            try:
                stamp = float(stamp_s)
            except (TypeError, ValueError, OverflowError):
                stamp = None
        if self._plainly_valid(sample, stamp):
            result = self._accept(sample, stamp)  # type: ignore[arg-type]
        else:
            result = self._check(sample, stamp, stamp_s)
            if result is None:
                result = self._accept(sample, stamp)  # type: ignore[arg-type]
        if type(result) is Rejection:
            self._counts[result.reason] += 1
        else:
            self.accepted += 1
        return result

    # -- checks, in the order of the module docstring --------------------------
    def _plainly_valid(self, s: object, stamp: float | None) -> bool:
        """Tell quickly that ``s`` at ``stamp`` passes every check of :meth:`_check`.

        The common sample's screen, one function on the same expressions as the checks
        (a NaN or Inf fails every norm comparison, so finiteness needs no test of its own).
        False does not mean rejected: :meth:`_check` then finds the reason, or none (a
        finite vector whose norm overflows is ABSURD_MAGNITUDE there too).
        """
        if type(s) is not RawSample or stamp is None or not 0.0 < stamp < _INF:
            return False
        w = s.angular_velocity
        if w is None:
            return False
        max_rate, _, max_speed, max_force, _, min_spacing = self._lim
        x, y, z = w
        if not _sqrt(x * x + y * y + z * z) <= max_rate:
            return False
        v, f, q = s.linear_velocity, s.specific_force, s.orientation
        if v is not None:
            x, y, z = v
            if not _sqrt(x * x + y * y + z * z) <= max_speed:
                return False
        if f is not None:
            x, y, z = f
            if not _sqrt(x * x + y * y + z * z) <= max_force:
                return False
        if q is not None:
            x, y, z, qw = q
            if not (abs(_sqrt(x * x + y * y + z * z + qw * qw) - 1.0)
                    <= QUATERNION_NORM_TOLERANCE):
                return False
        expected, frame = self.expected_frame_id, s.frame_id
        if not (expected is None or frame is None or frame == expected
                or _normalise_frame(frame) == expected):
            return False
        last = self.last_stamp_s
        # dt >= min_spacing_s > 0 excludes DUPLICATE_STAMP, OUT_OF_ORDER and FLOOD
        return last is None or stamp - last >= min_spacing
    def _check(self, s: RawSample, stamp: float | None, stamp_s: object) -> Rejection | None:
        if not isinstance(s, RawSample):
            return Rejection(RejectReason.MISSING_DATA, f"not a RawSample: {type(s).__name__}")
        if stamp is None:  # an explicit stamp_s that is not a number
            return Rejection(RejectReason.MISSING_STAMP,
                             f"stamp_s {stamp_s!r} is not a real number")
        if s.angular_velocity is None:
            return Rejection(RejectReason.MISSING_DATA, "sample has no angular velocity")
        return _non_finite(s, stamp) or self._out_of_range(s) or self._mistimed(s, stamp)

    def _out_of_range(self, s: RawSample) -> Rejection | None:
        """ABSURD_MAGNITUDE or INVALID_ORIENTATION of a sample with finite values."""
        max_rate, _, max_speed, max_force, _, _ = self._lim
        norm = _norm3(s.angular_velocity)
        if not norm <= max_rate:
            return Rejection(RejectReason.ABSURD_MAGNITUDE,
                             f"|angular_velocity| = {norm:.6g} > {max_rate:.6g}")
        v, f, q = s.linear_velocity, s.specific_force, s.orientation
        if v is not None:
            norm = _norm3(v)
            if not norm <= max_speed:
                return Rejection(RejectReason.ABSURD_MAGNITUDE,
                                 f"|linear_velocity| = {norm:.6g} > {max_speed:.6g}")
        if f is not None:
            norm = _norm3(f)
            if not norm <= max_force:
                return Rejection(RejectReason.ABSURD_MAGNITUDE,
                                 f"|specific_force| = {norm:.6g} > {max_force:.6g}")
        if q is not None:
            x, y, z, qw = q
            norm = _sqrt(x * x + y * y + z * z + qw * qw)
            if not abs(norm - 1.0) <= QUATERNION_NORM_TOLERANCE:
                return Rejection(RejectReason.INVALID_ORIENTATION,
                                 f"quaternion norm {norm:.6g} is not 1")
        return None

    def _mistimed(self, s: RawSample, stamp: float) -> Rejection | None:
        """MISSING_STAMP, FRAME_MISMATCH, DUPLICATE_STAMP, OUT_OF_ORDER or FLOOD."""
        if not stamp > 0.0:
            return Rejection(RejectReason.MISSING_STAMP, f"stamp {stamp!r} s is not > 0")
        expected = self.expected_frame_id
        if (expected is not None and s.frame_id is not None
                and _normalise_frame(s.frame_id) != expected):
            return Rejection(RejectReason.FRAME_MISMATCH,
                             f"frame_id {s.frame_id!r}, expected {expected!r}")
        last = self.last_stamp_s
        if last is None:
            return None
        dt = stamp - last
        if dt == 0.0:
            return Rejection(RejectReason.DUPLICATE_STAMP, f"stamp {stamp!r} s repeated")
        if dt < 0.0:
            return Rejection(RejectReason.OUT_OF_ORDER,
                             f"stamp {stamp!r} s is {-dt:.9g} s before the last accepted")
        min_spacing = self._lim[5]
        if dt < min_spacing:
            return Rejection(RejectReason.FLOOD,
                             f"spacing {dt:.3g} s < min_spacing_s {min_spacing:.3g} s")
        return None

    # -- estimation --------------------------------------------------------------
    def _accept(self, s: RawSample, stamp: float) -> MotionSample | Rejection:
        # Everything here is finite and in range (checked by _check).
        w, f = s.angular_velocity, s.specific_force
        v, velocity, gravity = self._velocity_and_gravity(s)
        last = self.last_stamp_s
        dt = None if last is None else stamp - last
        restarted = dt is None or dt > self._lim[4]
        v_dot = _ZERO3
        saturated = False
        if not restarted:
            _, max_accel, _, max_force, _, _ = self._lim
            alpha = dt / (dt + self._tau_s)
            w_dot, saturated = _filtered(self._w_dot, self._last_w, w, dt, alpha, max_accel)
            if v is not None and self._last_v is not None:
                v_dot, clip_v = _filtered(self._v_dot, self._last_v, v, dt, alpha, max_force)
                saturated = saturated or clip_v
        else:
            w_dot = _ZERO3
        mounting = self._mounting
        acceleration = f if v is None else v_dot
        out = ((velocity, acceleration, w, w_dot, gravity) if mounting.is_identity else
               mounting.transform_floats(velocity, acceleration, w, w_dot, gravity))
        # Defensive (cannot happen within the limits): a sum is finite only if
        # every term is; if it is not, look closer (it may just have overflowed).
        o0, o1, o2, o3, o4 = out
        total = (o0[0] + o0[1] + o0[2] + o1[0] + o1[1] + o1[2] + o2[0] + o2[1] + o2[2]
                 + o3[0] + o3[1] + o3[2] + o4[0] + o4[1] + o4[2])
        if not _isfinite(total) and not all(_finite3(vector) for vector in out):
            return Rejection(RejectReason.NON_FINITE, "estimate not finite")
        motion = BaseMotion.from_finite(*out)

        # Commit the state only now that the sample is accepted.
        if restarted and dt is not None:
            self.gap_count += 1
        if saturated:
            self.saturated += 1
        self.last_stamp_s = stamp
        self._last_w, self._w_dot = w, w_dot
        self._last_v, self._v_dot = v, (_ZERO3 if v is None else v_dot)
        return MotionSample(stamp_s=stamp, motion=motion, restarted=restarted)

    def _velocity_and_gravity(self, s: RawSample) -> tuple[Vector3 | None, Vector3, Vector3]:
        """(V to differentiate or None for Imu, V of the output, gravity), B components."""
        if s.specific_force is not None:
            # Imu: V = 0, dV/dt = f, g = 0, so exactly f reaches the beam.
            return None, _ZERO3, _ZERO3
        v = _ZERO3 if s.linear_velocity is None else s.linear_velocity
        if s.orientation is not None:
            return v, v, gravity_in_body_floats(s.orientation)
        if self.gravity_mode is GravityMode.ORIENTATION_ELSE_LEVEL:
            return v, v, WORLD_GRAVITY_M_S2
        return v, v, _ZERO3
