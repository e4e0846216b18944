"""Block stepping of a fleet (``GyroFleet.update_block``): == looping the fleet's update_rows, bit for bit.

And each device == its triad stepped alone to the 1e-12 of test_sensor_fleet.py (the nominal
device bit for bit), on both backends; a device with a tip spring (numpy engine steps handed
back in mid-block) and a block with saturation events stay the loop's bit for bit.
"""

import numpy as np
import pytest
from fleet_devices import BACKENDS, sampled_devices, usable

from gyro_sim_ros.errors import InputError
from gyro_sim_ros.physics.motion import BaseMotion, MotionBlock
from gyro_sim_ros.sensor import GyroTriad, SensorConfig
from gyro_sim_ros.sensor.fleet import GyroFleet

pytestmark = pytest.mark.slow


def _inputs(n, t0=1.0, rate=0.4, jitter=False):
    gaps = np.full(n, 1e-3)
    if jitter:
        gaps += np.random.default_rng(5).uniform(-3e-4, 3e-4, n)
        gaps[[10, 30]] = [4.2e-3, 0.0]
    stamps = t0 + np.cumsum(gaps)
    motions = []
    for t in stamps:
        phase = 2 * np.pi * 3.0 * t + np.array([0.0, 2.0, 4.0])
        motions.append(BaseMotion(angular_velocity=rate * np.sin(phase),
                                  angular_acceleration=rate * 2 * np.pi * 3.0 * np.cos(phase),
                                  acceleration=np.array([0.1, -0.2, 0.3]), gravity=np.array([0.0, 0.0, -9.81])))
    return stamps, motions


def _fleets(backend, n_devices, springs=()):
    configs, calibrations = sampled_devices(n_devices)
    seeds = list(range(20, 20 + n_devices))
    fleets = [GyroFleet.build(configs, seeds, 1.0, calibrations, backend=usable(backend)) for _ in range(2)]
    for fleet in fleets:
        for d in springs:
            fleet.triads[d].set_electrostatic_springs(0.01, 0.02)
    return fleets, configs, calibrations, seeds


def _loop(fleet, stamps, motions):
    out_stamps, floats, flags, ends = [], [], [], []
    for t, m in zip(stamps, motions, strict=True):
        s, f, b = fleet.update_rows(t, m)
        out_stamps += s
        floats.append(f)
        flags.append(b)
        ends.append(len(out_stamps))
    return np.array(out_stamps), np.concatenate(floats, axis=1), np.concatenate(flags, axis=1), np.array(ends)


def _assert_same(block_fleet, loop_fleet, stamps, motions):
    got = block_fleet.update_block(stamps, MotionBlock.from_motions(motions))
    want = _loop(loop_fleet, stamps, motions)
    for a, b in zip(got, want, strict=True):
        assert a.shape == b.shape and np.array_equal(a, b)
    for a, b in zip(block_fleet.triads, loop_fleet.triads, strict=True):
        assert a.counters == b.counters and a.time_s == b.time_s
        assert (a.chain.raw_index, a.chain.odr_index, a.chain.steps, a.chain.time_s, a.chain.bank.time_s) == \
            (b.chain.raw_index, b.chain.odr_index, b.chain.steps, b.chain.time_s, b.chain.bank.time_s)
    assert block_fleet.time_s == loop_fleet.time_s
    assert np.array_equal(block_fleet.unbatched_substeps, loop_fleet.unbatched_substeps)
    return got


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_fleet_block_is_the_loop_of_its_update_rows_and_each_device_its_triad(backend):
    (block, loop), configs, calibrations, seeds = _fleets(backend, 4)
    n = 400 if backend == "numba" else 60
    stamps, motions = _inputs(n, jitter=True)
    _, floats, flags, _ = _assert_same(block, loop, stamps[:n // 2], motions[:n // 2])
    _, floats2, flags2, _ = _assert_same(block, loop, stamps[n // 2:], motions[n // 2:])
    floats, flags = np.concatenate([floats, floats2], axis=1), np.concatenate([flags, flags2], axis=1)
    for d in range(4):
        alone = GyroTriad(configs[d], seed=seeds[d], start_time_s=1.0, calibration=calibrations[d], backend=backend)
        _, a_floats, a_flags, _ = alone.update_block(stamps, MotionBlock.from_motions(motions))
        if d == 0:
            assert floats[0].tobytes() == a_floats.tobytes()
        scale = np.max(np.abs(a_floats), axis=(0, 2), keepdims=True)
        assert np.all(np.abs(floats[d] - a_floats) <= 1e-12 * scale), d
        assert np.array_equal(flags[d], a_flags)
        assert block.triads[d].counters == alone.counters


def test_a_fleet_block_with_a_numpy_engine_device_and_events():
    (block, loop), *_ = _fleets("numba", 3, springs=(1,))
    stamps, motions = _inputs(80)
    _assert_same(block, loop, stamps, motions)
    assert block.unbatched_substeps.tolist() == [0, 80, 0]
    limit = SensorConfig().electronics.range_rad_s
    stamps, motions = _inputs(200, t0=float(stamps[-1]), rate=3.0 * limit)
    _assert_same(block, loop, stamps, motions)
    # the devices without a spring lock and saturate (counts handed back); the detuned one never locks
    assert block.triads[0].counters["saturations"] > 0 and block.triads[2].counters["saturations"] > 0


def test_a_fleet_block_refuses_a_bad_stamp_after_the_inputs_before_it():
    (block, loop), *_ = _fleets("numba", 2)
    stamps, motions = _inputs(10)
    bad = stamps.copy()
    bad[6] = 0.5
    with pytest.raises(InputError, match="before the fleet time"):
        block.update_block(bad, MotionBlock.from_motions(motions))
    _loop(loop, stamps[:6], motions[:6])
    assert block.time_s == loop.time_s and [t.counters for t in block.triads] == [t.counters for t in loop.triads]
    _assert_same(block, loop, stamps[6:], motions[6:])
