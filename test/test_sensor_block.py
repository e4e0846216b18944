"""Block stepping (``GyroTriad.update_block``): N inputs in one call == N calls of update_rows.

Bit for bit (np.array_equal on the floats) on both backends, for a changing 1 kHz motion from
power-on (the drive lock-in: drive_not_ready counts on every early sub-step, handed back to
Python), a block that saturates and deflects large (events, warnings), a near-resonant Q
(the kernels' exprel branch), irregular stamps (several sub-steps per input, jitter, repeated
stamps), a tip spring (numpy engine steps inside a block) and an invalid stamp in mid-block
(the loop's error after the inputs before it were stepped).
"""

import dataclasses
import warnings

import numpy as np
import pytest
from fleet_devices import BACKENDS, usable

from gyro_sim_ros.errors import InputError
from gyro_sim_ros.physics.motion import BaseMotion, MotionBlock
from gyro_sim_ros.sensor import GyroTriad, SensorConfig, calibrate
from gyro_sim_ros.sensor.readings import LargeDeflectionWarning

pytestmark = pytest.mark.slow


def _changing(stamps, rate=0.4, specific=0.3):
    """Motions of a 3 Hz rotation and a changing specific force at ``stamps`` (new operator every input)."""
    out = []
    for t in stamps:
        phase = 2 * np.pi * 3.0 * t + np.array([0.0, 2.0, 4.0])
        out.append(BaseMotion(angular_velocity=rate * np.sin(phase),
                              angular_acceleration=rate * 2 * np.pi * 3.0 * np.cos(phase),
                              acceleration=specific * np.cos(phase), gravity=np.array([0.0, 0.0, -9.81])))
    return out


def _pair(backend, config=None, seed=7):
    config = SensorConfig() if config is None else config
    calibration = calibrate(config, backend=backend)
    return [GyroTriad(config, seed=seed, calibration=calibration, backend=backend) for _ in range(2)]


def _loop(triad, stamps, motions):
    stamps_out, floats, flags, ends = [], [], [], []
    for t, m in zip(stamps, motions, strict=True):
        s, f, b = triad.update_rows(t, m)
        stamps_out += s
        floats += f
        flags += b
        ends.append(len(stamps_out))
    return (np.array(stamps_out), np.array(floats, dtype=float).reshape(-1, 6, 3),
            np.array(flags, dtype=bool).reshape(-1, 3, 3), np.array(ends))


def _assert_same(block_triad, loop_triad, stamps, motions, chunks=(None,)):
    """update_block over ``chunks`` (sizes; None: all) == the loop, outputs and state."""
    got = []
    at = 0
    for size in chunks:
        stop = len(stamps) if size is None else at + size
        got.append(block_triad.update_block(stamps[at:stop], MotionBlock.from_motions(motions[at:stop])))
        at = stop
    want = _loop(loop_triad, stamps, motions)
    offsets = np.cumsum([0] + [len(g[0]) for g in got])[:-1]
    stamps_b = np.concatenate([g[0] for g in got])
    floats_b = np.concatenate([g[1] for g in got])
    flags_b = np.concatenate([g[2] for g in got])
    ends_b = np.concatenate([g[3] + o for g, o in zip(got, offsets, strict=True)])
    assert np.array_equal(stamps_b, want[0])
    assert np.array_equal(floats_b, want[1])
    assert np.array_equal(flags_b, want[2])
    assert np.array_equal(ends_b, want[3])
    assert block_triad.counters == loop_triad.counters
    assert block_triad.time_s == loop_triad.time_s
    assert block_triad.motion is not None and np.array_equal(block_triad.motion.velocity, loop_triad.motion.velocity)
    for a, b in zip(block_triad.raw_pickoff(), loop_triad.raw_pickoff(), strict=True):
        assert np.array_equal(a, b)
    chain_a, chain_b = block_triad.chain, loop_triad.chain
    assert (chain_a.raw_index, chain_a.odr_index, chain_a.steps, chain_a.time_s, chain_a.bank.time_s) == \
        (chain_b.raw_index, chain_b.odr_index, chain_b.steps, chain_b.time_s, chain_b.bank.time_s)
    return floats_b


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_block_is_the_loop_of_update_rows_through_the_lock_in(backend):
    block, loop = _pair(usable(backend))
    n = 1500 if backend == "numba" else 400
    stamps = np.arange(1, n + 1) * 1e-3
    floats = _assert_same(block, loop, stamps, _changing(stamps), chunks=(7, 300, None))
    assert block.counters["drive_not_ready"] > 0 and block.drive_ready.all()     # the lock-in is in the block
    assert np.ptp(floats[-200:, 0, 0]) > 0.1                                       # the rate output moves


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_block_with_saturation_and_large_deflection_events(backend):
    block, loop = _pair(usable(backend))
    stamps = np.arange(1, 301) * 1e-3
    limit = SensorConfig().electronics.range_rad_s
    motions = _changing(stamps[:150]) + _changing(stamps[150:], rate=3.0 * limit, specific=2e5)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _assert_same(block, loop, stamps, motions)
    assert block.counters["saturations"] > 0 and block.counters["large_deflections"] > 0
    kinds = [w.category for w in caught]
    assert kinds.count(LargeDeflectionWarning) >= 2 and kinds.count(LargeDeflectionWarning) % 2 == 0


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_block_at_a_near_resonant_q(backend):
    nominal = SensorConfig()
    device = dataclasses.replace(nominal.device, quality_factor_drive=1200.0, quality_factor_sense=1200.0)
    block, loop = _pair(usable(backend), dataclasses.replace(nominal, device=device))
    stamps = np.arange(1, 401) * 1e-3
    _assert_same(block, loop, stamps, _changing(stamps))


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_block_of_irregular_stamps(backend):
    block, loop = _pair(usable(backend))
    rng = np.random.default_rng(3)
    gaps = 1e-3 + rng.uniform(-3e-4, 3e-4, 300)
    gaps[[20, 90, 200]] = [3.7e-3, 11.2e-3, 2.5e-3]           # several sub-steps per input
    gaps[[40, 41, 150]] = [0.0, 0.5e-12, 0.0]                 # repeated stamps (within the 1e-12 tolerance)
    stamps = np.cumsum(gaps)
    _assert_same(block, loop, stamps, _changing(stamps), chunks=(41, None))


def test_a_block_with_numpy_engine_steps():
    block, loop = _pair(usable("numba"))
    for triad in (block, loop):
        triad.set_electrostatic_springs(0.01, 0.02)          # the engine's eigen path: numpy, every sub-step
    stamps = np.arange(1, 61) * 1e-3
    _assert_same(block, loop, stamps, _changing(stamps))


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_bad_stamp_in_a_block_raises_after_the_inputs_before_it(backend):
    block, loop = _pair(usable(backend))
    stamps = np.arange(1, 21) * 1e-3
    motions = _changing(stamps)
    bad = stamps.copy()
    bad[12] = 1e-3
    with pytest.raises(InputError, match="before the triad time") as block_error:
        block.update_block(bad, MotionBlock.from_motions(motions))
    want = _loop(loop, stamps[:12], motions[:12])
    with pytest.raises(InputError, match="before the triad time") as loop_error:
        loop.update_rows(bad[12], motions[12])
    assert str(block_error.value) == str(loop_error.value)
    assert block.counters == loop.counters and block.time_s == loop.time_s
    # and the block goes on from where it stopped as the loop does
    rest = _assert_same(block, loop, stamps[12:], motions[12:])
    assert rest.shape[0] == 8 and want[1].shape[0] == 12
    bad[12] = np.nan
    with pytest.raises(InputError, match="before the triad time"):
        block.update_block(bad[12:13] + 1.0, MotionBlock.from_motions(motions[:1]))


def test_update_block_refuses_bad_arguments():
    triad = GyroTriad(SensorConfig(), seed=0, backend="numpy")
    motions = MotionBlock.from_motions([BaseMotion(), BaseMotion()])
    with pytest.raises(InputError, match="MotionBlock"):
        triad.update_block([1e-3, 2e-3], [BaseMotion(), BaseMotion()])
    with pytest.raises(InputError, match="one entry per motion"):
        triad.update_block([1e-3], motions)
    with pytest.raises(InputError, match="shape"):
        MotionBlock(np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 2)), np.zeros((2, 3)), np.zeros((2, 3)))
    with pytest.raises(InputError, match="rows"):
        MotionBlock(np.zeros((2, 3)), np.zeros((3, 3)), np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 3)))
    with pytest.raises(InputError, match="finite"):
        MotionBlock(np.full((1, 3), np.inf), *(np.zeros((1, 3)),) * 4)
    with pytest.raises(InputError, match="BaseMotions"):
        MotionBlock.from_motions([BaseMotion(), "x"])
    empty = triad.update_block(np.zeros(0), MotionBlock.from_motions([]))
    assert [a.shape for a in empty] == [(0,), (0, 6, 3), (0, 3, 3), (0,)]
    assert motions.motion(1).velocity.shape == (3,) and len(motions) == 2


def test_a_calm_block_needs_no_python_per_substep():
    """From power-on through the lock-in (drive_not_ready counts, summed in the kernel) no sub-step is handed back."""
    block, loop = _pair(usable("numba"))
    path = block.chain.path
    path.setup()
    handed_back = []
    complete = path.complete
    path.complete = lambda *args: handed_back.append(1) or complete(*args)
    stamps = np.arange(1, 1001) * 1e-3
    _assert_same(block, loop, stamps, _changing(stamps))
    assert not handed_back and block.counters["drive_not_ready"] > 0 and block.drive_ready.all()


@pytest.mark.parametrize("fleet", [False, True])
def test_outputs_grown_in_mid_block_change_nothing(monkeypatch, fleet):
    """The kernels stop when the reading outputs are full; grown, the block goes on (same readings)."""
    from gyro_sim_ros.sensor import _block_kernel, _fleet_block
    from gyro_sim_ros.sensor.fleet import GyroFleet
    usable("numba")
    small = lambda span_s, odr_period_s, max_instants: max_instants + 1     # noqa: E731 (full after 1 sub-step)
    monkeypatch.setattr(_block_kernel, "output_rows", small)
    monkeypatch.setattr(_fleet_block, "output_rows", small)
    block, loop = _pair("numba")
    stamps = np.arange(1, 301) * 1e-3
    motions = _changing(stamps)
    if fleet:
        block, loop = GyroFleet([block]), GyroFleet([loop])
        got = block.update_block(stamps, MotionBlock.from_motions(motions))[1][0]
        want = np.concatenate([loop.update_rows(t, m)[1][0] for t, m in zip(stamps, motions, strict=True)])
        assert np.array_equal(got, want)
    else:
        _assert_same(block, loop, stamps, motions)


@pytest.mark.parametrize("backend", BACKENDS)
def test_blocks_mixed_with_update_rows_and_copied_triads(backend):
    """update_rows between blocks, and a deepcopy taken after a block, continue as the plain loop."""
    import copy
    block, loop = _pair(usable(backend))
    stamps = np.arange(1, 201) * 1e-3
    motions = _changing(stamps)
    got = [block.update_block(stamps[:60], MotionBlock.from_motions(motions[:60]))[1]]
    got += [np.array(block.update_rows(t, m)[1]).reshape(-1, 6, 3) for t, m in zip(stamps[60:70], motions[60:70],
                                                                                   strict=True)]
    twin = copy.deepcopy(block)
    for triad in (block, twin):
        got_rest = triad.update_block(stamps[70:], MotionBlock.from_motions(motions[70:]))[1]
        assert np.array_equal(np.concatenate(got + [got_rest]), _loop(copy.deepcopy(loop), stamps, motions)[1])
    assert twin.counters == block.counters
