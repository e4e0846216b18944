"""Shared by the fleet and block tests: a backend that may be missing, and a small sampled fleet."""

import pytest

from gyro_sim_ros.population.sampling import sample_device
from gyro_sim_ros.population.tolerances import load_tolerances
from gyro_sim_ros.sensor import SensorConfig, calibrate
from gyro_sim_ros.sensor.fleet import nominal_calibration

BACKENDS = ["numba", "numpy"]


def usable(backend: str) -> str:
    """Return ``backend``, skipping the test where it is numba and numba is not installed."""
    if backend == "numba":
        pytest.importorskip("numba")
    return backend


def sampled_devices(n: int) -> tuple[list, list]:
    """Return the nominal device and n - 1 sampled ones (``surface_micromachined``, seed 1), calibrated.

    The nominal device keeps its own calibration, the sampled ones get the nominal calibration.
    """
    nominal = SensorConfig()
    tolerances = load_tolerances("surface_micromachined", nominal)
    calibration = calibrate(nominal)
    configs = [nominal] + [sample_device(tolerances, nominal, 1, i)[0] for i in range(1, n)]
    return configs, [calibration] + [nominal_calibration(calibration, c) for c in configs[1:]]
