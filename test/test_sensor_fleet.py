"""The batched fleet path (sensor/fleet.py): each device as its triad stepped alone.

The nominal device through the batched path gives the single triad's outputs bit for bit;
sampled devices (other frequencies, Q, misalignment) agree with their one-by-one triads to
1e-12 of the outputs' scale, on both backends; a device whose engine steps need the numpy
engine (a tip spring) is finished through the single path's own rest of a sub-step.
"""

import numpy as np
import pytest
from fleet_devices import BACKENDS, sampled_devices, usable

from gyro_sim_ros.errors import InputError
from gyro_sim_ros.physics.motion import BaseMotion
from gyro_sim_ros.sensor import GyroTriad
from gyro_sim_ros.sensor.fleet import GyroFleet, nominal_calibration

pytestmark = pytest.mark.slow
N_STEPS = 40


def _motions(n_steps, t0=1.0):
    """1 kHz inputs of a changing rate and specific force (the operator is new every step)."""
    for j in range(n_steps):
        t = t0 + (j + 1) * 1e-3
        phase = 2 * np.pi * 3.0 * t + np.array([0.0, 2.0, 4.0])
        yield t, BaseMotion(angular_velocity=0.4 * np.sin(phase),
                            angular_acceleration=0.4 * 2 * np.pi * 3.0 * np.cos(phase),
                            acceleration=np.array([0.1, -0.2, 0.3]), gravity=np.array([0.0, 0.0, -9.81]))


def _run(stepper, n_steps=N_STEPS):
    stamps, floats, flags = [], [], []
    for t, motion in _motions(n_steps):
        s, f, b = stepper.update_rows(t, motion)
        stamps += s
        floats.append(np.asarray(f, dtype=float))
        flags.append(np.asarray(b, dtype=bool))
    axis = 1 if isinstance(stepper, GyroFleet) else 0
    return stamps, np.concatenate(floats, axis=axis), np.concatenate(flags, axis=axis)


@pytest.mark.parametrize("backend", BACKENDS)
def test_the_nominal_device_in_a_fleet_is_the_single_triad_bit_for_bit(backend):
    configs, calibrations = sampled_devices(3)
    fleet = GyroFleet.build(configs, [5, 6, 7], 1.0, calibrations, backend=usable(backend))
    stamps, floats, flags = _run(fleet)
    single = GyroTriad(configs[0], seed=5, start_time_s=1.0, calibration=calibrations[0], backend=backend)
    s_stamps, s_floats, s_flags = _run(single)
    assert stamps == s_stamps and len(stamps) == N_STEPS
    assert floats[0].tobytes() == s_floats.tobytes()
    assert flags[0].tobytes() == s_flags.tobytes()
    assert fleet.triads[0].counters == single.counters
    assert fleet.time_s == single.time_s


@pytest.mark.parametrize("backend", BACKENDS)
def test_batched_devices_equal_their_triads_stepped_one_by_one(backend):
    configs, calibrations = sampled_devices(4)
    # the sampled devices really are other devices: frequencies, Q and misalignment differ
    for config in configs[1:]:
        assert config.device.beam.i22_m4 != configs[0].device.beam.i22_m4
        assert config.device.quality_factor_sense != configs[0].device.quality_factor_sense
        assert not np.array_equal(config.mounting.rotations(), configs[0].mounting.rotations())
    seeds = [11, 12, 13, 14]
    fleet = GyroFleet.build(configs, seeds, 1.0, calibrations, backend=usable(backend))
    _, floats, flags = _run(fleet)
    for d in (1, 2, 3):
        alone = GyroTriad(configs[d], seed=seeds[d], start_time_s=1.0, calibration=calibrations[d], backend=backend)
        _, a_floats, a_flags = _run(alone)
        scale = np.max(np.abs(a_floats), axis=(0, 2), keepdims=True)      # per field
        assert np.all(np.abs(floats[d] - a_floats) <= 1e-12 * scale), d
        assert np.array_equal(flags[d], a_flags)
        assert fleet.triads[d].counters == alone.counters
    # different devices give different readings (the fleet does not step one device D times)
    assert not np.allclose(floats[1, :, 0], floats[2, :, 0])


def test_a_device_needing_the_numpy_engine_is_finished_by_the_single_path():
    configs, calibrations = sampled_devices(2)
    fleet = GyroFleet.build(configs, [1, 2], 1.0, calibrations, backend=usable("numba"))
    alone = GyroTriad(configs[1], seed=2, start_time_s=1.0, calibration=calibrations[1], backend="numba")
    for triad in (fleet.triads[1], alone):
        triad.set_electrostatic_springs(0.01, 0.02)          # the engine's eigen path: numpy
    _, floats, flags = _run(fleet, 20)
    _, a_floats, a_flags = _run(alone, 20)
    assert floats[1].tobytes() == a_floats.tobytes() and np.array_equal(flags[1], a_flags)
    assert fleet.triads[1].counters == alone.counters


def test_a_fleet_refuses_bad_input():
    configs, calibrations = sampled_devices(1)
    with pytest.raises(InputError, match="at least one device"):
        GyroFleet([])
    early = GyroTriad(configs[0], seed=0, start_time_s=0.0, calibration=calibrations[0])
    late = GyroTriad(configs[0], seed=0, start_time_s=1.0, calibration=calibrations[0])
    with pytest.raises(InputError, match="share time_s"):
        GyroFleet([early, late])
    with pytest.raises(InputError, match="twice"):
        GyroFleet([late, late])
    fleet = GyroFleet([late])
    with pytest.raises(InputError, match="BaseMotion"):
        fleet.update_rows(1.001, "not a motion")
    fleet.update_rows(1.002, BaseMotion())
    with pytest.raises(InputError, match="before the fleet time"):
        fleet.update_rows(1.001, BaseMotion())
    with pytest.raises(InputError, match="one entry per device"):
        GyroFleet.build(configs, [1, 2])


def test_the_fleet_counts_the_substeps_its_batched_call_did_not_finish():
    configs, calibrations = sampled_devices(2)
    fleet = GyroFleet.build([configs[0], configs[0]], [1, 2], 1.0, [calibrations[0]] * 2, backend=usable("numba"))
    fleet.triads[1].set_electrostatic_springs(0.01, 0.02)      # every engine step of device 1 in numpy
    _run(fleet, 10)
    assert fleet.unbatched_substeps.tolist() == [0, 10]


def test_a_near_resonant_device_stays_in_the_batched_kernel(monkeypatch):
    """Drive Q 1200: once locked, every engine step is near-resonant (|i w - lambda| h <= 0.03).

    The numpy engine solves those steps in the exprel form (``propagation.bank_modal``); the
    batched kernel now does too, so no sub-step of the device leaves it.
    """
    import dataclasses

    from gyro_sim_ros.physics import propagation
    configs, calibrations = sampled_devices(1)
    device = dataclasses.replace(configs[0].device, quality_factor_drive=1200.0, quality_factor_sense=1200.0)
    config = dataclasses.replace(configs[0], device=device)
    calibration = nominal_calibration(calibrations[0], config)
    exprel = []
    numpy_modal = propagation.bank_modal
    monkeypatch.setattr(propagation, "bank_modal", lambda *a: exprel.append(1) or numpy_modal(*a))
    triad = GyroTriad(config, seed=1, start_time_s=1.0, calibration=calibration, backend="numpy")
    _run(triad, 60)
    assert len(exprel) >= 30                          # the numpy engine: near-resonant steps
    fleet = GyroFleet.build([config], [1], 1.0, [calibration], backend=usable("numba"))
    _run(fleet, 60)
    assert fleet.unbatched_substeps.tolist() == [0]
