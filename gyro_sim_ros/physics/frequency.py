"""Closed-form natural frequencies for rotation omega1 about the beam axis.

Three models, all for one bending mode pair k (exact tip-mass modes decouple by k):

``paper``
    Eq. (11): the paper drops the centrifugal omega1^2 terms between Eqs. (8) and (9),
    so omega = sqrt(Omega_k^2 + omega1^2) -+ omega1.
``complete``
    Keeps the centrifugal terms. In the rotating (sensor) frame the symmetric beam
    then has omega = |Omega_k -+ omega1|: the inertial-frame frequency stays Omega_k.
``rotor``
    The rigid rotor of Eqs. (12)-(13): omega = sqrt(omega1^2 + K L^2 / I0) -+ omega1,
    K = 3 E I / L^3, I0 = m L^3 / 3 + M_L L^2.

For I22 != I33 the ``paper`` and ``complete`` models use the quartic
lambda^4 - (a + b + 4 omega1^2) lambda^2 + a b = 0 of the pair
q'' - 2 w1 p' + a q = 0, p'' + 2 w1 q' + b p = 0, with a = Omega_u2^2 - c w1^2,
b = Omega_u3^2 - c w1^2 (c = 0 for ``paper``, 1 for ``complete``); it reduces to
the expressions above when a = b. A negative lambda^2 (divergence) gives NaN.
"""

from __future__ import annotations

import numpy as np

from gyro_sim_ros.errors import ParameterError
from gyro_sim_ros.physics.parameters import BeamParameters

MODELS = ("paper", "complete", "rotor")


def rotor_frequency_rad_s(params: BeamParameters, direction: int = 3) -> float:
    """sqrt(K L^2 / I0) of Eqs. (12)-(13) at omega1 = 0 [rad/s]."""
    stiffness = 3.0 * params.bending_stiffness(direction) / params.length_m**3
    inertia = (params.mass_per_length_kg_m * params.length_m**3 / 3.0
               + params.tip_mass_kg * params.length_m**2)
    return float(np.sqrt(stiffness * params.length_m**2 / inertia))


def _pair_frequencies(a: np.ndarray, b: np.ndarray, omega1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Roots of lambda^4 - (a + b + 4 w1^2) lambda^2 + a b = 0 (lower, upper) [rad/s]."""
    half_sum = 0.5 * (a + b) + 2.0 * omega1**2
    # stable form of half_sum +- sqrt(half_sum^2 - a b)
    discriminant = 0.25 * (a - b) ** 2 + omega1**2 * (2.0 * (a + b) + 4.0 * omega1**2)
    root = np.sqrt(np.where(discriminant >= 0.0, discriminant, np.nan))
    upper_sq = half_sum + root
    with np.errstate(divide="ignore", invalid="ignore"):
        lower_sq = np.where(upper_sq != 0.0, a * b / upper_sq, half_sum - root)
    lower = np.sqrt(np.where(lower_sq >= 0.0, lower_sq, np.nan))
    upper = np.sqrt(np.where(upper_sq >= 0.0, upper_sq, np.nan))
    return lower, upper


def closed_form_frequencies(params: BeamParameters, omega1_rad_s: float | np.ndarray,
                            model: str = "paper", mode: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper frequencies of bending mode pair ``mode`` at spin ``omega1`` [rad/s].

    Parameters
    ----------
    params : BeamParameters
    omega1_rad_s : float or ndarray
        Base rotation rate about the beam axis a1 [rad/s].
    model : {'paper', 'complete', 'rotor'}
        See the module docstring. ``rotor`` has one mode only.
    mode : int
        Mode number k >= 1 (root k of Eq. 10).
    """
    if model not in MODELS:
        raise ParameterError(f"model must be one of {MODELS}, got {model!r}")
    omega1 = np.abs(np.asarray(omega1_rad_s, dtype=float))
    if not np.all(np.isfinite(omega1)):
        raise ParameterError("omega1 must be finite")
    if model == "rotor":
        if mode != 1:
            raise ParameterError("the rigid-rotor model has a single mode (mode=1)")
        base = rotor_frequency_rad_s(params)
        radius = np.sqrt(base**2 + omega1**2)
        return radius - omega1, radius + omega1
    from gyro_sim_ros.physics.modes import natural_frequencies_rad_s  # scipy: the CLI reads MODELS only
    omega_u2 = natural_frequencies_rad_s(params, mode, direction=2)[-1]
    omega_u3 = natural_frequencies_rad_s(params, mode, direction=3)[-1]
    softening = omega1**2 if model == "complete" else 0.0
    return _pair_frequencies(omega_u2**2 - softening, omega_u3**2 - softening, omega1)


def figure3_table(params: BeamParameters, omega1_rad_s: np.ndarray) -> dict[str, np.ndarray]:
    """Columns of Figs. 3-4: beam (Eq. 11), complete model and rotor (Eq. 13) [rad/s]."""
    beam_lo, beam_hi = closed_form_frequencies(params, omega1_rad_s, "paper")
    full_lo, full_hi = closed_form_frequencies(params, omega1_rad_s, "complete")
    rotor_lo, rotor_hi = closed_form_frequencies(params, omega1_rad_s, "rotor")
    return {
        "omega1": np.asarray(omega1_rad_s, dtype=float),
        "beam_lower": beam_lo, "beam_upper": beam_hi,
        "rotor_lower": rotor_lo, "rotor_upper": rotor_hi,
        "complete_lower": full_lo, "complete_upper": full_hi,
        "difference_lower": beam_lo - rotor_lo, "difference_upper": beam_hi - rotor_hi,
    }
