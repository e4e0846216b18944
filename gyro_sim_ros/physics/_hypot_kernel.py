"""Numba kernel helpers: |z| of a complex number and hypot(x, y), inlined, the same bits as glibc's.

Numba's ``abs(complex)`` and ``math.hypot`` call libm's ``hypot``: an opaque function call,
~300 of them per triad sub-step (the closed-form operator's fixed-point square roots and its
tests, the propagation's resonance test, the electronics' phasor moduli). :func:`hypot` is
glibc's algorithm (``sysdeps/ieee754/dbl-64/e_hypot.c``, glibc >= 2.35, the build without
FMA that x86-64's libm uses): the correctly rounded sqrt(ax^2 + ay^2) followed by one
Newton correction from the exact residual, written out so that LLVM keeps it inline and
independent lanes overlap. Only its common case is written here; huge, tiny and
non-finite arguments take the libm call (``math.hypot``), so the result is libm's bit for bit
(test_hypot_kernel.py compares the two on millions of arguments of every magnitude).
"""

from __future__ import annotations

import math

import numba

# inline only well inside glibc's unscaled range (its LARGE_VAL 2^511, TINY_VAL 2^-511): near
# those bounds its residual terms underflow or it scales, so those arguments go to libm
_LARGE = 2.0 ** 400
_TINY = 2.0 ** -400
_EPS = 2.0 ** -54          # glibc's EPS: ay <= ax EPS gives ax + ay


@numba.njit(cache=True, inline="always")
def hypot(x, y):
    """sqrt(x^2 + y^2) as glibc's ``hypot`` (its common case inline, the rest through libm)."""
    ax = abs(x)
    ay = abs(y)
    if ax < ay:
        ax, ay = ay, ax
    if not (ax <= _LARGE and ay >= _TINY):      # huge, tiny, inf or NaN: libm's scaling
        if ay == 0.0 and ax <= _LARGE:
            return ax                           # libm's tiny branch: ax + 0
        return math.hypot(x, y)
    if ay <= ax * _EPS:
        return ax + ay
    h = math.sqrt(ax * ax + ay * ay)
    if h <= 2.0 * ay:
        delta = h - ay
        t1 = ax * (2.0 * delta - ax)
        t2 = (delta - 2.0 * (ax - ay)) * delta
    else:
        delta = h - ax
        t1 = 2.0 * delta * (ax - 2.0 * ay)
        t2 = (4.0 * delta - ay) * ay + delta * delta
    return h - (t1 + t2) / (2.0 * h)


@numba.njit(cache=True, inline="always")
def cabs(z):
    """|z| of a complex z: :func:`hypot` of its parts (numba's ``abs(z)``, the same bits)."""
    return hypot(z.real, z.imag)


@numba.njit(cache=True, inline="always", error_model="numpy")
def hypot_lanes(x, y, out, lanes):
    """out[:lanes] = :func:`hypot` (x, y) lane by lane, its common case without branches.

    Both arms of each ``if`` of :func:`hypot` are computed with the same operations and one
    is selected, so LLVM vectorizes the lane loops (two: a loop holding one long-latency
    operation lets the lanes' vectors overlap). Lanes outside that common case (huge, tiny
    or non-finite) are redone by :func:`hypot` (libm's scaling), so ``out`` is always
    :func:`hypot`'s; returns their count. Compile into an ``error_model="numpy"`` caller:
    with Python's error model each division carries a zero test, which stops the vectorizer.
    """
    irregular = 0
    for lane in range(lanes):
        ax = abs(x[lane])
        ay = abs(y[lane])
        hi = ay if ax < ay else ax
        lo = ax if ax < ay else ay
        common = (hi <= _LARGE) & ((lo >= _TINY) | (lo == 0.0))    # lo == 0: hypot's ax + 0, as ax + lo
        irregular += 0 if common else 1
        out[lane] = math.sqrt(hi * hi + lo * lo)
    for lane in range(lanes):
        ax = abs(x[lane])
        ay = abs(y[lane])
        hi = ay if ax < ay else ax
        lo = ax if ax < ay else ay
        h = out[lane]
        close = h <= 2.0 * lo
        delta = h - (lo if close else hi)
        t1 = hi * (2.0 * delta - hi) if close else 2.0 * delta * (hi - 2.0 * lo)
        t2 = (delta - 2.0 * (hi - lo)) * delta if close else (4.0 * delta - lo) * lo + delta * delta
        corrected = h - (t1 + t2) / (2.0 * h)
        out[lane] = hi + lo if lo <= hi * _EPS else corrected
    if irregular:
        for lane in range(lanes):
            ax = abs(x[lane])
            ay = abs(y[lane])
            hi = ay if ax < ay else ax
            lo = ax if ax < ay else ay
            if not (hi <= _LARGE and (lo >= _TINY or lo == 0.0)):
                out[lane] = hypot(x[lane], y[lane])
    return irregular
