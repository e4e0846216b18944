"""The two backends of the signal chain and the triad, against each other and on their own.

The numba kernels (gyro_sim_ros/sensor/kernels.py) against the numpy reference, and what each
backend must do on its own (copies, field ownership, rows).

The physics of both backends against closed forms is in test_sensor_core.py (parametrised the same way).
"""

import math
import warnings

import numpy as np
import pytest

pytest.importorskip("numba")

from gyro_sim_ros.errors import InputError  # noqa: E402
from gyro_sim_ros.physics.motion import BaseMotion  # noqa: E402
from gyro_sim_ros.sensor import kernels as sensor_kernels  # noqa: E402
from gyro_sim_ros.sensor._chain_kernel import bit_generator_pointers  # noqa: E402
from gyro_sim_ros.sensor.calibration import calibrate  # noqa: E402
from gyro_sim_ros.sensor.chain import SensorChain  # noqa: E402
from gyro_sim_ros.sensor.config import (  # noqa: E402
    DeviceConfig,
    DriveConfig,
    ElectronicsConfig,
    MountingConfig,
    NoiseConfig,
    SensorConfig,
)
from gyro_sim_ros.sensor.triad import GyroTriad, LargeDeflectionWarning  # noqa: E402

# The kernels do the reference's operations; the two backends' engines agree to rounding per step,
# which the drive loops' integrators carry over hundreds of steps (~1e-11 of the outputs measured).
RTOL = 1e-10
BACKENDS = ("numpy", "numba")          # the reference first
# quantities that hover about zero, compared on their natural scale instead of their own maximum
NATURAL_SCALE = {"phase_error": math.pi, "theta": 2 * math.pi,
                 "pll_integral": DriveConfig().pull_range * SensorConfig().nominal_drive_frequency_rad_s}


def _close(a, b, name):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, name
    scale = NATURAL_SCALE.get(name, float(np.max(np.abs(a))) if a.size else 0.0)
    assert float(np.max(np.abs(a - b), initial=0.0)) <= RTOL * scale, name


def _motion(i):
    return BaseMotion(angular_velocity=np.array([0.3 * math.sin(0.01 * i), 0.1, -0.2 * math.cos(0.02 * i)]),
                      angular_acceleration=np.array([0.003 * math.cos(0.01 * i), 0.0, 0.004 * math.sin(0.02 * i)]))


@pytest.mark.slow
def test_triad_numba_matches_numpy():
    config = SensorConfig.preset("table3")
    calibration = calibrate(config)
    triads = [GyroTriad(config, seed=7, calibration=calibration, backend=backend) for backend in BACKENDS]
    count = 0
    for i in range(300):
        stamp = (i + 1) * 1e-3
        ra, rb = (t.update(stamp, _motion(i)) for t in triads)
        assert len(ra) == len(rb)
        for x, y in zip(ra, rb, strict=True):
            assert x.stamp_s == y.stamp_s
            for name in ("rate_rad_s", "in_phase", "quadrature", "drive_amplitude_m", "sense_amplitude_m"):
                _close(getattr(x, name), getattr(y, name), name)
            for name in ("drive_ready", "saturated", "large_deflection"):
                assert np.array_equal(getattr(x, name), getattr(y, name)), name
            count += 1
        for (ta, a2, a3), (tb, b2, b3) in zip(triads[0].raw_tips(), triads[1].raw_tips(), strict=True):
            assert np.array_equal(ta, tb)
            _close(a2, b2, "u2")
            _close(a3, b3, "u3")
    assert count == 300
    assert triads[1].drive_ready.all()
    assert triads[0].counters == triads[1].counters
    assert triads[0].chain.steps == triads[1].chain.steps == 300
    assert triads[1].chain.path.kernels is sensor_kernels                           # the kernels ran


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["closed_loop", "open_loop"])
def test_chain_numba_matches_numpy_irregular_steps(mode):
    """Several ODR instants per call, sub-steps without raw samples, ADC clipping."""
    config = SensorConfig(drive=DriveConfig(mode=mode),
                          electronics=ElectronicsConfig(sense_adc_full_scale_m=2e-9))
    chains = [SensorChain(config, 2, np.random.default_rng(11), backend=backend) for backend in BACKENDS]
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


# --------------------------------------------------------------------------- the fused kernels
FIELDS = ("rate_rad_s", "in_phase", "quadrature", "true_rate_rad_s", "drive_amplitude_m", "sense_amplitude_m")
FLAGS = ("drive_ready", "saturated", "large_deflection")


@pytest.mark.parametrize("bit_generator", [np.random.PCG64, np.random.MT19937, np.random.Philox, np.random.SFC64])
def test_kernel_normals_are_the_generators(bit_generator):
    """Kernel normals are the Generator's: the same values, tails included, the same state after."""
    ours, theirs = np.random.Generator(bit_generator(5)), np.random.Generator(bit_generator(5))
    pointers = bit_generator_pointers(ours)
    for size in (1, 516, 300_000):          # ~0.7 % of draws leave the ziggurat's fast path
        out = np.empty(size)
        sensor_kernels.standard_normal_into(pointers, out)
        assert np.array_equal(out, theirs.standard_normal(size))
    assert np.array_equal(ours.standard_normal(8), theirs.standard_normal(8))
    assert not bit_generator_pointers(None).any() and not bit_generator_pointers(np.random.RandomState(0)).any()


def _triad_pair(config, seed=3):
    calibration = calibrate(config, rates_rad_s=[0.0, 1.0, -1.0], settle_s=0.1)
    return [GyroTriad(config, seed=seed, start_time_s=0.5, calibration=calibration, backend=backend)
            for backend in BACKENDS]


def _assert_same_readings(ra, rb):
    assert len(ra) == len(rb)
    for x, y in zip(ra, rb, strict=True):
        assert x.stamp_s == y.stamp_s and type(y.stamp_s) is float
        for name in FIELDS:
            _close(getattr(x, name), getattr(y, name), name)
            assert getattr(y, name).dtype == np.float64 and getattr(y, name).shape == (3,)
        for name in FLAGS:
            assert np.array_equal(getattr(x, name), getattr(y, name)), name
            assert getattr(y, name).dtype == bool


def _assert_same_state(triads):
    for (ta, a2, a3), (tb, b2, b3) in zip(triads[0].raw_tips(), triads[1].raw_tips(), strict=True):
        assert np.array_equal(ta, tb)
        _close(a2, b2, "u2")
        _close(a3, b3, "u3")
    assert triads[0].counters == triads[1].counters
    ca, cb = (t.chain for t in triads)
    for name in ("force", "omega", "theta", "agc_integral", "pll_integral", "phase_error", "z_drive", "z_ref",
                 "z_sense"):
        _close(getattr(ca, name), getattr(cb, name), name)
    assert np.array_equal(ca.ready_run, cb.ready_run) and np.array_equal(ca.ready, cb.ready)
    _close(ca.bank.states, cb.bank.states, "engine states")
    for name in ("turn_on", "gm", "walk"):
        _close(getattr(triads[0].bias, name), getattr(triads[1].bias, name), name)
    assert triads[0].chain.rng.bit_generator.state == triads[1].chain.rng.bit_generator.state
    assert triads[0].bias.rng.bit_generator.state == triads[1].bias.rng.bit_generator.state


@pytest.mark.slow
def test_triad_kernel_matches_numpy_with_mounting_springs_and_irregular_stamps():
    """Kernel path against numpy path on a hard run.

    Misaligned beams with lever arms, electrostatic springs switched on mid-run (every engine
    step then takes the numpy eigen-decomposition), several sub-steps and ODR instants per
    update, repeated stamps.
    """
    mounting = MountingConfig(misalignment_rad=((1e-3, 0.0, 2e-3), (0.0, -1e-3, 0.0), (3e-4, 0.0, 0.0)),
                              lever_arm_m=((0.01, 0.0, 0.0), (0.0, 0.02, 0.0), (0.0, 0.0, -0.01)))
    triads = _triad_pair(SensorConfig(mounting=mounting))
    stamp = 0.5
    steps = [1e-3, 0.4e-3, 2.5e-3, 0.0, 1e-3, 3.3e-3, 0.7e-3]
    for i in range(260):
        stamp += steps[i % len(steps)]
        if i == 200:
            assert triads[1].drive_ready.all()          # locked before the springs detune the drive
            for t in triads:
                t.set_electrostatic_springs(0.01, 0.02)
        motion = BaseMotion(velocity=(10.0, 0.0, 1.0), acceleration=(0.0, 0.3 * math.cos(0.02 * i), 0.0),
                            angular_velocity=(0.1 * math.sin(0.01 * i), 0.2, 0.5),
                            angular_acceleration=(0.01, 0.0, 0.0), gravity=(0.0, 0.0, -9.81))
        ra, rb = (t.update(stamp, motion) for t in triads)
        _assert_same_readings(ra, rb)
        _assert_same_state(triads)


@pytest.mark.slow
def test_triad_kernel_near_resonant_steps_stay_in_the_kernel(monkeypatch):
    """Near-resonant engine steps run in the compiled kernel (exprel branch), as numpy to rounding.

    A high-Q drive mode locked at resonance: |i omega - lambda| h < 0.03, so the engine steps
    take the exprel path; the numba triad never hands them to the numpy engine, the numpy triad
    computes them with the numpy propagation, and the readings agree.
    """
    config = SensorConfig(device=DeviceConfig(quality_factor_drive=20000.0))
    triads = _triad_pair(config)
    from gyro_sim_ros.physics import propagation
    calls, exprel_steps = [], []
    original = triads[1].chain.path._engine_numpy
    monkeypatch.setattr(triads[1].chain.path, "_engine_numpy", lambda *a: calls.append(1) or original(*a))
    numpy_exprel = propagation.bank_modal                  # the near-resonant form, numpy reference
    monkeypatch.setattr(propagation, "bank_modal", lambda *a: exprel_steps.append(1) or numpy_exprel(*a))
    for i in range(150):
        ra, rb = (t.update(0.5 + (i + 1) * 1e-3, BaseMotion(angular_velocity=(0.2, 0.0, 0.1))) for t in triads)
        _assert_same_readings(ra, rb)
    _assert_same_state(triads)
    assert len(exprel_steps) > 50                          # the steps are near-resonant ...
    assert not calls and triads[1].kernel_path is not None  # ... and the numba triad kept them


@pytest.mark.slow
def test_triad_kernel_warns_and_counts_like_numpy():
    """Large deflections (warnings, counts), ADC clipping and range saturation in both paths."""
    config = SensorConfig(drive=DriveConfig(amplitude_setpoint_m=24e-6),
                          electronics=ElectronicsConfig(drive_adc_full_scale_m=50e-6, sense_adc_full_scale_m=3e-9),
                          noise=NoiseConfig.none())
    triads = _triad_pair(config)
    caught = []
    for triad in triads:
        with warnings.catch_warnings(record=True) as record:
            warnings.simplefilter("always")
            out = triad.hold(BaseMotion(angular_velocity=(30.0, -0.5, 0.2)), 0.25)
        caught.append([(str(w.message), w.filename) for w in record
                       if issubclass(w.category, LargeDeflectionWarning)])
        triad.readings = out
    assert caught[0] == caught[1] and caught[1]
    _assert_same_readings(triads[0].readings, triads[1].readings)
    counters = triads[1].counters
    assert counters == triads[0].counters
    assert counters["large_deflections"] and counters["adc_clips"] and counters["saturations"]


@pytest.mark.parametrize("method", ["update", "update_rows"])
def test_large_deflection_warning_points_at_the_caller(method):
    """LargeDeflectionWarning is reported at the line that called update / update_rows, on both paths."""
    config = SensorConfig(drive=DriveConfig(amplitude_setpoint_m=24e-6),
                          electronics=ElectronicsConfig(drive_adc_full_scale_m=50e-6, sense_adc_full_scale_m=3e-9),
                          noise=NoiseConfig.none())
    motion = BaseMotion(angular_velocity=(30.0, -0.5, 0.2))
    for triad in _triad_pair(config):
        step = getattr(triad, method)
        with warnings.catch_warnings(record=True) as record:
            warnings.simplefilter("always")
            for i in range(250):
                step(0.5 + (i + 1) * 1e-3, motion)
        files = {w.filename for w in record if issubclass(w.category, LargeDeflectionWarning)}
        assert files == {__file__}


@pytest.mark.parametrize("backend", BACKENDS)
def test_triad_readings_own_their_fields(backend):
    """The fields of readings are distinct arrays: writing one changes no other."""
    triad = GyroTriad(SensorConfig.preset("table3"), seed=1, backend=backend)
    out = triad.hold(BaseMotion(angular_velocity=(0.1, 0.0, 0.0)), 0.05)
    before = [[getattr(r, name).copy() for name in FIELDS + FLAGS] for r in out]
    out[10].rate_rad_s[:] = 7.0
    out[10].saturated[:] = True
    for i, reading in enumerate(out):
        for name, value in zip(FIELDS + FLAGS, before[i], strict=True):
            if i != 10 or name not in ("rate_rad_s", "saturated"):
                assert np.array_equal(getattr(reading, name), value), (i, name)


@pytest.mark.parametrize("backend", BACKENDS)
def test_triad_copies_run_on_like_the_original(backend):
    """A deepcopy / pickle of a running triad continues exactly as the original.

    On the kernel path the copy has its own kernel setup (Generator addresses, arenas); it does
    not touch the original's.
    """
    import copy
    import pickle
    triad = GyroTriad(SensorConfig.preset("table3"), seed=4, backend=backend)
    motion = BaseMotion(angular_velocity=(0.1, 0.2, 0.3))
    triad.hold(motion, 0.03)
    copies = [copy.deepcopy(triad), pickle.loads(pickle.dumps(triad))]
    raw = triad.raw_tips()
    for other in copies:
        assert other.backend == backend
        for (t, u2, u3), (t_c, u2_c, u3_c) in zip(raw, other.raw_tips(), strict=True):
            assert np.array_equal(t, t_c) and np.array_equal(u2, u2_c) and np.array_equal(u3, u3_c)
    expected = triad.hold(motion, 0.03)
    for other in copies:
        got = other.hold(motion, 0.03)
        assert len(got) == len(expected) == 30
        for x, y in zip(expected, got, strict=True):
            for name in FIELDS + FLAGS:
                assert np.array_equal(getattr(x, name), getattr(y, name)), name
        if backend == "numba":
            assert other.chain.path.fused[0][0] is not triad.chain.path.fused[0][0]


@pytest.mark.parametrize("fast", [True, False])
def test_chain_kernel_with_the_numpy_engine_matches_numpy(fast):
    """The sensor kernel with every engine step in numpy, or in the kernel, against the numpy chain.

    ``cache.fast`` False: no closed form, the draws then made by numpy before the kernel.
    """
    config = SensorConfig(electronics=ElectronicsConfig(sense_adc_full_scale_m=2e-9))
    chains = [SensorChain(config, 3, np.random.default_rng(5), backend=backend) for backend in BACKENDS]
    for chain in chains:
        chain.bank.cache.fast = fast
    w = np.array([[2.0, 0.1, 0.0], [-1.5, 0.0, 0.2], [0.3, 0.3, 0.3]])
    f = np.array([[0.0, 0.0, 9.8], [0.0, 9.8, 0.0], [1.0, 0.0, 0.0]])
    end = 0.0
    for i in range(80):
        end += (1e-3, 2.2e-3, 0.3e-3)[i % 3]
        oa, ob = (c.advance(end, w, np.zeros((3, 3)), f) for c in chains)
        assert np.array_equal(oa.stamps, ob.stamps) and np.array_equal(oa.raw_t, ob.raw_t)
        for name in ("z_rel", "drive_amplitude", "sense_amplitude", "max_deflection", "raw_u"):
            _close(getattr(oa, name), getattr(ob, name), name)
        for name in ("ready", "adc_clipped"):
            assert np.array_equal(getattr(oa, name), getattr(ob, name)), name
    assert chains[1].path.fused[1] is fast and chains[1].path.numpy_draws is not fast
    assert chains[0].rng.bit_generator.state == chains[1].rng.bit_generator.state


@pytest.mark.parametrize("backend", BACKENDS)
def test_update_rows_are_update_as_lists(backend):
    """update_rows (the node's path) gives the values of update bit for bit, as Python floats and bools.

    The same state afterwards too: one twin stepped by each, stamps with several sub-steps and
    ODR instants per update, repeated stamps and updates with no reading.
    """
    config = SensorConfig.preset("table3")
    calibration = calibrate(config, rates_rad_s=[0.0, 1.0, -1.0], settle_s=0.1)
    twins = []
    for _ in range(2):
        twins.append(GyroTriad(config, seed=5, start_time_s=0.5, calibration=calibration, backend=backend))
    stamps = 0.5 + np.cumsum(np.tile([1e-3, 2.7e-3, 0.0, 0.31e-3, 4e-3], 40))
    n_readings = 0
    for i, stamp in enumerate(stamps.tolist()):
        readings = twins[0].update(stamp, _motion(i))
        times, floats, flags = twins[1].update_rows(stamp, _motion(i))
        assert times == [r.stamp_s for r in readings] and all(type(t) is float for t in times)
        assert len(floats) == len(flags) == len(readings)
        for r, fields, bits in zip(readings, floats, flags, strict=True):
            assert fields == [getattr(r, name).tolist() for name in FIELDS]   # FIELDS: update_rows' order
            assert all(type(v) is float for row in fields for v in row)
            assert bits == [getattr(r, name).tolist() for name in FLAGS]
            assert all(type(v) is bool for row in bits for v in row)
        n_readings += len(readings)
    assert n_readings > 300
    _assert_same_state(twins)


# --------------------------------------------------------------------------- the backend argument
def test_backend_argument_is_checked_and_defaults_to_the_process_default(monkeypatch):
    """backend= takes "numba" or "numpy" (else InputError, before any work).

    None follows GYRO_SIM_NO_NUMBA, read when the chain is made.
    """
    config = SensorConfig.preset("table3")
    calibration = calibrate(config, rates_rad_s=[0.0, 1.0, -1.0], settle_s=0.1)
    for bad in ("cuda", "NUMBA", ""):
        with pytest.raises(InputError, match="backend"):
            SensorChain(config, 1, None, backend=bad)
        with pytest.raises(InputError, match="backend"):
            GyroTriad(config, calibration=calibration, backend=bad)
        with pytest.raises(InputError, match="backend"):
            calibrate(config, backend=bad)
    monkeypatch.setenv("GYRO_SIM_NO_NUMBA", "1")
    assert GyroTriad(config, calibration=calibration).backend == "numpy"
    monkeypatch.delenv("GYRO_SIM_NO_NUMBA")
    triad = GyroTriad(config, calibration=calibration)
    assert triad.backend == triad.chain.backend == "numba"
    assert GyroTriad(config, calibration=calibration, backend="numpy").chain.backend == "numpy"


@pytest.mark.slow
def test_numpy_backend_does_not_import_numba(tmp_path, repo_root):
    """GYRO_SIM_NO_NUMBA=1: a calibrated triad runs without numba being imported.

    The kernel layout the numpy side shares with the kernels is numba-free.
    """
    import os
    import subprocess
    import sys
    code = ("import sys\n"
            "from gyro_sim_ros.physics.motion import BaseMotion\n"
            "from gyro_sim_ros.sensor import GyroTriad, SensorConfig, calibrate\n"
            "config = SensorConfig()\n"
            "triad = GyroTriad(config, calibration=calibrate(config, rates_rad_s=[0.0, 1.0], settle_s=0.02))\n"
            "assert len(triad.update(0.003, BaseMotion(angular_velocity=(0.1, 0, 0)))) == 3\n"
            "assert triad.backend == 'numpy' and 'numba' not in sys.modules, sorted(sys.modules)\n")
    env = dict(os.environ, GYRO_SIM_NO_NUMBA="1", PYTHONPATH=str(repo_root))       # this tree's package
    done = subprocess.run([sys.executable, "-c", code], env=env, cwd=tmp_path, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr


def test_adc_codes_from_the_reciprocal_are_the_divisions():
    """The ADC code from value * (1 / lsb) (with the division near ties) is rint(value / lsb), bit for bit."""
    numba = pytest.importorskip("numba")
    code_of = sensor_kernels._adc_code           # the kernel's helper (_adc's exact pass near ties)

    @numba.njit
    def mismatches(values, lsb):
        inverse = 1.0 / lsb
        bad = 0
        for v in values:
            got = code_of(v, lsb, inverse)
            want = np.rint(v / lsb)
            if not (got == want and math.copysign(1.0, got) == math.copysign(1.0, want)):
                bad += 1
        return bad

    rng = np.random.default_rng(3)
    electronics = ElectronicsConfig()
    for lsb in (electronics.sense_adc_full_scale_m / 2 ** 15, electronics.drive_adc_full_scale_m / 2 ** 15,
                1e-11 / 3.0, 0.1, 3.0):
        codes = rng.integers(-2 ** 15, 2 ** 15, 400_000).astype(float)
        ties = (codes + 0.5) * lsb                               # at and around the half-LSB ties
        near = np.concatenate([np.nextafter(ties, np.inf), np.nextafter(ties, -np.inf), ties,
                               np.nextafter(np.nextafter(ties, np.inf), np.inf)])
        spread = rng.uniform(-2 ** 15, 2 ** 15, 400_000) * lsb
        signed_zero = np.array([0.0, -0.0, 0.49 * lsb, -0.49 * lsb, 0.5 * lsb, -0.5 * lsb])
        assert mismatches(np.concatenate([near, spread, signed_zero]), lsb) == 0, lsb


def _straight_sample_work(params, first_index, odr_index, n_odr, tips, draws, noise_at, carrier, sos_sense,
                          zi_sense, sos_drive, zi_drive, z_state, drive, flags):
    """Do the raw-sample electronics of a chain sub-step plainly, sample by sample, in Python floats.

    Steps 2.-3. of ``_reference_step.ReferenceStep.substep``: noise add, ADC clip and rint(value / lsb),
    the I/Q products with the carrier, the direct-form-II-transposed sections (scipy's sosfilt),
    per ODR instant the filtered values at its last raw sample <= t_o + 1e-12 (none: the carried
    phasors), the window's max |u| / L and clip flag. Returns the kernel's outputs; the states are
    updated in place.
    """
    from gyro_sim_ros.sensor import _kernel_layout as lay
    count, k = tips.shape[0], tips.shape[1]
    origin, spacing = params[lay.P_ORIGIN], params[lay.P_SPACING]
    times = np.array([origin + float(first_index + n) * spacing for n in range(k)])
    stamps = np.array([origin + float(odr_index + r) * params[lay.P_ODR_PERIOD] for r in range(n_odr)])
    last = [int(np.searchsorted(times, t + 1e-12, side="right")) - 1 for t in stamps] + [k - 1]
    full = (params[lay.P_FS2], params[lay.P_FS3])
    lsb = (params[lay.P_LSB2], params[lay.P_LSB3])
    measured = np.empty((count, k, 2))
    clipped = np.zeros((count, k), bool)
    filtered = np.empty((count, k, 6))
    for b in range(count):
        for n in range(k):
            m = [float(tips[b, n, 0]), float(tips[b, n, 1])]
            for c in range(2):
                if noise_at >= 0:
                    m[c] = float(draws[noise_at + 2 * (b * k + n) + c]) * params[lay.P_SIGMA] + m[c]
                if abs(m[c]) > full[c]:
                    clipped[b, n] = True
                    m[c] = full[c] if m[c] > 0.0 else -full[c]
                if params[lay.P_QUANTISE] != 0.0:
                    m[c] = float(np.rint(m[c] / lsb[c])) * lsb[c]
            measured[b, n] = m
            s2, c2 = 2.0 * carrier[b, n].imag, 2.0 * carrier[b, n].real
            inputs = [m[0] * s2, m[0] * c2, m[1] * s2, m[1] * c2, m[1] * s2, m[1] * c2]
            for j, x in enumerate(inputs):
                sos, zi, row = (sos_sense, zi_sense, j * count + b) if j < 4 else (sos_drive, zi_drive,
                                                                                   (j - 4) * count + b)
                for s in range(sos.shape[0]):
                    y = sos[s, 0] * x + zi[row, s, 0]
                    zi[row, s, 0] = sos[s, 1] * x - sos[s, 4] * y + zi[row, s, 1]
                    zi[row, s, 1] = sos[s, 2] * x - sos[s, 5] * y
                    x = y
                filtered[b, n, j] = x
    rows_f = np.empty((n_odr, 3, count))
    rows_c = np.empty((n_odr, count), complex)
    rows_b = np.empty((n_odr, 2, count), bool)
    for b in range(count):
        start, top, hit = 0, drive[lay.D_PENDING_DEFL, b], bool(flags[lay.F_PENDING_CLIP, b])
        for r, j in enumerate(last):
            window = range(start, j + 1)
            if len(window):
                deflections = np.abs(tips[b, start:j + 1])
                peak = np.nan if np.isnan(deflections).any() else float(deflections.max())
                if peak / params[lay.P_LENGTH] > top or np.isnan(peak):
                    top = peak / params[lay.P_LENGTH]
                hit = hit or bool(clipped[b, window].any())
            if j >= 0:
                zs, zr, zd = (complex(filtered[b, j, 2 * i], filtered[b, j, 2 * i + 1]) for i in range(3))
            else:
                zs, zd, zr = (complex(z_state[row, b]) for row in (lay.Z_SENSE, lay.Z_DRIVE, lay.Z_REF))
            if r < n_odr:
                amp_r = abs(zr)
                rows_c[r, b] = zs * (zr.conjugate() / complex(amp_r if amp_r > 0 else 1.0, 0.0))
                rows_f[r, lay.RF_DRIVE_AMP, b], rows_f[r, lay.RF_SENSE_AMP, b] = abs(zd), abs(zs)
                rows_f[r, lay.RF_DEFL, b] = top
                rows_b[r, lay.RB_READY, b], rows_b[r, lay.RB_CLIP, b] = flags[lay.F_READY, b], hit
            else:
                z_state[lay.Z_SENSE, b], z_state[lay.Z_DRIVE, b], z_state[lay.Z_REF, b] = zs, zd, zr
                drive[lay.D_PENDING_DEFL, b], flags[lay.F_PENDING_CLIP, b] = top, hit
            start, top, hit = max(start, j + 1), 0.0, False
    return times, measured, stamps, rows_f, rows_c, rows_b


def _electronics_case(rng, count, k, n_odr, sections, noise, quantise, clipping, nan, rows_before, ties):
    """Random arguments of ``_sample_work``: tips ~1 um, the ADC full scales below them when ``clipping``."""
    from gyro_sim_ros.sensor import _kernel_layout as lay
    params = np.zeros(lay.N_PARAMS)
    params[lay.P_ORIGIN] = rng.uniform(-1.0, 1.0)
    params[lay.P_SPACING] = 1e-3 / 84
    params[lay.P_SIGMA] = 1e-8
    params[lay.P_FS2], params[lay.P_FS3] = (0.7e-6, 0.9e-6) if clipping else (1e-5, 2e-5)
    params[lay.P_LSB2], params[lay.P_LSB3] = params[lay.P_FS2] / 2 ** 15, params[lay.P_FS3] / 2 ** 15
    params[lay.P_QUANTISE] = float(quantise)
    params[lay.P_LENGTH] = 1.2e-3
    params[lay.P_ODR_PERIOD] = 1e-3 / max(n_odr, 1) if not rows_before else 1e-5
    first_index = int(rng.integers(0, 1000))
    start = (first_index * params[lay.P_SPACING]) / params[lay.P_ODR_PERIOD]
    # rows_before: the instants just before the first sample (rows with no sample, the carried phasors)
    odr_index = math.floor(start) - n_odr + 1 if rows_before else math.ceil(start)
    tips = rng.normal(0.0, 1e-6, (count, k, 2))
    if ties and k:                           # at the ADC's half-LSB ties, where the kernel divides
        codes = rng.integers(-2 ** 10, 2 ** 10, (count, k, 2)) + 0.5
        tips = codes * np.array([params[lay.P_LSB2], params[lay.P_LSB3]])
    if nan and k:
        tips[rng.integers(count), rng.integers(k), rng.integers(2)] = np.nan
    draws = rng.normal(size=3 + 2 * count * k)
    carrier = np.exp(1j * rng.uniform(0.0, 2.0 * np.pi, (count, k)))
    sos = [rng.uniform(-0.5, 0.5, (sections, 6)) for _ in range(2)]
    z_state = rng.normal(size=(3, count)) + 1j * rng.normal(size=(3, count))
    return [params, first_index, odr_index, n_odr, tips, draws, 3 if noise else -1, carrier,
            sos[0], rng.normal(size=(4 * count, sections, 2)), sos[1], rng.normal(size=(2 * count, sections, 2)),
            z_state, rng.normal(size=(lay.D_ROWS, count)), rng.integers(0, 2, (lay.F_ROWS, count)).astype(bool)]


def _same_bits(a, b):
    """Whether a and b are the same, bit for bit, NaN payloads aside (NaNs in the same places)."""
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind == "c":
        a, b = a.view(float), b.view(float)
    if a.dtype.kind != "f":
        return a.shape == b.shape and bool((a == b).all())
    nan = np.isnan(a)
    return a.shape == b.shape and bool((nan == np.isnan(b)).all()) and a[~nan].tobytes() == b[~nan].tobytes()


@pytest.mark.parametrize("seed", range(4))
def test_sample_work_is_the_straightforward_loop_bit_for_bit(seed):
    """The raw-sample kernel (passes over all beams, vectorised lanes) gives the plain loop's outputs and states.

    Random tips, draws and carriers with and without pick-off noise, quantisation on and off,
    clipping, NaN tips, 0-3 ODR instants, instants before the first sample (no sample: the
    carried phasors), K = 0, tips at the ADC's ties, one and two filter sections, 1-4 beams.
    """
    rng = np.random.default_rng(seed)
    for _ in range(40):
        count, k = int(rng.integers(1, 5)), int(rng.choice([0, 1, 7, 84]))
        case = _electronics_case(rng, count, k, int(rng.integers(0, 4)), int(rng.choice([1, 1, 2])),
                                 bool(rng.integers(2)), bool(rng.integers(2)), bool(rng.integers(2)),
                                 rng.random() < 0.2, rng.random() < 0.2, rng.random() < 0.2)
        n_odr = case[3]
        kernel_args = [np.array(x) if isinstance(x, np.ndarray) else x for x in case]
        plain_args = [np.array(x) if isinstance(x, np.ndarray) else x for x in case]
        times, measured = np.full(k, np.nan), np.full((count, k, 2), np.nan)
        stamps, rows_f = np.full(n_odr, np.nan), np.full((n_odr, 3, count), np.nan)
        rows_c, rows_b = np.full((n_odr, count), np.nan, complex), np.zeros((n_odr, 2, count), bool)
        sensor_kernels._sample_work(*kernel_args, times, measured, stamps, rows_f, rows_c, rows_b)
        want = _straight_sample_work(*plain_args)
        for name, got, expected in zip(("times", "measured", "stamps", "rows_f", "rows_c", "rows_b"),
                                       (times, measured, stamps, rows_f, rows_c, rows_b), want, strict=True):
            assert _same_bits(got, expected), name
        for index in (9, 11, 12, 13, 14):     # zi_sense, zi_drive, z_state, drive, flags
            assert _same_bits(kernel_args[index], plain_args[index]), index
