"""The batched rig (sensor/rig.py) against the single-experiment functions of sensor/characterize.py."""

import numpy as np
import pytest

from gyro_sim_ros.physics.motion import STANDARD_GRAVITY_M_S2, BaseMotion
from gyro_sim_ros.sensor import characterize as single
from gyro_sim_ros.sensor import rig
from gyro_sim_ros.sensor.calibration import calibrate
from gyro_sim_ros.sensor.config import MountingConfig, SensorConfig
from gyro_sim_ros.sensor.triad import GyroTriad

MISALIGNED = SensorConfig.preset("table3").replace(mounting=MountingConfig(
    misalignment_rad=((0.02, -0.01, 0.004), (-0.003, 0.015, 0.0), (0.01, 0.0, -0.02))))


def test_beam_inputs_equal_the_triads():
    config = MISALIGNED.replace(mounting=MountingConfig(misalignment_rad=MISALIGNED.mounting.misalignment_rad,
                                                        lever_arm_m=((0.01, 0.0, 0.0), (0.0, -0.02, 0.0),
                                                                     (0.0, 0.0, 0.03))))
    triad = GyroTriad(config, calibration=calibrate(config))
    motion = BaseMotion(velocity=(1.0, 2.0, 0.0), acceleration=(0.5, -9.0, 3.0), angular_velocity=(0.3, -1.0, 2.0),
                        angular_acceleration=(4.0, 0.0, -2.0), gravity=(0.0, 0.0, -9.81))
    for ours, theirs in zip(rig.beam_inputs(config, motion), triad.beam_inputs(motion), strict=True):
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-13)


@pytest.mark.slow
def test_batched_sweep_is_the_single_sweep_bit_for_bit():
    config = SensorConfig.preset("table3")
    cal = calibrate(config)
    freqs = [30.0, 100.0, 150.0, 300.0]
    expected = single.bandwidth(config, cal, freqs_hz=freqs, settle_s=0.12)
    got = rig.sweep(config, freqs, settle_s=0.12).response(cal)
    for key in ("gain_db", "phase_deg"):
        np.testing.assert_array_equal(got[key], expected[key])
    assert got["f3db_hz"] == expected["f3db_hz"]
    assert 90 < got["f3db_hz"] < 130                 # the 100 Hz low-pass and the split's peaking


@pytest.mark.slow
def test_batched_step_tests_are_the_triads_cross_axis_and_g_bit_for_bit():
    config = MISALIGNED
    cal = calibrate(config)
    settle, warmup = 0.1, 0.15
    record = rig.step_tests(config, rig.rate_motions() + rig.gravity_motions(), warmup_s=warmup, settle_s=settle)
    steady, peak = record.steady_change(cal), record.peak_change(cal)
    np.testing.assert_array_equal(steady[:3].T, single.cross_axis(config, cal, settle_s=settle, warmup_s=warmup))
    g = single.g_sensitivity(config, cal, settle_s=settle, warmup_s=warmup)
    np.testing.assert_array_equal(steady[3:].T / STANDARD_GRAVITY_M_S2, g["steady_rad_s_per_m_s2"])
    np.testing.assert_array_equal(peak[3:].T / STANDARD_GRAVITY_M_S2, g["peak_rad_s_per_m_s2"])
    # and it measures the mounting: beam i's a1 tilted towards IMU axis j by the rotation vector
    off_diagonal = steady[:3].T - np.diag(np.diag(steady[:3].T))
    assert np.max(np.abs(off_diagonal)) > 5e-3


def test_crossing_3db_interpolates_and_is_nan_without_a_crossing():
    freqs = np.array([1.0, 10.0, 20.0])
    assert rig.crossing_3db_hz(freqs, np.array([0.0, -2.0, -4.0])) == pytest.approx(15.0)
    assert np.isnan(rig.crossing_3db_hz(freqs, np.array([0.0, -1.0, -2.0])))
    assert np.isnan(rig.crossing_3db_hz(freqs, np.array([-4.0, -5.0, -6.0])))
