"""Numba kernels of the streaming hot path (closed-form operator, half-operator propagation).

Scalar-loop versions of ``operators._closed_form_numpy`` and of the harmonic-coefficient
branch of ``propagation._propagate_half_numpy``: the numpy versions spend their time in
the per-call overhead of ~100 tiny array operations. Same arithmetic, lane by lane, same
decisions (fixed iteration count and convergence test on the max over lanes, the
oscillatory / condition tests, the conservative projection, the _REGULAR switch);
results differ from the numpy reference only by rounding. Where the numpy code falls
back (no convergence or a rejected lane -> eig; a near-resonant step -> bank_modal)
the kernels report it and the callers take the numpy path.

Dispatch (and GYRO_SIM_NO_NUMBA=1) is in ``operators._kernel_module``: this module, and
numba, are imported on the first step, not with the package; ``cache=True`` compiles in
the first process and later ones load the machine code from ``__pycache__``.
"""

from __future__ import annotations

import cmath
import math

import numba
import numpy as np

from gyro_sim_ros.physics.operators import _CONDITION_FAST, _FIXED_POINT_MIN, _OSCILLATORY

_ITERATIONS = _FIXED_POINT_MIN   # == _FIXED_POINT_MAX (checked by the caller)


@numba.njit(cache=True)
def _isqrt(value):
    """math.isqrt for a non-negative int (not supported by numba)."""
    root = int(math.sqrt(value))
    while root * root > value:
        root -= 1
    while (root + 1) * (root + 1) <= value:
        root += 1
    return root


@numba.njit(cache=True)
def _csqrt(z):
    """Principal complex square root (C99 csqrt for finite z; numba's cmath.sqrt is slow)."""
    x = z.real
    y = z.imag
    if x == 0.0 and y == 0.0:
        return complex(0.0, y)
    if not (abs(x) < 1e300 and abs(y) < 1e300):
        return cmath.sqrt(z)               # inf, nan, or near overflow
    t = math.sqrt(0.5 * (abs(x) + math.hypot(x, y)))
    if x >= 0.0:
        return complex(t, 0.5 * (y / t))
    return complex(0.5 * (abs(y) / t), math.copysign(t, y))


@numba.njit(cache=True)
def closed_form_operator(coeffs, scales, blocks, tip_output, conservative, use_conservative):
    """Half operator of a decoupled bank (``operators._closed_form_numpy``, lane by lane).

    ``coeffs`` (B, 8 n_blocks) block coefficients; ``scales`` (n_blocks,) block
    frequencies; ``blocks`` (n_blocks, 4) state indices; ``tip_output`` (2, s);
    ``conservative`` (B,), used when ``use_conservative``. Returns (ok, min |rate|,
    packed) with packed (B, 2 s + 4, m) = [vectors (s rows); inverse_t (s rows);
    tip_vectors (2 rows); rates; -1 / rates] (one buffer: one allocation, one boxing);
    ok False means: use the eigen-decomposition (packed then undefined).
    """
    count = coeffs.shape[0]
    n_blocks = blocks.shape[0]
    half = 2 * n_blocks
    size = tip_output.shape[1]
    lanes = count * half
    packed = np.zeros((count, 2 * size + 4, half), dtype=np.complex128)
    vectors = packed[:, :size]
    inverse_t = packed[:, size:2 * size]
    tip_vectors = packed[:, 2 * size:2 * size + 2]
    rates = packed[:, 2 * size + 2]
    neg_inv_rates = packed[:, 2 * size + 3]
    mu_all = np.empty(lanes, dtype=np.complex128)
    r_all = np.empty(lanes, dtype=np.complex128)
    q2 = np.empty(lanes, dtype=np.complex128)
    q1 = np.empty(lanes, dtype=np.complex128)
    q0 = np.empty(lanes, dtype=np.complex128)
    shift = np.empty(lanes, dtype=np.complex128)
    base = np.empty(lanes, dtype=np.complex128)
    sign = np.empty(lanes)
    for lane in range(lanes):
        beam = lane // half
        k = (lane % half) // 2
        sign[lane] = 1.0 if lane % 2 == 0 else -1.0
        base_index = 8 * k
        f0 = coeffs[beam, base_index]
        f1 = coeffs[beam, base_index + 1]
        f2 = coeffs[beam, base_index + 2]
        f3 = coeffs[beam, base_index + 3]
        f4 = coeffs[beam, base_index + 4]
        f5 = coeffs[beam, base_index + 5]
        f6 = coeffs[beam, base_index + 6]
        f7 = coeffs[beam, base_index + 7]
        q2[lane] = complex(f2 * f2 + f4 * f6, 0.0)
        q1[lane] = complex(2.0 * (f2 * f3) + f4 * f7 + f6 * f5, 0.0)
        q0[lane] = complex(f3 * f3 + f5 * f7, 0.0)
        shift[lane] = complex(-0.5 * f0, 0.0)
        base[lane] = complex(f1 - 0.25 * (f0 * f0), 0.0)
        mu_all[lane] = 1j * _csqrt(base[lane]) + shift[lane]
    # fixed-point iteration; iterations outside, lanes inside (independent lanes overlap in
    # the CPU: each iteration is a latency-bound chain of square roots). The convergence
    # test is on the max over lanes, as in the numpy code.
    delta3 = 0.0
    delta4 = 0.0
    for iteration in range(_ITERATIONS):
        for lane in range(lanes):
            mu = mu_all[lane]
            r = _csqrt((q2[lane] * mu + q1[lane]) * mu + q0[lane]) * sign[lane]
            new = 1j * _csqrt(base[lane] - r) + shift[lane]
            if iteration >= _ITERATIONS - 2:
                d = abs(new - mu)
                if iteration == _ITERATIONS - 2:
                    if d > delta3 or d != d:
                        delta3 = d
                elif d > delta4 or d != d:
                    delta4 = d
            mu_all[lane] = new
            r_all[lane] = r
    if not (delta4 <= 2e-15 or (delta4 <= 1e-13 and delta4 <= 1e-3 * delta3)):
        return False, 0.0, packed
    min_rate = math.inf
    for lane in range(lanes):
        beam = lane // half
        column = lane % half
        k = column // 2
        base_index = 8 * k
        f0 = coeffs[beam, base_index]
        f2 = coeffs[beam, base_index + 2]
        f3 = coeffs[beam, base_index + 3]
        f4 = coeffs[beam, base_index + 4]
        f5 = coeffs[beam, base_index + 5]
        f6 = coeffs[beam, base_index + 6]
        f7 = coeffs[beam, base_index + 7]
        mu = mu_all[lane]
        r = r_all[lane]
        kl = mu * f2 + f3
        nb = -(mu * f4 + f5)
        nc = -(mu * f6 + f7)
        plus = r + kl
        minus = r - kl
        if abs(plus) >= abs(minus):
            x0, x1, z0, z1 = nb, plus, nc, plus
        else:
            x0, x1, z0, z1 = minus, nc, minus, nb
        # left rows: [z^T (mu + D~), z^T] / (z^T (2 mu + D~) x)   (scaled units)
        l0 = z0 * (mu + f0 + f2) + z1 * f6
        l1 = z0 * f4 + z1 * (mu + f0 - f2)
        norm = l0 * x0 + l1 * x1 + mu * (z0 * x0 + z1 * x1)
        modulus = abs(mu)
        if not (mu.imag >= _OSCILLATORY * modulus):
            return False, 0.0, packed
        if not ((abs(x0) + abs(x1)) * (abs(z0) + abs(z1)) * (1.0 + modulus * modulus)
                < _CONDITION_FAST * abs(norm)):
            return False, 0.0, packed
        if use_conservative and conservative[beam] and abs(mu.real) < 1e-9 * modulus:
            mu = complex(0.0, mu.imag)
        omega = complex(scales[k], 0.0)
        lam = mu * omega
        inv_norm = 1.0 / norm
        rates[beam, column] = lam
        neg_inv_rates[beam, column] = -1.0 / lam
        rate_abs = abs(lam)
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
    for beam in range(count):
        for o in range(2):
            for column in range(half):
                acc = 0j
                for i in range(size):
                    acc += tip_output[o, i] * vectors[beam, i, column]
                tip_vectors[beam, o, column] = acc
    return True, min_rate, packed


_UNIFORM_MIN = 8          # offsets from which a (to rounding) uniform set uses the two-table exps


@numba.njit(cache=True)
def propagate_half(packed, min_rate, states, b, g, omega, phase0, duration, offsets, use_grid, first,
                   spacing, n_grid, regular_limit, carrier):
    """Harmonic-coefficient branch of ``propagation._propagate_half_numpy``.

    ``packed``: the operator as from :func:`closed_form_operator`. Samples at ``offsets``
    (K,), or on a grid (``use_grid``: offsets first + j spacing, j < n_grid; ``offsets``
    unused; the carrier is written to ``carrier`` (B, K)). Returns (ok, tips (B, K, 2),
    end states (B, s)); ok False, nothing computed, when
    min(|rate|, |i omega - rate|) * scale <= ``regular_limit`` (the caller then takes
    the exprel path of ``bank_modal``). Offsets uniform to rounding (|t_k - (t_0 + k d)|
    <= 2 eps max t) get their exponentials from two small tables, as a grid does.
    """
    count, half = packed.shape[0], packed.shape[2]
    size = states.shape[1]
    vectors = packed[:, :size]
    inverse_t = packed[:, size:2 * size]
    tip_vectors = packed[:, 2 * size:2 * size + 2]
    rates = packed[:, 2 * size + 2]
    neg_inv_rates = packed[:, 2 * size + 3]
    n_samples = n_grid if use_grid else offsets.shape[0]
    tips = np.empty((count, n_samples, 2))
    new_states = np.empty((count, size))
    if use_grid:
        scale = duration
        if n_grid:
            last = first + spacing * (n_grid - 1)
            if last > scale:
                scale = last
        elif scale < 0.0:
            scale = 0.0
    else:
        top = 0.0
        for k in range(n_samples):
            if offsets[k] > top:
                top = offsets[k]
        scale = duration if duration >= top else top
    low = min_rate
    for beam in range(count):
        spin = complex(0.0, omega[beam])
        for c in range(half):
            d = abs(spin - rates[beam, c])
            if d < low:
                low = d
    if low * scale <= regular_limit:
        return False, tips, new_states
    tabled = use_grid
    if not use_grid and n_samples >= _UNIFORM_MIN:
        first = offsets[0]
        spacing = (offsets[n_samples - 1] - first) / (n_samples - 1)
        tolerance = 2.0 * 2.220446049250313e-16 * top
        tabled = spacing > 0.0
        for k in range(n_samples):
            if not abs(offsets[k] - (first + spacing * k)) <= tolerance:
                tabled = False
                break
    width = half + 1
    ext = np.empty(width, dtype=np.complex128)
    coef = np.empty((width, 2), dtype=np.complex128)
    end = np.empty(half, dtype=np.complex128)
    inner = 1
    outer = 0
    if tabled:
        if n_samples > 1:
            inner = _isqrt(n_samples - 1) + 1
        outer = -(-n_samples // inner)
    near = np.empty((inner, width), dtype=np.complex128)
    near0 = np.empty((inner, width), dtype=np.complex128)
    near1 = np.empty((inner, width), dtype=np.complex128)
    far = np.empty((outer, width), dtype=np.complex128)
    stride = spacing * inner
    for beam in range(count):
        spin = complex(0.0, omega[beam])
        rot = cmath.exp(complex(0.0, phase0[beam]))
        turn = cmath.exp(spin * duration)
        tf0 = 0j
        tf1 = 0j
        tp0 = 0j
        tp1 = 0j
        tn0 = 0j
        tn1 = 0j
        for c in range(half):
            eta0 = 0j
            beta = 0j
            gamma = 0j
            for i in range(size):
                w = inverse_t[beam, i, c]
                eta0 += states[beam, i] * w
                beta += b[beam, i] * w
                gamma += g[beam, i] * w
            lam = rates[beam, c]
            cc = beta * neg_inv_rates[beam, c]
            gamma_half = -0.5j * gamma
            p = gamma_half * rot / (spin - lam)
            n = gamma_half / rot / (spin + lam)
            a = eta0 - cc
            a -= p
            a -= n
            end[c] = cmath.exp(lam * duration) * a + cc + p * turn + n / turn
            w0 = tip_vectors[beam, 0, c]
            w1 = tip_vectors[beam, 1, c]
            tf0 += w0 * cc
            tf1 += w1 * cc
            tp0 += w0 * p
            tp1 += w1 * p
            tn0 += w0 * n
            tn1 += w1 * n
            coef[c, 0] = w0 * a
            coef[c, 1] = w1 * a
            ext[c] = lam
        coef[half, 0] = tp0 + tn0.conjugate()
        coef[half, 1] = tp1 + tn1.conjugate()
        ext[half] = spin
        forced0 = tf0.real
        forced1 = tf1.real
        if tabled:
            # exp(r (first + j spacing)) = near[j mod inner] far[j // inner] (as _grid_exp),
            # both tables by short product recurrences (<= ~sqrt(K) factors: rounding of
            # order sqrt(K) eps, below the eps |r tau| of the exponentials themselves);
            # near carries the tip coefficients already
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
            for k in range(n_samples):
                jo = k // inner
                ji = k - jo * inner
                s0 = 0.0
                s1 = 0.0
                for c in range(width):
                    f = far[jo, c]
                    s0 += (f * near0[ji, c]).real
                    s1 += (f * near1[ji, c]).real
                if use_grid:
                    carrier[beam, k] = rot * (far[jo, half] * near[ji, half])
                tips[beam, k, 0] = 2.0 * (s0 + forced0)
                tips[beam, k, 1] = 2.0 * (s1 + forced1)
        else:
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
        for i in range(size):
            acc = 0.0
            for c in range(half):
                acc += (vectors[beam, i, c] * end[c]).real
            new_states[beam, i] = 2.0 * acc
    return True, tips, new_states
