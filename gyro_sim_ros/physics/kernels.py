"""Numba kernels of the streaming hot path (closed-form operator, half-operator propagation).

Scalar-loop versions of ``closed_form.closed_form_numpy`` and of both branches of
``propagation.propagate_half_numpy`` (the harmonic-coefficient form here, the near-resonant
exprel form in ``_exprel_kernel.py``): the numpy versions spend their time in the per-call
overhead of ~100 tiny array operations. Same arithmetic, lane by lane, same decisions
(fixed iteration count and convergence test on the max over lanes, the oscillatory /
condition tests, the conservative projection, the REGULAR_THRESHOLD switch); results
differ from the numpy reference only by rounding. Where the numpy code falls back to
the eigen-decomposition (no convergence, a rejected lane, springs) the kernels report it
and the callers take the numpy path.

Callers take this module for the ``"numba"`` backend only (``backend.kernel_module``): it,
and numba, are imported on the first step, not with the package; ``cache=True`` compiles in
the first process and later ones load the machine code from ``__pycache__`` (flushed when
closed_form.py, _exprel_kernel.py, _harmonic_kernel.py, _modal_kernel.py, _hypot_kernel.py or
_roots_kernel.py, compiled in, changes: ``backend.refresh_stale_caches``).
"""

from __future__ import annotations

import cmath
import math
import os

import numba
import numpy as np

from gyro_sim_ros.physics._exprel_kernel import near_resonant_into
from gyro_sim_ros.physics._harmonic_kernel import (
    add_mode,
    harmonic_scratch,
    harmonic_tips_into,
    sample_scale,
    uniform_layout,
)
from gyro_sim_ros.physics._hypot_kernel import cabs
from gyro_sim_ros.physics._modal_kernel import modal_projection, packed_views, physical_state_into
from gyro_sim_ros.physics._roots_kernel import LANE_BLOCK, roots_lanes, roots_scalar
from gyro_sim_ros.physics.backend import cached_dispatchers, refresh_stale_caches
from gyro_sim_ros.physics.closed_form import CONDITION_MAX, ITERATIONS_MIN, OSCILLATORY_MIN

_ITERATIONS = ITERATIONS_MIN   # == ITERATIONS_MAX (checked by the caller)
_WARM_ITERATIONS = 3           # from the previous step's roots (closed_form_into)


# ---------------------------------------------------------------- helpers of closed_form_into's tests
# The branch choice and the oscillatory / condition tests compare moduli: decided from squared
# moduli (a few roundings, no square root or division) when they are further apart than
# _DECIDED relative (> 1e3 ulps; hypot is within 1 ulp), otherwise from the moduli themselves
# exactly as before: the same decisions, hence the same bits.
_DECIDED = 1e-12
_SQUARED_LOW = 1e-70        # squared moduli kept in [_SQUARED_LOW, 1 / _SQUARED_LOW]: no under- or overflow
_SQUARED_HIGH = 1e70


@numba.njit(cache=True, inline="always")
def _squared(z):
    """|z|^2 to a few roundings (no square root)."""
    return z.real * z.real + z.imag * z.imag


@numba.njit(cache=True, inline="always")
def _in_range(value):
    """Tell whether a squared modulus is far from under- and overflow (False for NaN)."""
    return _SQUARED_LOW <= value <= _SQUARED_HIGH


@numba.njit(cache=True, inline="always")
def _first_branch(plus, minus):
    """cabs(plus) >= cabs(minus), the same decision."""
    p2 = _squared(plus)
    m2 = _squared(minus)
    if _in_range(p2) and _in_range(m2):
        if p2 > m2 * (1.0 + _DECIDED):
            return True
        if p2 < m2 * (1.0 - _DECIDED):
            return False
    return cabs(plus) >= cabs(minus)


@numba.njit(cache=True, inline="always")
def _oscillatory(mu):
    """Im(mu) >= OSCILLATORY_MIN cabs(mu), the same decision."""
    m2 = _squared(mu)
    mi = mu.imag
    if _in_range(m2):
        if mi < 0.0:
            return False
        bound = (OSCILLATORY_MIN * OSCILLATORY_MIN) * m2
        if mi * mi > bound * (1.0 + _DECIDED):
            return True
        if mi * mi < bound * (1.0 - _DECIDED):
            return False
    return mi >= OSCILLATORY_MIN * cabs(mu)


@numba.njit(cache=True, inline="always")
def _conditioned(x0, x1, z0, z1, mu, norm):
    """(|x0| + |x1|)(|z0| + |z1|)(1 + |mu|^2) < CONDITION_MAX |norm| as the cabs compute it, the same decision.

    (a + b)^2 lies in [a^2 + b^2, 2 (a^2 + b^2)]: the squared left side is bracketed without roots.
    """
    x2 = _squared(x0) + _squared(x1)
    z2 = _squared(z0) + _squared(z1)
    m2 = _squared(mu)
    n2 = _squared(norm)
    if _in_range(x2) and _in_range(z2) and _in_range(m2) and _in_range(n2):
        low = x2 * z2 * ((1.0 + m2) * (1.0 + m2))
        right = (CONDITION_MAX * CONDITION_MAX) * n2
        if 4.0 * low * (1.0 + _DECIDED) < right:
            return True
        if low > right * (1.0 + _DECIDED):
            return False
    modulus = cabs(mu)
    return ((cabs(x0) + cabs(x1)) * (cabs(z0) + cabs(z1)) * (1.0 + modulus * modulus)
            < CONDITION_MAX * cabs(norm))


@numba.njit(cache=True, inline="always")
def _block_coefficients(coeffs, beam, k):
    """Return the eight coefficients (``first_order.LinearMap``) of block k of a beam."""
    base_index = 8 * k
    return (coeffs[beam, base_index], coeffs[beam, base_index + 1], coeffs[beam, base_index + 2],
            coeffs[beam, base_index + 3], coeffs[beam, base_index + 4], coeffs[beam, base_index + 5],
            coeffs[beam, base_index + 6], coeffs[beam, base_index + 7])


@numba.njit(cache=True)
def closed_form_operator(coeffs, scales, blocks, tip_output, conservative, use_conservative):
    """Half operator of a decoupled bank (``closed_form.closed_form_numpy``, lane by lane).

    ``coeffs`` (B, 8 n_blocks) block coefficients; ``scales`` (n_blocks,) block
    frequencies; ``blocks`` (n_blocks, 4) state indices; ``tip_output`` (2, s);
    ``conservative`` (B,), used when ``use_conservative``. Returns (ok, min |rate|,
    packed) with packed (B, 2 s + 4, m) = [vectors (s rows); inverse_t (s rows);
    tip_vectors (2 rows); rates; -1 / rates] (one buffer: one allocation, one boxing);
    ok False means: use the eigen-decomposition (packed then undefined).
    """
    packed = np.empty((coeffs.shape[0], 2 * tip_output.shape[1] + 4, 2 * blocks.shape[0]), dtype=np.complex128)
    ok, min_rate = closed_form_into(coeffs, scales, blocks, tip_output, conservative, use_conservative, packed,
                                    False)
    return ok, min_rate, packed


@numba.njit(cache=True)
def _converged_roots(work, lanes, iterations, warm):
    """Run the fixed point on the lanes of ``work`` (rows as ``closed_form_into``); tell whether it converged.

    All lanes at once (vectors; the scalar code for huge, tiny or non-finite values). The
    convergence test is on the max over lanes of the last two iterations' steps, as in the
    numpy code.
    """
    q2, q1, q0, shift, base, sign = work[0], work[1], work[2], work[3], work[4], work[5]
    mu_all, mu_imag, r_all, r_imag, dist_before, dist_last = work[6], work[7], work[8], work[9], work[10], work[11]
    if warm:
        start_re = work[6].copy()
        start_im = work[7].copy()
    if not roots_lanes(q2, q1, q0, shift, base, sign, mu_all, mu_imag, r_all, r_imag, dist_before, dist_last,
                       work[12:16], iterations, warm):
        if warm:                             # the scalar path from the same start
            work[6] = start_re
            work[7] = start_im
        roots_scalar(q2, q1, q0, shift, base, sign, mu_all, mu_imag, r_all, r_imag, dist_before, dist_last,
                     iterations, warm)
    delta3 = 0.0
    delta4 = 0.0
    for lane in range(lanes):
        d = dist_before[lane]
        if d > delta3 or d != d:
            delta3 = d
        d = dist_last[lane]
        if d > delta4 or d != d:
            delta4 = d
    return delta4 <= 2e-15 or (delta4 <= 1e-13 and delta4 <= 1e-3 * delta3)


@numba.njit(cache=True)
def closed_form_into(coeffs, scales, blocks, tip_output, conservative, use_conservative, packed, warm):
    """:func:`closed_form_operator` into ``packed`` (B, 2 s + 4, m), overwritten: (ok, min |rate|).

    ``warm``: ``packed`` holds the operator of the previous step of the same bank (the streaming
    path: rates that change a little from step to step); the fixed point then starts from its
    roots, lambda / omega_k, for :data:`_WARM_ITERATIONS` iterations instead of
    :data:`_ITERATIONS` from the uncoupled guess (same convergence test; when it fails, the
    cold start follows). The contraction is ~omega1 / omega (~1e-5), so a start 1e-7 away (1 kHz
    input) is at rounding after two iterations: the third reproduces the cold start's roots,
    to the bit in the trials of test_closed_form_kernel_lanes.py, else within its test's
    rounding.
    """
    count = coeffs.shape[0]
    n_blocks = blocks.shape[0]
    half = 2 * n_blocks
    size = tip_output.shape[1]
    lanes = count * half
    padded = -(-lanes // LANE_BLOCK) * LANE_BLOCK
    work = np.empty((16, padded))           # one allocation for the lanes' values (rows: see roots_lanes)
    if warm:                                # the previous roots, before packed is cleared
        lane = 0
        for beam in range(count):
            for column in range(half):
                mu = packed[beam, 2 * size + 2, column] / scales[column // 2]
                work[6, lane] = mu.real
                work[7, lane] = mu.imag
                lane += 1
    packed[...] = 0j
    vectors = packed[:, :size]
    inverse_t = packed[:, size:2 * size]
    tip_vectors = packed[:, 2 * size:2 * size + 2]
    rates = packed[:, 2 * size + 2]
    neg_inv_rates = packed[:, 2 * size + 3]
    q2, q1, q0, shift, base, sign = work[0], work[1], work[2], work[3], work[4], work[5]
    mu_all, mu_imag, r_all, r_imag = work[6], work[7], work[8], work[9]
    lane = 0
    for beam in range(count):                # lanes (beam, block k, branch e): no integer divisions
        for k in range(n_blocks):
            f0, f1, f2, f3, f4, f5, f6, f7 = _block_coefficients(coeffs, beam, k)
            for e in range(2):
                q2[lane] = f2 * f2 + f4 * f6
                q1[lane] = 2.0 * (f2 * f3) + f4 * f7 + f6 * f5
                q0[lane] = f3 * f3 + f5 * f7
                shift[lane] = -0.5 * f0
                base[lane] = f1 - 0.25 * (f0 * f0)
                sign[lane] = 1.0 if e == 0 else -1.0
                lane += 1
    source = 0
    for lane in range(lanes, padded):        # padding lanes: copies of real ones
        for row in range(8):
            work[row, lane] = work[row, source]
        source = source + 1 if source + 1 < lanes else 0
    if not (warm and _converged_roots(work, lanes, _WARM_ITERATIONS, True)):
        if not _converged_roots(work, lanes, _ITERATIONS, False):
            return False, 0.0
    min_rate = math.inf
    beam = 0
    column = 0
    for lane in range(lanes):                # lane = beam half + column (counted: no division)
        k = column // 2
        f0, _, f2, f3, f4, f5, f6, f7 = _block_coefficients(coeffs, beam, k)
        mu = complex(mu_all[lane], mu_imag[lane])
        r = complex(r_all[lane], r_imag[lane])
        kl = mu * f2 + f3
        nb = -(mu * f4 + f5)
        nc = -(mu * f6 + f7)
        plus = r + kl
        minus = r - kl
        if _first_branch(plus, minus):
            x0, x1, z0, z1 = nb, plus, nc, plus
        else:
            x0, x1, z0, z1 = minus, nc, minus, nb
        # left rows: [z^T (mu + D~), z^T] / (z^T (2 mu + D~) x)   (scaled units)
        l0 = z0 * (mu + f0 + f2) + z1 * f6
        l1 = z0 * f4 + z1 * (mu + f0 - f2)
        norm = l0 * x0 + l1 * x1 + mu * (z0 * x0 + z1 * x1)
        if not _oscillatory(mu):
            return False, 0.0
        if not _conditioned(x0, x1, z0, z1, mu, norm):
            return False, 0.0
        if use_conservative and conservative[beam] and abs(mu.real) < 1e-9 * cabs(mu):
            mu = complex(0.0, mu.imag)
        omega = complex(scales[k], 0.0)
        lam = mu * omega
        inv_norm = 1.0 / norm
        rates[beam, column] = lam
        neg_inv_rates[beam, column] = -1.0 / lam
        rate_abs = cabs(lam)
        if rate_abs < min_rate:
            min_rate = rate_abs
        i0 = blocks[k, 0]
        i1 = blocks[k, 1]
        i2 = blocks[k, 2]
        i3 = blocks[k, 3]
        vectors[beam, i0, column] = x0
        vectors[beam, i1, column] = x1
        vectors[beam, i2, column] = lam * x0
        vectors[beam, i3, column] = lam * x1
        inverse_t[beam, i0, column] = l0 * inv_norm
        inverse_t[beam, i1, column] = l1 * inv_norm
        inv_scaled = inv_norm / omega
        inverse_t[beam, i2, column] = z0 * inv_scaled
        inverse_t[beam, i3, column] = z1 * inv_scaled
        column += 1
        if column == half:
            column = 0
            beam += 1
    # tip_output @ vectors: a block's columns over its rows only when they are ascending (the
    # other rows hold +0, and adding t * (+0), t finite, to a sum from 0j never changes it:
    # the sum is never -0), so this is the full sum's bits
    for column in range(half):
        k = column // 2
        i0, i1, i2, i3 = blocks[k, 0], blocks[k, 1], blocks[k, 2], blocks[k, 3]
        ascending = i0 < i1 < i2 < i3
        for beam in range(count):
            for o in range(2):
                acc = 0j
                if ascending:
                    acc += tip_output[o, i0] * vectors[beam, i0, column]
                    acc += tip_output[o, i1] * vectors[beam, i1, column]
                    acc += tip_output[o, i2] * vectors[beam, i2, column]
                    acc += tip_output[o, i3] * vectors[beam, i3, column]
                else:
                    for i in range(size):
                        acc += tip_output[o, i] * vectors[beam, i, column]
                tip_vectors[beam, o, column] = acc
    return True, min_rate


@numba.njit(cache=True)
def propagate_half(packed, min_rate, states, b, g, omega, phase0, duration, offsets, use_grid, first,
                   spacing, n_grid, regular_limit, carrier):
    """:func:`propagate_half_into` with fresh outputs: (regular, tips (B, K, 2), end states (B, s))."""
    n_samples = n_grid if use_grid else offsets.shape[0]
    tips = np.empty((states.shape[0], n_samples, 2))
    new_states = np.empty((states.shape[0], states.shape[1]))
    regular = propagate_half_into(packed, min_rate, states, b, g, omega, phase0, duration, offsets, use_grid,
                                  first, spacing, n_grid, regular_limit, carrier, tips, new_states)
    return regular, tips, new_states


@numba.njit(cache=True)
def propagate_half_into(packed, min_rate, states, b, g, omega, phase0, duration, offsets, use_grid, first,
                        spacing, n_grid, regular_limit, carrier, tips, new_states):
    """``propagation.propagate_half_numpy``: one step of a half operator.

    ``packed``: the operator as from :func:`closed_form_operator`. Samples at ``offsets``
    (K,), or on a grid (``use_grid``: offsets first + j spacing, j < n_grid; ``offsets``
    unused; the carrier is written to ``carrier`` (B, K)). Writes the tips (B, K, 2) to
    ``tips`` and the end states (B, s) to ``new_states``. Returns True for the
    harmonic-coefficient form; False when min(|rate|, |i omega - rate|) * scale <=
    ``regular_limit`` (a near-resonant step), computed in the exprel form
    (``_exprel_kernel.near_resonant_into``, as ``bank_modal``). In the coefficient form,
    offsets uniform to rounding (|t_k - (t_0 + k d)| <= 2 eps max t) get their
    exponentials from two small tables, as a grid does.
    """
    count, half = packed.shape[0], packed.shape[2]
    vectors, inverse_t, tip_vectors, rates, neg_inv_rates = packed_views(packed, states.shape[1])
    n_samples, scale = sample_scale(offsets, use_grid, first, spacing, n_grid, duration)
    low = min_rate
    for beam in range(count):
        spin = complex(0.0, omega[beam])
        for c in range(half):
            d = cabs(spin - rates[beam, c])
            if d < low:
                low = d
    if low * scale <= regular_limit:
        near_resonant_into(packed, states, b, g, omega, phase0, duration, offsets, use_grid, first, spacing,
                           n_grid, regular_limit, carrier, tips, new_states)
        return False
    tabled, first, spacing = uniform_layout(offsets, use_grid, first, spacing, n_samples)
    width = half + 1
    ext = np.empty(width, dtype=np.complex128)
    coef = np.empty((width, 2), dtype=np.complex128)
    end = np.empty(half, dtype=np.complex128)
    scratch = harmonic_scratch(n_samples, width, tabled)
    for beam in range(count):
        spin = complex(0.0, omega[beam])
        rot = cmath.exp(complex(0.0, phase0[beam]))
        turn = cmath.exp(spin * duration)
        sums = (0j, 0j, 0j, 0j, 0j, 0j)
        for c in range(half):
            eta0, beta, gamma = modal_projection(inverse_t, states, b, g, beam, c)
            lam = rates[beam, c]
            cc = beta * neg_inv_rates[beam, c]
            gamma_half = -0.5j * gamma
            p = gamma_half * rot / (spin - lam)
            n = gamma_half / rot / (spin + lam)
            end[c], _, sums = add_mode(eta0, cc, p, n, lam, duration, turn, tip_vectors[beam, 0, c],
                                       tip_vectors[beam, 1, c], sums, coef, ext, c)
        tf0, tf1, tp0, tp1, tn0, tn1 = sums
        coef[half, 0] = tp0 + tn0.conjugate()
        coef[half, 1] = tp1 + tn1.conjugate()
        ext[half] = spin
        harmonic_tips_into(ext, coef, tf0.real, tf1.real, rot, offsets, n_samples, tabled, use_grid, first, spacing,
                           scratch, beam, tips, carrier)
        physical_state_into(vectors, end, beam, new_states)
    return True


# --------------------------------------------------------------------------- the fused bank step
# ``bank_advance``: one ``BeamBank.advance`` (feature rows and the linear map, the operator,
# the propagation) in one call, for ``BeamBank`` and the sensor chain's kernel.

@numba.njit(cache=True)
def linear_map(w, dw, tip, specific, amplitude, matrix, out):
    """Compute out (B, C) = phi @ matrix, phi the rows of ``first_order.step_features``.

    The sums are those of its einsum: over the 19 features in order, from 0.0.
    """
    count = w.shape[0]
    width = matrix.shape[1]
    for b in range(count):
        w0 = w[b, 0]
        w1 = w[b, 1]
        w2 = w[b, 2]
        dw0 = dw[b, 0]
        dw1 = dw[b, 1]
        dw2 = dw[b, 2]
        ww00 = w0 * w0                      # _SQ_LEFT * _SQ_RIGHT
        ww11 = w1 * w1
        ww22 = w2 * w2
        ww12 = w1 * w2
        ww01 = w0 * w1
        ww02 = w0 * w2
        tip0 = tip[b, 0]
        tip1 = tip[b, 1]
        f1 = specific[b, 1]
        f2 = specific[b, 2]
        a0 = amplitude[b, 0]
        a1 = amplitude[b, 1]
        for m in range(width):
            # the 19 features in order from 0.0 (features in registers: no phi array per call)
            acc = 0.0
            acc += 1.0 * matrix[0, m]
            acc += w0 * matrix[1, m]
            acc += w1 * matrix[2, m]
            acc += w2 * matrix[3, m]
            acc += dw0 * matrix[4, m]
            acc += dw1 * matrix[5, m]
            acc += dw2 * matrix[6, m]
            acc += ww00 * matrix[7, m]
            acc += ww11 * matrix[8, m]
            acc += ww22 * matrix[9, m]
            acc += ww12 * matrix[10, m]
            acc += ww01 * matrix[11, m]
            acc += ww02 * matrix[12, m]
            acc += tip0 * matrix[13, m]
            acc += tip1 * matrix[14, m]
            acc += f1 * matrix[15, m]
            acc += f2 * matrix[16, m]
            acc += a0 * matrix[17, m]
            acc += a1 * matrix[18, m]
            out[b, m] = acc


@numba.njit(cache=True, inline="always")
def _same_bits(a, b):
    """Tell whether a and b are the same float (0.0 and -0.0 differ, as in ``OperatorCache`` keys)."""
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


# ``bank_advance`` modes for its operator
OP_CACHED = 0        # one-entry cache in (packed, key, info): reuse when (omega, omega', f_D) are the same bits
OP_GIVEN = 1         # ``packed`` holds the operator (``info[1]`` its min |rate|)
OP_BUILD = 2         # build it into ``packed`` (no cache)
# ``bank_advance`` results
BANK_OK = 0
BANK_NO_CLOSED_FORM = 1     # springs, or the closed form rejected the step: eigen-decomposition (numpy)


@numba.njit(cache=True)
def bank_advance(matrix, n_coeffs, scales, blocks, tip_output, undamped, w, dw, tip, specific, amplitude,
                 spring, omega, phase0, duration, offsets, use_grid, first, spacing, n_grid, regular_limit,
                 mode, packed, key, info, states, new_states, tips, carrier):
    """``BeamBank.advance`` of a decoupled bank through the closed form (same operations).

    ``matrix`` (19, C) ``first_order.LinearMap.matrix``; ``n_coeffs``, ``scales``, ``blocks``,
    ``tip_output`` of the map; ``undamped``: ``FirstOrderForm.undamped``. Inputs (B, .) as
    ``BeamBank.advance``; samples at ``offsets`` or on the grid (``use_grid``, ``first``,
    ``spacing``, ``n_grid``; the carrier to ``carrier`` (B, K)), as :func:`propagate_half`.
    The operator per ``mode`` (OP_*) in ``packed`` (B, 2 s + 4, m), ``key`` (B, 8) its
    (omega, omega', f_D) and ``info`` [valid, min |rate|] (updated). Writes ``new_states``
    (B, s) and ``tips`` (B, K, 2) and returns BANK_OK, near-resonant steps included (the
    exprel form); BANK_NO_CLOSED_FORM (nothing written but the operator buffers) sends the
    caller to the numpy code.
    """
    count = w.shape[0]
    size = states.shape[1]
    out = np.empty((count, matrix.shape[1]))
    linear_map(w, dw, tip, specific, amplitude, matrix, out)
    if mode != OP_GIVEN:
        hit = False
        if mode == OP_CACHED and info[0] != 0.0:
            hit = True
            for b in range(count):
                for j in range(3):
                    if not (_same_bits(key[b, j], w[b, j]) and _same_bits(key[b, 3 + j], dw[b, j])):
                        hit = False
                for j in range(2):
                    if not _same_bits(key[b, 6 + j], spring[b, j]):
                        hit = False
        if not hit:
            warm = mode == OP_CACHED and info[0] != 0.0       # packed: this bank's previous operator
            info[0] = 0.0
            for b in range(count):
                for j in range(2):
                    if spring[b, j] != 0.0:
                        return BANK_NO_CLOSED_FORM
            conservative = np.zeros(count, dtype=np.bool_)
            use_conservative = False
            if undamped:
                for b in range(count):
                    if dw[b, 0] == 0.0:
                        conservative[b] = True
                        use_conservative = True
            ok, min_rate = closed_form_into(out[:, :n_coeffs], scales, blocks, tip_output, conservative,
                                            use_conservative, packed, warm)
            if not ok:
                return BANK_NO_CLOSED_FORM
            info[0] = 1.0
            info[1] = min_rate
            for b in range(count):
                for j in range(3):
                    key[b, j] = w[b, j]
                    key[b, 3 + j] = dw[b, j]
                for j in range(2):
                    key[b, 6 + j] = spring[b, j]
    propagate_half_into(packed, info[1], states, out[:, n_coeffs:n_coeffs + size], out[:, n_coeffs + size:],
                        omega, phase0, duration, offsets, use_grid, first, spacing, n_grid, regular_limit, carrier,
                        tips, new_states)
    return BANK_OK


# numba's cache does not follow the constants and code taken from other files (see refresh_stale_caches)
refresh_stale_caches(__name__.rsplit(".", 1)[-1], cached_dispatchers(globals()),
                     [os.path.join(os.path.dirname(__file__), name)
                      for name in ("closed_form.py", "_exprel_kernel.py", "_harmonic_kernel.py", "_modal_kernel.py",
                                   "_hypot_kernel.py", "_roots_kernel.py")])
