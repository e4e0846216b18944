"""The near-resonant (exprel) branch of the half-operator kernel (``physics/_exprel_kernel.py``).

A drive within 0.03 / h of a rate (``propagation.REGULAR_THRESHOLD``) is solved in the
exprel form, in numba as in numpy: the kernel against the numpy reference
(``propagate_half_numpy`` -> ``bank_modal``) over exact resonance with light damping
(Q 1e3..1e5), detunings |d| h from 1e-8 to 0.03, offsets and grid sampling, both sides of
the exprel series switch; the two forms against each other across the 0.03 switch (both
exact: they differ by rounding only); and the exprel form against the matrix exponential of
the augmented system, an independent solution.
"""

import cmath

import numpy as np
import pytest
from test_kernels import close, closed_form, forcing

from gyro_sim_ros.physics.damping import ModalDamping
from gyro_sim_ros.physics.equations import BeamModel
from gyro_sim_ros.physics.first_order import FirstOrderForm
from gyro_sim_ros.physics.parameters import TABLE3
from gyro_sim_ros.physics.propagation import (
    REGULAR_THRESHOLD,
    augmented_states,
    exprel,
    propagate_half,
    propagate_half_numpy,
)

H = 5e-4                       # sub-step [s]: the damping rate of Q = 1e3 at 0.016 / h (near-resonant)
TOL = 1e-13                    # of each array's peak (the state scale)
GRID = (3e-6, H / 25, 25)
EPS = np.finfo(float).eps
_FORMS = {}


def kernels_or_skip():
    return pytest.importorskip("gyro_sim_ros.physics.kernels", reason="numba is not installed")


def form_for(quality_factor: float) -> FirstOrderForm:
    """TABLE3 with a 6 % stiffer a3 (split frequencies), two modes, uniform Q."""
    if quality_factor not in _FORMS:
        params = TABLE3.replace(i33_m4=1.06 * TABLE3.i33_m4)
        model = BeamModel.build(params, 2, damping=ModalDamping.uniform(quality_factor))
        _FORMS[quality_factor] = FirstOrderForm(model)
    return _FORMS[quality_factor]


def resonant_step(quality_factor: float, detuning_h: np.ndarray, seed: int):
    """Operator, states, b, g, omega, phase0 of three beams driven at Im(rate_j) + d (d h = detuning_h).

    The drive hits the first mode of beam 0 and 1 and the second (sense) mode of beam 2. The
    states are those after 2 Q / omega of this drive from rest (one exact step of the numpy
    reference), plus a little of every mode: the free and the forced response are of one scale.
    """
    rng = np.random.default_rng(seed)
    form = form_for(quality_factor)
    w = rng.uniform(-3, 3, (3, 3))
    dw = rng.uniform(-20, 20, (3, 3))
    operator = closed_form(form, w, dw, "numpy")
    b, g = forcing(form, rng, w, dw)
    mode = np.array([0, 0, 1])
    omega = operator.rates[np.arange(3), mode].imag + np.asarray(detuning_h) / H
    phase0 = rng.uniform(0, 2 * np.pi, 3)
    settle = 2.0 * quality_factor / float(omega.min())
    rest = np.zeros((3, form.linear.size))
    _, driven, _ = propagate_half_numpy(operator, rest, b, g, omega, phase0 - omega * settle, settle, np.zeros(0),
                                        None)
    states = driven * (1.0 + 0.1 * rng.normal(size=driven.shape))
    return form, w, dw, operator, states, b, g, omega, phase0


def run_kernel(operator, states, b, g, omega, phase0, offsets, grid, regular_limit):
    """``kernels.propagate_half`` with ``regular_limit``: (regular, tips, end, carrier)."""
    kernels = kernels_or_skip()
    packed = operator.packed_form()
    if grid is None:
        carrier = np.zeros((0, 0), dtype=complex)
        regular, tips, end = kernels.propagate_half(packed, operator.min_rate, states, b, g, omega, phase0, H,
                                                    offsets, False, 0.0, 0.0, 0, regular_limit, carrier)
        return regular, tips, end, None
    carrier = np.empty((3, grid[2]), dtype=complex)
    regular, tips, end = kernels.propagate_half(packed, operator.min_rate, states, b, g, omega, phase0, H,
                                                np.zeros(0), True, grid[0], grid[1], grid[2], regular_limit, carrier)
    return regular, tips, end, carrier


def numpy_takes_exprel(operator, omega, scale: float) -> bool:
    """Tell whether ``propagate_half_numpy`` takes its exprel branch (its test, recomputed)."""
    low = min(operator.min_rate, float(np.abs(1j * omega[:, None] - operator.rates).min()))
    return low * scale <= REGULAR_THRESHOLD


def test_kernel_exprel_is_the_numpy_exprel():
    """The kernel's exprel equals ``propagation.exprel`` (itself checked against the definition)."""
    kernels_or_skip()
    from gyro_sim_ros.physics import _exprel_kernel
    rng = np.random.default_rng(3)
    sizes = np.concatenate([np.logspace(-14, 0, 60), [9.99e-4, 1e-3, 1.001e-3]])
    z = sizes * np.exp(1j * rng.uniform(0, 2 * np.pi, sizes.size))
    expected = exprel(z)
    got = np.array([_exprel_kernel.exprel(complex(v)) for v in z])
    assert np.all(np.abs(got - expected) <= 4e-16 * np.abs(expected))      # (an ulp or two)
    assert _exprel_kernel.exprel(0j) == 1.0
    for v in z[::7]:                      # numpy's complex expm1, operation for operation
        assert abs(_exprel_kernel.cexpm1(complex(v)) - np.expm1(v)) <= 2e-16 * abs(np.expm1(v))
    assert abs(_exprel_kernel.cexpm1(complex(0.3, -2.0)) - (cmath.exp(complex(0.3, -2.0)) - 1)) <= 1e-15


@pytest.mark.parametrize("quality_factor", [1e3, 1e4, 1e5])
@pytest.mark.parametrize("sampling", ["offsets", "grid"])
def test_near_resonant_kernel_matches_numpy(quality_factor, sampling):
    """Kernel = numpy exprel path to 1e-13 of the state scale, exact resonance to |d| h = 0.03."""
    detunings = np.concatenate([[0.0], np.logspace(-8, np.log10(0.03), 10)])
    rng = np.random.default_rng(int(quality_factor))
    exprel_steps = 0
    for j, d in enumerate(detunings):
        detuning = d * np.array([1.0, -1.0, 1.0]) * rng.choice([1.0, 0.5], 3)
        detuning[1] = 0.0 if j % 2 else detuning[1]              # some beam at exact resonance
        _, _, _, operator, states, b, g, omega, phase0 = resonant_step(quality_factor, detuning, j)
        offsets = None if sampling == "grid" else np.sort(rng.uniform(0, H, 19))
        grid = GRID if sampling == "grid" else None
        regular, tips, end, carrier = run_kernel(operator, states, b, g, omega, phase0, offsets, grid,
                                                 REGULAR_THRESHOLD)
        tips_s, end_s, carrier_s = propagate_half_numpy(operator, states, b, g, omega, phase0, H, offsets, grid)
        scale = H if grid is None else max(H, grid[0] + grid[1] * (grid[2] - 1))
        assert (not regular) == numpy_takes_exprel(operator, omega, scale)
        exprel_steps += not regular
        close(tips, tips_s, f"tips, Q {quality_factor:g}, d h {d:.1e}", TOL)
        close(end, end_s, f"end states, Q {quality_factor:g}, d h {d:.1e}", TOL)
        if grid is not None:
            close(carrier, carrier_s, "carrier", 1e-14)
    assert exprel_steps >= len(detunings) - 1            # (the largest detuning of Q 1e3 may be regular)


@pytest.mark.parametrize("sampling", ["offsets", "grid"])
def test_the_two_forms_agree_across_the_switch(sampling):
    """Coefficient and exprel forms differ by rounding only on both sides of |i w - lambda| h = 0.03.

    Each form is forced (regular_limit 0: the coefficient form; inf: the exprel form) at
    distances 0.01..0.1 / h from the rate. Both are exact; the coefficient form's rounding
    grows as eps / (|i w - lambda| h) (its terms P e^{i w tau} ~ gamma / (i w - lambda) cancel
    to the response ~ gamma tau; the grid's product tables add a factor ~sqrt(K)), which the
    0.03 switch keeps below ~1e-13 of the state scale.
    """
    rng = np.random.default_rng(5)
    for j, distance in enumerate(np.linspace(0.01, 0.1, 10)):
        _, _, _, operator, states, b, g, omega, phase0 = resonant_step(1e5, np.full(3, distance), 40 + j)
        offsets = None if sampling == "grid" else np.sort(rng.uniform(0, H, 19))
        grid = GRID if sampling == "grid" else None
        regular_c, tips_c, end_c, carrier_c = run_kernel(operator, states, b, g, omega, phase0, offsets, grid, 0.0)
        regular_e, tips_e, end_e, carrier_e = run_kernel(operator, states, b, g, omega, phase0, offsets, grid, np.inf)
        assert regular_c and not regular_e
        rounding = 20 * EPS / distance
        close(tips_e, tips_c, f"tips at |i w - lambda| h = {distance:.3f}", rounding)
        close(end_e, end_c, f"end states at |i w - lambda| h = {distance:.3f}", rounding)
        if grid is not None:
            close(carrier_e, carrier_c, "carrier", 1e-14)


@pytest.mark.parametrize("sampling", ["offsets", "uniform offsets", "grid"])
def test_terms_away_from_resonance_may_take_the_coefficient_form(sampling):
    """The exprel step with every term per sample = with only the resonant ones, to rounding.

    A near-resonant step evaluates the terms within the regular limit of resonance sample by
    sample and the others in the harmonic-coefficient form; the regular limit inf makes every
    term per sample (the plain exprel form of ``bank_modal``). Both are exact: they differ by
    the coefficient form's rounding on the terms kept out, ~eps / (|lambda - c| h) with
    |lambda - c| h > 0.03 (the other modes, the far spin, the static term).
    """
    kernels_or_skip()
    rng = np.random.default_rng(11)
    for j, d in enumerate([0.0, 1e-6, 3e-3, 0.02]):
        _, _, _, operator, states, b, g, omega, phase0 = resonant_step(1e4, np.array([d, -d, 0.5 * d]), 70 + j)
        offsets = {"grid": None, "offsets": np.sort(rng.uniform(0, H, 19)),
                   "uniform offsets": 2e-6 + H / 20 * np.arange(19)}[sampling]    # the last: the tabled path
        grid = GRID if sampling == "grid" else None
        regular_t, tips_t, end_t, carrier_t = run_kernel(operator, states, b, g, omega, phase0, offsets, grid,
                                                         REGULAR_THRESHOLD)
        regular_a, tips_a, end_a, carrier_a = run_kernel(operator, states, b, g, omega, phase0, offsets, grid,
                                                         np.inf)
        assert not regular_t and not regular_a
        rounding = 20 * EPS / REGULAR_THRESHOLD
        close(tips_t, tips_a, f"tips, d h {d:.1e}", rounding)
        close(end_t, end_a, f"end states, d h {d:.1e}", rounding)
        if grid is not None:
            close(carrier_t, carrier_a, "carrier", 1e-14)


@pytest.mark.parametrize("grid", [None, GRID])
def test_near_resonant_step_matches_the_matrix_exponential(backend, grid):
    """The exprel form (each backend) against expm of the system augmented with the drive oscillator."""
    rng = np.random.default_rng(8)
    for quality_factor, detuning in ((1e4, [0.0, 1e-6, -3e-3]), (1e3, [1e-8, 0.0, 0.01])):
        form, w, dw, operator, states, b, g, omega, phase0 = resonant_step(quality_factor, np.array(detuning), 9)
        offsets = None if grid else np.sort(rng.uniform(0, H, 23))
        taus = grid[0] + grid[1] * np.arange(grid[2]) if grid else offsets
        assert numpy_takes_exprel(operator, omega, H)
        tips, end, _ = propagate_half(operator, states, b, g, omega, phase0, H, offsets, grid, backend)
        a = form.a_matrix(w, dw, np.zeros((3, 2)))
        for beam in range(3):
            exact = augmented_states(a[beam], states[beam], b[beam], g[beam], omega[beam], phase0[beam],
                                     np.append(taus, H))
            close(tips[beam], exact[:-1] @ form.tip_output.T, f"tips vs expm, Q {quality_factor:g}", 1e-11)
            close(end[beam], exact[-1], f"end state vs expm, Q {quality_factor:g}", 1e-11)


@pytest.mark.parametrize("n_samples", [1, 3, 4, 5, 84, 85, 334])
def test_the_tabled_exponentials_are_the_direct_ones_to_a_few_ulps(n_samples):
    """exponentials_into on a grid (two tables) = e^{rate tau} per sample, the step's end direct."""
    from gyro_sim_ros.physics import _exprel_kernel
    first, spacing, duration = 3.1e-6, 1.19e-5, 1e-3
    taus = np.append(first + spacing * np.arange(n_samples), duration)
    for rate in (complex(-5.2, 6.6e4), complex(-0.01, -6.59e4), complex(-30.0, 1.3e5), 2j * np.pi * 1.05e4):
        out = np.empty(n_samples + 1, dtype=np.complex128)
        _exprel_kernel.exponentials_into(rate, taus, n_samples, True, first, spacing, out)
        direct = np.exp(rate * taus)
        # both are e^{rate tau} to the rounding of their argument: a phase |rate tau| of 66 rad
        # is known to ~ulp(66) = 1.4e-14 whichever way its sum is formed (the tables add
        # spacing j to first + spacing m i), so the bound is a few ulps of the argument
        bound = 4 * np.finfo(float).eps * (1.0 + np.abs(rate * taus)) * np.abs(direct)
        assert np.all(np.abs(out - direct) <= bound), np.max(np.abs(out - direct) / bound)
        assert abs(out[-1] - np.exp(rate * duration)) <= bound[-1]    # the end (off the grid): direct
