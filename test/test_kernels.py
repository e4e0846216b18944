"""The numba kernels of the streaming hot path against the numpy reference code.

``_closed_form_operator`` and ``_propagate_half`` take ``use_numba`` (True: kernel,
False: numpy); both must give the same operators, tips, end states and carriers to
rounding (<= 1e-12 of the peak), take the same fallbacks (None -> eig, near-resonant
steps -> bank_modal), and a whole ``BeamBank`` run must agree with the numpy one.
"""

import numpy as np
import pytest

pytest.importorskip("numba", reason="numba is not installed: the numpy path is the only path")

from gyro_sim_ros.physics import operators  # noqa: E402
from gyro_sim_ros.physics.damping import ModalDamping  # noqa: E402
from gyro_sim_ros.physics.engine import BankDrive, BeamBank, StepInputs  # noqa: E402
from gyro_sim_ros.physics.equations import BeamModel  # noqa: E402
from gyro_sim_ros.physics.first_order import FirstOrderForm, _features  # noqa: E402
from gyro_sim_ros.physics.modes import natural_frequencies_rad_s  # noqa: E402
from gyro_sim_ros.physics.operators import _closed_form_operator, _HalfOperator  # noqa: E402
from gyro_sim_ros.physics.parameters import TABLE3  # noqa: E402
from gyro_sim_ros.physics.propagation import _propagate_half  # noqa: E402

TOL = 1e-12
OMEGA0 = float(natural_frequencies_rad_s(TABLE3, 1, direction=3)[0])
H = 1e-3

_MODELS = {}


def model_for(n_modes: int, damped: bool, split: bool) -> BeamModel:
    key = (n_modes, damped, split)
    if key not in _MODELS:
        params = TABLE3.replace(i33_m4=1.06 * TABLE3.i33_m4) if split else TABLE3
        damping = ModalDamping.uniform(1000) if damped else ModalDamping()
        _MODELS[key] = BeamModel.build(params, n_modes, damping=damping)
    return _MODELS[key]


def close(actual, expected, what):
    """|actual - expected| <= TOL * peak |expected| (entry by entry)."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    assert actual.shape == expected.shape, what
    peak = float(np.abs(expected).max(initial=0.0))
    error = float(np.abs(actual - expected).max(initial=0.0))
    assert error <= TOL * peak or error == 0.0, f"{what}: error {error:.3e} vs peak {peak:.3e}"


def random_rates(rng, count, cross_zero):
    """omega (B, 3), omega' (B, 3): omega1 of either sign (and exactly 0 for one beam)."""
    w = rng.uniform(-30, 30, (count, 3))
    dw = rng.uniform(-200, 200, (count, 3))
    if cross_zero:
        w[:, 0] = rng.uniform(-1e-3, 1e-3, count) * rng.choice([1.0, 1e6], count)
        w[0, 0] = 0.0
    if count > 1:
        dw[1, 0] = 0.0            # omega1' = 0: a conservative step when undamped
    return w, dw


def operator_pair(form: FirstOrderForm, w, dw):
    """Kernel and numpy closed-form operators for these rates (as OperatorCache._get builds them)."""
    count = w.shape[0]
    zeros2 = np.zeros((count, 2))
    coeffs = _features(w, dw, zeros2, np.zeros_like(w), zeros2) @ form.linear.matrix[:, :form.linear.n_coeffs]
    conservative = None
    if form.undamped:
        conservative = dw[:, 0] == 0.0
        if not conservative.any():
            conservative = None
    fast = _closed_form_operator(form.linear, coeffs, conservative, use_numba=True)
    slow = _closed_form_operator(form.linear, coeffs, conservative, use_numba=False)
    return fast, slow


def compare_operators(fast: _HalfOperator, slow: _HalfOperator):
    assert isinstance(fast, _HalfOperator)
    for name in ("rates", "vectors", "inverse_t", "tip_vectors", "neg_inv_rates"):
        close(getattr(fast, name), getattr(slow, name), name)
    assert abs(fast.min_rate - slow.min_rate) <= TOL * slow.min_rate


CASES = [(count, n_modes, damped, split, cross)
         for count in (1, 3) for n_modes in (1, 2, 3) for damped in (False, True)
         for split in (False, True) for cross in (False, True)]


@pytest.mark.parametrize("count,n_modes,damped,split,cross", CASES)
def test_closed_form_and_propagation_match_numpy(count, n_modes, damped, split, cross):
    rng = np.random.default_rng(1000 * count + 100 * n_modes + 10 * damped + 2 * split + cross)
    form = FirstOrderForm(model_for(n_modes, damped, split))
    size = form.linear.size
    for trial in range(4):
        w, dw = random_rates(rng, count, cross)
        fast, slow = operator_pair(form, w, dw)
        assert (fast is None) == (slow is None)
        if slow is None:
            continue
        compare_operators(fast, slow)
        # consistent scales: velocities ~ omega x displacements, forced response ~ free response
        states = rng.normal(size=(count, size)) * 1e-4 / form.scale
        # b, g act on the velocity rows only (as FirstOrderForm.b_terms, g_terms)
        b = rng.normal(size=(count, size)) * 1e-4 * OMEGA0 * rng.choice([0.0, 1.0])
        g = rng.normal(size=(count, size)) * 1e-5 * OMEGA0
        b[:, :size // 2] = g[:, :size // 2] = 0.0
        # drive near the first mode but >= 2 / h from every rate (tips ~ free response)
        omega = np.abs(slow.rates[:, 0].imag) + rng.choice([-1.0, 1.0], count) * rng.uniform(2e3, 8e3, count)
        phase0 = rng.uniform(0, 2 * np.pi, count)
        arbitrary = np.sort(rng.uniform(0, H, int(rng.integers(0, 40))))
        uniform = np.linspace(0.0, H, 84, endpoint=False)
        shifted = (np.arange(7, 7 + 30) * (H / 30)) - 7 * (H / 30) + 1e-9  # uniform to ~ulps only
        grid = (float(rng.uniform(0, H / 50)), H / 50, 49)
        for offsets, grid_arg in ((arbitrary, None), (uniform, None), (shifted, None),
                                  (np.zeros(0), None), (None, grid), (None, (0.0, H / 3, 1))):
            tips_f, end_f, carrier_f = _propagate_half(fast, states, b, g, omega, phase0, H, offsets,
                                                       grid_arg, use_numba=True)
            tips_s, end_s, carrier_s = _propagate_half(slow, states, b, g, omega, phase0, H, offsets,
                                                       grid_arg, use_numba=False)
            close(tips_f, tips_s, "tips")
            close(end_f, end_s, "end states")
            assert (carrier_f is None) == (grid_arg is None) == (carrier_s is None)
            # the kernel on a numpy-built operator (packed on the fly)
            tips_m, end_m, _ = _propagate_half(slow, states, b, g, omega, phase0, H, offsets,
                                               grid_arg, use_numba=True)
            close(tips_m, tips_s, "tips (numpy operator)")
            close(end_m, end_s, "end states (numpy operator)")
            if carrier_s is not None:
                close(carrier_f, carrier_s, "carrier")


def test_near_resonant_step_falls_back_identically():
    """A drive at a rate of the operator: the exprel path (numpy in both) gives the same result."""
    form = FirstOrderForm(model_for(2, False, True))
    rng = np.random.default_rng(7)
    w, dw = random_rates(rng, 3, False)
    fast, slow = operator_pair(form, w, dw)
    omega = fast.rates[:, 0].imag.copy()          # i omega within 0.03 / h of a rate: irregular
    size = form.linear.size
    args = (rng.normal(size=(3, size)), rng.normal(size=(3, size)), rng.normal(size=(3, size)),
            omega, rng.uniform(0, 6, 3), H)
    for offsets, grid in ((np.sort(rng.uniform(0, H, 20)), None), (None, (0.0, H / 20, 20))):
        tips_f, end_f, carrier_f = _propagate_half(fast, *args, offsets, grid, use_numba=True)
        tips_s, end_s, carrier_s = _propagate_half(slow, *args, offsets, grid, use_numba=False)
        close(tips_f, tips_s, "tips")
        close(end_f, end_s, "end states")
        if grid is not None:
            close(carrier_f, carrier_s, "carrier")


def test_non_converging_or_overdamped_falls_back_to_eig():
    """Lanes the closed form rejects (statically unstable: huge omega2^2 - K) give None both ways."""
    form = FirstOrderForm(model_for(1, True, True))
    w = np.array([[0.0, 3e6, 0.0], [1.0, 2.0, 3.0]])
    dw = np.zeros((2, 3))
    fast, slow = operator_pair(form, w, dw)
    assert fast is None and slow is None


@pytest.mark.parametrize("damped", [False, True])
def test_bank_run_matches_numpy(monkeypatch, damped):
    """BeamBank.step over changing inputs: default (kernel) path vs the numpy path."""
    model = model_for(2, damped, True)
    rng = np.random.default_rng(3 + damped)
    steps = 60
    inputs = []
    for k in range(steps):
        w, dw = random_rates(rng, 3, k % 2 == 0)
        inputs.append(StepInputs(w, dw, rng.uniform(-10, 10, (3, 3)), rng.normal(size=(3, 2)) * 1e-9))
    amplitude = np.tile([0.0, 1e-10], (3, 1))
    offsets = [np.sort(rng.uniform(0, H, 84)), np.linspace(0, H, 84, endpoint=False), None]

    def run():
        bank = BeamBank(model, 3)
        phase = np.zeros(3)
        out = []
        for k, row in enumerate(inputs):
            out.append(bank.step(H, row, BankDrive(amplitude, np.full(3, OMEGA0), phase), offsets[k % 3]))
            phase = np.fmod(phase + OMEGA0 * H, 2 * np.pi)
        return np.concatenate(out, axis=1), bank.states, bank.cache.closed_form

    monkeypatch.setattr(operators, "_KERNELS", False)
    tips_s, states_s, closed_s = run()
    kernels = pytest.importorskip("gyro_sim_ros.physics.kernels")
    monkeypatch.setattr(operators, "_KERNELS", kernels)
    tips_f, states_f, closed_f = run()
    assert closed_f == closed_s > 0
    close(tips_f, tips_s, "tips")
    close(states_f, states_s, "end states")


def test_environment_switch(monkeypatch):
    """GYRO_SIM_NO_NUMBA=1 resolves to the numpy path; the kernels compile only when called."""
    monkeypatch.setattr(operators, "_KERNELS", None)
    monkeypatch.setenv("GYRO_SIM_NO_NUMBA", "1")
    assert operators._kernel_module() is False
    monkeypatch.setattr(operators, "_KERNELS", None)
    monkeypatch.delenv("GYRO_SIM_NO_NUMBA")
    assert operators._kernel_module() is not False
    assert operators._kernel_module(False) is False


def test_linear_map_is_the_einsum_bit_for_bit():
    """kernels.linear_map (the fused step's feature rows and map) = einsum(_features, matrix)."""
    from gyro_sim_ros.physics import kernels
    rng = np.random.default_rng(11)
    form = FirstOrderForm(model_for(2, True, True))
    matrix = form.linear.matrix
    for count in (1, 3, 5):
        w, dw = random_rates(rng, count, True)
        tip, specific = rng.normal(size=(count, 2)) * 1e-9, rng.normal(size=(count, 3)) * 10
        amplitude = rng.normal(size=(count, 2)) * 1e-9
        tip[0] = 0.0
        specific[-1, 1] = -0.0
        out = np.empty((count, matrix.shape[1]))
        kernels.linear_map(w, dw, tip, specific, amplitude, matrix, out)
        expected = np.einsum("bf,fm->bm", _features(w, dw, tip, specific, amplitude), matrix)
        assert np.array_equal(out, expected) and np.array_equal(np.signbit(out), np.signbit(expected))


@pytest.mark.parametrize("damped", [False, True])
def test_bank_kernel_step_keeps_the_cache_books(monkeypatch, damped):
    """BeamBank steps through kernels.bank_advance: the same tips, states and OperatorCache
    counts as the numpy path, over repeated inputs (hits), springs (eigen-decomposition),
    a near-resonant drive (the exprel path) and grid sampling (BeamBank._advance)."""
    from gyro_sim_ros.physics import engine
    model = model_for(2, damped, True)
    rng = np.random.default_rng(9)
    w, dw = random_rates(rng, 3, False)
    inputs = StepInputs(w, dw, rng.uniform(-10, 10, (3, 3)), rng.normal(size=(3, 2)) * 1e-9)
    sprung = StepInputs(w, dw, inputs.specific_force, inputs.tip_force_n, np.tile([0.01, 0.02], (3, 1)))
    amplitude = np.tile([0.0, 1e-10], (3, 1))
    form = FirstOrderForm(model)

    def run():
        bank = BeamBank(model, 3, cache_entries=4)
        out = []
        for k in range(24):
            step = (sprung if k in (5, 6) else inputs if k % 3
                    else StepInputs(*random_rates(rng_run, 3, k % 2 == 0), inputs.specific_force))
            omega = np.full(3, OMEGA0)
            if k == 9:                            # drive at a rate of the step's operator: exprel path
                omega = bank.cache._get(step.angular_velocity, step.angular_acceleration,
                                        step.spring_n_per_m).rates[:, 0].imag.copy()
            out.append(bank.step(H, step, BankDrive(amplitude, omega, np.full(3, 0.1 * k)),
                                 np.linspace(0, H, 30, endpoint=False)))
            states = bank.states
            tips, carrier = bank._advance(H / 2, step.angular_velocity, step.angular_acceleration,
                                          step.specific_force, step.tip_force_n, step.spring_n_per_m, amplitude,
                                          omega, np.full(3, 0.2 * k), grid=(1e-6, H / 40, 20))
            assert bank.states is not states          # fresh state arrays, never stepped in place
            out += [tips, carrier.real, carrier.imag]
        cache = bank.cache
        return out, bank.states, (cache.hits, cache.misses, cache.closed_form)

    monkeypatch.setattr(operators, "_KERNELS", False)
    rng_run = np.random.default_rng(1)
    slow, states_s, books_s = run()
    kernels = pytest.importorskip("gyro_sim_ros.physics.kernels")
    monkeypatch.setattr(operators, "_KERNELS", kernels)
    rng_run = np.random.default_rng(1)
    exprel = []
    numpy_half = engine._propagate_half_numpy
    monkeypatch.setattr(engine, "_propagate_half_numpy", lambda *a: exprel.append(1) or numpy_half(*a))
    fast, states_f, books_f = run()
    assert exprel                                  # near-resonant steps took the exprel path
    assert books_f == books_s and books_s[0] > 0 and books_s[2] > 0
    for a, b in zip(fast, slow):
        close(a, b, "tips / carrier")
    close(states_f, states_s, "end states")
    assert form.linear.blocks is not None
