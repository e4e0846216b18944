"""Numba kernel of the near-resonant (exprel) form of a half-operator step.

The scalar-loop twin of the near-resonant branch of ``propagation.propagate_half_numpy``
(``propagation.bank_modal`` on the upper-half modes): for every mode j and sample tau,

    eta_j(tau) = e^{lambda_j tau} eta_j(0) + beta_j E(lambda_j, 0, tau)
                 + gamma_j / (2i) [e^{i phi0} E(lambda_j, i w, tau) - e^{-i phi0} E(lambda_j, -i w, tau)],

    E(a, c, tau) = (e^{a tau} - e^{c tau}) / (a - c)              if |a - c| tau_max >= 1e-3,
                 = tau e^{c tau} exprel((a - c) tau)                  else (series near 0),

with tau_max the largest sample or end time of the step (the same per-term switch as
``bank_modal``). No coefficient 1 / (i w - lambda) appears, so a drive at (or within
0.03 / h of) a rate costs no accuracy; the same operations as the numpy code, element
by element, so the two differ by rounding only. ``kernels.propagate_half_into`` calls
:func:`near_resonant_into` where the harmonic-coefficient form would lose digits
(min(|lambda|, |i w - lambda|) h <= ``propagation.REGULAR_THRESHOLD``).
"""

from __future__ import annotations

import cmath
import math

import numba
import numpy as np

from gyro_sim_ros.physics._modal_kernel import modal_projection, packed_views, physical_state_into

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


@numba.njit(cache=True)
def near_resonant_into(packed, states, b, g, omega, phase0, duration, offsets, use_grid, first, spacing,
                       n_grid, carrier, tips, new_states):
    """Write tips (B, K, 2), end states (B, s) and, on a grid, the carrier (B, K) of one step.

    Arguments as ``kernels.propagate_half_into`` (``packed`` the half operator: vectors,
    inverse_t, tip_vectors, rates); samples at ``offsets`` (K,) or on the grid first + j
    spacing, j < ``n_grid`` (``use_grid``). Every sample costs one complex exponential per
    mode and one for the drive (on a grid from two short tables, :func:`exponentials_into`);
    the divisions by lambda - c and e^{i phi0} of ``bank_modal`` are products with reciprocals
    formed once per step (a few ulps apart: rounding only).
    """
    count, half = packed.shape[0], packed.shape[2]
    vectors, inverse_t, tip_vectors, rates, _ = packed_views(packed, states.shape[1])
    n_samples = n_grid if use_grid else offsets.shape[0]
    taus = np.empty(n_samples + 1)
    for k in range(n_samples):
        taus[k] = first + spacing * k if use_grid else offsets[k]
    taus[n_samples] = duration
    tau_max = 0.0
    for k in range(n_samples + 1):
        if taus[k] > tau_max:
            tau_max = taus[k]
    eta0 = np.empty(half, dtype=np.complex128)
    beta = np.empty(half, dtype=np.complex128)
    half_gamma = np.empty(half, dtype=np.complex128)
    near = np.empty((half, 3), dtype=np.bool_)
    inverse = np.empty((half, 3), dtype=np.complex128)
    eta = np.empty(half, dtype=np.complex128)
    e_rates = np.empty((half, n_samples + 1), dtype=np.complex128)
    e_spins = np.empty(n_samples + 1, dtype=np.complex128)
    for beam in range(count):
        spin = complex(0.0, omega[beam])
        rot = cmath.exp(complex(0.0, phase0[beam]))
        inv_rot = 1.0 / rot
        for c in range(half):
            e0, be, ga = modal_projection(inverse_t, states, b, g, beam, c)
            eta0[c] = e0
            beta[c] = be
            half_gamma[c] = ga / 2j
            lam = rates[beam, c]
            for j, diff in enumerate((lam, lam - spin, lam + spin)):      # lambda - c, c = 0, +i w, -i w
                near[c, j] = abs(diff) * tau_max < _EXPREL_SWITCH
                inverse[c, j] = 0j if near[c, j] else 1.0 / diff
            exponentials_into(lam, taus, n_samples, use_grid, first, spacing, e_rates[c])
        exponentials_into(spin, taus, n_samples, use_grid, first, spacing, e_spins)
        for k in range(n_samples + 1):
            tau = taus[k]
            e_plus = e_spins[k]
            e_minus = e_plus.conjugate()            # exp(-i w tau), exactly (cos even, sin odd)
            for c in range(half):
                lam = rates[beam, c]
                e_rate = e_rates[c, k]
                conv0 = convolution(e_rate, 1.0 + 0j, lam, inverse[c, 0], tau, near[c, 0])
                conv1 = convolution(e_rate, e_plus, lam - spin, inverse[c, 1], tau, near[c, 1])
                conv2 = convolution(e_rate, e_minus, lam + spin, inverse[c, 2], tau, near[c, 2])
                eta[c] = e_rate * eta0[c] + beta[c] * conv0 + half_gamma[c] * (rot * conv1 - conv2 * inv_rot)
            if k == n_samples:
                break
            for o in range(2):
                acc = 0j
                for c in range(half):
                    acc += eta[c] * tip_vectors[beam, o, c]
                tips[beam, k, o] = 2.0 * acc.real
            if use_grid:
                carrier[beam, k] = rot * e_plus
        physical_state_into(vectors, eta, beam, new_states)
