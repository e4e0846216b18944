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

# The per-sample path (RawSample construction, MotionEstimator.push) works on
# tuples of Python floats: at this size every numpy call costs more than the
# arithmetic it does. Only the result becomes arrays (see _base_motion).
_ZERO3 = (0.0, 0.0, 0.0)
_LEVEL_GRAVITY = (0.0, 0.0, -STANDARD_GRAVITY_M_S2)
_isfinite = math.isfinite
_sqrt = math.sqrt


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
        # Float copies for the estimator's per-sample path: rows of R^T, and r.
        object.__setattr__(self, "_rt_rows", tuple(tuple(row) for row in matrix.T.tolist()))
        object.__setattr__(self, "_lever_floats", tuple(r.tolist()))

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

    def _transform_floats(self, velocity: tuple, acceleration: tuple, w: tuple, w_dot: tuple,
                          gravity: tuple) -> tuple[tuple, tuple, tuple, tuple, tuple]:
        """:meth:`transform` on 3-tuples of floats (the estimator's per-sample path)."""
        if self.is_identity:  # type: ignore[attr-defined]
            return velocity, acceleration, w, w_dot, gravity
        (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = self._rt_rows  # type: ignore[attr-defined]
        r0, r1, r2 = self._lever_floats  # type: ignore[attr-defined]
        w0, w1, w2 = w
        d0, d1, d2 = w_dot
        # V + omega x r and dV/dt + omega_dot x r, in B components
        u0 = velocity[0] + (w1 * r2 - w2 * r1)
        u1 = velocity[1] + (w2 * r0 - w0 * r2)
        u2 = velocity[2] + (w0 * r1 - w1 * r0)
        e0 = acceleration[0] + (d1 * r2 - d2 * r1)
        e1 = acceleration[1] + (d2 * r0 - d0 * r2)
        e2 = acceleration[2] + (d0 * r1 - d1 * r0)
        g0, g1, g2 = gravity
        return ((a0 * u0 + a1 * u1 + a2 * u2, b0 * u0 + b1 * u1 + b2 * u2,
                 c0 * u0 + c1 * u1 + c2 * u2),
                (a0 * e0 + a1 * e1 + a2 * e2, b0 * e0 + b1 * e1 + b2 * e2,
                 c0 * e0 + c1 * e1 + c2 * e2),
                (a0 * w0 + a1 * w1 + a2 * w2, b0 * w0 + b1 * w1 + b2 * w2,
                 c0 * w0 + c1 * w1 + c2 * w2),
                (a0 * d0 + a1 * d1 + a2 * d2, b0 * d0 + b1 * d1 + b2 * d2,
                 c0 * d0 + c1 * d1 + c2 * d2),
                (a0 * g0 + a1 * g1 + a2 * g2, b0 * g0 + b1 * g1 + b2 * g2,
                 c0 * g0 + c1 * g1 + c2 * g2))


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
def _stamp(value: object) -> float:
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise InputError(f"RawSample.stamp_s must be a real number, got {value!r}") from exc


def _float_tuple(name: str, value: object, length: int) -> tuple[float, ...] | None:
    """``value`` as a tuple of ``length`` Python floats (NaN allowed), or None.

    Fast path: a tuple or list of exactly ``length`` floats (what the message
    conversions produce) is taken as is; anything else goes through numpy.
    """
    if value is None:
        return None
    kind = type(value)
    if (kind is tuple or kind is list) and len(value) == length:  # type: ignore[arg-type]
        for c in value:  # type: ignore[union-attr]
            if type(c) is not float:
                break
        else:
            return value if kind is tuple else tuple(value)  # type: ignore[return-value]
    try:
        array = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InputError(f"RawSample.{name} must be {length} real numbers, got {value!r}") from exc
    if array.shape != (length,):
        raise InputError(f"RawSample.{name} must have {length} components, "
                         f"got shape {np.shape(value)}")
    return tuple(array.tolist())


@dataclass(frozen=True, eq=False, init=False)
class RawSample:
    """One input message, unvalidated (NaN/Inf allowed: the estimator rejects them).

    Attributes
    ----------
    stamp_s : float
        Header stamp [s] (node clock time of arrival for Twist).
    angular_velocity : tuple of 3 floats, or None
        omega in the input frame [rad/s]; None if the message has none.
    linear_velocity : tuple of 3 floats, or None
        V of the input-frame origin, input-frame components [m/s] (twist inputs).
    specific_force : tuple of 3 floats, or None
        Accelerometer reading f = a - g, input-frame components [m/s^2] (Imu).
        Takes precedence over ``linear_velocity`` if both are given.
    orientation : tuple (x, y, z, w) of floats, or None
        Orientation of the input frame in a z-up world frame, if known.
    frame_id : str or None
        Frame of the vectors; None when the message has no header (Twist).

    The vectors may be given as any sequence or array of real numbers; they are
    stored as tuples of Python floats (a tuple of floats, as the message
    conversions produce, is stored as is, for about a microsecond per sample).
    Only the shapes are checked here (InputError): conversions always produce
    well-formed samples, so a shape error is a programming error.
    """

    stamp_s: float
    angular_velocity: tuple[float, float, float] | None
    linear_velocity: tuple[float, float, float] | None = None
    specific_force: tuple[float, float, float] | None = None
    orientation: tuple[float, float, float, float] | None = None
    frame_id: str | None = None

    def __init__(self, stamp_s: float, angular_velocity: object,
                 linear_velocity: object = None, specific_force: object = None,
                 orientation: object = None, frame_id: str | None = None) -> None:
        # Frozen: fields are written to the instance dict directly (what the
        # generated __init__ does through object.__setattr__, but cheaper).
        d = self.__dict__
        d["stamp_s"] = stamp_s if type(stamp_s) is float else _stamp(stamp_s)
        d["angular_velocity"] = _float_tuple("angular_velocity", angular_velocity, 3)
        d["linear_velocity"] = (None if linear_velocity is None else
                                _float_tuple("linear_velocity", linear_velocity, 3))
        d["specific_force"] = (None if specific_force is None else
                               _float_tuple("specific_force", specific_force, 3))
        d["orientation"] = (None if orientation is None else
                            _float_tuple("orientation", orientation, 4))
        if frame_id is not None and not isinstance(frame_id, str):
            raise InputError(f"RawSample.frame_id must be a str or None, got {frame_id!r}")
        d["frame_id"] = frame_id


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


@dataclass(frozen=True, init=False)
class MotionSample:
    """An accepted sample: its stamp [s] and the base motion of the IMU (IMU frame).

    ``restarted`` is True for the first sample and the first after a gap: its
    derivatives are zero, not estimated.
    """

    stamp_s: float
    motion: BaseMotion
    restarted: bool = False

    def __init__(self, stamp_s: float, motion: BaseMotion, restarted: bool = False) -> None:
        d = self.__dict__  # frozen: as RawSample.__init__
        d["stamp_s"] = stamp_s
        d["motion"] = motion
        d["restarted"] = restarted


def _normalise_frame(frame_id: str) -> str:
    return frame_id.lstrip("/")


def _finite3(v: tuple) -> bool:
    return _isfinite(v[0]) and _isfinite(v[1]) and _isfinite(v[2])


def _norm3(v: tuple) -> float:
    # sqrt of the sum of squares, as np.linalg.norm (so |x| near 1e154 and
    # beyond overflows to inf as it did there).
    x, y, z = v
    return _sqrt(x * x + y * y + z * z)


def _gravity_floats(q: tuple) -> tuple[float, float, float]:
    """:func:`gravity_in_body` of a finite, non-zero quaternion, on floats:
    the last row of R(q) times -g_n."""
    x, y, z, w = q
    norm = _sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    g = -STANDARD_GRAVITY_M_S2
    return (2.0 * (x * z - y * w) * g, 2.0 * (y * z + x * w) * g,
            (1.0 - 2.0 * (x * x + y * y)) * g)


def _filtered(state: tuple, previous: tuple, current: tuple, dt: float, alpha: float,
              limit: float) -> tuple[tuple[float, float, float], bool]:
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

    ``limits`` and ``mounting`` may be replaced at run time (the new values
    apply from the next sample). Statistics: :attr:`counts` (rejections by
    reason), :attr:`accepted`, :attr:`gap_count`, :attr:`saturated` (clipped
    derivative estimates), :attr:`last_stamp_s` (setting it to None makes the
    next sample start afresh, like :meth:`reset`).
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
        self._counts = {reason: 0 for reason in RejectReason}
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
        """True if nothing was accepted yet or the last accepted stamp is more than
        ``max_gap_s`` before ``now_s`` (same time base as the stamps)."""
        if self.last_stamp_s is None:
            return True
        return not (now_s - self.last_stamp_s <= self.limits.max_gap_s)

    def reset(self) -> None:
        """Forget the sample history (the next sample starts afresh); keeps the counts.

        For deliberate time jumps backwards (a looping bag, a simulator reset)."""
        self.last_stamp_s = None
        self._last_w: tuple[float, float, float] | None = None
        self._last_v: tuple[float, float, float] | None = None
        self._w_dot: tuple[float, float, float] = _ZERO3
        self._v_dot: tuple[float, float, float] = _ZERO3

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
        result = self._check(sample, stamp, stamp_s)
        if result is None:
            result = self._accept(sample, stamp)  # type: ignore[arg-type]
        if type(result) is Rejection:
            self._counts[result.reason] += 1
        else:
            self.accepted += 1
        return result

    def _check(self, s: RawSample, stamp: float | None, stamp_s: object) -> Rejection | None:
        if not isinstance(s, RawSample):
            return Rejection(RejectReason.MISSING_DATA, f"not a RawSample: {type(s).__name__}")
        if stamp is None:  # an explicit stamp_s that is not a number
            return Rejection(RejectReason.MISSING_STAMP,
                             f"stamp_s {stamp_s!r} is not a real number")
        w = s.angular_velocity
        if w is None:
            return Rejection(RejectReason.MISSING_DATA, "sample has no angular velocity")
        if not _isfinite(stamp):
            return Rejection(RejectReason.NON_FINITE, f"stamp {stamp!r}")
        v, f, q = s.linear_velocity, s.specific_force, s.orientation
        if not _finite3(w):
            return Rejection(RejectReason.NON_FINITE, f"angular_velocity {list(w)}")
        if v is not None and not _finite3(v):
            return Rejection(RejectReason.NON_FINITE, f"linear_velocity {list(v)}")
        if f is not None and not _finite3(f):
            return Rejection(RejectReason.NON_FINITE, f"specific_force {list(f)}")
        if q is not None and not (_finite3(q) and _isfinite(q[3])):
            return Rejection(RejectReason.NON_FINITE, f"orientation {list(q)}")
        max_rate, _, max_speed, max_force, _, min_spacing = self._lim
        norm = _norm3(w)
        if not norm <= max_rate:
            return Rejection(RejectReason.ABSURD_MAGNITUDE,
                             f"|angular_velocity| = {norm:.6g} > {max_rate:.6g}")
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
            if not abs(norm - 1.0) <= _QUATERNION_NORM_TOLERANCE:
                return Rejection(RejectReason.INVALID_ORIENTATION,
                                 f"quaternion norm {norm:.6g} is not 1")
        if not stamp > 0.0:
            return Rejection(RejectReason.MISSING_STAMP, f"stamp {stamp!r} s is not > 0")
        expected = self.expected_frame_id
        if expected is not None and s.frame_id is not None:
            if _normalise_frame(s.frame_id) != expected:
                return Rejection(RejectReason.FRAME_MISMATCH,
                                 f"frame_id {s.frame_id!r}, expected {expected!r}")
        last = self.last_stamp_s
        if last is not None:
            dt = stamp - last
            if dt == 0.0:
                return Rejection(RejectReason.DUPLICATE_STAMP, f"stamp {stamp!r} s repeated")
            if dt < 0.0:
                return Rejection(RejectReason.OUT_OF_ORDER,
                                 f"stamp {stamp!r} s is {-dt:.9g} s before the last accepted")
            if dt < min_spacing:
                return Rejection(RejectReason.FLOOD,
                                 f"spacing {dt:.3g} s < min_spacing_s {min_spacing:.3g} s")
        return None

    def _accept(self, s: RawSample, stamp: float) -> MotionSample | Rejection:
        # Everything here is finite and in range (checked by _check).
        _, max_accel, _, max_force, max_gap, _ = self._lim
        w = s.angular_velocity
        f = s.specific_force
        if f is not None:
            # Imu: V = 0, dV/dt = f, g = 0, so exactly f reaches the beam.
            v = None
            velocity = gravity = _ZERO3
        else:
            v = _ZERO3 if s.linear_velocity is None else s.linear_velocity
            velocity = v
            if s.orientation is not None:
                gravity = _gravity_floats(s.orientation)
            elif self.gravity_mode is GravityMode.ORIENTATION_ELSE_LEVEL:
                gravity = _LEVEL_GRAVITY
            else:
                gravity = _ZERO3

        last = self.last_stamp_s
        dt = None if last is None else stamp - last
        restarted = dt is None or dt > max_gap
        saturated = False
        if restarted:
            w_dot = v_dot = _ZERO3
        else:
            alpha = dt / (dt + self._tau_s)
            w_dot, saturated = _filtered(self._w_dot, self._last_w, w, dt, alpha, max_accel)
            if v is None or self._last_v is None:
                v_dot = _ZERO3
            else:
                v_dot, clip_v = _filtered(self._v_dot, self._last_v, v, dt, alpha, max_force)
                saturated = saturated or clip_v

        out = self._mounting._transform_floats(velocity, f if v is None else v_dot, w, w_dot,
                                               gravity)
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
