"""Base (support) motion of the beam, in the sensor frame a1 a2 a3 (a1 along the beam).

The beam's equations (Eqs. 2, 15-16) need the base-origin velocity V and the
angular velocity omega with their rates, all as components in the moving frame.
Only one combination of V, dV/dt and omega reaches the beam: the acceleration of
the base origin, dV/dt + omega x V (the R1/R2 terms of Eq. 16). A uniform gravity
field acts like a base acceleration of -g, so the beam is forced by the *specific
force* dV/dt + omega x V - g, which is what an accelerometer at the root reads.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from gyro_sim_ros.errors import InputError
from gyro_sim_ros.physics.validation import finite_vector

_ZERO3 = (0.0, 0.0, 0.0)
STANDARD_GRAVITY_M_S2 = 9.80665
"""Standard gravity g_n [m/s^2] (CGPM 1901), the magnitude used for g."""

_FIELDS = ("velocity", "acceleration", "angular_velocity", "angular_acceleration", "gravity")
_PACK15 = struct.Struct("15d").pack


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Return a x b for two 3-vectors (np.cross costs ~20 us a call at this size)."""
    (a1, a2, a3), (b1, b2, b3) = (v.tolist() if isinstance(v, np.ndarray) else v for v in (a, b))
    return np.array([a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1])


@dataclass(frozen=True, eq=False)
class BaseMotion:
    """Base motion at one instant (all vectors are moving-frame components, SI).

    Attributes
    ----------
    velocity : array (3,)
        V, velocity of the base origin O' [m/s].
    acceleration : array (3,)
        dV_i/dt, time derivative of the moving-frame components of V [m/s^2].
    angular_velocity : array (3,)
        omega, angular velocity of the base [rad/s]; omega[0] = omega1 is the
        measured rate about the beam axis.
    angular_acceleration : array (3,)
        d omega_i / dt [rad/s^2].
    gravity : array (3,)
        Gravitational acceleration g in the moving frame [m/s^2] (zero by default,
        as in the paper).
    """

    velocity: np.ndarray = field(default=_ZERO3)
    acceleration: np.ndarray = field(default=_ZERO3)
    angular_velocity: np.ndarray = field(default=_ZERO3)
    angular_acceleration: np.ndarray = field(default=_ZERO3)
    gravity: np.ndarray = field(default=_ZERO3)

    def __post_init__(self) -> None:
        for name in _FIELDS:
            object.__setattr__(self, name, finite_vector(name, getattr(self, name), 3))

    @classmethod
    def from_finite(cls, velocity: tuple, acceleration: tuple, angular_velocity: tuple,
                    angular_acceleration: tuple, gravity: tuple) -> "BaseMotion":
        """Trusted constructor from five 3-tuples of floats the caller has checked finite.

        Stores what the validating constructor stores (float64, shape (3,),
        C-contiguous, read-only arrays: rows of one array over an immutable
        buffer) without re-validating: ~2 µs instead of ~25 µs, for the 1 kHz
        input path of the node (:class:`~gyro_sim_ros.motion_input.MotionEstimator`).
        """
        rows = np.frombuffer(_PACK15(*velocity, *acceleration, *angular_velocity,
                                     *angular_acceleration, *gravity)).reshape(5, 3)
        motion = object.__new__(cls)
        # frozen: the fields go into the instance dict directly (what object.__setattr__
        # does, without a call per field)
        motion.__dict__.update(zip(_FIELDS, rows, strict=True))
        return motion

    @property
    def origin_acceleration(self) -> np.ndarray:
        """Acceleration of the base origin, dV/dt + omega x V [m/s^2] (R1 of Eq. 16)."""
        return self.acceleration + cross3(self.angular_velocity, self.velocity)

    @property
    def specific_force(self) -> np.ndarray:
        """dV/dt + omega x V - g [m/s^2]: the one linear input that forces the beam."""
        return self.origin_acceleration - self.gravity

    def advanced(self, duration_s: float) -> "BaseMotion":
        """Return the motion after ``duration_s`` with dV/dt and d omega/dt held constant."""
        return BaseMotion(
            velocity=self.velocity + self.acceleration * duration_s,
            acceleration=self.acceleration,
            angular_velocity=self.angular_velocity + self.angular_acceleration * duration_s,
            angular_acceleration=self.angular_acceleration,
            gravity=self.gravity,
        )


@dataclass(frozen=True, eq=False)
class MotionBlock:
    """N base motions at N instants, one (N, 3) array per :class:`BaseMotion` field.

    The input of the block stepping (``GyroTriad.update_block``, ``GyroFleet.update_block``):
    row i of every field is the i-th motion. Fields as :class:`BaseMotion`'s (moving-frame
    components, SI); stored as read-only, C-contiguous float64 arrays, all finite.
    """

    velocity: np.ndarray
    acceleration: np.ndarray
    angular_velocity: np.ndarray
    angular_acceleration: np.ndarray
    gravity: np.ndarray

    def __post_init__(self) -> None:
        count = None
        for name in _FIELDS:
            try:
                array = np.array(getattr(self, name), dtype=float, order="C")
            except (TypeError, ValueError) as exc:
                raise InputError(f"{name} must be an (N, 3) array of real numbers") from exc
            if array.ndim != 2 or array.shape[1] != 3:
                raise InputError(f"{name} must have shape (N, 3), got {array.shape}")
            if count is not None and array.shape[0] != count:
                raise InputError(f"every field of a MotionBlock needs {count} rows, {name} has {array.shape[0]}")
            if not np.all(np.isfinite(array)):
                raise InputError(f"{name} must be finite")
            count = array.shape[0]
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    @classmethod
    def from_motions(cls, motions: Sequence[BaseMotion]) -> "MotionBlock":
        """Stack a sequence of :class:`BaseMotion` into a block (the same values)."""
        motions = list(motions)
        if not all(isinstance(m, BaseMotion) for m in motions):
            raise InputError("a MotionBlock is made of BaseMotions")
        return cls(*(np.array([getattr(m, name) for m in motions], dtype=float).reshape(-1, 3) for name in _FIELDS))

    def __len__(self) -> int:
        return self.velocity.shape[0]

    def motion(self, index: int) -> BaseMotion:
        """Return row ``index`` as a :class:`BaseMotion` (its fields are read-only views of the rows)."""
        motion = object.__new__(BaseMotion)
        motion.__dict__.update((name, getattr(self, name)[index]) for name in _FIELDS)
        return motion
