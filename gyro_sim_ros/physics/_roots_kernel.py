"""Numba kernel of the closed form's roots: the fixed-point iteration over all lanes at once.

``kernels.closed_form_into`` solves each lane's (beam, block, branch) upper-half-plane root
by the fixed point of ``closed_form.py`` (mu = -dbar/2 + i sqrt(base - e sqrt(q(mu)))),
~ 2 complex square roots per lane and iteration: a latency-bound chain of square roots and
divisions per lane. :func:`roots_lanes` runs the lanes as vectors (AVX2: 4 lanes a
register) in short loops, so that the lanes' vectors overlap in the CPU: each step of
:func:`csqrt` and of ``_hypot_kernel.hypot`` is one loop over the lanes, both arms of its
``if`` computed and one selected. The operations of every lane are those of the scalar
:func:`roots_scalar` (:func:`csqrt`, complex products written out as numba computes them,
zero imaginary parts included), so the roots are the same bits; lanes outside the common
case of ``hypot`` (huge, tiny, non-finite) are counted and the caller then takes
:func:`roots_scalar` for the whole call.

The lane arrays are 1-d rows of one C array (a 2-d view there stops the vectorizer), their
length a multiple of :data:`LANE_BLOCK` (LLVM's vector loop takes 8 lanes a pass: a
remainder would run scalar), the padding lanes copies of real ones (they change no max).
"""

from __future__ import annotations

import cmath
import math
import os

import numba

from gyro_sim_ros.physics._hypot_kernel import cabs, hypot, hypot_lanes
from gyro_sim_ros.physics.backend import cached_dispatchers, refresh_stale_caches

LANE_BLOCK = 8            # lanes padded to a multiple of this (vector width 4 x LLVM's interleave 2)


@numba.njit(cache=True)
def csqrt(z):
    """Principal complex square root (C99 csqrt for finite z; numba's cmath.sqrt is slow)."""
    x = z.real
    y = z.imag
    if x == 0.0 and y == 0.0:
        return complex(0.0, y)
    if not (abs(x) < 1e300 and abs(y) < 1e300):
        return cmath.sqrt(z)               # inf, nan, or near overflow
    t = math.sqrt(0.5 * (abs(x) + hypot(x, y)))
    if x >= 0.0:
        return complex(t, 0.5 * (y / t))
    return complex(0.5 * (abs(y) / t), math.copysign(t, y))


@numba.njit(cache=True, inline="always", error_model="numpy")
def csqrt_lanes(x, y, re, im, lanes):
    """(re, im)[:lanes] = :func:`csqrt` (x + i y) lane by lane, without branches.

    Returns the count of lanes outside ``hypot``'s common case (their values garbage; in
    the common case |x|, |y| < 1e300, so csqrt's cmath branch is never needed). 0.5 |y| / t
    is taken as 0.5 |y / t|: the same bits (division is exact in sign).
    """
    irregular = hypot_lanes(x, y, re, lanes)
    for lane in range(lanes):
        im[lane] = math.sqrt(0.5 * (abs(x[lane]) + re[lane]))
    for lane in range(lanes):
        xl = x[lane]
        yl = y[lane]
        t = im[lane]
        ratio = yl / t
        if xl >= 0.0:
            a = t
            b = 0.5 * ratio
        else:
            a = 0.5 * abs(ratio)
            b = math.copysign(t, yl)
        zero = (xl == 0.0) & (yl == 0.0)
        re[lane] = 0.0 if zero else a
        im[lane] = yl if zero else b
    return irregular


@numba.njit(cache=True, error_model="numpy")
def roots_lanes(q2, q1, q0, shift, base, sign, mu_re, mu_im, r_re, r_im, dist_before, dist_last, scratch,
                iterations, warm):
    """Run the fixed-point iteration of ``kernels.closed_form_into`` over all lanes, vectorized.

    Lane arrays (L,): ``q2, q1, q0`` of q(mu), ``shift`` = -dbar / 2, ``base``, ``sign``
    (the branch e = +-1); ``warm``: start from the roots in (``mu_re``, ``mu_im``), else from
    -dbar / 2 + i sqrt(base); writes the roots (``mu_re``, ``mu_im``), the last e sqrt(q(mu))
    (``r_re``, ``r_im``) and |new - old| of the last two iterations (``dist_before``,
    ``dist_last``); ``scratch`` 4 rows (L,). Returns False when a lane left the common case
    (the outputs are then garbage: use :func:`roots_scalar`).
    """
    lanes = q2.shape[0]
    xr, xi, sr, si = scratch[0], scratch[1], scratch[2], scratch[3]
    irregular = 0
    if not warm:
        for lane in range(lanes):
            xr[lane] = base[lane]
            xi[lane] = 0.0
        irregular = csqrt_lanes(xr, xi, sr, si, lanes)
        for lane in range(lanes):                  # 1j * s + shift
            mu_re[lane] = (0.0 * sr[lane] - 1.0 * si[lane]) + shift[lane]
            mu_im[lane] = (0.0 * si[lane] + 1.0 * sr[lane]) + 0.0
    for iteration in range(iterations):
        for lane in range(lanes):                  # (q2 mu + q1) mu + q0
            mr = mu_re[lane]
            mi = mu_im[lane]
            pr = (q2[lane] * mr - 0.0 * mi) + q1[lane]
            pi = (q2[lane] * mi + 0.0 * mr) + 0.0
            xr[lane] = (pr * mr - pi * mi) + q0[lane]
            xi[lane] = (pr * mi + pi * mr) + 0.0
        irregular += csqrt_lanes(xr, xi, sr, si, lanes)
        for lane in range(lanes):                  # r = e sqrt(q); base - r
            e = sign[lane]
            rr = sr[lane] * e - si[lane] * 0.0
            ri = sr[lane] * 0.0 + si[lane] * e
            r_re[lane] = rr
            r_im[lane] = ri
            xr[lane] = base[lane] - rr
            xi[lane] = 0.0 - ri
        irregular += csqrt_lanes(xr, xi, sr, si, lanes)
        for lane in range(lanes):                  # new = 1j * sqrt(base - r) + shift; new - mu
            new_re = (0.0 * sr[lane] - 1.0 * si[lane]) + shift[lane]
            new_im = (0.0 * si[lane] + 1.0 * sr[lane]) + 0.0
            xr[lane] = new_re - mu_re[lane]
            xi[lane] = new_im - mu_im[lane]
            mu_re[lane] = new_re
            mu_im[lane] = new_im
        if iteration == iterations - 2:
            irregular += hypot_lanes(xr, xi, dist_before, lanes)
        elif iteration == iterations - 1:
            irregular += hypot_lanes(xr, xi, dist_last, lanes)
    return irregular == 0


@numba.njit(cache=True)
def roots_scalar(q2, q1, q0, shift, base, sign, mu_re, mu_im, r_re, r_im, dist_before, dist_last, iterations,
                 warm):
    """:func:`roots_lanes` lane by lane in complex arithmetic (any argument; the reference)."""
    lanes = q2.shape[0]
    for lane in range(lanes):
        if not warm:
            mu = 1j * csqrt(complex(base[lane], 0.0)) + complex(shift[lane], 0.0)
            mu_re[lane] = mu.real
            mu_im[lane] = mu.imag
    for iteration in range(iterations):
        for lane in range(lanes):
            mu = complex(mu_re[lane], mu_im[lane])
            q = (complex(q2[lane], 0.0) * mu + complex(q1[lane], 0.0)) * mu + complex(q0[lane], 0.0)
            r = csqrt(q) * sign[lane]
            new = 1j * csqrt(complex(base[lane], 0.0) - r) + complex(shift[lane], 0.0)
            if iteration == iterations - 2:
                dist_before[lane] = cabs(new - mu)
            elif iteration == iterations - 1:
                dist_last[lane] = cabs(new - mu)
            mu_re[lane] = new.real
            mu_im[lane] = new.imag
            r_re[lane] = r.real
            r_im[lane] = r.imag


# numba's cache does not follow the code taken from other files (see backend.refresh_stale_caches)
refresh_stale_caches(__name__.rsplit(".", 1)[-1], cached_dispatchers(globals()),
                     [os.path.join(os.path.dirname(__file__), "_hypot_kernel.py")])
