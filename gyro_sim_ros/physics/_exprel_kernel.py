"""Numba kernel of the near-resonant (exprel) form of a half-operator step.

The near-resonant twin of ``propagation.propagate_half_numpy``'s exprel branch
(``propagation.bank_modal`` on the upper-half modes): for every mode j and sample tau,

    eta_j(tau) = e^{lambda_j tau} eta_j(0) + beta_j E(lambda_j, 0, tau)
                 + gamma_j / (2i) [e^{i phi0} E(lambda_j, i w, tau) - e^{-i phi0} E(lambda_j, -i w, tau)],

    E(a, c, tau) = (e^{a tau} - e^{c tau}) / (a - c)              if |a - c| tau_max >= 1e-3,
                 = tau e^{c tau} exprel((a - c) tau)                  else (series near 0),

with tau_max the largest sample or end time of the step (the same per-term switch as
``bank_modal``). Only the terms near resonance (|a - c| tau_max <= the regular limit 0.03)
are evaluated so, sample by sample: no coefficient 1 / (c - a) of those appears, so a drive
at (or within 0.03 / h of) a rate costs no accuracy. Every other term, algebraically the same
(e^{a tau} - e^{c tau}) / (a - c), is taken into the harmonic-coefficient form of the regular
steps (``_harmonic_kernel.py``), whose rounding there is ~eps / (|a - c| tau_max) of the
response, below 1e-13 of the state scale. ``kernels.propagate_half_into`` calls
:func:`near_resonant_into` where the harmonic-coefficient form of the whole bank would lose
digits (min(|lambda|, |i w - lambda|) h <= ``propagation.REGULAR_THRESHOLD``); it agrees with
``bank_modal`` to rounding.
"""

from __future__ import annotations

import cmath
import math
import os

import numba
import numpy as np

from gyro_sim_ros.physics._harmonic_kernel import (
    add_mode,
    harmonic_scratch,
    harmonic_tips_into,
    sample_scale,
    uniform_layout,
)
from gyro_sim_ros.physics._modal_kernel import modal_projection, packed_views, physical_state_into
from gyro_sim_ros.physics.backend import cached_dispatchers, refresh_stale_caches

_EXPREL_SWITCH = 1e-3      # = propagation._EXPREL_SWITCH (test_exprel_kernel checks it)


@numba.njit(cache=True)
def cexpm1(z):
    """e^z - 1 for complex z, as numpy's complex expm1 (accurate for small |z|)."""
    half_sine = math.sin(0.5 * z.imag)
    return complex(math.expm1(z.real) * math.cos(z.imag) - 2.0 * half_sine * half_sine,
                   math.exp(z.real) * math.sin(z.imag))


@numba.njit(cache=True)
def exprel(z):
    """(e^z - 1) / z for complex z, value 1 at 0 (``propagation.exprel``: the series below 1e-3)."""
    if abs(z) < _EXPREL_SWITCH:
        return 1.0 + z * (0.5 + z * (1.0 / 6.0 + z * (1.0 / 24.0 + z * (1.0 / 120.0 + z / 720.0))))
    return cexpm1(z) / z


@numba.njit(cache=True)
def convolution(e_rate, e_c, diff, inverse, tau, near):
    """E(lambda, c, tau) from e^{lambda tau}, e^{c tau}, lambda - c and 1 / (lambda - c) (module docstring)."""
    if near:
        return tau * e_c * exprel(diff * tau)
    return (e_rate - e_c) * inverse


@numba.njit(cache=True)
def exponentials_into(rate, taus, n_samples, use_grid, first, spacing, out):
    """out[k] = e^{rate taus[k]}, k <= n_samples; on a grid from two short tables, not an exp per sample.

    On the grid taus[k] = first + spacing k (k < n_samples), e^{rate taus[k]} = far[k // m]
    near[k % m] with m = ceil(sqrt(n_samples)): ~2 sqrt(K) complex exponentials instead of K,
    equal to the direct ones to a few ulps of the argument |rate tau| (its sum formed another
    way; rounding only: the near resonant form's divided differences keep their ~1e-13 of the
    state scale, test_exprel_kernel). The last entry (the step's end, off the grid) is a direct exponential.
    """
    if not use_grid or n_samples < 4:
        for k in range(n_samples + 1):
            out[k] = cmath.exp(rate * taus[k])
        return
    m = int(math.ceil(math.sqrt(n_samples)))
    near = np.empty(m, dtype=np.complex128)
    for j in range(m):
        near[j] = cmath.exp(rate * (spacing * j))
    for i in range((n_samples + m - 1) // m):
        far = cmath.exp(rate * (first + spacing * (m * i)))
        for j in range(min(m, n_samples - m * i)):
            out[m * i + j] = far * near[j]
    out[n_samples] = cmath.exp(rate * taus[n_samples])


@numba.njit(cache=True, inline="always")
def _spin_exponential(e_spins, j, k):
    """e^{c_j tau_k} of term j (c_0 = 0, c_1 = +i w, c_2 = -i w) from ``e_spins[k]`` = e^{i w tau_k}."""
    if j == 0:
        return 1.0 + 0j
    if j == 1:
        return e_spins[k]
    return e_spins[k].conjugate()               # exp(-i w tau), exactly (cos even, sin odd)


@numba.njit(cache=True)
def _term(e_rate, e_spins, j, taus, diff, inverse, near, k):
    """E(lambda, c_j, tau_k) of one term: :func:`convolution`."""
    return convolution(e_rate[k], _spin_exponential(e_spins, j, k), diff, inverse, taus[k], near)


@numba.njit(cache=True)
def _add_term(e_rate, e_spins, j, taus, diff, inverse, near, weight, n_samples, beam, tips):
    """Add 2 Re(weight_o E(lambda, c_j, tau_k)) of one term near resonance to ``tips[beam, k, o]``, k < K.

    The divided difference (the usual case: |lambda - c| tau_max >= 1e-3) in a loop of its own,
    without the series' branch (whose exponentials the compiler would otherwise evaluate
    speculatively for every sample).
    """
    w0 = weight[0]
    w1 = weight[1]
    if near:
        for k in range(n_samples):
            conv = _term(e_rate, e_spins, j, taus, diff, inverse, near, k)
            tips[beam, k, 0] += 2.0 * (w0 * conv).real
            tips[beam, k, 1] += 2.0 * (w1 * conv).real
        return
    for k in range(n_samples):
        conv = (e_rate[k] - _spin_exponential(e_spins, j, k)) * inverse
        tips[beam, k, 0] += 2.0 * (w0 * conv).real
        tips[beam, k, 1] += 2.0 * (w1 * conv).real


@numba.njit(cache=True, inline="always")
def _tabled_exponentials(scratch, resonant, any_spin, n_samples, e_rates, e_spins):
    """e^{lambda_c tau_k} (modes with a per-sample term) and e^{i w tau_k} from the harmonic tables.

    ``scratch`` as ``_harmonic_kernel.harmonic_tips_into`` left it: e^{r (first + k spacing)} =
    far[k // inner, term] near[k % inner, term], the drive spin the last term (the same
    exponentials as :func:`exponentials_into` to a few ulps of |r tau|, without making them again).
    """
    near, _, _, far = scratch
    inner = near.shape[0]
    spin_at = near.shape[1] - 1
    for c in range(resonant.shape[0]):
        if resonant[c, 0] or resonant[c, 1] or resonant[c, 2]:
            for k in range(n_samples):
                e_rates[c, k] = far[k // inner, c] * near[k % inner, c]
    if any_spin:
        for k in range(n_samples):
            e_spins[k] = far[k // inner, spin_at] * near[k % inner, spin_at]


@numba.njit(cache=True)
def near_resonant_into(packed, states, b, g, omega, phase0, duration, offsets, use_grid, first, spacing,
                       n_grid, regular_limit, carrier, tips, new_states):
    """Write tips (B, K, 2), end states (B, s) and, on a grid, the carrier (B, K) of one step.

    Arguments as ``kernels.propagate_half_into`` (``packed`` the half operator: vectors,
    inverse_t, tip_vectors, rates); samples at ``offsets`` (K,) or on the grid first + j
    spacing, j < ``n_grid`` (``use_grid``). Term by term (mode j, c = 0, +i w, -i w): a term
    within ``regular_limit`` / tau_max of resonance (|lambda_j - c| tau_max <= regular_limit,
    the bank's switch applied to the term) is evaluated per sample as ``bank_modal`` does,
    E(lambda, c, tau) from :func:`convolution` (its exponentials from :func:`exponentials_into`);
    every other term in the harmonic-coefficient form (``_harmonic_kernel.harmonic_tips_into``,
    the regular form's own code), which is exact too and, away from resonance, as accurate:
    the two differ by rounding only (~20 eps / (|lambda - c| tau_max) of the state scale,
    below 1e-13 outside the regular limit 0.03). A locked drive near its mode thus costs the
    regular form plus one per-sample term per beam, not three convolutions per mode and sample.
    """
    count, half = packed.shape[0], packed.shape[2]
    vectors, inverse_t, tip_vectors, rates, neg_inv_rates = packed_views(packed, states.shape[1])
    n_samples, tau_max = sample_scale(offsets, use_grid, first, spacing, n_grid, duration)
    taus = np.empty(n_samples + 1)
    for k in range(n_samples):
        taus[k] = first + spacing * k if use_grid else offsets[k]
    taus[n_samples] = duration
    tabled, grid_first, grid_spacing = uniform_layout(offsets, use_grid, first, spacing, n_samples)
    width = half + 1
    ext = np.empty(width, dtype=np.complex128)
    coef = np.empty((width, 2), dtype=np.complex128)
    end = np.empty(half, dtype=np.complex128)
    e_ends = np.empty(half, dtype=np.complex128)
    scratch = harmonic_scratch(n_samples, width, tabled)
    resonant = np.empty((half, 3), dtype=np.bool_)       # term (mode, c) evaluated per sample
    near = np.empty((half, 3), dtype=np.bool_)           # ... by the exprel series
    inverse = np.empty((half, 3), dtype=np.complex128)
    weights = np.empty((half, 3, 2), dtype=np.complex128)   # tip weight x factor of a per-sample term
    factors = np.empty((half, 3), dtype=np.complex128)
    e_rates = np.empty((half, n_samples + 1), dtype=np.complex128)
    e_spins = np.empty(n_samples + 1, dtype=np.complex128)
    for beam in range(count):
        spin = complex(0.0, omega[beam])
        rot = cmath.exp(complex(0.0, phase0[beam]))
        inv_rot = 1.0 / rot
        turn = cmath.exp(spin * duration)
        sums = (0j, 0j, 0j, 0j, 0j, 0j)
        any_spin = False
        for c in range(half):
            eta0, beta, gamma = modal_projection(inverse_t, states, b, g, beam, c)
            lam = rates[beam, c]
            half_gamma = gamma / 2j
            factors[c, 0] = beta
            factors[c, 1] = half_gamma * rot
            factors[c, 2] = -(half_gamma * inv_rot)
            any_mode = False
            for j, diff in enumerate((lam, lam - spin, lam + spin)):      # lambda - c, c = 0, +i w, -i w
                distance = abs(diff) * tau_max
                resonant[c, j] = distance <= regular_limit
                near[c, j] = distance < _EXPREL_SWITCH
                inverse[c, j] = 1.0 / diff if resonant[c, j] and not near[c, j] else 0j
                if resonant[c, j]:
                    any_mode = True
                    any_spin = any_spin or j > 0
            # the harmonic-coefficient part: the terms away from resonance (as the regular form)
            gamma_half = -0.5j * gamma
            cc = 0j if resonant[c, 0] else beta * neg_inv_rates[beam, c]
            p = 0j if resonant[c, 1] else gamma_half * rot / (spin - lam)
            n = 0j if resonant[c, 2] else gamma_half / rot / (spin + lam)
            w0 = tip_vectors[beam, 0, c]
            w1 = tip_vectors[beam, 1, c]
            end[c], e_ends[c], sums = add_mode(eta0, cc, p, n, lam, duration, turn, w0, w1, sums, coef, ext, c)
            for j in range(3):
                weights[c, j, 0] = w0 * factors[c, j] if resonant[c, j] else 0j
                weights[c, j, 1] = w1 * factors[c, j] if resonant[c, j] else 0j
            if any_mode and not tabled:
                exponentials_into(lam, taus, n_samples, use_grid, first, spacing, e_rates[c])
        tf0, tf1, tp0, tp1, tn0, tn1 = sums
        coef[half, 0] = tp0 + tn0.conjugate()
        coef[half, 1] = tp1 + tn1.conjugate()
        ext[half] = spin
        harmonic_tips_into(ext, coef, tf0.real, tf1.real, rot, offsets, n_samples, tabled, use_grid, grid_first,
                           grid_spacing, scratch, beam, tips, carrier)
        if tabled:             # the exponentials of the per-sample terms: from the tables just made
            _tabled_exponentials(scratch, resonant, any_spin, n_samples, e_rates, e_spins)
            for c in range(half):
                e_rates[c, n_samples] = e_ends[c]
            e_spins[n_samples] = turn
        elif any_spin:
            exponentials_into(spin, taus, n_samples, use_grid, first, spacing, e_spins)
        # the terms near resonance, sample by sample (bank_modal's convolutions), one term at a time
        for c in range(half):
            lam = rates[beam, c]
            for j in range(3):
                if not resonant[c, j]:
                    continue
                diff = lam if j == 0 else (lam - spin if j == 1 else lam + spin)
                _add_term(e_rates[c], e_spins, j, taus, diff, inverse[c, j], near[c, j], weights[c, j],
                          n_samples, beam, tips)
                end[c] += factors[c, j] * _term(e_rates[c], e_spins, j, taus, diff, inverse[c, j], near[c, j],
                                                n_samples)
        physical_state_into(vectors, end, beam, new_states)


# numba's cache does not follow the code taken from other files (see backend.refresh_stale_caches)
refresh_stale_caches(__name__.rsplit(".", 1)[-1], cached_dispatchers(globals()),
                     [os.path.join(os.path.dirname(__file__), name)
                      for name in ("_harmonic_kernel.py", "_modal_kernel.py", "_hypot_kernel.py")])
