"""Rotations, gravity and the rigid IMU mounting: the frames of the input side.

Frames and conventions (REP 103: body x forward, y left, z up; SI units)
-------------------------------------------------------------------------
* *World frame* W: gravity-aligned, z up (REP 105 odom/map); gravity is
  ``(0, 0, -g_n)`` in it.
* *Input frame* B, origin O: the frame an input message's vectors are in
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

Quaternions are (x, y, z, w) as in tf2 and scipy's ``Rotation``.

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

Rotations off the per-sample path come from scipy's ``Rotation``; the two
things the estimator does for every input sample (gravity from a message's
orientation, the mounting transform) also exist as hand-written float
functions, :func:`gravity_in_body_floats` and :meth:`Mounting.transform_floats`,
because at 3-vector size a scipy or numpy call costs more than its arithmetic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from gyro_sim_ros.errors import InputError, ParameterError
from gyro_sim_ros.physics.motion import STANDARD_GRAVITY_M_S2, BaseMotion, cross3
from gyro_sim_ros.physics.validation import finite_vector, real_scalar

QUATERNION_NORM_TOLERANCE = 1e-2
"""Largest accepted |‖q‖ - 1| of an orientation or mounting quaternion (1 %)."""

WORLD_GRAVITY_M_S2 = (0.0, 0.0, -STANDARD_GRAVITY_M_S2)
"""Gravity in the z-up world frame, also the body gravity of a level vehicle [m/s^2]."""

Vector3 = tuple[float, float, float]


# --------------------------------------------------------------------------- #
# Rotations
# --------------------------------------------------------------------------- #
def quaternion_to_matrix(quaternion: object) -> np.ndarray:
    """Rotation matrix of a unit quaternion (x, y, z, w).

    Parameters
    ----------
    quaternion : (4,) array_like
        (x, y, z, w), finite and non-zero; normalised first.

    Returns
    -------
    ndarray (3, 3)
        For the orientation of a frame S relative to B, the matrix that takes S
        components into B components (``v_B = R v_S``), as in tf2.

    Raises
    ------
    InputError
        For a non-finite, zero or wrongly sized quaternion.
    """
    q = finite_vector("quaternion", quaternion, 4)
    try:
        return Rotation.from_quat(q).as_matrix()
    except ValueError:      # scipy: "Found zero norm quaternions"
        raise InputError("quaternion must be non-zero") from None


def quaternion_from_rpy(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of ``Rz(yaw) Ry(pitch) Rx(roll)`` [rad].

    As tf2's ``setRPY`` and URDF ``rpy`` (fixed axes x, y, z).
    """
    return tuple(Rotation.from_euler("xyz", (roll, pitch, yaw)).as_quat().tolist())


def gravity_in_body(orientation: object) -> np.ndarray:
    """Gravity in body components, ``R(q)^T (0, 0, -g_n)`` [m/s^2].

    Parameters
    ----------
    orientation : (4,) array_like
        Orientation q (x, y, z, w) of the body relative to the z-up world frame.
    """
    return quaternion_to_matrix(orientation).T @ np.array(WORLD_GRAVITY_M_S2)


def gravity_in_body_floats(q: tuple[float, float, float, float]) -> Vector3:
    """:func:`gravity_in_body` of a finite, non-zero quaternion, on Python floats (unchecked).

    ``R(q)^T (0, 0, -g_n)`` is -g_n times the last row of R(q). Hand-written
    because it runs for every input sample that carries an orientation: 0.8 µs
    against 70-90 µs for ``Rotation.from_quat(q).inv().apply(g)`` (scipy 1.17;
    timeit on the project VM while other jobs shared its 2 cores, so the ratio,
    about 100, is what matters).
    """
    x, y, z, w = q
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    g = -STANDARD_GRAVITY_M_S2
    return (2.0 * (x * z - y * w) * g, 2.0 * (y * z + x * w) * g,
            (1.0 - 2.0 * (x * x + y * y)) * g)


# --------------------------------------------------------------------------- #
# Mounting
# --------------------------------------------------------------------------- #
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
    matrix : ndarray (3, 3)
        R (derived, read-only).
    is_identity : bool
        No rotation and no lever arm: :meth:`transform` returns its input.
    """

    rotation: np.ndarray = field(default=(0.0, 0.0, 0.0, 1.0))
    lever_arm_m: np.ndarray = field(default=(0.0, 0.0, 0.0))
    matrix: np.ndarray = field(init=False, repr=False)
    is_identity: bool = field(init=False, repr=False)
    # Float copies for the per-sample path (transform_floats): rows of R^T, and r.
    _rt_rows: tuple = field(init=False, repr=False)
    _lever_floats: Vector3 = field(init=False, repr=False)

    def __post_init__(self) -> None:
        q, r = _checked_mounting(self.rotation, self.lever_arm_m)
        q.setflags(write=False)
        matrix = quaternion_to_matrix(q)
        matrix.setflags(write=False)
        set_field = object.__setattr__
        set_field(self, "rotation", q)
        set_field(self, "lever_arm_m", r)
        set_field(self, "matrix", matrix)
        set_field(self, "is_identity", bool(np.all(q == (0.0, 0.0, 0.0, 1.0)) and not np.any(r)))
        set_field(self, "_rt_rows", tuple(tuple(row) for row in matrix.T.tolist()))
        set_field(self, "_lever_floats", tuple(r.tolist()))

    @classmethod
    def from_rpy(cls, roll: float, pitch: float, yaw: float,
                 lever_arm_m: object = (0.0, 0.0, 0.0)) -> Mounting:
        """Mounting from URDF/tf roll-pitch-yaw angles [rad] (``Rz Ry Rx``)."""
        angles = [real_scalar(f"Mounting.{n}", v) for n, v in
                  (("roll", roll), ("pitch", pitch), ("yaw", yaw))]
        return cls(rotation=quaternion_from_rpy(*angles), lever_arm_m=lever_arm_m)

    def transform(self, motion: BaseMotion) -> BaseMotion:
        """Return the base motion of the IMU point P in IMU-frame components, from that of O in B.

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

    def transform_floats(self, velocity: Vector3, acceleration: Vector3, w: Vector3,
                         w_dot: Vector3, gravity: Vector3
                         ) -> tuple[Vector3, Vector3, Vector3, Vector3, Vector3]:
        """:meth:`transform` on 3-tuples of Python floats, returning the five tuples.

        The estimator's per-sample path, hand-written: 3 µs against 80 µs for
        :meth:`transform` on arrays (five ``R^T @`` products, two cross products
        and the BaseMotion; timeit on the shared project VM, ratio about 30).
        """
        if self.is_identity:
            return velocity, acceleration, w, w_dot, gravity
        (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = self._rt_rows
        r0, r1, r2 = self._lever_floats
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


def _checked_mounting(rotation: object, lever_arm_m: object) -> tuple[np.ndarray, np.ndarray]:
    """Return the normalised rotation and the lever arm as float arrays, or raise ParameterError."""
    try:
        q = finite_vector("Mounting.rotation", rotation, 4)
        r = finite_vector("Mounting.lever_arm_m", lever_arm_m, 3)
    except InputError as exc:
        raise ParameterError(str(exc)) from None
    norm = float(np.linalg.norm(q))
    if not abs(norm - 1.0) <= QUATERNION_NORM_TOLERANCE:
        raise ParameterError(
            f"Mounting.rotation must be a unit quaternion (x, y, z, w), got norm {norm!r}")
    return q / norm, r
