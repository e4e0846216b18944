"""Numba kernel of the per-sample work of ``SensorChain._substep``.

One call per sub-step replaces ~40 small numpy operations (pick-off noise add, ADC
clip and quantisation, I/Q demodulation products, the SOS low-passes with state carried
in place, the per-window deflection max and clip flags, the phasors at the ODR samples,
the AGC / PLL / drive_ready update of ``SensorChain._loop_update``).
The random draws stay in numpy (same Generator calls in the same order); the arithmetic
is the same, element by element, so results differ from the numpy path by rounding only
(the low-pass is the direct-form-II-transposed recursion of ``scipy.signal.sosfilt``).

Dispatch (and GYRO_SIM_NO_NUMBA=1) is in ``chain._kernel_module``: this module, and
numba, are imported on the first sub-step, not with the package; ``cache=True``
compiles in the first process and later ones load the machine code from ``__pycache__``.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def _sos_step(sos, zi, row, x):
    """One sample of the cascaded sections of ``sos`` on row ``row`` of the state ``zi``."""
    for s in range(sos.shape[0]):
        y = sos[s, 0] * x + zi[row, s, 0]
        zi[row, s, 0] = sos[s, 1] * x - sos[s, 4] * y + zi[row, s, 1]
        zi[row, s, 1] = sos[s, 2] * x - sos[s, 5] * y
        x = y
    return x


# indices of the scalar parameters (``SensorChain._kernel_params``)
P_SIGMA, P_FS2, P_FS3, P_LSB2, P_LSB3, P_QUANTISE, P_LENGTH, P_ORIGIN, P_SPACING, P_ODR_PERIOD = range(10)
P_CLOSED, P_SETPOINT, P_AGC_KI, P_AGC_KP, P_PLL_KI, P_PLL_KP, P_U_MAX, P_FORCE_NOMINAL = range(10, 18)
P_OMEGA_NOMINAL, P_PULL, P_TOL_A, P_TOL_P, P_READY_COUNT = range(18, 23)
N_PARAMS = 23
# rows of the drive state (``SensorChain._kernel_drive_state``)
D_PHASE, D_AGC, D_PLL, D_FORCE, D_OMEGA, D_LAST = range(6)


@numba.njit(cache=True)
def substep_outputs(params, first_index, odr_index, end_s, h, tips, noise, carrier, sos_sense, zi_sense,
                    sos_drive, zi_drive, z_state, pending_defl, pending_clip, ready, drive, run):
    """Everything of ``SensorChain._substep`` after the engine call (K >= 0 samples).

    ``params`` (N_PARAMS,) scalar parameters (P_* indices); ``first_index`` global index
    of the first raw sample; ``odr_index`` next ODR instant; ``tips`` (B, K, 2) true tip
    displacements; ``noise`` (B, K, 2) standard normal pick-off draws, or an empty array
    (no pick-off noise); ``carrier`` (B, K) exp(i theta) of the NCO; ``zi_sense``
    (4B, n, 2), ``zi_drive`` (2B, n, 2) low-pass states (updated in place). Read only:
    ``z_state`` (3, B) complex [z_sense, z_drive, z_ref] of the previous sub-step,
    ``pending_defl``/``pending_clip`` (B,) window state since the last ODR instant,
    ``ready`` (B,) drive_ready flags, ``drive`` (6, B) drive state (D_* rows), ``run``
    (B,) ready run lengths.

    Returns (times (K,), measured (B, K, 2), stamps (R,), z (R + 1, 4, B) complex
    [z_sense, z_drive, z_ref, z_rel], amp (R + 1, 2, B) [|z_drive|, |z_sense|],
    defl (R + 1, B), clip (R + 1, B), ready_out (R, B), new drive (6, B), new run (B,),
    new ready (B,)), row R of z / defl / clip being the new z_state / pending state.
    """
    count = tips.shape[0]
    k = tips.shape[1]
    origin = params[P_ORIGIN]
    spacing = params[P_SPACING]
    sigma = params[P_SIGMA]
    fs2 = params[P_FS2]
    fs3 = params[P_FS3]
    lsb2 = params[P_LSB2]
    lsb3 = params[P_LSB3]
    quantise = params[P_QUANTISE] != 0.0
    length = params[P_LENGTH]
    with_noise = noise.shape[0] == count and noise.shape[1] == k
    times = np.empty(k)
    for n in range(k):
        times[n] = origin + float(first_index + n) * spacing
    # ODR instants in (start, end]: the filtered value at the last raw sample <= t_o
    n_odr = 0
    odr_period = params[P_ODR_PERIOD]
    while origin + float(odr_index + n_odr) * odr_period <= end_s + 1e-12:
        n_odr += 1
    stamps = np.empty(n_odr)
    ends = np.empty(n_odr, dtype=np.int64)
    for r in range(n_odr):
        t_o = origin + float(odr_index + r) * odr_period
        stamps[r] = t_o
        bound = t_o + 1e-12
        lo = 0                               # searchsorted(bound, side="right") - 1
        hi = k
        while lo < hi:
            mid = (lo + hi) // 2
            if bound < times[mid]:
                hi = mid
            else:
                lo = mid + 1
        ends[r] = lo - 1
    measured = np.empty((count, k, 2))
    filtered = np.empty((6, count, k))        # sense: u2 sin, u2 cos, u3 sin, u3 cos; drive: u3 sin, u3 cos
    peak = np.empty((count, k))
    clipped = np.zeros((count, k), dtype=np.bool_)
    for b in range(count):
        for n in range(k):
            t2 = tips[b, n, 0]
            t3 = tips[b, n, 1]
            a2 = abs(t2)
            a3 = abs(t3)
            peak[b, n] = a2 if a2 >= a3 or a2 != a2 else a3     # max, NaN-propagating
            if with_noise:
                m2 = noise[b, n, 0] * sigma + t2
                m3 = noise[b, n, 1] * sigma + t3
            else:
                m2 = t2
                m3 = t3
            if abs(m2) > fs2:
                clipped[b, n] = True
                m2 = fs2 if m2 > 0.0 else -fs2
            if abs(m3) > fs3:
                clipped[b, n] = True
                m3 = fs3 if m3 > 0.0 else -fs3
            if quantise:
                m2 = np.rint(m2 / lsb2) * lsb2
                m3 = np.rint(m3 / lsb3) * lsb3
            measured[b, n, 0] = m2
            measured[b, n, 1] = m3
            c = carrier[b, n]
            s2 = 2.0 * c.imag
            c2 = 2.0 * c.real
            filtered[0, b, n] = _sos_step(sos_sense, zi_sense, b, m2 * s2)
            filtered[1, b, n] = _sos_step(sos_sense, zi_sense, count + b, m2 * c2)
            filtered[2, b, n] = _sos_step(sos_sense, zi_sense, 2 * count + b, m3 * s2)
            filtered[3, b, n] = _sos_step(sos_sense, zi_sense, 3 * count + b, m3 * c2)
            filtered[4, b, n] = _sos_step(sos_drive, zi_drive, b, m3 * s2)
            filtered[5, b, n] = _sos_step(sos_drive, zi_drive, count + b, m3 * c2)
    rows = n_odr + 1
    z = np.empty((rows, 4, count), dtype=np.complex128)
    amp = np.empty((rows, 2, count))
    defl = np.empty((rows, count))
    clip = np.empty((rows, count), dtype=np.bool_)
    ready_out = np.empty((n_odr, count), dtype=np.bool_)
    pos = 0
    for r in range(rows):
        j = ends[r] if r < n_odr else k - 1
        stop = j + 1 if r < n_odr else k
        for b in range(count):
            if j >= 0:
                zs = complex(filtered[0, b, j], filtered[1, b, j])
                zr = complex(filtered[2, b, j], filtered[3, b, j])
                zd = complex(filtered[4, b, j], filtered[5, b, j])
            else:
                zs = z_state[0, b]
                zd = z_state[1, b]
                zr = z_state[2, b]
            amp_r = abs(zr)
            ref = zr.conjugate() / complex(amp_r if amp_r > 0 else 1.0, 0.0)
            z[r, 0, b] = zs
            z[r, 1, b] = zd
            z[r, 2, b] = zr
            z[r, 3, b] = zs * ref
            amp[r, 0, b] = abs(zd)
            amp[r, 1, b] = abs(zs)
            # window [pos, stop) merged into the pending state (reset at each instant);
            # max(p) / L == max(p / L): the rounded division is monotone
            top = pending_defl[b] if r == 0 else 0.0
            hit = pending_clip[b] if r == 0 else False
            for n in range(pos, stop):
                p = peak[b, n] / length
                if p > top or p != p:
                    top = p                  # NaN is sticky (p > NaN is False)
                hit = hit or clipped[b, n]
            defl[r, b] = top
            clip[r, b] = hit
            if r < n_odr:
                ready_out[r, b] = ready[b]
        if stop > pos:
            pos = stop
    new_drive, new_run, new_ready = _drive_loop(params, h, amp[n_odr, 0], z[n_odr, 1], drive, run)
    return times, measured, stamps, z, amp, defl, clip, ready_out, new_drive, new_run, new_ready


@numba.njit(cache=True)
def _drive_loop(params, h, amps, z_drive, drive, run):
    """``SensorChain._loop_update`` (AGC + PLL, drive_ready), beam by beam, same operations.

    ``amps`` (B,) |z_drive|; ``drive`` (6, B) the D_* rows; ``run`` (B,) ready run
    lengths. Returns fresh (drive (6, B), run (B,), ready (B,)).
    """
    count = amps.shape[0]
    pi = math.pi
    half_pi = 0.5 * pi
    two_pi = 2.0 * math.pi
    new = drive.copy()
    new_run = np.empty_like(run)
    ready = np.empty(count, dtype=np.bool_)
    closed = params[P_CLOSED] != 0.0
    setpoint = params[P_SETPOINT]
    for i in range(count):
        zd = z_drive[i]
        new[D_PHASE, i] = (math.atan2(zd.imag, zd.real) + half_pi + pi) % two_pi - pi
    if closed and h > 0:
        agc_ki = params[P_AGC_KI]
        agc_kp = params[P_AGC_KP]
        pll_ki = params[P_PLL_KI]
        pll_kp = params[P_PLL_KP]
        u_max = params[P_U_MAX]
        force_nominal = params[P_FORCE_NOMINAL]
        omega_nominal = params[P_OMEGA_NOMINAL]
        pull = params[P_PULL]
        usable_level = 0.01 * setpoint
        for i in range(count):
            a = amps[i]
            # AGC: relative force u = F / F_nominal, PI with anti-windup (clamping)
            error = (setpoint - a) / setpoint
            integral = drive[D_AGC, i] + agc_ki * error * h
            u = agc_kp * error + integral
            if not ((u > u_max) | (u < 0.0)):
                new[D_AGC, i] = integral
            new[D_FORCE, i] = (0.0 if u < 0.0 else (u_max if u > u_max else u)) * force_nominal
            # PLL: PI on the phase error, gated until the pick-off amplitude is usable
            e = new[D_PHASE, i] if a > usable_level else 0.0
            p = drive[D_PLL, i] + pll_ki * e * h
            p = -pull if p < -pull else (pull if p > pull else p)
            new[D_PLL, i] = p
            q = pll_kp * e + p
            new[D_OMEGA, i] = omega_nominal + (-pull if q < -pull else (pull if q > pull else q))
    ready_count = params[P_READY_COUNT]
    for i in range(count):
        a = amps[i]
        if closed:
            ok = (abs(a / setpoint - 1.0) < params[P_TOL_A]) and (abs(new[D_PHASE, i]) < params[P_TOL_P])
        else:
            # open loop: the amplitude is not regulated; ready once it has settled
            floor = 1e-30 if 1e-30 > a else a          # Python max(a, 1e-30)
            change = abs(a - drive[D_LAST, i]) / floor
            ok = change < 1e-4 and a > 0.0
        new_run[i] = run[i] + 1 if ok else 0
        ready[i] = new_run[i] >= ready_count
        new[D_LAST, i] = a
    return new, new_run, ready
