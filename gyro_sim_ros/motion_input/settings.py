"""The estimator's settings: plausibility limits of the input and the gravity model.

:class:`MotionLimits` (the thresholds of the ABSURD_MAGNITUDE, FLOOD and gap checks and the
derivative clips) and :class:`GravityMode` (gravity for twist inputs without orientation),
as :class:`~gyro_sim_ros.motion_input.estimator.MotionEstimator` uses them.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from gyro_sim_ros.errors import ParameterError
from gyro_sim_ros.physics.motion import STANDARD_GRAVITY_M_S2
from gyro_sim_ros.physics.validation import real_scalar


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


class GravityMode(enum.Enum):
    """Gravity for twist-type samples (Imu specific force already contains it)."""

    ORIENTATION_ELSE_LEVEL = "orientation_else_level"
    """From the sample's orientation if any, else (0, 0, -g_n): vehicle level."""
    ORIENTATION_ELSE_ZERO = "orientation_else_zero"
    """From the sample's orientation if any, else zero."""

    @classmethod
    def from_assume_level(cls, assume_level_gravity: bool) -> GravityMode:
        """Return the mode selected by the node parameter ``assume_level_gravity``."""
        return cls.ORIENTATION_ELSE_LEVEL if assume_level_gravity else cls.ORIENTATION_ELSE_ZERO
