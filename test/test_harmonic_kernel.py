"""The harmonic-coefficient form on a step's samples (``_harmonic_kernel.harmonic_tips_into``).

Its tabled path (samples first + j spacing: exponentials from two short tables per term, the
sample sums as vector lanes) is compared bit for bit with the straightforward loop it
rewrites (the tables by one product recurrence per term, the sum over the terms in order per
sample), and to rounding with the direct exponentials 2 Re(sum_c coef e^{ext tau}) + 2 forced.
"""

from __future__ import annotations

import cmath

import numba
import numpy as np
import pytest

from gyro_sim_ros.physics import _harmonic_kernel


@numba.njit
def _straightforward(ext, coef, forced0, forced1, rot, first, spacing, n_samples):
    """Return the tabled form written plainly: per term near[j] = e^{r first} q^j, far[j] = Q^j, then per sample."""
    width = ext.shape[0]
    inner = _harmonic_kernel.isqrt(n_samples - 1) + 1 if n_samples > 1 else 1
    outer = -(-n_samples // inner)
    near = np.empty((inner, width), dtype=np.complex128)
    far = np.empty((outer, width), dtype=np.complex128)
    for c in range(width):
        value = cmath.exp(ext[c] * first)
        ratio = cmath.exp(ext[c] * spacing)
        for j in range(inner):
            near[j, c] = value
            value = value * ratio
        value = 1.0 + 0j
        ratio = cmath.exp(ext[c] * (spacing * inner))
        for j in range(outer):
            far[j, c] = value
            value = value * ratio
    tips = np.empty((n_samples, 2))
    carrier = np.empty(n_samples, dtype=np.complex128)
    for k in range(n_samples):
        jo = k // inner
        ji = k % inner
        s0 = 0.0
        s1 = 0.0
        for c in range(width):
            s0 += (far[jo, c] * (near[ji, c] * coef[c, 0])).real
            s1 += (far[jo, c] * (near[ji, c] * coef[c, 1])).real
        carrier[k] = rot * (far[jo, width - 1] * near[ji, width - 1])
        tips[k, 0] = 2.0 * (s0 + forced0)
        tips[k, 1] = 2.0 * (s1 + forced1)
    return tips, carrier


@numba.njit
def _kernel(ext, coef, forced0, forced1, rot, offsets, use_grid, first, spacing, n_samples):
    """harmonic_tips_into for one beam (beam 1 of 3, the others left NaN), its layout from the samples."""
    tabled, first, spacing = _harmonic_kernel.uniform_layout(offsets, use_grid, first, spacing, n_samples)
    scratch = _harmonic_kernel.harmonic_scratch(n_samples, ext.shape[0], tabled)
    tips = np.full((3, n_samples, 2), np.nan)
    carrier = np.full((3, n_samples), np.nan + 0j)
    _harmonic_kernel.harmonic_tips_into(ext, coef, forced0, forced1, rot, offsets, n_samples, tabled, use_grid,
                                        first, spacing, scratch, 1, tips, carrier)
    return tabled, tips, carrier


def _terms(rng, width):
    """Random decaying rates near a 10 kHz mode (the drive spin last) and tip coefficients."""
    ext = np.empty(width, dtype=np.complex128)
    ext[:-1] = -rng.uniform(1.0, 300.0, width - 1) + 1j * rng.uniform(-1.4e5, 1.4e5, width - 1)
    ext[-1] = 1j * rng.uniform(5e4, 7e4)
    coef = rng.standard_normal((width, 2)) + 1j * rng.standard_normal((width, 2))
    return ext, coef


@pytest.mark.parametrize("n_samples", [1, 2, 5, 8, 84, 85, 334])
@pytest.mark.parametrize("width", [2, 5, 9])
def test_tabled_tips_are_the_straightforward_loop_bit_for_bit(n_samples, width):
    rng = np.random.default_rng(1000 * n_samples + width)
    first, spacing = 2.07e-6, 1.197e-5
    for _ in range(5):
        ext, coef = _terms(rng, width)
        forced0, forced1 = rng.standard_normal(2)
        rot = cmath.exp(1j * rng.uniform(-7.0, 7.0))
        want_tips, want_carrier = _straightforward(ext, coef, forced0, forced1, rot, first, spacing, n_samples)
        tabled, tips, carrier = _kernel(ext, coef, forced0, forced1, rot, np.empty(0), True, first, spacing,
                                        n_samples)
        assert tabled
        assert tips[1].tobytes() == want_tips.tobytes()
        assert carrier[1].tobytes() == want_carrier.tobytes()
        assert np.all(np.isnan(tips[[0, 2]]))          # only its beam written
        if n_samples >= 8:                             # offsets on the same grid: the same tables
            offsets = first + spacing * np.arange(n_samples)
            tabled, tips, _ = _kernel(ext, coef, forced0, forced1, rot, offsets, False, 0.0, 0.0, n_samples)
            assert tabled
            direct_grid = _straightforward(ext, coef, forced0, forced1, rot, offsets[0],
                                           (offsets[-1] - offsets[0]) / (n_samples - 1), n_samples)[0]
            assert tips[1].tobytes() == direct_grid.tobytes()


@pytest.mark.parametrize("uniform", [True, False])
@pytest.mark.parametrize("n_samples", [5, 84, 334])
def test_tips_are_the_direct_exponential_sum_to_rounding(n_samples, uniform):
    rng = np.random.default_rng(n_samples)
    ext, coef = _terms(rng, 5)
    forced0, forced1 = 0.3, -0.7
    offsets = 2.07e-6 + 1.197e-5 * np.arange(n_samples)
    if not uniform:
        offsets = np.sort(rng.uniform(0.0, 1e-3, n_samples))
    tabled, tips, _ = _kernel(ext, coef, forced0, forced1, 1.0 + 0j, offsets, False, 0.0, 0.0, n_samples)
    assert tabled == (uniform and n_samples >= 8)
    terms = np.exp(np.outer(offsets, ext))                           # (K, W)
    direct = 2.0 * ((terms @ coef).real + np.array([forced0, forced1]))
    scale = 2.0 * np.sum(np.abs(coef), axis=0) * (1.0 + np.max(np.abs(ext)) * offsets.max())
    assert np.all(np.abs(tips[1] - direct) <= 64 * np.finfo(float).eps * scale)
