"""The closed form's vectorized roots (``physics/_roots_kernel.py``) and their scalar fallback.

``roots_lanes`` (all lanes as vectors, branch-free) must give ``roots_scalar``'s (complex
arithmetic lane by lane) bits exactly, signed zeros included, on lanes of every kind the
kernel meets (the default device's, mode-matched blocks, zero couplings or damping, random
ones) and report the lanes outside ``hypot``'s common case (tiny, huge, non-finite), for
which ``kernels.closed_form_into`` then takes ``roots_scalar``: that path is checked to be
taken and to agree with the numpy reference ``closed_form_numpy``.
"""

import numpy as np
import pytest

from gyro_sim_ros.physics.closed_form import ITERATIONS_MIN, closed_form_numpy, closed_form_operator
from gyro_sim_ros.physics.damping import ModalDamping
from gyro_sim_ros.physics.equations import BeamModel
from gyro_sim_ros.physics.first_order import FirstOrderForm, step_features
from gyro_sim_ros.physics.parameters import TABLE3

TOL = 1e-12


def roots_module_or_skip():
    return pytest.importorskip("gyro_sim_ros.physics._roots_kernel", reason="numba is not installed")


def lane_values(coeffs: np.ndarray, n_blocks: int, padded: int) -> np.ndarray:
    """Rows q2, q1, q0, shift, base, sign (6, padded) of the coefficients' lanes (closed_form.py's products).

    q = (mu d' + kappa)^2 + (mu D12 + K12)(mu D21 + K21): q2 = d'^2 + D12 D21, q1 = 2 d' kappa +
    D12 K21 + D21 K12, q0 = kappa^2 + K12 K21; shift = -dbar / 2, base = kbar - dbar^2 / 4;
    lanes (beam, block, branch e = +-1), padded with copies of the first ones.
    """
    half = 2 * n_blocks
    lanes = coeffs.shape[0] * half
    rows = np.empty((6, padded))
    for lane in range(padded):
        source = lane % lanes
        f = coeffs[source // half, 8 * ((source % half) // 2):][:8]
        rows[:, lane] = (f[2] * f[2] + f[4] * f[6], 2.0 * (f[2] * f[3]) + f[4] * f[7] + f[6] * f[5],
                         f[3] * f[3] + f[5] * f[7], -0.5 * f[0], f[1] - 0.25 * (f[0] * f[0]),
                         1.0 if source % 2 == 0 else -1.0)
    return rows


def both_roots(rows: np.ndarray):
    """(vector path ok, its 6 outputs, the scalar path's 6 outputs) for lane rows (6, L)."""
    module = roots_module_or_skip()
    padded = rows.shape[1]
    fast, slow = np.full((6, padded), 7.0), np.full((6, padded), -7.0)
    inputs = [np.ascontiguousarray(row) for row in rows]
    ok = module.roots_lanes(*inputs, *fast, np.empty((4, padded)), ITERATIONS_MIN, False)
    module.roots_scalar(*inputs, *slow, ITERATIONS_MIN, False)
    return ok, fast, slow


def device_like(rng: np.random.Generator, lanes: int) -> np.ndarray:
    """Coefficients of ``lanes`` / 4 beams of 2 blocks, near the default device's (scaled units)."""
    block = np.array([1.0e-3, 1.029, 1.44e-5, 2.91e-2, -2.3e-7, 1.7e-9, 2.3e-7, -1.8e-9])
    count = lanes // 4
    coeffs = np.tile(block, (count, 2)) * (1.0 + 1e-3 * rng.standard_normal((count, 16)))
    coeffs[:, 4::8] *= rng.uniform(-1e4, 1e4, (count, 2))
    coeffs[:, 5::8] *= rng.uniform(-1e4, 1e4, (count, 2))
    return coeffs


@pytest.mark.parametrize("kind", ["device", "matched", "zeros", "random"])
def test_vector_roots_are_the_scalar_roots_bit_for_bit(kind):
    module = roots_module_or_skip()
    rng = np.random.default_rng(["device", "matched", "zeros", "random"].index(kind))
    for trial in range(200):
        lanes = int(rng.choice([4, 8, 12, 20]))
        coeffs = device_like(rng, lanes)
        if kind == "matched":          # mode-matched blocks: d', kappa ~ 0, the two roots close
            coeffs[:, 2::8] *= rng.choice([0.0, 1e-12, -1e-9], coeffs[:, 2::8].shape)
            coeffs[:, 3::8] *= rng.choice([0.0, 1e-12, -1e-8], coeffs[:, 3::8].shape)
        elif kind == "zeros":          # exact (signed) zeros: no rotation, no damping, ...
            for j in rng.choice(8, int(rng.integers(1, 6)), replace=False):
                if j != 1:
                    coeffs[:, j::8] = rng.choice([0.0, -0.0])
        elif kind == "random":
            coeffs *= 10.0 ** rng.uniform(-2, 2, coeffs.shape) * rng.choice([-1.0, 1.0], coeffs.shape)
            coeffs[:, 1::8] = 1.0 + 0.05 * rng.standard_normal(coeffs[:, 1::8].shape)
        padded = -(-lanes // module.LANE_BLOCK) * module.LANE_BLOCK
        ok, fast, slow = both_roots(lane_values(coeffs, 2, padded))
        assert ok, (kind, trial)
        assert fast.tobytes() == slow.tobytes(), (kind, trial)


def test_vector_roots_report_the_lanes_outside_the_common_case():
    """Tiny (< 2^-400, nonzero), huge (> 2^400) and non-finite values send the call to the scalar roots."""
    rng = np.random.default_rng(5)
    coeffs = device_like(rng, 8)
    tiny_damping = coeffs.copy()
    tiny_damping[0, 0] = 1e-300          # Re(mu) ~ 1e-300 and q1 = 0: Im q(mu) = 2 q2 Re(mu) Im(mu), tiny
    tiny_damping[0, [2, 5, 7]] = 0.0
    huge = coeffs * 1e130
    nan = coeffs.copy()
    nan[1, 9] = np.nan
    for case in (tiny_damping, huge, nan):
        ok, _, slow = both_roots(lane_values(case, 2, 8))
        assert not ok
    ok, _, slow = both_roots(lane_values(tiny_damping, 2, 8))
    assert np.isfinite(slow).all()


def test_kernel_through_the_scalar_fallback_matches_numpy():
    """A bank whose lanes leave the common case: the kernel's operator (scalar roots) vs closed_form_numpy."""
    roots_module_or_skip()
    form = FirstOrderForm(BeamModel.build(TABLE3.replace(i33_m4=1.06 * TABLE3.i33_m4), 2,
                                          damping=ModalDamping.uniform(1000)))
    linear = form.linear
    w = np.array([[10.0, -4.0, 2.0], [3.0, -20.0, 5.0], [0.1, 2.0, -7.0]])
    zeros2 = np.zeros((3, 2))
    coeffs = step_features(w, np.zeros_like(w), zeros2, np.zeros_like(w), zeros2) @ linear.matrix[:, :linear.n_coeffs]
    coeffs[0, 0] = 1e-300                # first block of beam 0: tiny damping and q1 = 0 (as above)
    coeffs[0, [2, 5, 7]] = 0.0
    ok, _, _ = both_roots(lane_values(coeffs, linear.n_blocks, 16))
    assert not ok                        # the scalar path is the one taken
    fast = closed_form_operator(linear, coeffs, None, "numba")
    slow = closed_form_numpy(linear, coeffs, None)
    assert fast is not None and slow is not None
    for name in ("rates", "vectors", "inverse_t", "tip_vectors", "neg_inv_rates"):
        actual, expected = getattr(fast, name), getattr(slow, name)
        assert np.abs(actual - expected).max() <= TOL * np.abs(expected).max(), name
    assert abs(fast.min_rate - slow.min_rate) <= TOL * slow.min_rate


def test_kernel_matches_numpy_on_a_triad_like_bank():
    """Three beams of two blocks (the default triad's 12 lanes, vector path): kernel vs closed_form_numpy."""
    roots_module_or_skip()
    form = FirstOrderForm(BeamModel.build(TABLE3.replace(i33_m4=1.06 * TABLE3.i33_m4), 2,
                                          damping=ModalDamping.uniform(1000)))
    linear = form.linear
    rng = np.random.default_rng(9)
    for _ in range(20):
        w, dw = rng.uniform(-30, 30, (3, 3)), rng.uniform(-200, 200, (3, 3))
        zeros2 = np.zeros((3, 2))
        coeffs = step_features(w, dw, zeros2, np.zeros_like(w), zeros2) @ linear.matrix[:, :linear.n_coeffs]
        ok, _, _ = both_roots(lane_values(coeffs, linear.n_blocks, 16))
        assert ok
        fast = closed_form_operator(linear, coeffs, None, "numba")
        slow = closed_form_numpy(linear, coeffs, None)
        for name in ("rates", "vectors", "inverse_t", "tip_vectors", "neg_inv_rates"):
            actual, expected = getattr(fast, name), getattr(slow, name)
            assert np.abs(actual - expected).max() <= TOL * np.abs(expected).max(), name


def near(rng: np.random.Generator, n: int) -> np.ndarray:
    """Factors 1 + k 2^-52 (|k| up to ~10^4, mostly small: both sides of the 1e-12 margin) and 5 % far ones."""
    k = np.round(rng.standard_normal(n) * 10.0 ** rng.uniform(0, 3.5, n))
    factor = 1.0 + k * 2.0 ** -52
    far = rng.random(n) < 0.05
    factor[far] = rng.uniform(0.0, 3.0, int(far.sum()))
    return factor


def test_modulus_decisions_are_the_moduli_comparisons():
    """The branch choice and the two tests from squared moduli decide as the cabs comparisons do.

    ``closed_form_into`` takes them from squares (no root) unless the two sides are within 1e-12
    relative; arguments at the edge (ratios 1 + k ulps), far from it, tiny, huge, zero, NaN.
    """
    numba = pytest.importorskip("numba")
    kernels = pytest.importorskip("gyro_sim_ros.physics.kernels")
    from gyro_sim_ros.physics._hypot_kernel import cabs
    from gyro_sim_ros.physics.closed_form import CONDITION_MAX, OSCILLATORY_MIN
    first_branch, oscillatory, conditioned = kernels._first_branch, kernels._oscillatory, kernels._conditioned

    @numba.njit
    def disagreements(a, b, c, d, e, f):
        bad = 0
        for i in range(a.shape[0]):
            if first_branch(a[i], b[i]) != (cabs(a[i]) >= cabs(b[i])):
                bad += 1
            if oscillatory(a[i]) != (a[i].imag >= OSCILLATORY_MIN * cabs(a[i])):
                bad += 1
            modulus = cabs(e[i])
            exact = ((cabs(a[i]) + cabs(b[i])) * (cabs(c[i]) + cabs(d[i])) * (1.0 + modulus * modulus)
                     < CONDITION_MAX * cabs(f[i]))
            if conditioned(a[i], b[i], c[i], d[i], e[i], f[i]) != exact:
                bad += 1
        return bad

    rng = np.random.default_rng(11)
    n = 200_000
    scale = 10.0 ** rng.choice([0.0, -3.0, 2.0, -40.0, 40.0, -200.0], n)
    a = (rng.standard_normal(n) + 1j * rng.standard_normal(n)) * scale
    turn = np.exp(1j * rng.uniform(0, 2 * np.pi, n))
    b = a * turn * near(rng, n)                        # |b| = |a| (1 + k ulps): the branch edge
    # Im(a) / |a| = OSCILLATORY_MIN (1 + k ulps): the oscillatory edge, on a quarter of them
    edge = rng.random(n) < 0.25
    angle = np.arcsin(OSCILLATORY_MIN * near(rng, n).clip(0, 10))
    a[edge] = np.abs(a[edge]) * np.exp(1j * angle[edge])
    c = (rng.standard_normal(n) + 1j * rng.standard_normal(n)) * 10.0 ** rng.uniform(-3, 1, n)
    d = (rng.standard_normal(n) + 1j * rng.standard_normal(n)) * 10.0 ** rng.uniform(-3, 1, n)
    e = rng.standard_normal(n) + 1j * (1.0 + rng.random(n))
    ae, be, ce, de, ee = np.abs(a), np.abs(b), np.abs(c), np.abs(d), np.abs(e)
    # |f| = (|a| + |b|)(|c| + |d|)(1 + |e|^2) / CONDITION_MAX (1 + k ulps): the condition edge
    f = (ae + be) * (ce + de) * (1.0 + ee * ee) / CONDITION_MAX * near(rng, n) * np.exp(1j * rng.uniform(0, 6, n))
    special = rng.random(n) < 0.01
    a[special] = rng.choice([0.0, np.nan, np.inf, 1e-300, 1e300], int(special.sum()))
    assert disagreements(a, b, c, d, e, f) == 0


def _kernel_operator(linear, coeffs, packed, warm):
    """``kernels.closed_form_into`` of ``coeffs`` into ``packed`` (warm: from the operator it holds)."""
    from gyro_sim_ros.physics import kernels
    conservative = np.zeros(coeffs.shape[0], dtype=bool)
    return kernels.closed_form_into(np.ascontiguousarray(coeffs), linear.scales, linear.blocks, linear.tip_output,
                                    conservative, False, packed, warm)


@pytest.mark.parametrize("rate_hz", [3.0, 100.0])
def test_warm_start_from_the_previous_step_gives_the_cold_operator(rate_hz):
    """Rates changing every 1 ms input: the roots started from the last step's = the cold start's, bit for bit.

    The fixed point contracts by ~omega1 / omega (~1e-5): from the previous step's roots (1e-7
    away) its three warm iterations land on the same floating-point fixed point as the five
    from the uncoupled guess.
    """
    roots_module_or_skip()
    form = FirstOrderForm(BeamModel.build(TABLE3.replace(i33_m4=1.06 * TABLE3.i33_m4), 2,
                                          damping=ModalDamping.uniform(1000)))
    linear = form.linear
    shape = (3, 2 * linear.size + 4, linear.size // 2)
    streamed, cold = np.zeros(shape, dtype=complex), np.zeros(shape, dtype=complex)
    zeros2 = np.zeros((3, 2))
    for i in range(300):
        t = i * 1e-3
        phase = 2 * np.pi * rate_hz * t + np.array([[0.0], [2.0], [4.0]]) + np.arange(3)
        w = 0.8 * np.sin(phase)
        dw = 0.8 * 2 * np.pi * rate_hz * np.cos(phase)
        coeffs = step_features(w, dw, zeros2, np.zeros_like(w), zeros2) @ linear.matrix[:, :linear.n_coeffs]
        ok_warm, rate_warm = _kernel_operator(linear, coeffs, streamed, i > 0)
        ok_cold, rate_cold = _kernel_operator(linear, coeffs, cold, False)
        assert ok_warm and ok_cold
        assert streamed.tobytes() == cold.tobytes() and rate_warm == rate_cold, i


def test_a_warm_start_far_from_the_roots_falls_back_to_the_cold_start():
    """A stale or garbage previous operator (other rates, NaN) cannot change the result: the cold start follows."""
    roots_module_or_skip()
    form = FirstOrderForm(BeamModel.build(TABLE3.replace(i33_m4=1.06 * TABLE3.i33_m4), 2,
                                          damping=ModalDamping.uniform(1000)))
    linear = form.linear
    shape = (3, 2 * linear.size + 4, linear.size // 2)
    zeros2 = np.zeros((3, 2))
    w = np.array([[10.0, -4.0, 2.0], [3.0, -20.0, 5.0], [0.1, 2.0, -7.0]])
    coeffs = step_features(w, np.zeros_like(w), zeros2, np.zeros_like(w), zeros2) @ linear.matrix[:, :linear.n_coeffs]
    cold = np.zeros(shape, dtype=complex)
    assert _kernel_operator(linear, coeffs, cold, False)[0]
    nan_start = np.full(shape, np.nan, dtype=complex)
    assert _kernel_operator(linear, coeffs, nan_start, True)[0]
    assert nan_start.tobytes() == cold.tobytes()           # the warm test failed: the cold start's bytes
    for start in (0.0, 1e3 + 5e2j, -2.0):                  # far starts: converged from there, or the cold start
        packed = np.full(shape, start, dtype=complex)
        ok, _ = _kernel_operator(linear, coeffs, packed, True)
        assert ok
        rates = packed[:, 2 * linear.size + 2]
        expected = cold[:, 2 * linear.size + 2]
        assert np.abs(rates - expected).max() <= TOL * np.abs(expected).max(), start
