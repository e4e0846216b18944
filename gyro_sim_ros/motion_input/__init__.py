"""Vehicle base motion in, :class:`~gyro_sim_ros.physics.motion.BaseMotion` of the IMU out.

The ROS-free input side of the gyro node: the message conversions
(:mod:`gyro_sim_ros.ros.conversions`, :mod:`gyro_sim_ros.ros.cdr`) turn each
incoming message into a :class:`RawSample`; a :class:`MotionEstimator` checks it,
estimates what the message lacks and returns the base motion of the IMU for the
beam model, or a :class:`Rejection` that says why the sample was dropped. Nothing
here imports rclpy or message types.

Modules: :mod:`~gyro_sim_ros.motion_input.frames` (frames, quaternions, gravity, the
IMU :class:`Mounting` and its rigid-body transform),
:mod:`~gyro_sim_ros.motion_input.samples` (what goes in and comes out),
:mod:`~gyro_sim_ros.motion_input.settings` (the estimator's limits and gravity mode),
:mod:`~gyro_sim_ros.motion_input.estimator` (checks, derivative estimation, gravity
model), :mod:`~gyro_sim_ros.motion_input.block_estimator` (the estimator on a block's arrays).
"""

from gyro_sim_ros.motion_input.estimator import MotionEstimator
from gyro_sim_ros.motion_input.frames import (
    STANDARD_GRAVITY_M_S2,
    Mounting,
    gravity_in_body,
    quaternion_from_rpy,
    quaternion_to_matrix,
)
from gyro_sim_ros.motion_input.samples import MotionSample, RawSample, Rejection, RejectReason, SampleBlock
from gyro_sim_ros.motion_input.settings import GravityMode, MotionLimits

__all__ = [
    "STANDARD_GRAVITY_M_S2",
    "GravityMode",
    "MotionEstimator",
    "MotionLimits",
    "MotionSample",
    "Mounting",
    "RawSample",
    "RejectReason",
    "Rejection",
    "SampleBlock",
    "gravity_in_body",
    "quaternion_from_rpy",
    "quaternion_to_matrix",
]
