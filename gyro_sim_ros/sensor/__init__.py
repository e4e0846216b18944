"""Sensor layer of the emulated vibrating-beam gyroscope (pure Python, no ROS).

``SensorConfig`` describes the device, drive, electronics, noise and mounting;
``calibrate`` runs the virtual rate table; ``GyroTriad`` is the three-axis
sensor the ROS node steps. See docs/SENSOR.md.
"""

from gyro_sim_ros.sensor.calibration import Calibration, CalibrationError, calibrate
from gyro_sim_ros.sensor.config import (DeviceConfig, DriveConfig, ElectronicsConfig, MountingConfig,
                                        NoiseConfig, SensorConfig)
from gyro_sim_ros.sensor.triad import GyroReading, GyroTriad, LargeDeflectionWarning

__all__ = ["SensorConfig", "DeviceConfig", "DriveConfig", "ElectronicsConfig", "NoiseConfig",
           "MountingConfig", "GyroTriad", "GyroReading", "Calibration", "CalibrationError", "calibrate",
           "LargeDeflectionWarning"]
