"""Exceptions raised by gyro_sim_ros.

All errors derive from :class:`GyroSimError`, so a caller can catch one type.
"""


class GyroSimError(Exception):
    """Base class of every error raised by this package."""


class ParameterError(GyroSimError, ValueError):
    """A device, model or solver parameter is invalid (names the field)."""


class InputError(GyroSimError, ValueError):
    """A base-motion sample, time stamp or array has an invalid value or shape."""
