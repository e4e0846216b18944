"""Numba kernels of the streaming sensor path (the ``"numba"`` backend): one call per sub-step of ``SensorChain``.

:func:`chain_substep` does a whole chain sub-step (``_reference_step.ReferenceStep.substep``,
the numpy reference) in one call: the drive and
thermomechanical tip forces, the engine step (``physics.kernels.bank_advance``: feature
rows, closed-form operator, propagation on the raw-sample grid), the NCO phase, the
per-sample work (pick-off noise add, ADC clip and quantisation, I/Q demodulation products,
the SOS low-passes with state carried in place, the per-window deflection max and clip
flags, the phasors at the ODR samples) and the AGC / PLL / drive_ready update of
``drive_loop.update_drive_loops``. :func:`triad_substep` adds, for ``GyroTriad.update``, the
beam inputs of the IMU motion before it and the readings after it (calibration, bias
terms, clipping, flags, counters). State lives in arrays updated in place, outputs go
to arrays the caller made: no array is boxed on the way back.

The random draws are the numpy path's: the kernels draw them from the same Generator's
bit generator (``_normal_kernel.standard_normal_into``: numpy's ziggurat on numpy's PCG64
stepped in registers, or on any other bit generator's own C functions; the same numbers in
the same order, and the Generator's state moves on as if numpy had drawn them; not
thread-safe against other users of that Generator, as the chain owns it). The arithmetic is
the same, element by element, as the numpy path, so results differ from it by rounding only (the
low-pass is the direct-form-II-transposed recursion of ``scipy.signal.sosfilt``). Where
numpy's compiled loops fuse a multiply-add (its SIMD complex product; OpenBLAS's 3 x 3
products of the beam inputs) the kernels do the same fused operations (:func:`_fma`), so
on this kind of machine (x86-64 with FMA) the two agree bit for bit there too. When the
engine step needs the numpy code (springs, a step the closed form rejects; near-resonant
steps stay in the kernel, in the exprel form) :func:`chain_substep` returns S_ENGINE
before changing any state but the draws; the caller (``_chain_kernel.ChainKernel``) runs
the numpy engine step and calls again with ``engine_done``. The arrays' rows, parameter
entries and result bits are those of ``_kernel_layout.py``, which the Python side imports too.

The chain's ``backend="numba"`` selects these kernels; this module, and numba, are imported
on the first sub-step, not with the package; ``cache=True`` compiles in the first process and
later ones load the machine code from ``__pycache__``. Numba's cache does not follow calls into
other files: it is flushed at import when one of the files compiled in (sensor/_normal_kernel.py,
physics/kernels.py, physics/closed_form.py, physics/_exprel_kernel.py, physics/_harmonic_kernel.py,
physics/_modal_kernel.py, physics/_hypot_kernel.py, physics/_roots_kernel.py, sensor/_kernel_layout.py)
changed (``backend.refresh_stale_caches``).
"""

from __future__ import annotations

import math
import os

import numba
import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

from gyro_sim_ros.physics._hypot_kernel import cabs
from gyro_sim_ros.physics.backend import cached_dispatchers, refresh_stale_caches
from gyro_sim_ros.physics.kernels import BANK_OK, OP_CACHED, bank_advance
from gyro_sim_ros.sensor._kernel_layout import (
    B_LARGE,
    B_READY,
    B_SATURATED,
    BIAS_GM,
    BIAS_TURN_ON,
    BIAS_WALK,
    C_ADC_CLIPS,
    C_LARGE,
    C_NOT_READY,
    C_SATURATIONS,
    D_AGC,
    D_FORCE,
    D_LAST,
    D_OMEGA,
    D_PENDING_DEFL,
    D_PHASE,
    D_PLL,
    D_ROWS,
    D_THETA,
    F_PENDING_CLIP,
    F_READY,
    G_NEXT_UINT64,
    L_BITGEN,
    L_BLOCK_INDEX,
    L_BLOCKS,
    L_COLS,
    L_COUNT,
    L_DRIVE,
    L_DRIVE_SECTIONS,
    L_INFO,
    L_KEY,
    L_MATRIX,
    L_PACKED,
    L_PARAMS,
    L_RUN,
    L_SCALES,
    L_SENSE_SECTIONS,
    L_SIZE,
    L_SOS_DRIVE,
    L_SOS_SENSE,
    L_STATES,
    L_TIP,
    L_Z_STATE,
    L_ZI_DRIVE,
    L_ZI_SENSE,
    N_BITGEN,
    N_COUNTS,
    N_PARAMS,
    N_TRIAD_PARAMS,
    O_DRIVE_AMP,
    O_IN_PHASE,
    O_QUADRATURE,
    O_RATE,
    O_SENSE_AMP,
    O_TRUE_RATE,
    P_AGC_KI,
    P_AGC_KP,
    P_CLOSED,
    P_FORCE_NOMINAL,
    P_FS2,
    P_FS3,
    P_LENGTH,
    P_LSB2,
    P_LSB3,
    P_N_COEFFS,
    P_ODR_PERIOD,
    P_OMEGA_NOMINAL,
    P_ORIGIN,
    P_PLL_KI,
    P_PLL_KP,
    P_PSD2,
    P_PSD3,
    P_PULL,
    P_QUANTISE,
    P_RAW_RATE,
    P_READY_COUNT,
    P_REGULAR,
    P_SETPOINT,
    P_SIGMA,
    P_SPACING,
    P_THERMAL,
    P_TOL_A,
    P_TOL_P,
    P_U_MAX,
    P_UNDAMPED,
    R_K_SHIFT,
    R_ODR_SHIFT,
    RB_CLIP,
    RB_READY,
    RF_DEFL,
    RF_DRIVE_AMP,
    RF_SENSE_AMP,
    S_CAPACITY,
    S_COUNTS,
    S_ENGINE,
    S_MASK,
    S_WARN,
    T_BIAS_ACTIVE,
    T_DEFL_LIMIT,
    T_GM_SCALE,
    T_LIMIT,
    T_PHI,
    T_ROT_IM,
    T_ROT_RE,
    T_SF,
    T_WALK_SCALE,
    T_ZRO,
    TI_BITGEN,
    TI_INCR,
    TI_LEVER,
    X_DEFL,
    X_STAMP,
    X_WARN,
    Z_DRIVE,
    Z_REF,
    Z_SENSE,
)
from gyro_sim_ros.sensor._normal_kernel import standard_normal_into


@intrinsic
def _fma(typingctx, a, b, c):
    """Compute a * b + c rounded once (llvm.fma: the FMA instruction, or libm's correctly rounded fma)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        double = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [double], ir.FunctionType(double, [double] * 3))
        return builder.call(fn, args)

    return sig, codegen


@intrinsic
def _double_from_bits(typingctx, bits):
    """Return the float64 whose IEEE 754 bit pattern is the int64 ``bits`` (a bitcast)."""
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


@numba.njit(cache=True, inline="always")
def _cmul(x, y):
    """Multiply x * y as numpy's SIMD complex product: (fma(a, c, -(b d)), fma(a, d, b c))."""
    a = x.real
    b = x.imag
    c = y.real
    d = y.imag
    return complex(_fma(a, c, -(b * d)), _fma(a, d, b * c))


@numba.njit(cache=True, inline="always")
def _dot3(r0, r1, r2, x0, x1, x2):
    """Compute the 3-term dot product of numpy's (OpenBLAS) 3 x 3 gemv: fma(r2, x2, fma(r0, x0, r1 x1))."""
    return _fma(r2, x2, _fma(r0, x0, r1 * x1))


@numba.njit(cache=True)
def _sos_step(sos, zi, row, x):
    """One sample of the cascaded sections of ``sos`` on row ``row`` of the state ``zi``."""
    for s in range(sos.shape[0]):
        y = sos[s, 0] * x + zi[row, s, 0]
        zi[row, s, 0] = sos[s, 1] * x - sos[s, 4] * y + zi[row, s, 1]
        zi[row, s, 1] = sos[s, 2] * x - sos[s, 5] * y
        x = y
    return x




@numba.njit(cache=True, inline="always")
def _adc_code(value, lsb, inv_lsb):
    """Return rint(value / lsb), the ADC code, from the product with ``inv_lsb`` = 1 / lsb where that is exact.

    The product q = value inv_lsb is within 3 ulps (|q| 3.1e-16) of the rounded quotient; away
    from the half-integers by more than that, both round to the same integer, so the division
    (~4x a product's cost, one per raw sample and channel) is made only for the rare q within
    1e-15 |q| of a tie: the same code bit for bit, sign of zero included.
    """
    q = value * inv_lsb
    code = np.rint(q)
    if abs(abs(q - code) - 0.5) <= 1e-15 * abs(q):
        code = np.rint(value / lsb)
    return code


@numba.njit(cache=True, inline="always")
def _window_top(top, peak, length):
    """Return a window's max |u| / L: the larger of its start value ``top`` and ``peak`` / L.

    ``peak``: the max |u| of its samples (-1: none, NaN: some NaN). One division per window, not
    one per sample: the rounded division by L > 0 is monotone, so max(|u|) / L == max(|u| / L)
    bit for bit; a NaN anywhere gives NaN, as the running max of |u| / L did.
    """
    if peak >= 0.0 or peak != peak:
        p = peak / length
        if p > top or p != p:
            top = p
    return top


@numba.njit(cache=True, inline="always")
def _odr_ends(params, first_index, odr_index, n_odr, k, times, stamps):
    """Write the raw sample times and ODR stamps; return ends (n_odr + 1,): each row's last sample.

    Row r < n_odr: the instant t_o, the filtered value at the last raw sample <= t_o
    (searchsorted(t_o + 1e-12, side="right") - 1; -1: none); row n_odr: K - 1, the sub-step's end.
    """
    origin = params[P_ORIGIN]
    spacing = params[P_SPACING]
    for n in range(k):
        times[n] = origin + float(first_index + n) * spacing
    odr_period = params[P_ODR_PERIOD]
    ends = np.empty(n_odr + 1, dtype=np.int64)
    for r in range(n_odr):
        t_o = origin + float(odr_index + r) * odr_period
        stamps[r] = t_o
        bound = t_o + 1e-12
        lo = 0
        hi = k
        while lo < hi:
            mid = (lo + hi) // 2
            if bound < times[mid]:
                hi = mid
            else:
                lo = mid + 1
        ends[r] = lo - 1
    ends[n_odr] = k - 1
    return ends


@numba.njit(cache=True, inline="always")
def _adc_pass(params, values, noise, with_noise, measured, clipped, exact):
    """Return how many codes were near a tie; see :func:`_adc` (``exact``: ``_adc_code`` with its division).

    Element i of the flat (B K 2,) arrays is channel i % 2 (u2, u3) of its sample. Without
    ``exact`` the code is rint of the product with 1 / lsb and the near-tie test of
    ``_adc_code`` is only counted (the division would keep the loop scalar).
    """
    sigma = params[P_SIGMA]
    fs2 = params[P_FS2]
    fs3 = params[P_FS3]
    lsb2 = params[P_LSB2]
    lsb3 = params[P_LSB3]
    quantise = params[P_QUANTISE] != 0.0
    inv_lsb2 = 1.0 / lsb2 if quantise else 0.0
    inv_lsb3 = 1.0 / lsb3 if quantise else 0.0
    near_ties = 0                             # a count: an integer sum vectorises, a bool or did not
    for i in range(values.shape[0]):
        odd = (i & 1) != 0
        full_scale = fs3 if odd else fs2
        m = values[i]
        if with_noise:
            m = noise[i] * sigma + m
        over = abs(m) > full_scale
        clipped[i] = over
        rail = full_scale if m > 0.0 else -full_scale
        m = rail if over else m
        if quantise:
            lsb = lsb3 if odd else lsb2
            inv_lsb = inv_lsb3 if odd else inv_lsb2
            if exact:
                code = _adc_code(m, lsb, inv_lsb)
            else:
                q = m * inv_lsb
                code = np.rint(q)
                near_ties += 1 if abs(abs(q - code) - 0.5) <= 1e-15 * abs(q) else 0
            m = code * lsb
        measured[i] = m
    return near_ties


@numba.njit(cache=True)
def _adc_exact(params, values, noise, with_noise, measured, clipped):
    """Do :func:`_adc_pass` with ``_adc_code``'s division (the rare near-tie case).

    A function of its own: inlined next to the fast pass, it kept LLVM from vectorising that one.
    """
    _adc_pass(params, values, noise, with_noise, measured, clipped, True)


@numba.njit(cache=True)
def _adc(params, values, draws, noise_at, measured, clipped):
    """Pick-off noise, ADC clip and quantisation of every raw sample: ``measured``, ``clipped`` (B K 2,).

    ``values`` (B K 2,) the true tips, flat (C order of (B, K, 2)). The clip as selects (the rail
    where |m| > full scale; NaN passes), in a loop that vectorises; when some code was within
    ``_adc_code``'s 1e-15 of a tie (rare), the loop again with its division: the same values bit
    for bit.
    """
    size = values.shape[0]
    with_noise = noise_at >= 0
    noise = draws[noise_at:noise_at + size] if with_noise else values
    if _adc_pass(params, values, noise, with_noise, measured, clipped, False) > 0:
        _adc_exact(params, values, noise, with_noise, measured, clipped)


@numba.njit(cache=True)
def _lowpass_inputs(measured, carrier, lanes):
    """Write the I/Q demodulation products into ``lanes`` (K, W), beam b's six in columns 6b..6b+5.

    m2 2 sin, m2 2 cos, m3 2 sin, m3 2 cos (the four sense low-pass inputs), then m3 2 sin, m3 2 cos
    again (the two drive ones). Columns 6B..W-1 (padding) are not written.
    """
    for b in range(measured.shape[0]):
        x = lanes[:, 6 * b:6 * b + 6]
        for n in range(measured.shape[1]):
            c = carrier[b, n]
            s2 = 2.0 * c.imag
            c2 = 2.0 * c.real
            m2 = measured[b, n, 0]
            m3 = measured[b, n, 1]
            x[n, 0] = m2 * s2
            x[n, 1] = m2 * c2
            x[n, 2] = m3 * s2
            x[n, 3] = m3 * c2
            x[n, 4] = m3 * s2
            x[n, 5] = m3 * c2


@numba.njit(cache=True)
def _lowpass_single(sos_sense, zi_sense, sos_drive, zi_drive, lanes):
    """Run the one-section low-passes of all beams over ``lanes`` (K, W) (see :func:`_lowpass_inputs`), in place.

    ``_sos_step``'s recursion, the same operations, one lane per filter: the 6 B chains advance
    together sample by sample, in a loop over the lanes that vectorises (one beam's six chains
    alone keep the scalar FP units busy); the padding lanes get zeros. The filter states
    (``zi_sense``, ``zi_drive``) are updated in place.
    """
    count = zi_drive.shape[0] // 2
    width = lanes.shape[1]
    lanes[:, 6 * count:] = 0.0
    coef = np.zeros((5, width))               # two arrays, not views of one: measured faster
    state = np.zeros((2, width))
    for b in range(count):
        for c in range(6):
            sos = sos_sense if c < 4 else sos_drive
            zi = zi_sense if c < 4 else zi_drive
            row = (c if c < 4 else c - 4) * count + b
            j = 6 * b + c
            coef[0, j] = sos[0, 0]                 # b0, b1, b2, a1, a2
            coef[1, j] = sos[0, 1]
            coef[2, j] = sos[0, 2]
            coef[3, j] = sos[0, 4]
            coef[4, j] = sos[0, 5]
            state[0, j] = zi[row, 0, 0]
            state[1, j] = zi[row, 0, 1]
    b0 = coef[0]
    b1 = coef[1]
    b2 = coef[2]
    a1 = coef[3]
    a2 = coef[4]
    p = state[0]
    q = state[1]
    for n in range(lanes.shape[0]):
        x = lanes[n]
        for j in range(width):
            v = x[j]
            y = b0[j] * v + p[j]
            p[j] = b1[j] * v - a1[j] * y + q[j]
            q[j] = b2[j] * v - a2[j] * y
            x[j] = y
    for b in range(count):
        for c in range(6):
            zi = zi_sense if c < 4 else zi_drive
            row = (c if c < 4 else c - 4) * count + b
            zi[row, 0, 0] = p[6 * b + c]
            zi[row, 0, 1] = q[6 * b + c]


@numba.njit(cache=True)
def _lowpass_sections(sos_sense, zi_sense, sos_drive, zi_drive, lanes):
    """:func:`_lowpass_single` for any number of sections (``_sos_step``, the states in place)."""
    count = zi_drive.shape[0] // 2
    for n in range(lanes.shape[0]):
        for b in range(count):
            for c in range(6):
                if c < 4:
                    lanes[n, 6 * b + c] = _sos_step(sos_sense, zi_sense, c * count + b, lanes[n, 6 * b + c])
                else:
                    lanes[n, 6 * b + c] = _sos_step(sos_drive, zi_drive, (c - 4) * count + b, lanes[n, 6 * b + c])


@numba.njit(cache=True, inline="always")
def _window_peak(tips, beam, bits, start, stop):
    """Return the max over samples start..stop-1 of beam ``beam`` of max(|u2|, |u3|) (-1: none; NaN: some NaN).

    ``tips`` (B, K, 2) the tips, ``bits`` (B K 2,) their flat int64 view. For non-negative doubles the bit
    patterns order as the values, and |u|'s is u's with the sign bit cleared: the max of those
    (an integer reduction, which vectorises) is the max |u| exactly. A NaN's pattern is above
    +inf's: then the running max of the samples in order, NaN sticky (the last NaN met is kept).
    """
    at = 2 * tips.shape[1] * beam
    window = bits[at + 2 * start:at + 2 * stop]    # indices from 0: no wraparound selects, the loop vectorises
    top_bits = -1
    for i in range(window.shape[0]):
        v = window[i] & 0x7FFFFFFFFFFFFFFF
        top_bits = v if v > top_bits else top_bits
    if top_bits < 0:
        return -1.0
    if top_bits <= 0x7FF0000000000000:
        return _double_from_bits(top_bits)
    peak = -1.0
    for n in range(start, stop):
        a2 = abs(tips[beam, n, 0])
        a3 = abs(tips[beam, n, 1])
        a = a2 if a2 >= a3 or a2 != a2 else a3      # max, NaN-propagating
        if a > peak or a != a:
            peak = a
    return peak


@numba.njit(cache=True)
def _sample_work(params, first_index, odr_index, n_odr, tips, draws, noise_at, carrier, sos_sense,
                 zi_sense, sos_drive, zi_drive, z_state, drive, flags, times, measured, stamps, rows_f,
                 rows_c, rows_b):
    """Do steps 2.-3. of a chain sub-step and its ODR outputs (K >= 0 samples).

    ``tips`` (B, K, 2) true tip displacements; pick-off draws at ``draws[noise_at:]``
    ((B, K, 2) in C order; ``noise_at`` < 0: no pick-off noise); ``carrier`` (B, K)
    exp(i theta) of the NCO; ``zi_sense`` (4B, n, 2), ``zi_drive`` (2B, n, 2) low-pass
    states, ``z_state`` (3, B) [z_sense, z_drive, z_ref], the pending window state in
    ``drive[D_PENDING_DEFL]`` and ``flags[F_PENDING_CLIP]``: all updated in place.
    Writes ``times`` (K,), ``measured`` (B, K, 2) and, per ODR instant r < ``n_odr``,
    ``stamps[r]``, ``rows_c[r]`` = z_rel, ``rows_f[r]`` (RF_* rows), ``rows_b[r]`` (RB_*).

    In passes over all beams and samples, each the same operations per element as the plain
    sample-by-sample loop (bit for bit; ``test_sensor_kernels.py`` compares the two): the
    per-sample work with no recurrence (:func:`_adc`, vectorised; :func:`_lowpass_inputs`), the
    low-pass recursions of all beams together (:func:`_lowpass_single`, vectorised over the
    filters), then per beam and row the window's max |u| / L and clip flag (vectorised
    reductions) and the phasors at the row's sample. ``tips``, ``draws`` and ``measured``
    are C-contiguous (they are flattened and viewed as int64 here).
    """
    count = tips.shape[0]
    k = tips.shape[1]
    length = params[P_LENGTH]
    ends = _odr_ends(params, first_index, odr_index, n_odr, k, times, stamps)
    size = 2 * count * k
    flat_tips = tips.reshape(size)            # flat once: a reshape per beam and window cost ~25 ns each
    clipped = np.empty(size, dtype=np.uint8)
    _adc(params, flat_tips, draws, noise_at, measured.reshape(size), clipped)
    # the low-pass lanes: 6 per beam, padded to a multiple of 4 and at least 20 (below ~20 lanes
    # LLVM keeps the lane loop scalar: its runtime alias checks would not pay)
    width = max(20, (6 * count + 3) // 4 * 4)
    lanes = np.empty((k, width))
    _lowpass_inputs(measured, carrier, lanes)
    if sos_sense.shape[0] == 1 and sos_drive.shape[0] == 1:
        _lowpass_single(sos_sense, zi_sense, sos_drive, zi_drive, lanes)
    else:
        _lowpass_sections(sos_sense, zi_sense, sos_drive, zi_drive, lanes)
    # rows r < n_odr: the instants (window [stop_{r-1}, stop_r), stop_r = ends[r] + 1, phasors at
    # sample ends[r]); row n_odr: the end of the sub-step (window up to K, phasors at K - 1)
    bits = flat_tips.view(np.int64)
    for b in range(count):
        at = 2 * k * b                        # the beam's first element in the flat arrays
        start = 0
        top = drive[D_PENDING_DEFL, b]        # the pending state opens window 0
        hit = flags[F_PENDING_CLIP, b]
        for r in range(n_odr + 1):
            stop = ends[r] + 1
            top = _window_top(top, _window_peak(tips, b, bits, start, stop), length)
            window = clipped[at + 2 * start:at + 2 * stop]
            clips = 0
            for i in range(window.shape[0]):
                clips += window[i]
            hit |= clips > 0
            j = ends[r]
            if j >= 0:
                zs = complex(lanes[j, 6 * b], lanes[j, 6 * b + 1])
                zr = complex(lanes[j, 6 * b + 2], lanes[j, 6 * b + 3])
                zd = complex(lanes[j, 6 * b + 4], lanes[j, 6 * b + 5])
            else:
                zs = z_state[Z_SENSE, b]
                zd = z_state[Z_DRIVE, b]
                zr = z_state[Z_REF, b]
            if r < n_odr:
                amp_r = cabs(zr)
                ref = zr.conjugate() / complex(amp_r if amp_r > 0 else 1.0, 0.0)
                rows_c[r, b] = zs * ref
                rows_f[r, RF_DRIVE_AMP, b] = cabs(zd)
                rows_f[r, RF_SENSE_AMP, b] = cabs(zs)
                rows_f[r, RF_DEFL, b] = top
                rows_b[r, RB_READY, b] = flags[F_READY, b]
                rows_b[r, RB_CLIP, b] = hit
            else:
                z_state[Z_SENSE, b] = zs
                z_state[Z_DRIVE, b] = zd
                z_state[Z_REF, b] = zr
                drive[D_PENDING_DEFL, b] = top
                flags[F_PENDING_CLIP, b] = hit
            start = stop
            top = 0.0
            hit = False


@numba.njit(cache=True, inline="always")
def _drive_loop(params, h, z_drive, drive, run, flags):
    """``drive_loop.update_drive_loops`` (AGC + PLL, drive_ready), beam by beam, same operations.

    ``z_drive`` (B,) the drive phasors at the end of the sub-step; ``drive`` (D_ROWS, B),
    ``run`` (B,) ready run lengths and ``flags[F_READY]`` updated in place (each beam's old
    values read before its new ones are written).
    """
    count = z_drive.shape[0]
    pi = math.pi
    half_pi = 0.5 * pi
    two_pi = 2.0 * math.pi
    closed = params[P_CLOSED] != 0.0
    setpoint = params[P_SETPOINT]
    regulate = closed and h > 0
    agc_ki = params[P_AGC_KI]
    agc_kp = params[P_AGC_KP]
    pll_ki = params[P_PLL_KI]
    pll_kp = params[P_PLL_KP]
    u_max = params[P_U_MAX]
    force_nominal = params[P_FORCE_NOMINAL]
    omega_nominal = params[P_OMEGA_NOMINAL]
    pull = params[P_PULL]
    usable_level = 0.01 * setpoint
    ready_count = params[P_READY_COUNT]
    for i in range(count):                    # the beams are independent: one pass, no amplitude array
        zd = z_drive[i]
        a = cabs(zd)
        drive[D_PHASE, i] = (math.atan2(zd.imag, zd.real) + half_pi + pi) % two_pi - pi
        if regulate:
            # AGC: relative force u = F / F_nominal, PI with anti-windup (clamping)
            error = (setpoint - a) / setpoint
            integral = drive[D_AGC, i] + agc_ki * error * h
            u = agc_kp * error + integral
            if not ((u > u_max) | (u < 0.0)):
                drive[D_AGC, i] = integral
            drive[D_FORCE, i] = (0.0 if u < 0.0 else (u_max if u > u_max else u)) * force_nominal
            # PLL: PI on the phase error, gated until the pick-off amplitude is usable
            e = drive[D_PHASE, i] if a > usable_level else 0.0
            p = drive[D_PLL, i] + pll_ki * e * h
            p = -pull if p < -pull else (pull if p > pull else p)
            drive[D_PLL, i] = p
            q = pll_kp * e + p
            drive[D_OMEGA, i] = omega_nominal + (-pull if q < -pull else (pull if q > pull else q))
        if closed:
            ok = (abs(a / setpoint - 1.0) < params[P_TOL_A]) and (abs(drive[D_PHASE, i]) < params[P_TOL_P])
        else:
            # open loop: the amplitude is not regulated; ready once it has settled
            floor = 1e-30 if 1e-30 > a else a          # Python max(a, 1e-30)
            change = abs(a - drive[D_LAST, i]) / floor
            ok = change < 1e-4 and a > 0.0
        run[i] = run[i] + 1 if ok else 0
        flags[F_READY, i] = run[i] >= ready_count
        drive[D_LAST, i] = a




@numba.njit(cache=True)
def _chain_arrays(arena_f, arena_c, arena_i):
    """Return the chain's arrays as views of its arenas (see the L_* layout)."""
    count = arena_i[L_COUNT]
    cols = arena_i[L_COLS]
    n_blocks = arena_i[L_BLOCKS]
    size = arena_i[L_SIZE]
    ns = arena_i[L_SENSE_SECTIONS]
    nd = arena_i[L_DRIVE_SECTIONS]
    at = arena_i[L_PARAMS]
    params = arena_f[at:at + N_PARAMS]
    at = arena_i[L_MATRIX]
    matrix = arena_f[at:at + 19 * cols].reshape((19, cols))
    at = arena_i[L_SCALES]
    scales = arena_f[at:at + n_blocks]
    at = arena_i[L_TIP]
    tip_output = arena_f[at:at + 2 * size].reshape((2, size))
    at = arena_i[L_SOS_SENSE]
    sos_sense = arena_f[at:at + 6 * ns].reshape((ns, 6))
    at = arena_i[L_SOS_DRIVE]
    sos_drive = arena_f[at:at + 6 * nd].reshape((nd, 6))
    at = arena_i[L_KEY]
    key = arena_f[at:at + 8 * count].reshape((count, 8))
    at = arena_i[L_INFO]
    info = arena_f[at:at + 2]
    at = arena_i[L_STATES]
    states = arena_f[at:at + count * size].reshape((count, size))
    at = arena_i[L_DRIVE]
    drive = arena_f[at:at + D_ROWS * count].reshape((D_ROWS, count))
    at = arena_i[L_ZI_SENSE]
    zi_sense = arena_f[at:at + 8 * count * ns].reshape((4 * count, ns, 2))
    at = arena_i[L_ZI_DRIVE]
    zi_drive = arena_f[at:at + 4 * count * nd].reshape((2 * count, nd, 2))
    at = arena_i[L_PACKED]
    packed = arena_c[at:at + count * (2 * size + 4) * (size // 2)].reshape((count, 2 * size + 4, size // 2))
    at = arena_i[L_Z_STATE]
    z_state = arena_c[at:at + 3 * count].reshape((3, count))
    at = arena_i[L_BLOCK_INDEX]
    blocks = arena_i[at:at + 4 * n_blocks].reshape((n_blocks, 4))
    at = arena_i[L_RUN]
    run = arena_i[at:at + count]
    at = arena_i[L_BITGEN]
    bitgen = arena_i[at:at + N_BITGEN]
    return (params, matrix, scales, blocks, tip_output, sos_sense, sos_drive, packed, key, info, states, drive, run,
            z_state, zi_sense, zi_drive, bitgen)


@numba.njit(cache=True)
def chain_substep(arena_f, arena_c, arena_i, flags, spring, inputs, end_s, start_s, raw_index, odr_index,
                  engine_done, draws, tips, carrier, raw, raw_at, stamps, rows_f, rows_c, rows_b):
    """One chain sub-step (the arrays in their arenas: :func:`_chain_arrays`)."""
    (params, matrix, scales, blocks, tip_output, sos_sense, sos_drive, packed, key, info, states, drive, run,
     z_state, zi_sense, zi_drive, bitgen) = _chain_arrays(arena_f, arena_c, arena_i)
    return _chain_substep(params, matrix, scales, blocks, tip_output, sos_sense, sos_drive, packed, key, info,
                          states, drive, run, flags, z_state, zi_sense, zi_drive, bitgen, spring, inputs, end_s,
                          start_s, raw_index, odr_index, engine_done, draws, tips, carrier, raw, raw_at, stamps,
                          rows_f, rows_c, rows_b)


@numba.njit(cache=True)
def _chain_substep(params, matrix, scales, blocks, tip_output, sos_sense, sos_drive, packed, key, info, states,
                   drive, run, flags, z_state, zi_sense, zi_drive, bitgen, spring, inputs, end_s, start_s,
                   raw_index, odr_index, engine_done, draws, tips, carrier, raw, raw_at, stamps, rows_f, rows_c,
                   rows_b):
    """One chain sub-step from ``start_s`` (the chain's time) to ``end_s`` (same operations as the reference).

    Constants: ``params`` (N_PARAMS,), the engine's ``_LinearMap`` arrays (``matrix``,
    ``scales``, ``blocks``, ``tip_output``) and the low-pass sections. State, updated in
    place: the operator buffers of ``bank_advance`` (``packed``, ``key``, ``info``), the
    bank's ``states`` (B, s), ``drive`` (D_ROWS, B), ``run`` (B,), ``flags`` (F_ROWS, B),
    ``z_state`` (3, B), ``zi_sense``, ``zi_drive``; ``bitgen``: the pointers of the noise
    Generator's bit generator (G_* entries; all 0: ``draws`` made by the caller). Inputs:
    ``spring`` (B, 2), ``inputs`` (3, B, 3) = omega, omega', specific force, held. The raw
    grid and the ODR instants follow from the next raw index ``raw_index`` and ODR index
    ``odr_index`` (``ChainKernel.grid``: K samples, R instants). ``draws`` (scratch): the
    sub-step's standard normal draws (thermal (2, B, 2) first when P_THERMAL and h > 0, then
    the pick-off (B, K, 2)), drawn here unless ``engine_done`` (with ``engine_done`` the caller
    has stepped the bank and gives ``tips`` (B, K, 2) and ``carrier`` (B, K), else those two are
    not read). Outputs: times (K,) then measured (B, K, 2) at ``raw[raw_at:]``, the ODR rows of
    :func:`_sample_work`. Returns bits + K << R_K_SHIFT + R << R_ODR_SHIFT, the bits being
    S_ENGINE (the engine step needs the numpy engine; only without ``engine_done``: nothing was
    changed but the operator buffers) or S_CAPACITY (nothing changed), else 0.
    """
    w = inputs[0]
    count = w.shape[0]
    # the sub-step's grid (ChainKernel.grid, the same operations)
    origin = params[P_ORIGIN]
    spacing = params[P_SPACING]
    h = end_s - start_s
    k = math.ceil((end_s - origin) * params[P_RAW_RATE] - 1e-9) - raw_index
    if k < 0:
        k = 0
    offset = origin + float(raw_index) * spacing - start_s
    first_offset = 0.0 if 0.0 > offset else offset          # Python max(offset, 0.0)
    n_odr = 0                                                # ODR instants in (start, end]
    odr_period = params[P_ODR_PERIOD]
    bound = end_s + 1e-12
    while origin + float(odr_index + n_odr) * odr_period <= bound:
        n_odr += 1
    thermal = 4 * count if params[P_THERMAL] != 0.0 and h > 0 else 0
    pickoff = 2 * count * k if params[P_SIGMA] > 0 and k else 0
    noise_at = thermal if pickoff else -1
    sizes = (k << R_K_SHIFT) + (n_odr << R_ODR_SHIFT)
    stop = raw_at + k * (1 + 2 * count)
    if stop > raw.shape[0] or thermal + pickoff > draws.shape[0] or n_odr > stamps.shape[0]:
        return S_CAPACITY + sizes
    times = raw[raw_at:raw_at + k]
    measured = raw[raw_at + k:stop].reshape((count, k, 2))
    first_index = raw_index
    if not engine_done:
        if bitgen[G_NEXT_UINT64] != 0:
            standard_normal_into(bitgen, draws[:thermal + pickoff])
        forces = np.zeros((2, count, 2))             # one allocation: tip forces, drive amplitudes
        tip_force = forces[0]
        amplitude = forces[1]
        if params[P_THERMAL] != 0.0 and h > 0:
            # sqrt(S / 2h), sqrt(2 S / 2h) of the thermomechanical forces
            static2 = math.sqrt(params[P_PSD2] / (2.0 * h))
            static3 = math.sqrt(params[P_PSD3] / (2.0 * h))
            band2 = math.sqrt(2.0 * params[P_PSD2] / (2.0 * h))
            band3 = math.sqrt(2.0 * params[P_PSD3] / (2.0 * h))
            for b in range(count):
                tip_force[b, 0] = draws[2 * b] * static2
                tip_force[b, 1] = draws[2 * b + 1] * static3
                amplitude[b, 0] = draws[2 * count + 2 * b] * band2
                amplitude[b, 1] = draws[2 * count + 2 * b + 1] * band3 + drive[D_FORCE, b]
        else:
            for b in range(count):
                amplitude[b, 1] = drive[D_FORCE, b]
        tips = np.empty((count, k, 2))
        carrier = np.empty((count, k), dtype=np.complex128)
        status = bank_advance(matrix, int(params[P_N_COEFFS]), scales, blocks, tip_output,
                              params[P_UNDAMPED] != 0.0, w, inputs[1], tip_force, inputs[2], amplitude, spring,
                              drive[D_OMEGA], drive[D_THETA], h, draws[:0], True, first_offset,
                              params[P_SPACING], k, params[P_REGULAR], OP_CACHED, packed, key, info, states,
                              states, tips, carrier)
        if status != BANK_OK:
            return S_ENGINE + sizes
    two_pi = 2.0 * math.pi
    for b in range(count):
        drive[D_THETA, b] = (drive[D_THETA, b] + drive[D_OMEGA, b] * h) % two_pi
    _sample_work(params, first_index, odr_index, n_odr, tips, draws, noise_at, carrier, sos_sense,
                 zi_sense, sos_drive, zi_drive, z_state, drive, flags, times, measured, stamps, rows_f, rows_c,
                 rows_b)
    _drive_loop(params, h, z_state[Z_DRIVE], drive, run, flags)
    return sizes


@numba.njit(cache=True)
def _lever_matrix(w0, w1, w2, d0, d1, d2):
    """Return [w]x [w]x + [dw]x (3, 3), the product as numpy's 3 x 3 gemm (an fma chain over k)."""
    cw = np.array([[0.0, -w2, w1], [w2, 0.0, -w0], [-w1, w0, 0.0]])
    cdw = np.array([[0.0, -d2, d1], [d2, 0.0, -d0], [-d1, d0, 0.0]])
    m = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            m[i, j] = _fma(cw[i, 2], cw[2, j], _fma(cw[i, 1], cw[1, j], cw[i, 0] * cw[0, j])) + cdw[i, j]
    return m


@numba.njit(cache=True, inline="always")
def beam_inputs(velocity, acceleration, angular_velocity, angular_acceleration, gravity, rotations_t, lever,
                inputs):
    """Write ``GyroTriad.beam_inputs`` of a ``BaseMotion``'s vectors into ``inputs`` (3, B, 3).

    omega_k, omega_dot_k, f_k (the same products: ``motion.cross3``, and numpy's 3 x 3 matmuls).

    ``rotations_t`` (B, 3, 3) R_k^T; ``lever`` (B, 3) lever arms, or (0, 3) for none.
    """
    w0, w1, w2 = angular_velocity[0], angular_velocity[1], angular_velocity[2]
    d0, d1, d2 = angular_acceleration[0], angular_acceleration[1], angular_acceleration[2]
    v0, v1, v2 = velocity[0], velocity[1], velocity[2]
    # specific force dV/dt + omega x V - g (BaseMotion.specific_force)
    s0 = acceleration[0] + (w1 * v2 - w2 * v1) - gravity[0]
    s1 = acceleration[1] + (w2 * v0 - w0 * v2) - gravity[1]
    s2 = acceleration[2] + (w0 * v1 - w1 * v0) - gravity[2]
    count = rotations_t.shape[0]
    with_lever = lever.shape[0] != 0
    m = _lever_matrix(w0, w1, w2, d0, d1, d2) if with_lever else lever       # (0, 3): not read
    for b in range(count):
        f0, f1, f2 = s0, s1, s2
        if with_lever:
            # f + lever @ ([w]x [w]x + [dw]x)^T; (lever @ m.T)[b, j] = sum_i lever[b, i] m[j, i]
            f0 = s0 + _fma(lever[b, 2], m[0, 2], _fma(lever[b, 1], m[0, 1], lever[b, 0] * m[0, 0]))
            f1 = s1 + _fma(lever[b, 2], m[1, 2], _fma(lever[b, 1], m[1, 1], lever[b, 0] * m[1, 0]))
            f2 = s2 + _fma(lever[b, 2], m[2, 2], _fma(lever[b, 1], m[2, 1], lever[b, 0] * m[2, 0]))
        for i in range(3):
            r0 = rotations_t[b, i, 0]
            r1 = rotations_t[b, i, 1]
            r2 = rotations_t[b, i, 2]
            inputs[0, b, i] = _dot3(r0, r1, r2, w0, w1, w2)
            inputs[1, b, i] = _dot3(r0, r1, r2, d0, d1, d2)
            inputs[2, b, i] = _dot3(r0, r1, r2, f0, f1, f2)


@numba.njit(cache=True, inline="always")
def _readings(tparams, n_odr, stamps, rows_f, rows_c, rows_b, true_rate, bias, bias_draws, large_prev,
              fout, bout, extra, row0, incr):
    """Make the readings of the ``n_odr`` instants (``GyroTriad._readings_of``, same operations).

    Calibrated rate, in-phase and quadrature, the bias terms (``BiasModel.next``, state
    ``bias`` (3, 3) = turn-on, GM, walk, updated in place; draws (R, 2, 3) flat), clipping,
    flags, the large-deflection warning state ``large_prev`` (in place), counts (``incr``, C_*
    entries). Row r goes to row ``row0`` + r of ``fout``, ``bout``, ``extra``. Returns the S_* bits.
    """
    rotation = complex(tparams[T_ROT_RE], tparams[T_ROT_IM])
    sf = tparams[T_SF]
    zro = tparams[T_ZRO]
    limit = tparams[T_LIMIT]
    defl_limit = tparams[T_DEFL_LIMIT]
    phi = tparams[T_PHI]
    gm_scale = tparams[T_GM_SCALE]
    walk_scale = tparams[T_WALK_SCALE]
    active = tparams[T_BIAS_ACTIVE] != 0.0
    count = rows_c.shape[1]
    result = 0
    incr[:] = 0
    for r in range(n_odr):
        o = row0 + r
        extra[o, X_STAMP] = stamps[r]
        any_large = False
        new_large = False
        for b in range(count):
            z = _cmul(rows_c[r, b], rotation)
            real = z.real
            rate = (real - zro) / sf
            fout[o, O_IN_PHASE, b] = real / sf
            fout[o, O_QUADRATURE, b] = z.imag / sf
            if active:
                at = 6 * r + b
                bias[BIAS_GM, b] = phi * bias[BIAS_GM, b] + gm_scale * bias_draws[at]
                bias[BIAS_WALK, b] = bias[BIAS_WALK, b] + walk_scale * bias_draws[at + 3]
            rate = rate + (bias[BIAS_TURN_ON, b] + bias[BIAS_GM, b] + bias[BIAS_WALK, b])
            clip = rows_b[r, RB_CLIP, b]
            saturated = abs(rate) > limit or clip
            if rate > limit:
                rate = limit
            elif rate < -limit:
                rate = -limit
            fout[o, O_RATE, b] = rate
            fout[o, O_TRUE_RATE, b] = true_rate[b]
            fout[o, O_DRIVE_AMP, b] = rows_f[r, RF_DRIVE_AMP, b]
            fout[o, O_SENSE_AMP, b] = rows_f[r, RF_SENSE_AMP, b]
            defl = rows_f[r, RF_DEFL, b]
            extra[o, X_DEFL + b] = defl
            large = defl > defl_limit
            ready = rows_b[r, RB_READY, b]
            bout[o, B_READY, b] = ready
            bout[o, B_SATURATED, b] = saturated
            bout[o, B_LARGE, b] = large
            if large:
                any_large = True
                if not large_prev[b]:
                    new_large = True
            if saturated:
                incr[C_SATURATIONS] += 1
                result |= S_COUNTS
            if clip:
                incr[C_ADC_CLIPS] += 1
                result |= S_COUNTS
            if large:
                incr[C_LARGE] += 1
                result |= S_COUNTS
            if not ready:
                incr[C_NOT_READY] += 1
                result |= S_COUNTS
        extra[o, X_WARN] = 0.0
        if any_large and new_large:
            extra[o, X_WARN] = 1.0
            result |= S_WARN
        for b in range(count):
            large_prev[b] = bout[o, B_LARGE, b]
    return result


@numba.njit(cache=True)
def triad_views(arena_f, arena_c, arena_i, triad_f, triad_i):
    """Return the arrays of a triad's arenas that :func:`triad_substep_views` takes: (chain, triad) views.

    chain: :func:`_chain_arrays`; triad: (rotations_t (B, 3, 3), lever (n, 3), tparams
    (N_TRIAD_PARAMS,), bias (3, B), incr (N_COUNTS,), bias_bitgen (N_BITGEN,)) of ``triad_f`` and
    ``triad_i`` (TI_* layout). Views, not copies: a block kernel makes them once for all its
    sub-steps (the reshapes cost ~0.5 us, a few % of a sub-step).
    """
    chain = _chain_arrays(arena_f, arena_c, arena_i)
    count = chain[11].shape[1]
    n_lever = triad_i[TI_LEVER]
    rotations_t = triad_f[:9 * count].reshape((count, 3, 3))
    at = 9 * count
    lever = triad_f[at:at + 3 * n_lever].reshape((n_lever, 3))
    at += 3 * n_lever
    tparams = triad_f[at:at + N_TRIAD_PARAMS]
    at += N_TRIAD_PARAMS
    bias = triad_f[at:at + 3 * count].reshape((3, count))
    return chain, (rotations_t, lever, tparams, bias, triad_i[TI_INCR:TI_INCR + N_COUNTS],
                   triad_i[TI_BITGEN:TI_BITGEN + N_BITGEN])


@numba.njit(cache=True)
def triad_substep(arena_f, arena_c, arena_i, flags, spring, inputs, end_s, start_s, raw_index, odr_index,
                  engine_done, draws, tips, carrier, raw, raw_at, velocity, acceleration, angular_velocity,
                  angular_acceleration, gravity, triad_f, triad_i, large_prev, bias_draws, fout, bout, extra, row0):
    """Do one sub-step of ``GyroTriad.update``.

    The arguments of :func:`chain_substep` up to ``raw_at``, then the held motion's vectors,
    the triad's arenas (TI_* layout), the bias draws (scratch, (R, 2, 3); drawn here when the
    arena holds the bias Generator's pointers, else made by the caller) and the reading blocks
    (rows ``row0`` to ``row0 + R - 1`` written): :func:`triad_substep_views` of the arenas'
    :func:`triad_views`.
    """
    return triad_substep_views(triad_views(arena_f, arena_c, arena_i, triad_f, triad_i), flags, spring, inputs,
                               end_s, start_s, raw_index, odr_index, engine_done, draws, tips, carrier, raw, raw_at,
                               velocity, acceleration, angular_velocity, angular_acceleration, gravity, large_prev,
                               bias_draws, fout, bout, extra, row0)


@numba.njit(cache=True)
def triad_substep_views(views, flags, spring, inputs, end_s, start_s, raw_index, odr_index, engine_done, draws,
                        tips, carrier, raw, raw_at, velocity, acceleration, angular_velocity, angular_acceleration,
                        gravity, large_prev, bias_draws, fout, bout, extra, row0):
    """:func:`triad_substep` with the arenas' arrays as :func:`triad_views` made them.

    :func:`beam_inputs` of the motion into ``inputs`` (3, B, 3) (kept there: with
    ``engine_done`` they are read, not recomputed), the chain's sub-step, and the readings of
    its ODR instants (:func:`_readings`). Returns as :func:`_chain_substep`, the bits being
    S_ENGINE or S_CAPACITY (nothing changed) or the S_* bits of the readings.
    """
    (params, matrix, scales, blocks, tip_output, sos_sense, sos_drive, packed, key, info, states, drive, run,
     z_state, zi_sense, zi_drive, bitgen) = views[0]
    rotations_t, lever, tparams, bias, incr, bias_bitgen = views[1]
    count = drive.shape[1]
    if not engine_done:
        beam_inputs(velocity, acceleration, angular_velocity, angular_acceleration, gravity, rotations_t,
                    lever, inputs)
    rows = fout.shape[0] - row0                  # instants the outputs can take
    if tparams[T_BIAS_ACTIVE] != 0.0 and bias_draws.shape[0] // 6 < rows:
        rows = bias_draws.shape[0] // 6
    if rows < 0:
        rows = 0
    stamps = np.empty(rows)
    rows_f = np.empty((rows, 3, count))
    rows_c = np.empty((rows, count), dtype=np.complex128)
    rows_b = np.empty((rows, 2, count), dtype=np.bool_)
    result = _chain_substep(params, matrix, scales, blocks, tip_output, sos_sense, sos_drive, packed, key, info,
                            states, drive, run, flags, z_state, zi_sense, zi_drive, bitgen, spring, inputs, end_s,
                            start_s, raw_index, odr_index, engine_done, draws, tips, carrier, raw, raw_at, stamps,
                            rows_f, rows_c, rows_b)
    if result & S_MASK:
        return result
    n_odr = result >> R_ODR_SHIFT
    if tparams[T_BIAS_ACTIVE] != 0.0 and bias_bitgen[G_NEXT_UINT64] != 0:
        standard_normal_into(bias_bitgen, bias_draws[:6 * n_odr])
    return result + _readings(tparams, n_odr, stamps, rows_f, rows_c, rows_b, angular_velocity, bias, bias_draws,
                              large_prev, fout, bout, extra, row0, incr)


# numba's cache does not follow the code and constants compiled in from other files
_HERE = os.path.dirname(__file__)
#: The other files whose code or constants ``triad_substep`` compiles in; a kernel module that
#: calls it depends on these and on this file (:data:`TRIAD_SUBSTEP_SOURCES`).
SUBSTEP_DEPENDENCIES = [os.path.join(_HERE, "_normal_kernel.py"),
                        os.path.join(_HERE, "..", "physics", "kernels.py"),
                        os.path.join(_HERE, "..", "physics", "closed_form.py"),
                        os.path.join(_HERE, "..", "physics", "_exprel_kernel.py"),
                        os.path.join(_HERE, "..", "physics", "_harmonic_kernel.py"),
                        os.path.join(_HERE, "..", "physics", "_modal_kernel.py"),
                        os.path.join(_HERE, "..", "physics", "_hypot_kernel.py"),
                        os.path.join(_HERE, "..", "physics", "_roots_kernel.py"),
                        os.path.join(_HERE, "_kernel_layout.py")]
#: Every file compiled into ``triad_substep``: the stale-cache dependencies of its callers' modules.
TRIAD_SUBSTEP_SOURCES = [os.path.join(_HERE, "kernels.py"), *SUBSTEP_DEPENDENCIES]
refresh_stale_caches(__name__.rsplit(".", 1)[-1], cached_dispatchers(globals()), SUBSTEP_DEPENDENCIES)
