"""Vehicle base motion in, :class:`~gyro_sim_ros.physics.motion.BaseMotion` out.

This module is the ROS-free input side of the gyro node: the message
conversions (:mod:`gyro_sim_ros.ros.conversions`) turn each incoming message
into a :class:`RawSample`; a :class:`MotionEstimator` checks it, estimates what
the message lacks and returns the base motion of the IMU for the beam model, or
a :class:`Rejection` that says why the sample was dropped. Nothing here imports
rclpy or message types, and :meth:`MotionEstimator.push` never raises.

Frames and conventions (REP 103: body x forward, y left, z up; SI units)
-------------------------------------------------------------------------
* *Input frame* B, origin O: the frame the message's vectors are in
  (``header.frame_id`` of TwistStamped / Imu, ``child_frame_id`` of Odometry,
  assumed body-fixed for Twist).
* *IMU frame* S, origin P: the emulated sensor triad, rigidly mounted on the
  vehicle. The mounting (:class:`Mounting`) is the input->IMU transform in the
  tf / URDF sense, i.e. what ``static_transform_publisher <input> <imu>`` or a
  URDF joint from the input link to the IMU link holds:

  - ``rotation`` is the unit quaternion (x, y, z, w) of S relative to B. Its
    matrix R takes IMU-frame components into input-frame components,
    ``v_B = R v_S``, hence ``v_S = R^T v_B``;
  - ``lever_arm_m`` is r, the position of P relative to O in B components.

Rigid-body kinematics of the transform (R and r constant in B)
--------------------------------------------------------------
With V_O, A_O = dV_O/dt (derivative of the B components), omega, omega_dot,
g all in B components::

    omega_S     = R^T omega
    omega_dot_S = R^T omega_dot                  (R constant)
    V_P         = R^T (V_O + omega x r)
    A_P         = R^T (A_O + omega_dot x r)      (= d/dt of V_P's components)
    g_S         = R^T g

so the specific force at P is the familiar
``f_P = A_P + omega_S x V_P - g_S = R^T (f_O + omega_dot x r + omega x (omega x r))``
with ``f_O = A_O + omega x V_O - g``: the Euler (tangential) and centripetal
terms of the lever arm.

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

Robustness (each a :class:`RejectReason`, counted in :attr:`MotionEstimator.counts`)
-----------------------------------------------------------------------------------
Checks run in this order; a rejected sample leaves the estimator's state
untouched:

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
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from gyro_sim_ros.errors import InputError, ParameterError
from gyro_sim_ros.physics.motion import BaseMotion, cross3
from gyro_sim_ros.physics.validation import finite_vector, real_scalar

STANDARD_GRAVITY_M_S2 = 9.80665
"""Standard gravity g_n [m/s^2] (CGPM 1901), the magnitude used for g."""

_WORLD_GRAVITY = np.array([0.0, 0.0, -STANDARD_GRAVITY_M_S2])
_QUATERNION_NORM_TOLERANCE = 1e-2


# --------------------------------------------------------------------------- #
# Rotations
# --------------------------------------------------------------------------- #
def quaternion_to_matrix(quaternion: object) -> np.ndarray:
    """Rotation matrix of a unit quaternion (x, y, z, w).

    For the orientation of a frame S relative to B, the matrix takes S
    components into B components (``v_B = R v_S``), as in tf2.
    The quaternion is normalised first; it must be finite and non-zero.
    """
    q = finite_vector("quaternion", quaternion, 4)
    norm = float(np.linalg.norm(q))
    if not norm > 0.0:
        raise InputError("quaternion must be non-zero")
    x, y, z, w = q / norm
    return np.array([
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)],
        [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)],
        [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)],
    ])


def quaternion_from_rpy(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of ``Rz(yaw) Ry(pitch) Rx(roll)``, as tf2's ``setRPY``
    and URDF ``rpy`` (fixed axes x, y, z)."""
    cr, sr = math.cos(roll / 2.0), math.sin(roll / 2.0)
    cp, sp = math.cos(pitch / 2.0), math.sin(pitch / 2.0)
    cy, sy = math.cos(yaw / 2.0), math.sin(yaw / 2.0)
    return (sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def gravity_in_body(orientation: object) -> np.ndarray:
    """Gravity in body components, ``R(q)^T (0, 0, -g_n)``, for the orientation q
    (x, y, z, w) of the body relative to a z-up world frame."""
    return quaternion_to_matrix(orientation).T @ _WORLD_GRAVITY


# --------------------------------------------------------------------------- #
# Configuration
# --------------------------------------------------------------------------- #
@dataclass(frozen=True)
class MotionLimits:
    """Plausibility limits and timing guards of the input (all > 0).

    The defaults are well beyond any vehicle but catch garbage: 100 rad/s is
    about 5700 deg/s (three times the 2000 deg/s full scale of common MEMS
    gyros), 50 g of specific force, 1000 m/s.
    """

    max_angular_rate_rad_s: float = 100.0
    """Largest accepted |omega| of an input sample."""
    max_angular_accel_rad_s2: float = 1.0e4
    """Clip of the estimated |omega_dot| (the raw difference is clipped)."""
    max_speed_m_s: float = 1000.0
    """Largest accepted |V| of a twist input."""
    max_specific_force_m_s2: float = 50.0 * STANDARD_GRAVITY_M_S2
    """Largest accepted |f| of an Imu input; clip of the estimated |dV/dt|."""
    max_gap_s: float = 0.1
    """A longer stamp gap restarts the derivative filter; input is stale after it."""
    min_spacing_s: float = 1.0e-5
    """Samples closer than this to the last accepted one are rejected (FLOOD)."""

    def __post_init__(self) -> None:
        for name in ("max_angular_rate_rad_s", "max_angular_accel_rad_s2", "max_speed_m_s",
                     "max_specific_force_m_s2", "max_gap_s", "min_spacing_s"):
            object.__setattr__(self, name, real_scalar(f"MotionLimits.{name}",
                                                       getattr(self, name), positive=True))
        if not self.min_spacing_s < self.max_gap_s:
            raise ParameterError(
                f"MotionLimits.min_spacing_s ({self.min_spacing_s}) must be smaller than "
                f"MotionLimits.max_gap_s ({self.max_gap_s})")


@dataclass(frozen=True, eq=False)
class Mounting:
    """Rigid mounting of the IMU frame S on the input frame B (see module docstring).

    Attributes
    ----------
    rotation : (x, y, z, w)
        Unit quaternion of S relative to B (input->IMU transform, tf sense); its
        matrix R gives ``v_B = R v_S``. Norms within 1 % of 1 are normalised,
        others rejected. Stored normalised, as a read-only array.
    lever_arm_m : (3,)
        Position r of the IMU origin P relative to O, in B components [m].
    """

    rotation: np.ndarray = field(default=(0.0, 0.0, 0.0, 1.0))
    lever_arm_m: np.ndarray = field(default=(0.0, 0.0, 0.0))

    def __post_init__(self) -> None:
        try:
            q = finite_vector("Mounting.rotation", self.rotation, 4)
            r = finite_vector("Mounting.lever_arm_m", self.lever_arm_m, 3)
        except InputError as exc:
            raise ParameterError(str(exc)) from exc
        norm = float(np.linalg.norm(q))
        if not abs(norm - 1.0) <= _QUATERNION_NORM_TOLERANCE:
            raise ParameterError(
                f"Mounting.rotation must be a unit quaternion (x, y, z, w), got norm {norm!r}")
        q = q / norm
        q.setflags(write=False)
        object.__setattr__(self, "rotation", q)
        object.__setattr__(self, "lever_arm_m", r)
        object.__setattr__(self, "is_identity", bool(np.all(q == (0.0, 0.0, 0.0, 1.0)) and not np.any(r)))
        matrix = quaternion_to_matrix(q)
        matrix.setflags(write=False)
        object.__setattr__(self, "_matrix", matrix)

    @classmethod
    def from_rpy(cls, roll: float, pitch: float, yaw: float,
                 lever_arm_m: object = (0.0, 0.0, 0.0)) -> "Mounting":
        """Mounting from URDF/tf roll-pitch-yaw angles [rad] (``Rz Ry Rx``)."""
        angles = [real_scalar(f"Mounting.{n}", v) for n, v in
                  (("roll", roll), ("pitch", pitch), ("yaw", yaw))]
        return cls(rotation=quaternion_from_rpy(*angles), lever_arm_m=lever_arm_m)

    @property
    def matrix(self) -> np.ndarray:
        """R, taking IMU-frame components into input-frame components."""
        return self._matrix  # type: ignore[attr-defined]

    def transform(self, motion: BaseMotion) -> BaseMotion:
        """Base motion of the IMU point P in IMU-frame components, from that of O in B.

        ``motion`` is the input-frame motion of the origin O; the result obeys
        the rigid-body relations of the module docstring, so its
        :attr:`~BaseMotion.specific_force` is ``R^T (f_O + omega_dot x r +
        omega x (omega x r))``.
        """
        if self.is_identity:
            return motion
        rt = self.matrix.T
        r = self.lever_arm_m
        w, w_dot = motion.angular_velocity, motion.angular_acceleration
        return BaseMotion(
            velocity=rt @ (motion.velocity + cross3(w, r)),
            acceleration=rt @ (motion.acceleration + cross3(w_dot, r)),
            angular_velocity=rt @ w,
            angular_acceleration=rt @ w_dot,
            gravity=rt @ motion.gravity,
        )


class GravityMode(enum.Enum):
    """Gravity for twist-type samples (Imu specific force already contains it)."""

    ORIENTATION_ELSE_LEVEL = "orientation_else_level"
    """From the sample's orientation if any, else (0, 0, -g_n): vehicle level."""
    ORIENTATION_ELSE_ZERO = "orientation_else_zero"
    """From the sample's orientation if any, else zero."""

    @classmethod
    def from_assume_level(cls, assume_level_gravity: bool) -> "GravityMode":
        """The mode selected by the node parameter ``assume_level_gravity``."""
        return cls.ORIENTATION_ELSE_LEVEL if assume_level_gravity else cls.ORIENTATION_ELSE_ZERO


# --------------------------------------------------------------------------- #
# Samples and results
# --------------------------------------------------------------------------- #
def _optional_array(name: str, value: object, length: int) -> np.ndarray | None:
    """``value`` as a read-only float array of shape (length,), NaN allowed, or None."""
    if value is None:
        return None
    try:
        array = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InputError(f"RawSample.{name} must be {length} real numbers, got {value!r}") from exc
    if array.shape != (length,):
        raise InputError(f"RawSample.{name} must have {length} components, "
                         f"got shape {np.shape(value)}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class RawSample:
    """One input message, unvalidated (NaN/Inf allowed: the estimator rejects them).

    Attributes
    ----------
    stamp_s : float
        Header stamp [s] (node clock time of arrival for Twist).
    angular_velocity : (3,) or None
        omega in the input frame [rad/s]; None if the message has none.
    linear_velocity : (3,) or None
        V of the input-frame origin, input-frame components [m/s] (twist inputs).
    specific_force : (3,) or None
        Accelerometer reading f = a - g, input-frame components [m/s^2] (Imu).
        Takes precedence over ``linear_velocity`` if both are given.
    orientation : (x, y, z, w) or None
        Orientation of the input frame in a z-up world frame, if known.
    frame_id : str or None
        Frame of the vectors; None when the message has no header (Twist).

    Only the shapes are checked here (InputError): conversions always produce
    well-formed samples, so a shape error is a programming error.
    """

    stamp_s: float
    angular_velocity: np.ndarray | None
    linear_velocity: np.ndarray | None = None
    specific_force: np.ndarray | None = None
    orientation: np.ndarray | None = None
    frame_id: str | None = None

    def __post_init__(self) -> None:
        try:
            stamp = float(self.stamp_s)
        except (TypeError, ValueError) as exc:
            raise InputError(
                f"RawSample.stamp_s must be a real number, got {self.stamp_s!r}") from exc
        object.__setattr__(self, "stamp_s", stamp)
        for name, length in (("angular_velocity", 3), ("linear_velocity", 3),
                             ("specific_force", 3), ("orientation", 4)):
            object.__setattr__(self, name, _optional_array(name, getattr(self, name), length))
        if self.frame_id is not None and not isinstance(self.frame_id, str):
            raise InputError(f"RawSample.frame_id must be a str or None, got {self.frame_id!r}")


class RejectReason(enum.Enum):
    """Why a sample was rejected (the values are the diagnostics keys)."""

    MISSING_DATA = "missing_data"
    NON_FINITE = "non_finite"
    ABSURD_MAGNITUDE = "absurd_magnitude"
    INVALID_ORIENTATION = "invalid_orientation"
    MISSING_STAMP = "missing_stamp"
    FRAME_MISMATCH = "frame_mismatch"
    DUPLICATE_STAMP = "duplicate_stamp"
    OUT_OF_ORDER = "out_of_order"
    FLOOD = "flood"


@dataclass(frozen=True)
class Rejection:
    """A rejected sample: the reason and a human-readable detail for the log."""

    reason: RejectReason
    detail: str


@dataclass(frozen=True)
class MotionSample:
    """An accepted sample: its stamp [s] and the base motion of the IMU (IMU frame).

    ``restarted`` is True for the first sample and the first after a gap: its
    derivatives are zero, not estimated.
    """

    stamp_s: float
    motion: BaseMotion
    restarted: bool = False


def _clip_norm(vector: np.ndarray, limit: float) -> tuple[np.ndarray, bool]:
    norm = float(np.linalg.norm(vector))
    if norm > limit:
        return vector * (limit / norm), True
    return vector, False


def _normalise_frame(frame_id: str) -> str:
    return frame_id.lstrip("/")


# --------------------------------------------------------------------------- #
# Estimator
# --------------------------------------------------------------------------- #
class MotionEstimator:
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

    Statistics: :attr:`counts` (rejections by reason), :attr:`accepted`,
    :attr:`gap_count`, :attr:`saturated` (clipped derivative estimates),
    :attr:`last_stamp_s`.
    """

    def __init__(self, limits: MotionLimits | None = None, mounting: Mounting | None = None,
                 expected_frame_id: str | None = None, derivative_cutoff_hz: float = 20.0,
                 gravity_mode: GravityMode = GravityMode.ORIENTATION_ELSE_LEVEL) -> None:
        self.limits = MotionLimits() if limits is None else limits
        self.mounting = Mounting() if mounting is None else mounting
        if not isinstance(self.limits, MotionLimits):
            raise ParameterError(f"limits must be a MotionLimits, got {limits!r}")
        if not isinstance(self.mounting, Mounting):
            raise ParameterError(f"mounting must be a Mounting, got {mounting!r}")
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
        self._counts = {reason: 0 for reason in RejectReason}
        self.accepted = 0
        self.gap_count = 0
        self.saturated = 0
        self.last_stamp_s: float | None = None
        self.reset()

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
        """True if nothing was accepted yet or the last accepted stamp is more than
        ``max_gap_s`` before ``now_s`` (same time base as the stamps)."""
        if self.last_stamp_s is None:
            return True
        return not (now_s - self.last_stamp_s <= self.limits.max_gap_s)

    def reset(self) -> None:
        """Forget the sample history (the next sample starts afresh); keeps the counts.

        For deliberate time jumps backwards (a looping bag, a simulator reset)."""
        self.last_stamp_s = None
        self._last_w: np.ndarray | None = None
        self._last_v: np.ndarray | None = None
        self._w_dot = np.zeros(3)
        self._v_dot = np.zeros(3)

    # -- main entry ---------------------------------------------------------
    def push(self, sample: RawSample) -> MotionSample | Rejection:
        """Check ``sample`` and return the IMU's base motion or a :class:`Rejection`.

        Never raises for any :class:`RawSample`; a rejection leaves the state as it was.
        """
        with np.errstate(all="ignore"):
            result = self._check(sample)
            if result is None:
                result = self._accept(sample)
        if isinstance(result, Rejection):
            self._counts[result.reason] += 1
        else:
            self.accepted += 1
        return result

    def _check(self, s: RawSample) -> Rejection | None:
        lim = self.limits
        if not isinstance(s, RawSample):
            return Rejection(RejectReason.MISSING_DATA, f"not a RawSample: {type(s).__name__}")
        if s.angular_velocity is None:
            return Rejection(RejectReason.MISSING_DATA, "sample has no angular velocity")
        vectors = {"angular_velocity": s.angular_velocity, "linear_velocity": s.linear_velocity,
                   "specific_force": s.specific_force, "orientation": s.orientation}
        if not math.isfinite(s.stamp_s):
            return Rejection(RejectReason.NON_FINITE, f"stamp {s.stamp_s!r}")
        for name, vector in vectors.items():
            if vector is not None and not np.all(np.isfinite(vector)):
                return Rejection(RejectReason.NON_FINITE, f"{name} {vector.tolist()}")
        for name, vector, limit in (
                ("|angular_velocity|", s.angular_velocity, lim.max_angular_rate_rad_s),
                ("|linear_velocity|", s.linear_velocity, lim.max_speed_m_s),
                ("|specific_force|", s.specific_force, lim.max_specific_force_m_s2)):
            if vector is None:
                continue
            norm = float(np.linalg.norm(vector))
            if not norm <= limit:
                return Rejection(RejectReason.ABSURD_MAGNITUDE,
                                 f"{name} = {norm:.6g} > {limit:.6g}")
        if s.orientation is not None:
            norm = float(np.linalg.norm(s.orientation))
            if not abs(norm - 1.0) <= _QUATERNION_NORM_TOLERANCE:
                return Rejection(RejectReason.INVALID_ORIENTATION,
                                 f"quaternion norm {norm:.6g} is not 1")
        if not s.stamp_s > 0.0:
            return Rejection(RejectReason.MISSING_STAMP, f"stamp {s.stamp_s!r} s is not > 0")
        if self.expected_frame_id is not None and s.frame_id is not None:
            if _normalise_frame(s.frame_id) != self.expected_frame_id:
                return Rejection(RejectReason.FRAME_MISMATCH,
                                 f"frame_id {s.frame_id!r}, expected {self.expected_frame_id!r}")
        if self.last_stamp_s is not None:
            dt = s.stamp_s - self.last_stamp_s
            if dt == 0.0:
                return Rejection(RejectReason.DUPLICATE_STAMP, f"stamp {s.stamp_s!r} s repeated")
            if dt < 0.0:
                return Rejection(RejectReason.OUT_OF_ORDER,
                                 f"stamp {s.stamp_s!r} s is {-dt:.9g} s before the last accepted")
            if dt < lim.min_spacing_s:
                return Rejection(RejectReason.FLOOD,
                                 f"spacing {dt:.3g} s < min_spacing_s {lim.min_spacing_s:.3g} s")
        return None

    def _gravity(self, s: RawSample) -> np.ndarray:
        if s.orientation is not None:
            return gravity_in_body(s.orientation)
        if self.gravity_mode is GravityMode.ORIENTATION_ELSE_LEVEL:
            return _WORLD_GRAVITY.copy()
        return np.zeros(3)

    def _filtered(self, state: np.ndarray, previous: np.ndarray, current: np.ndarray,
                  dt: float, limit: float) -> tuple[np.ndarray, bool]:
        raw, clipped = _clip_norm((current - previous) / dt, limit)
        alpha = dt / (dt + self._tau_s)
        return state + alpha * (raw - state), clipped

    def _accept(self, s: RawSample) -> MotionSample | Rejection:
        lim = self.limits
        w = np.array(s.angular_velocity, dtype=float)
        if s.specific_force is not None:
            # Imu: V = 0, dV/dt = f, g = 0, so exactly f reaches the beam.
            v = None
            velocity, gravity = np.zeros(3), np.zeros(3)
        else:
            v = (np.zeros(3) if s.linear_velocity is None
                 else np.array(s.linear_velocity, dtype=float))
            velocity, gravity = v, self._gravity(s)

        dt = None if self.last_stamp_s is None else s.stamp_s - self.last_stamp_s
        restarted = dt is None or dt > lim.max_gap_s
        saturated = False
        if restarted:
            w_dot, v_dot = np.zeros(3), np.zeros(3)
        else:
            w_dot, clip_w = self._filtered(self._w_dot, self._last_w, w, dt,
                                           lim.max_angular_accel_rad_s2)
            saturated |= clip_w
            if v is None or self._last_v is None:
                v_dot = np.zeros(3)
            else:
                v_dot, clip_v = self._filtered(self._v_dot, self._last_v, v, dt,
                                               lim.max_specific_force_m_s2)
                saturated |= clip_v

        acceleration = np.array(s.specific_force, dtype=float) if v is None else v_dot
        candidate = (velocity, acceleration, w, w_dot, gravity)
        if not all(np.all(np.isfinite(x)) for x in candidate):  # defensive: cannot happen
            return Rejection(RejectReason.NON_FINITE, "estimate not finite")
        motion = self.mounting.transform(BaseMotion(
            velocity=velocity, acceleration=acceleration, angular_velocity=w,
            angular_acceleration=w_dot, gravity=gravity))

        # Commit the state only now that the sample is accepted.
        if restarted and dt is not None:
            self.gap_count += 1
        if saturated:
            self.saturated += 1
        self.last_stamp_s = s.stamp_s
        self._last_w, self._w_dot = w, w_dot
        self._last_v, self._v_dot = v, (v_dot if v is not None else np.zeros(3))
        return MotionSample(stamp_s=s.stamp_s, motion=motion, restarted=restarted)
