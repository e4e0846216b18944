"""Numba helpers of both propagation kernels: the harmonic-coefficient form on the step's samples.

A step's tip outputs in the harmonic-coefficient form are, per beam and output o,

    u_o(tau_k) = 2 Re( sum_c coef[c, o] e^{ext[c] tau_k} ) + 2 forced_o,

over the upper-half rates and the drive spin (``ext``, ``coef`` as ``kernels.propagate_half_into``
makes them). :func:`harmonic_tips_into` evaluates it on the samples: with one complex exponential
per sample and term, or, on a uniform set (the raw-sample grid), from two short tables per term,
e^{r (first + j spacing)} = near[j mod inner] far[j // inner] (~2 sqrt(K) exponentials instead of
K; short product recurrences: rounding of order sqrt(K) eps, below the eps |r tau| of the
exponentials themselves). ``kernels.propagate_half_into`` (the regular form) and
``_exprel_kernel.near_resonant_into`` (the near-resonant one, for its terms away from resonance)
both call it, so the two share the arithmetic bit for bit.
"""

from __future__ import annotations

import cmath
import math

import numba
import numpy as np

_UNIFORM_MIN = 8          # offsets from which a (to rounding) uniform set uses the two-table exps


@numba.njit(cache=True)
def isqrt(value):
    """math.isqrt for a non-negative int (not supported by numba)."""
    root = int(math.sqrt(value))
    while root * root > value:
        root -= 1
    while (root + 1) * (root + 1) <= value:
        root += 1
    return root


@numba.njit(cache=True, inline="always")
def sample_scale(offsets, use_grid, first, spacing, n_grid, duration):
    """Return (K, the largest sample or end time tau_max) of a step's samples (grid or ``offsets``)."""
    n_samples = n_grid if use_grid else offsets.shape[0]
    if use_grid:
        scale = duration
        if n_grid:
            last = first + spacing * (n_grid - 1)
            if last > scale:
                scale = last
        elif scale < 0.0:
            scale = 0.0
        return n_samples, scale
    top = 0.0
    for k in range(n_samples):
        if offsets[k] > top:
            top = offsets[k]
    return n_samples, (duration if duration >= top else top)


@numba.njit(cache=True, inline="always")
def uniform_layout(offsets, use_grid, first, spacing, n_samples):
    """Return (tabled, first, spacing): whether the samples take the two tables, and their grid.

    A grid always does; ``offsets`` (K >= 8) do when uniform to rounding,
    |t_k - (t_0 + k d)| <= 2 eps max t.
    """
    if use_grid:
        return True, first, spacing
    if n_samples < _UNIFORM_MIN:
        return False, first, spacing
    top = 0.0
    for k in range(n_samples):
        if offsets[k] > top:
            top = offsets[k]
    first = offsets[0]
    spacing = (offsets[n_samples - 1] - first) / (n_samples - 1)
    tolerance = 2.0 * 2.220446049250313e-16 * top
    if not spacing > 0.0:
        return False, first, spacing
    for k in range(n_samples):
        if not abs(offsets[k] - (first + spacing * k)) <= tolerance:
            return False, first, spacing
    return True, first, spacing


@numba.njit(cache=True)
def harmonic_scratch(n_samples, width, tabled):
    """Return (near, near0, near1, far) tables of :func:`harmonic_tips_into` for K samples, ``width`` terms."""
    inner = 1
    outer = 0
    if tabled:
        if n_samples > 1:
            inner = isqrt(n_samples - 1) + 1
        outer = -(-n_samples // inner)
    return (np.empty((inner, width), dtype=np.complex128), np.empty((inner, width), dtype=np.complex128),
            np.empty((inner, width), dtype=np.complex128), np.empty((outer, width), dtype=np.complex128))


@numba.njit(cache=True, inline="always")
def add_mode(eta0, cc, p, n, lam, duration, turn, w0, w1, sums, coef, ext, c):
    """Add mode c's coefficient-form terms: its coefficients ``coef[c]``, ``ext[c]`` and the tip sums.

    eta(tau) = a e^{lambda tau} + cc + p e^{i w tau} + n e^{-i w tau}, a = eta0 - cc - p - n;
    ``sums`` = (forced, spin and counter-spin tip sums of outputs 0, 1: tf0, tf1, tp0, tp1, tn0,
    tn1), the weights ``w0``, ``w1`` the mode's tip vector. Returns (the mode's end state eta(h),
    e^{lambda h}, the new sums).
    """
    a = eta0 - cc
    a -= p
    a -= n
    e_end = cmath.exp(lam * duration)
    end = e_end * a + cc + p * turn + n / turn
    tf0, tf1, tp0, tp1, tn0, tn1 = sums
    coef[c, 0] = w0 * a
    coef[c, 1] = w1 * a
    ext[c] = lam
    return end, e_end, (tf0 + w0 * cc, tf1 + w1 * cc, tp0 + w0 * p, tp1 + w1 * p, tn0 + w0 * n, tn1 + w1 * n)


@numba.njit(cache=True, inline="always")
def harmonic_tips_into(ext, coef, forced0, forced1, rot, offsets, n_samples, tabled, use_grid, first, spacing,
                       scratch, beam, tips, carrier):
    """Write ``beam``'s tips (K, 2) of the harmonic-coefficient form (module docstring).

    ``ext`` (W,) the terms' rates (the drive spin last), ``coef`` (W, 2) their tip coefficients,
    ``forced0``/``forced1`` the constant parts. Tabled (uniform samples first + j spacing, the
    tables ``scratch`` from :func:`harmonic_scratch`) or at ``offsets``; on a grid (``use_grid``)
    also the carrier rot e^{ext[-1] tau_k} to ``carrier[beam]``.
    """
    width = ext.shape[0]
    spin_at = width - 1
    if tabled:
        near, near0, near1, far = scratch
        inner = near.shape[0]
        outer = far.shape[0]
        stride = spacing * inner
        for c in range(width):
            r = ext[c]
            value = cmath.exp(r * first)
            ratio = cmath.exp(r * spacing)
            w0 = coef[c, 0]
            w1 = coef[c, 1]
            for j in range(inner):
                near[j, c] = value
                near0[j, c] = value * w0
                near1[j, c] = value * w1
                value = value * ratio
            value = 1.0 + 0j
            ratio = cmath.exp(r * stride)
            for j in range(outer):
                far[j, c] = value
                value = value * ratio
        for jo in range(outer):          # sample k = jo * inner + ji
            for ji in range(min(inner, n_samples - jo * inner)):
                k = jo * inner + ji
                s0 = 0.0
                s1 = 0.0
                for c in range(width):
                    f = far[jo, c]
                    s0 += (f * near0[ji, c]).real
                    s1 += (f * near1[ji, c]).real
                if use_grid:
                    carrier[beam, k] = rot * (far[jo, spin_at] * near[ji, spin_at])
                tips[beam, k, 0] = 2.0 * (s0 + forced0)
                tips[beam, k, 1] = 2.0 * (s1 + forced1)
        return
    for k in range(n_samples):
        t = offsets[k]
        s0 = 0.0
        s1 = 0.0
        for c in range(width):
            e = cmath.exp(ext[c] * t)
            s0 += (e * coef[c, 0]).real
            s1 += (e * coef[c, 1]).real
        tips[beam, k, 0] = 2.0 * (s0 + forced0)
        tips[beam, k, 1] = 2.0 * (s1 + forced1)
