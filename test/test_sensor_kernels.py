"""The numba kernel of the signal chain (gyro_sim_ros/sensor/kernels.py) against the numpy path."""

import math

import numpy as np
import pytest

pytest.importorskip("numba")

from gyro_sim_ros.physics.motion import BaseMotion
from gyro_sim_ros.sensor.calibration import calibrate
from gyro_sim_ros.sensor.chain import SensorChain
from gyro_sim_ros.sensor.config import DriveConfig, ElectronicsConfig, SensorConfig
from gyro_sim_ros.sensor.triad import GyroTriad

RTOL = 1e-12


def _close(a, b, name):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, name
    scale = float(np.max(np.abs(a))) if a.size else 0.0
    assert float(np.max(np.abs(a - b), initial=0.0)) <= RTOL * scale, name


def _motion(i):
    return BaseMotion(angular_velocity=np.array([0.3 * math.sin(0.01 * i), 0.1, -0.2 * math.cos(0.02 * i)]),
                      angular_acceleration=np.array([0.003 * math.cos(0.01 * i), 0.0, 0.004 * math.sin(0.02 * i)]))


def test_triad_numba_matches_numpy():
    config = SensorConfig.preset("table3")
    calibration = calibrate(config)
    triads = []
    for use_numba in (False, True):
        triad = GyroTriad(config, seed=7, calibration=calibration)
        triad.chain.use_numba = use_numba
        triads.append(triad)
    count = 0
    for i in range(300):
        stamp = (i + 1) * 1e-3
        ra, rb = (t.update(stamp, _motion(i)) for t in triads)
        assert len(ra) == len(rb)
        for x, y in zip(ra, rb):
            assert x.stamp_s == y.stamp_s
            for name in ("rate_rad_s", "in_phase", "quadrature", "drive_amplitude_m", "sense_amplitude_m"):
                _close(getattr(x, name), getattr(y, name), name)
            for name in ("drive_ready", "saturated", "large_deflection"):
                assert np.array_equal(getattr(x, name), getattr(y, name)), name
            count += 1
        for (ta, a2, a3), (tb, b2, b3) in zip(triads[0].raw_tips(), triads[1].raw_tips()):
            assert np.array_equal(ta, tb)
            _close(a2, b2, "u2")
            _close(a3, b3, "u3")
    assert count == 300
    assert triads[1].drive_ready.all()
    assert triads[0].counters == triads[1].counters
    assert type(triads[0].chain._kernels) is bool and triads[1].chain._kernels    # both paths ran


@pytest.mark.parametrize("mode", ["closed_loop", "open_loop"])
def test_chain_numba_matches_numpy_irregular_steps(mode):
    """Several ODR instants per call, sub-steps without raw samples, ADC clipping."""
    config = SensorConfig(drive=DriveConfig(mode=mode),
                          electronics=ElectronicsConfig(sense_adc_full_scale_m=2e-9))
    chains = []
    for use_numba in (False, True):
        chain = SensorChain(config, 2, np.random.default_rng(11))
        chain.use_numba = use_numba
        chains.append(chain)
    steps = [2.3e-3, 0.4e-3, 5e-6, 1e-3, 3.7e-3, 7e-6, 0.61e-3]
    w = np.array([[2.0, 0.1, 0.0], [-1.5, 0.0, 0.2]])
    dw = np.zeros((2, 3))
    f = np.array([[0.0, 0.0, 9.8], [0.0, 9.8, 0.0]])
    end = 0.0
    clipped = 0
    for i in range(120):
        end += steps[i % len(steps)]
        oa, ob = (c.advance(end, w, dw, f) for c in chains)
        assert np.array_equal(oa.stamps, ob.stamps)
        assert np.array_equal(oa.raw_t, ob.raw_t)
        for name in ("z_rel", "drive_amplitude", "sense_amplitude", "max_deflection", "raw_u"):
            _close(getattr(oa, name), getattr(ob, name), name)
        for name in ("ready", "adc_clipped"):
            assert np.array_equal(getattr(oa, name), getattr(ob, name)), name
        clipped += int(ob.adc_clipped.sum())
    for name in ("force", "omega", "theta", "agc_integral", "pll_integral", "phase_error", "z_drive", "z_ref"):
        _close(getattr(chains[0], name), getattr(chains[1], name), name)
    assert np.array_equal(chains[0].ready_run, chains[1].ready_run)
    assert clipped > 0
