"""Exact-discretisation engine: the beam model stepped in real time.

Over a step in which the base motion and the tip forces are held constant, the
first-order modal equations (``equations.py``) are linear with constant
coefficients and a harmonic drive:

    y' = A y + b + g sin(omega_d t + phi),      y = [x; x'].

With A = V diag(lambda) V^-1 and eta = V^-1 y, every mode j is solved exactly,

    eta_j(tau) = e^{lambda_j tau} eta_j(0) + beta_j E(lambda_j, 0, tau)
                 + gamma_j / (2i) [e^{i phi0} E(lambda_j, i omega_d, tau)
                                   - e^{-i phi0} E(lambda_j, -i omega_d, tau)],

    E(a, c, tau) = int_0^tau e^{a (tau - s)} e^{c s} ds = (e^{a tau} - e^{c tau}) / (a - c),

evaluated through exprel when a ~ c (drive at an undamped resonance, a zero
eigenvalue), so no step length and no drive frequency is special. The states are
scaled by the modal frequencies before the eigen-decomposition, which keeps the
decomposition's rounding at the level of eps * omega, not eps * omega^2. If A is
defective (not diagonalisable to within 1e8 in condition number) the step falls
back to the matrix exponential of the system augmented with the drive oscillator.

The engine steps a *bank* of B beams of one model at once (B = 3 for a triad), so
that the small linear algebra of all beams goes through one batched LAPACK call.
Eigen-decompositions are cached by the inputs that set A (omega, omega', f_D), so
repeated inputs cost no new decomposition; b and the drive are applied per step.
``simulate_track`` is the batch path for a whole known input history: it
decomposes every distinct step in one call and only the state recursion runs
step by step.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from gyro_sim_ros.errors import InputError
from gyro_sim_ros.physics.equations import BeamModel, force_coefficients, stiffness_coefficients
from gyro_sim_ros.physics.forces import TipForces
from gyro_sim_ros.physics.motion import BaseMotion
from gyro_sim_ros.physics.validation import finite_vector, positive_int, real_scalar

_NO_FORCES = TipForces()
_EXPREL_SWITCH = 1e-3          # |z| below which exprel uses its series
_DEFECTIVE_CONDITION = 1e8     # cond(V) above which the eigen-solution is not trusted


@dataclass(frozen=True)
class DriveInput:
    """Harmonic tip drive over a step: amplitude_n[k] sin(omega t + phase) along a2, a3.

    Attributes
    ----------
    amplitude_n : tuple (2,)
        Drive force amplitudes along a2 and a3 [N].
    frequency_rad_s : float
        Drive frequency omega_d [rad/s].
    phase_rad : float
        Phase phi of the drive at t = 0 (absolute time) [rad].
    """

    amplitude_n: tuple[float, float] = (0.0, 0.0)
    frequency_rad_s: float = 0.0
    phase_rad: float = 0.0

    def __post_init__(self) -> None:
        amplitude = finite_vector("amplitude_n", self.amplitude_n, 2)
        object.__setattr__(self, "amplitude_n", (float(amplitude[0]), float(amplitude[1])))
        object.__setattr__(self, "frequency_rad_s",
                           real_scalar("frequency_rad_s", self.frequency_rad_s, non_negative=True))
        object.__setattr__(self, "phase_rad", real_scalar("phase_rad", self.phase_rad))

    def phase_at(self, time_s: float) -> float:
        """omega_d t + phi reduced to [0, 2 pi)."""
        return math.fmod(self.frequency_rad_s * time_s + self.phase_rad, 2.0 * math.pi)

    def force_n(self, time_s: float) -> np.ndarray:
        """(f_2, f_3) at ``time_s`` [N]."""
        return np.array(self.amplitude_n) * math.sin(self.frequency_rad_s * time_s + self.phase_rad)


NO_DRIVE = DriveInput()


def exprel(z: np.ndarray) -> np.ndarray:
    """(e^z - 1) / z for complex z, accurate near 0 (value 1 at z = 0)."""
    z = np.asarray(z, dtype=complex)
    small = np.abs(z) < _EXPREL_SWITCH
    safe = np.where(small, 1.0, z)
    series = 1.0 + z * (0.5 + z * (1.0 / 6.0 + z * (1.0 / 24.0 + z * (1.0 / 120.0 + z / 720.0))))
    return np.where(small, series, np.expm1(safe) / safe)


class FirstOrderForm:
    """y' = A y + b + g sin(.) of a model, with A, b, g linear in the step's inputs.

    A = a_terms[0] + sum_k c_k a_terms[k] with c = [stiffness coefficients 1..6, w1]
    (``equations.stiffness_coefficients``), b = force_coefficients @ b_terms, and
    g = drive amplitudes @ g_terms. Inputs may be stacked (leading axes).
    """

    def __init__(self, model: BeamModel) -> None:
        size = 2 * model.n_modes
        inv_mass = np.linalg.inv(model.mass)
        blocks = []
        for term in model.stiffness_terms:
            a = np.zeros((2 * size, 2 * size))
            a[size:, :size] = -inv_mass @ term
            blocks.append(a)
        blocks[0][:size, size:] = np.eye(size)
        blocks[0][size:, size:] = -inv_mass @ model.damping
        gyro = np.zeros((2 * size, 2 * size))
        gyro[size:, size:] = -inv_mass @ (2.0 * model.coriolis_unit)
        blocks.append(gyro)
        self.model = model
        self.a_terms = np.array(blocks)
        self.b_terms = np.concatenate([np.zeros((6, size)), model.force_terms @ inv_mass.T], axis=1)
        self.g_terms = self.b_terms[:2]          # unit tip forces along a2, a3
        self.scale = _state_scale(model)
        n = model.n_modes
        output = np.zeros((2, 2 * size))
        output[0, :n] = model.basis.tip_shape
        output[1, n:size] = model.basis.tip_shape
        self.tip_output = output                 # (u2(L), u3(L)) = tip_output @ y
        self.mode_blocks = _mode_blocks(self.a_terms, n)
        self.undamped = not np.any(model.damping)
        self.linear = _LinearMap(self)

    def conservative(self, angular_acceleration: np.ndarray) -> np.ndarray:
        """Per step: True where the step's system conserves energy (no damping, omega1' = 0)."""
        return np.logical_and(self.undamped, np.asarray(angular_acceleration)[..., 0] == 0.0)

    def decoupled(self, spring_n_per_m: np.ndarray) -> bool:
        """True when A splits into one 4 x 4 block per mode (orthogonal modes, no f_D)."""
        return self.mode_blocks is not None and not np.any(spring_n_per_m)

    def a_matrix(self, angular_velocity: np.ndarray, angular_acceleration: np.ndarray,
                 spring_n_per_m: np.ndarray) -> np.ndarray:
        """A for stacked steps (shape (..., 4n, 4n))."""
        coeffs = stiffness_coefficients(angular_velocity, angular_acceleration, spring_n_per_m,
                                        self.model.centrifugal)
        w1 = np.asarray(angular_velocity, dtype=float)[..., :1]
        weights = np.concatenate([coeffs, w1], axis=-1)
        return np.tensordot(weights, self.a_terms, axes=1)

    def b_vector(self, inputs: "StepInputs") -> np.ndarray:
        """b for stacked steps (shape (..., 4n))."""
        return force_coefficients(inputs.angular_velocity, inputs.angular_acceleration,
                                  inputs.specific_force, inputs.tip_force_n) @ self.b_terms


_SPRING_TERMS = (3, 4)

# Feature vector phi of a step (one row per beam), in which A, b and g are linear:
# [1, w1, w2, w3, w1', w2', w3', w1^2, w2^2, w3^2, w2 w3, w1 w2, w1 w3, f_S2, f_S3, a2, a3, F2, F3]
# (F: drive amplitudes). Springs f_D are not in phi: the closed form only runs without them.
_N_FEATURES = 19
_SQ_LEFT = np.array([0, 1, 2, 1, 0, 0])
_SQ_RIGHT = np.array([0, 1, 2, 2, 1, 2])


def _features(w: np.ndarray, dw: np.ndarray, tip: np.ndarray, specific: np.ndarray,
              amplitude: np.ndarray) -> np.ndarray:
    """phi (B, 19) of stacked step inputs (see ``_N_FEATURES``)."""
    ones = np.ones((w.shape[0], 1))
    return np.concatenate([ones, w, dw, w[:, _SQ_LEFT] * w[:, _SQ_RIGHT], tip, specific[:, 1:],
                           amplitude], axis=1)


class _LinearMap:
    """phi @ matrix = [per-block quadratic-eigenproblem coefficients (if decoupled), b, g].

    For mode block k (states q_k, p_k and their rates) A = [[0, I], [-K, -D]], i.e.
    x'' + D x' + K x = 0 with 2 x 2 K, D. In units of the block frequency omega_k
    (mu = lambda / omega_k, K~ = K / omega_k^2, D~ = D / omega_k) the eight numbers
    kept per block are [dbar, kbar, d', kappa, D12, K12, D21, K21] with
    dbar = (D11 + D22) / 2, kbar = (K11 + K22) / 2, d' = (D11 - D22) / 2,
    kappa = (K11 - K22) / 2 (differences taken term by term, so a symmetric beam's
    splitting is not lost to rounding of omega^2).
    """

    def __init__(self, form: "FirstOrderForm") -> None:
        model = form.model
        size = 4 * model.n_modes
        weights = np.zeros((_N_FEATURES, 8))          # phi -> A weights [1, c1..c6, w1]
        centrifugal = 1.0 if model.centrifugal else 0.0
        weights[0, 0] = 1.0
        weights[9, 1], weights[7, 1] = 1.0, centrifugal
        weights[8, 2], weights[7, 2] = 1.0, centrifugal
        weights[10, 5] = 1.0
        weights[4, 6] = 1.0
        weights[1, 7] = 1.0
        forces = np.zeros((_N_FEATURES, 6))           # phi -> force_coefficients
        forces[13, 0] = forces[14, 1] = forces[15, 2] = forces[16, 3] = 1.0
        forces[6, 4] = forces[11, 4] = 1.0
        forces[12, 5], forces[5, 5] = 1.0, -1.0
        drive = np.zeros((_N_FEATURES, 2))
        drive[17, 0] = drive[18, 1] = 1.0
        parts = []
        self.blocks = form.mode_blocks
        if self.blocks is not None:
            terms = form.a_terms
            n_blocks = self.blocks.shape[0]
            coeffs = np.zeros((terms.shape[0], n_blocks, 8))
            scales = np.empty(n_blocks)
            for k, (q, p, qd, pd) in enumerate(self.blocks):
                omega = math.sqrt(-terms[0][pd, p])
                scales[k] = omega
                stiff = -terms[:, [qd, pd]][:, :, [q, p]] / omega**2
                damp = -terms[:, [qd, pd]][:, :, [qd, pd]] / omega
                coeffs[:, k] = np.stack([
                    (damp[:, 0, 0] + damp[:, 1, 1]) / 2, (stiff[:, 0, 0] + stiff[:, 1, 1]) / 2,
                    (damp[:, 0, 0] - damp[:, 1, 1]) / 2, (stiff[:, 0, 0] - stiff[:, 1, 1]) / 2,
                    damp[:, 0, 1], stiff[:, 0, 1], damp[:, 1, 0], stiff[:, 1, 0]], axis=1)
            parts.append(weights @ coeffs.reshape(terms.shape[0], -1))
            self.scales = scales
            self.n_blocks = n_blocks
            # assembly of the half operators: block k, branch e -> column 2 k + e
            cols = 2 * np.arange(n_blocks)[:, None, None] + np.arange(2)[None, None, :]
            self.rows = self.blocks[:, :, None]          # (nb, 4, 1)
            self.cols = cols                             # (nb, 1, 2)
            self.half = 2 * n_blocks
            # lane l = (beam, block k, branch e): flat index of its 4 states in (B, s, m)
            beams = np.arange(_MAX_LANES // (2 * n_blocks))
            state = self.blocks[None, :, None, :]                           # (1, nb, 1, 4)
            column = (2 * np.arange(n_blocks)[:, None] + np.arange(2)[None, :])[None, :, :, None]
            flat = (beams[:, None, None, None] * size + state) * self.half + column
            self.lane_index = np.ascontiguousarray(
                np.moveaxis(flat.reshape(-1, 4), 1, 0))                     # (4, lanes)
            self.lane_scales = np.tile(np.repeat(scales, 2), len(beams)).astype(complex)
        self.n_coeffs = sum(part.shape[1] for part in parts)
        parts.append(forces @ form.b_terms)
        parts.append(drive @ form.g_terms)
        self.matrix = np.ascontiguousarray(np.concatenate(parts, axis=1))
        self.size = size
        self.tip_output = form.tip_output


# Closed-form eigen-solution of one 2-DOF block (see _LinearMap): det(mu^2 + mu D + K) = 0
# is written s^2 = q(mu) with s = mu^2 + dbar mu + kbar and
# q(mu) = (mu d' + kappa)^2 + (mu D12 + K12)(mu D21 + K21), so the two upper-half-plane
# roots solve mu = -dbar/2 + i sqrt(kbar - dbar^2/4 - e sqrt(q(mu))), e = +-1: a fixed
# point whose contraction is ~ |q'| / (4 |r|) ~ omega1 / omega (tiny), with both close
# roots of a near-degenerate (mode-matched) pair kept apart by the sign e. Products for
# q2, q1, q0 (q = q2 mu^2 + q1 mu + q0) and dbar^2, taken from the eight coefficients:
_PRODUCT_LEFT = np.array([2, 4, 2, 4, 6, 3, 5, 0])
_PRODUCT_RIGHT = np.array([2, 6, 3, 7, 5, 3, 7, 0])
_PRODUCT_SUM = np.zeros((8, 4))
_PRODUCT_SUM[[0, 1], 0] = 1.0                  # q2 = d'^2 + D12 D21
_PRODUCT_SUM[[2, 3, 4], 1] = [2.0, 1.0, 1.0]   # q1 = 2 d' kappa + D12 K21 + D21 K12
_PRODUCT_SUM[[5, 6], 2] = 1.0                  # q0 = kappa^2 + K12 K21
_PRODUCT_SUM[7, 3] = 0.25                      # dbar^2 / 4
_PRODUCT_SUM_T = np.ascontiguousarray(_PRODUCT_SUM.T).astype(complex)
_MAX_LANES = 4096
_BRANCH_LANES = np.tile(np.array([1.0 + 0j, -1.0 + 0j]), _MAX_LANES // 2)
_FIXED_POINT_MIN, _FIXED_POINT_MAX = 5, 5
_OSCILLATORY = 0.1           # Im(mu) of every root at least this (scaled): real system, paired
_CONDITION_FAST = 1e3        # eigenvalue condition number above which the eig path is used


class _HalfOperator:
    """Eigen-solution of a bank whose A has complex-conjugate eigenpairs only.

    Only the upper-half-plane eigenvalues are kept (``rates`` (B, m), m = s / 2) with
    their right vectors ``vectors`` (B, s, m) and left rows, stored transposed as
    ``inverse_t`` (B, s, m); y = 2 Re(vectors @ eta) for a real state.
    """

    __slots__ = ("rates", "vectors", "inverse_t", "tip_vectors", "neg_inv_rates", "min_rate")

    def __init__(self, rates, vectors, inverse_t, tip_vectors) -> None:
        self.rates = rates
        self.vectors = vectors
        self.inverse_t = inverse_t
        self.tip_vectors = tip_vectors
        self.neg_inv_rates = -1.0 / rates
        self.min_rate = float(np.abs(rates).min())


def _closed_form_operator(linear: _LinearMap, coeffs: np.ndarray,
                          conservative: np.ndarray | None) -> _HalfOperator | None:
    """Half operator of a decoupled bank from its block coefficients, or None (use eig).

    Works on "lanes" l = (beam, block, branch), flattened, so every operation is on
    contiguous complex vectors (numpy call overhead dominates at this size).
    """
    count = coeffs.shape[0]
    lanes = count * linear.half
    if lanes > _MAX_LANES:
        return None
    f = np.repeat(coeffs.reshape(count * linear.n_blocks, 8).T, 2, axis=1).astype(complex, order="C")
    prod = _PRODUCT_SUM_T @ (f[_PRODUCT_LEFT] * f[_PRODUCT_RIGHT])        # (4, lanes)
    q2, q1, q0 = prod[0], prod[1], prod[2]
    shift = -0.5 * f[0]
    base = f[1] - prod[3]
    sign = _BRANCH_LANES[:lanes]
    mu = np.sqrt(base)
    mu *= 1j
    mu += shift
    previous = math.inf
    converged = False
    for iteration in range(_FIXED_POINT_MAX):
        r = q2 * mu
        r += q1
        r *= mu
        r += q0
        r = np.sqrt(r)
        r *= sign
        new = np.sqrt(base - r)
        new *= 1j
        new += shift
        if iteration + 2 >= _FIXED_POINT_MIN:
            # linear convergence with a tiny ratio (~ omega1 / omega); a fixed iteration count
            # per lane keeps every beam's result independent of the others in the bank
            delta = float(np.abs(new - mu).max())
            if iteration + 1 == _FIXED_POINT_MIN and (delta <= 2e-15 or (delta <= 1e-13 and delta <= 1e-3 * previous)):
                mu = new
                converged = True
                break
            previous = delta
        mu = new
    if not converged:
        return None
    kl = mu * f[2] + f[3]
    nb = -(mu * f[4] + f[5])
    nc = -(mu * f[6] + f[7])
    plus, minus = r + kl, r - kl                 # s +- kappa(mu), s = e r at the root
    first = np.abs(plus) >= np.abs(minus)
    x0 = np.where(first, nb, minus)
    x1 = np.where(first, plus, nc)
    z0 = np.where(first, nc, minus)
    z1 = np.where(first, plus, nb)
    # left rows: [z^T (mu + D~), z^T] / (z^T (2 mu + D~) x)   (scaled units)
    l0 = z0 * (mu + f[0] + f[2]) + z1 * f[6]
    l1 = z0 * f[4] + z1 * (mu + f[0] - f[2])
    norm = l0 * x0 + l1 * x1 + mu * (z0 * x0 + z1 * x1)
    modulus = np.abs(mu)
    ok = mu.imag >= _OSCILLATORY * modulus
    ok &= ((np.abs(x0) + np.abs(x1)) * (np.abs(z0) + np.abs(z1)) * (1.0 + modulus * modulus)
           < _CONDITION_FAST * np.abs(norm))
    if not ok.all():
        return None
    if conservative is not None:
        rounding = np.repeat(conservative, linear.half) & (np.abs(mu.real) < 1e-9 * modulus)
        mu = np.where(rounding, 1j * mu.imag, mu)
    omega = linear.lane_scales[:lanes]
    lam = mu * omega
    inv_norm = 1.0 / norm
    right = np.empty((4, lanes), dtype=complex)
    right[0] = x0
    right[1] = x1
    np.multiply(lam, x0, out=right[2])
    np.multiply(lam, x1, out=right[3])
    left = np.empty((4, lanes), dtype=complex)
    np.multiply(l0, inv_norm, out=left[0])
    np.multiply(l1, inv_norm, out=left[1])
    inv_norm /= omega
    np.multiply(z0, inv_norm, out=left[2])
    np.multiply(z1, inv_norm, out=left[3])
    size, half = linear.size, linear.half
    vectors = np.zeros((count, size, half), dtype=complex)
    inverse_t = np.zeros((count, size, half), dtype=complex)
    where = linear.lane_index[:, :lanes]
    vectors.reshape(-1)[where] = right
    inverse_t.reshape(-1)[where] = left
    return _HalfOperator(lam.reshape(count, half), vectors, inverse_t, linear.tip_output @ vectors)


def _mode_blocks(a_terms: np.ndarray, n_modes: int) -> np.ndarray | None:
    """State indices [k, n+k, 2n+k, 3n+k] of each mode k if A couples no two modes.

    Exact tip-mass modes make M, K1 and C diagonal, so, without electrostatic
    springs, every coupling in A (Coriolis, centrifugal, w2 w3, w1') stays inside
    one mode's (q_k, p_k) pair. Entries below 1e-11 of a term's largest (the
    rounding of the modal integrals) are cleared in ``a_terms`` when so.
    """
    size = a_terms.shape[1]
    index = np.arange(size) % n_modes
    cross = index[:, None] != index[None, :]
    for k, term in enumerate(a_terms):
        if k in _SPRING_TERMS:
            continue
        tiny = np.abs(term) <= 1e-11 * np.abs(term).max(initial=0.0)
        if np.any(cross & ~tiny):
            return None
    for k, term in enumerate(a_terms):
        if k not in _SPRING_TERMS:
            term[cross] = 0.0
    return np.array([[k, n_modes + k, 2 * n_modes + k, 3 * n_modes + k] for k in range(n_modes)])


def _state_scale(model: BeamModel) -> np.ndarray:
    """Per-state scale [omega_i for displacements, 1 for velocities]."""
    frequencies = np.sqrt(np.diag(model.structural_stiffness) / np.diag(model.mass))
    return np.concatenate([frequencies, np.ones_like(frequencies)])


def _stacked(name: str, value: object, width: int, count: int | None) -> np.ndarray:
    """``value`` as a finite float array of shape (count, width) (broadcast from (width,))."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be numbers, got {value!r}") from exc
    if array.ndim == 1:
        array = array.reshape(1, -1)
    rows = array.shape[0] if array.ndim == 2 else -1
    if array.ndim != 2 or array.shape[1] != width or (count is not None and rows not in (1, count)):
        raise InputError(f"{name} must have shape (B, {width}), got {np.shape(value)}")
    if count is not None and rows == 1 and count > 1:
        array = np.repeat(array, count, axis=0)
    if not np.isfinite(array).all():
        raise InputError(f"{name} must be finite")
    return array


@dataclass(frozen=True, eq=False)
class StepInputs:
    """Inputs held over one step, one row per beam (B rows; all SI, beam frame).

    Attributes
    ----------
    angular_velocity, angular_acceleration : ndarray (B, 3)
        omega [rad/s] and omega' [rad/s^2].
    specific_force : ndarray (B, 3)
        dV/dt + omega x V - g at the beam root [m/s^2].
    tip_force_n : ndarray (B, 2)
        Static tip forces (f_S2, f_S3) [N] (rebalance, noise, bias), zero by default.
    spring_n_per_m : ndarray (B, 2)
        Electrostatic springs (f_D2, f_D3) [N/m], zero by default.
    """

    angular_velocity: np.ndarray
    angular_acceleration: np.ndarray
    specific_force: np.ndarray
    tip_force_n: np.ndarray = (0.0, 0.0)
    spring_n_per_m: np.ndarray = (0.0, 0.0)

    def __post_init__(self) -> None:
        rates = _stacked("angular_velocity", self.angular_velocity, 3, None)
        count = rates.shape[0]
        object.__setattr__(self, "angular_velocity", rates)
        for name, width in (("angular_acceleration", 3), ("specific_force", 3),
                            ("tip_force_n", 2), ("spring_n_per_m", 2)):
            object.__setattr__(self, name, _stacked(name, getattr(self, name), width, count))

    @property
    def count(self) -> int:
        """Number of beams B."""
        return self.angular_velocity.shape[0]

    @classmethod
    def from_motion(cls, motion: BaseMotion, forces: TipForces = _NO_FORCES) -> "StepInputs":
        """Single-beam inputs from a :class:`BaseMotion` and :class:`TipForces`."""
        return cls(motion.angular_velocity, motion.angular_acceleration, motion.specific_force,
                   forces.sense_force_n, forces.spring_n_per_m)

    def rows(self, start: int, stop: int) -> "StepInputs":
        """Rows start..stop-1 as new inputs."""
        return StepInputs(self.angular_velocity[start:stop], self.angular_acceleration[start:stop],
                          self.specific_force[start:stop], self.tip_force_n[start:stop],
                          self.spring_n_per_m[start:stop])

    def a_key(self) -> bytes:
        """Bytes of the inputs that set A (cache key)."""
        return (self.angular_velocity.tobytes() + self.angular_acceleration.tobytes()
                + self.spring_n_per_m.tobytes())


@dataclass(frozen=True, eq=False)
class BankOperator:
    """Eigen-solution of y' = A y for every beam of a bank (module docstring).

    ``rates`` (B, s); ``vectors``/``inverse`` (B, s, s) act on physical states;
    ``tip_vectors`` (B, 2, s) = tip_output @ vectors. Beams whose A is defective
    have ``defective[b]`` set and are propagated with the augmented exponential of
    ``generator[b]``.
    """

    rates: np.ndarray
    vectors: np.ndarray
    inverse: np.ndarray
    tip_vectors: np.ndarray
    generator: np.ndarray
    defective: np.ndarray


def decompose(form: FirstOrderForm, a: np.ndarray, decoupled: bool = False,
              conservative: np.ndarray | None = None) -> BankOperator:
    """Batched eigen-decomposition of A (B, s, s) in frequency-scaled states.

    With ``decoupled`` (see :meth:`FirstOrderForm.decoupled`) each mode's 4 x 4
    block is decomposed on its own, in one batched call: same result, less work.
    Where ``conservative[b]`` (no damping, omega1' = 0: a gyroscopic Hamiltonian
    system) the rounding-level real parts of oscillatory eigenvalues are cleared,
    so an undamped beam keeps its energy exactly over hour-long runs.
    """
    scale = form.scale
    scaled = (a * scale[:, None]) / scale[None, :]
    if decoupled:
        rates, vectors_scaled, inverse_scaled = _blockwise_eig(scaled, form.mode_blocks)
    else:
        rates, vectors_scaled = np.linalg.eig(scaled)
        with np.errstate(all="ignore"):
            inverse_scaled = np.linalg.inv(vectors_scaled)
    condition = (np.abs(vectors_scaled).sum(axis=1).max(axis=1)
                 * np.abs(inverse_scaled).sum(axis=1).max(axis=1))
    defective = ~np.isfinite(condition) | (condition > _DEFECTIVE_CONDITION)
    if conservative is not None and np.any(conservative):
        rounding = np.abs(rates.real) < 1e-9 * np.abs(rates)
        rates = np.where(conservative[:, None] & rounding, 1j * rates.imag, rates)
    vectors = vectors_scaled / scale[None, :, None]
    inverse = inverse_scaled * scale[None, None, :]
    return BankOperator(rates, vectors, inverse, form.tip_output @ vectors, a, defective)


def _closed_form_full(form: FirstOrderForm, w: np.ndarray, dw: np.ndarray,
                      spring: np.ndarray) -> BankOperator | None:
    """The closed-form eigen-solution as a full :class:`BankOperator` (conjugates added), or None.

    The batch path uses it where the streaming path does, so both see the same
    (rounding-exact) eigenvalues, which matters over hour-long tracks.
    """
    if form.mode_blocks is None or np.any(spring):
        return None
    count = w.shape[0]
    zeros2 = np.zeros((count, 2))
    coeffs = _features(w, dw, zeros2, np.zeros_like(w), zeros2) @ form.linear.matrix[:, :form.linear.n_coeffs]
    conservative = form.conservative(dw) if form.undamped else None
    half = _closed_form_operator(form.linear, coeffs, conservative)
    if half is None:
        return None
    rates = np.concatenate([half.rates, half.rates.conj()], axis=1)
    vectors = np.concatenate([half.vectors, half.vectors.conj()], axis=2)
    inverse_t = np.concatenate([half.inverse_t, half.inverse_t.conj()], axis=2)
    a = form.a_matrix(w, dw, spring)
    return BankOperator(rates, vectors, np.swapaxes(inverse_t, 1, 2), form.tip_output @ vectors, a,
                        np.zeros(count, dtype=bool))


def _blockwise_eig(scaled: np.ndarray, blocks: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eigen-decomposition of block-diagonal (after permutation) matrices, block by block."""
    count, size = scaled.shape[0], scaled.shape[1]
    n_blocks, width = blocks.shape
    rows, cols = blocks[:, :, None], blocks[:, None, :]
    sub = scaled[:, rows, cols].reshape(count * n_blocks, width, width)
    sub_rates, sub_vectors = np.linalg.eig(sub)
    with np.errstate(all="ignore"):
        sub_inverse = np.linalg.inv(sub_vectors)
    rates = np.empty((count, size), dtype=complex)
    rates[:, blocks] = sub_rates.reshape(count, n_blocks, width)
    vectors = np.zeros((count, size, size), dtype=complex)
    inverse = np.zeros((count, size, size), dtype=complex)
    vectors[:, rows, cols] = sub_vectors.reshape(count, n_blocks, width, width)
    inverse[:, rows, cols] = sub_inverse.reshape(count, n_blocks, width, width)
    return rates, vectors, inverse


def bank_modal(rates: np.ndarray, eta0: np.ndarray, beta: np.ndarray, gamma: np.ndarray,
               omega: np.ndarray, phase0: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Exact modal coordinates eta(tau) of every beam (module docstring), shape (B, K, s).

    ``rates``, ``eta0``, ``beta``, ``gamma`` are (B, s); ``omega``, ``phase0`` (B,);
    ``tau`` is (K,) shared offsets or (B, K) per beam. The three convolutions
    E(lambda, c, tau) for c = 0, +i omega, -i omega are formed in one pass.
    """
    count = rates.shape[0]
    tau_b = np.broadcast_to(tau, (count, np.shape(tau)[-1]))
    spin = 1j * np.asarray(omega, dtype=float)
    c = np.stack([np.zeros(count, dtype=complex), spin, -spin])          # (3, B)
    diff = rates[None, :, :] - c[:, :, None]                             # (3, B, s)
    exp_rates = np.exp(rates[:, None, :] * tau_b[:, :, None])            # (B, K, s)
    exp_c = np.exp(c[:, :, None] * tau_b[None, :, :])[..., None]         # (3, B, K, 1)
    near = np.abs(diff) * tau_b.max(axis=1, initial=0.0)[None, :, None] < _EXPREL_SWITCH
    any_near = near.any()
    safe = np.where(near, 1.0, diff) if any_near else diff
    conv = (exp_rates[None] - exp_c) / safe[:, :, None, :]              # (3, B, K, s)
    if any_near:
        series = tau_b[None, :, :, None] * exp_c * exprel(diff[:, :, None, :] * tau_b[None, :, :, None])
        conv = np.where(near[:, :, None, :], series, conv)
    rot = np.exp(1j * np.asarray(phase0, dtype=float))[:, None, None]
    half_gamma = (gamma / 2j)[:, None, :]
    return (exp_rates * eta0[:, None, :] + beta[:, None, :] * conv[0]
            + half_gamma * (rot * conv[1] - conv[2] / rot))


_REGULAR = 3e-2   # |rate - c| h above which the harmonic-coefficient form is used


def propagate(form: FirstOrderForm, operator: BankOperator, states: np.ndarray, b: np.ndarray,
              g: np.ndarray, omega: np.ndarray, phase0: np.ndarray, offsets: np.ndarray,
              duration: float) -> tuple[np.ndarray, np.ndarray]:
    """Tips at ``offsets`` (B, K, 2) and states at ``duration`` (B, s) of one bank step.

    Usually in the harmonic-coefficient form eta(tau) = e^{lambda tau} A + C
    + P e^{i w tau} + N e^{-i w tau} (one complex exponential per sample and mode,
    projected on the tip outputs before anything else); where a rate comes within
    0.03 / h of 0 or of +-i omega (near an undamped resonance) the whole step uses the
    exprel form of :func:`bank_modal` instead; defective beams use the exponential.
    """
    inverse = operator.inverse
    eta0 = np.einsum("bij,bj->bi", inverse, states)
    beta = np.einsum("bij,bj->bi", inverse, b)
    gamma = np.einsum("bij,bj->bi", inverse, g)
    rates = operator.rates
    spin = 1j * omega[:, None]
    scale = max(duration, float(offsets.max(initial=0.0)))
    regular = ((beta == 0) | (np.abs(rates) * scale > _REGULAR)) & (
        (gamma == 0) | ((np.abs(spin - rates) * scale > _REGULAR) & (np.abs(spin + rates) * scale > _REGULAR)))
    if regular.all():
        tips, end = _coefficient_form(operator, eta0, beta, gamma, spin, phase0, offsets, duration)
    else:
        eta = bank_modal(rates, eta0, beta, gamma, omega, phase0, np.append(offsets, duration))
        tips = np.einsum("bks,bos->bko", eta[:, :-1, :], operator.tip_vectors).real
        end = eta[:, -1, :]
    new_states = np.einsum("bis,bs->bi", operator.vectors, end).real
    for beam in np.nonzero(operator.defective)[0]:
        exact = augmented_states(operator.generator[beam], states[beam], b[beam], g[beam],
                                 omega[beam], phase0[beam], np.append(offsets, duration))
        tips[beam] = exact[:-1] @ form.tip_output.T
        new_states[beam] = exact[-1]
    return tips, new_states


def _coefficient_form(operator: BankOperator, eta0: np.ndarray, beta: np.ndarray, gamma: np.ndarray,
                      spin: np.ndarray, phase0: np.ndarray, offsets: np.ndarray,
                      duration: float) -> tuple[np.ndarray, np.ndarray]:
    """Tips and end modal state through A, C, P, N (see :func:`propagate`)."""
    rates = operator.rates
    rot = np.exp(1j * phase0)[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        c = np.where(beta == 0, 0.0, -beta / rates)
        p = np.where(gamma == 0, 0.0, gamma * rot / (2j * (spin - rates)))
        n = np.where(gamma == 0, 0.0, gamma / rot / (2j * (spin + rates)))
    a = eta0 - c - p - n
    w_plus = np.exp(spin * duration)
    end = np.exp(rates * duration) * a + c + p * w_plus + n / w_plus
    tips = np.zeros((rates.shape[0], offsets.size, 2))
    if offsets.size:
        weights = operator.tip_vectors                                 # (B, 2, s)
        decaying = np.exp(rates[:, None, :] * offsets[None, :, None]) * a[:, None, :]
        harmonic = np.exp(spin * offsets[None, :])[:, :, None]         # (B, K, 1)
        pw = np.einsum("bs,bos->bo", p, weights)[:, None, :]
        nw = np.einsum("bs,bos->bo", n, weights)[:, None, :]
        cw = np.einsum("bs,bos->bo", c, weights)[:, None, :]
        tips = (np.einsum("bks,bos->bko", decaying, weights) + cw + harmonic * pw + nw / harmonic).real
    return tips, end


def _grid_exp(rates: np.ndarray, first: float, spacing: float, count: int) -> np.ndarray:
    """exp(rates * (first + j spacing)) for j < count, shape (B, count, m), from two small tables."""
    inner = max(1, int(math.isqrt(max(count - 1, 0))) + 1)
    outer = -(-count // inner)
    near = np.exp(rates[:, None, :] * (first + spacing * np.arange(inner))[None, :, None])
    far = np.exp(rates[:, None, :] * (spacing * inner * np.arange(outer))[None, :, None])
    table = far[:, :, None, :] * near[:, None, :, :]
    return table.reshape(rates.shape[0], outer * inner, rates.shape[1])[:, :count]


def _propagate_half(operator: _HalfOperator, states: np.ndarray, b: np.ndarray, g: np.ndarray,
                    omega: np.ndarray, phase0: np.ndarray, duration: float,
                    offsets: np.ndarray | None, grid: tuple[float, float, int] | None
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """:func:`propagate` for a :class:`_HalfOperator` (conjugate modes implied: y = 2 Re).

    Returns tips (B, K, 2), end states (B, s) and, on a ``grid`` (first, spacing,
    count) of offsets, the drive carrier exp(i (phase0 + omega tau_j)) (B, K).
    """
    lam = operator.rates                                                  # (B, m)
    count, half = lam.shape
    inverse_t = operator.inverse_t
    eta0 = np.matmul(states[:, None, :], inverse_t)[:, 0]
    beta = np.matmul(b[:, None, :], inverse_t)[:, 0]
    gamma = np.matmul(g[:, None, :], inverse_t)[:, 0]
    spin = (1j * omega)[:, None]                                          # (B, 1)
    if grid is not None:
        scale = max(duration, grid[0] + grid[1] * (grid[2] - 1) if grid[2] else 0.0)
    else:
        scale = max(duration, float(offsets.max(initial=0.0)))
    below = spin - lam
    rot = np.exp(1j * phase0)
    if min(operator.min_rate, float(np.abs(below).min())) * scale <= _REGULAR:
        taus = np.append(offsets if grid is None else grid[0] + grid[1] * np.arange(grid[2]), duration)
        eta = bank_modal(lam, eta0, beta, gamma, omega, phase0, taus)
        tips = 2.0 * np.einsum("bks,bos->bko", eta[:, :-1, :], operator.tip_vectors).real
        end = eta[:, -1, :]
        carrier = None if grid is None else rot[:, None] * np.exp(spin * (taus[:-1])[None, :])
    else:
        # eta(tau) = a e^{lam tau} + c + p e^{i w tau} + n e^{-i w tau}
        forced = np.empty((count, half, 3), dtype=complex)
        c, p, n = forced[:, :, 0], forced[:, :, 1], forced[:, :, 2]
        np.multiply(beta, operator.neg_inv_rates, out=c)
        gamma_half = -0.5j * gamma
        np.divide(gamma_half * rot[:, None], below, out=p)
        np.divide(gamma_half / rot[:, None], spin + lam, out=n)
        a = eta0 - c
        a -= p
        a -= n
        growth = np.exp(lam * duration)
        turn = np.exp(spin * duration)
        end = growth * a + c + p * turn + n / turn
        weights = operator.tip_vectors                                       # (B, 2, m)
        tip_forced = weights @ forced                                        # (B, 2, 3)
        coef = np.empty((count, half + 1, 2), dtype=complex)
        np.multiply(np.swapaxes(weights, 1, 2), a[:, :, None], out=coef[:, :half])
        coef[:, half] = tip_forced[:, :, 1] + tip_forced[:, :, 2].conj()
        rates = np.empty((count, half + 1), dtype=complex)
        rates[:, :half] = lam
        rates[:, half:] = spin
        if grid is not None:
            table = _grid_exp(rates, grid[0], grid[1], grid[2])
            carrier = rot[:, None] * table[:, :, half]
        else:
            table = np.exp(rates[:, None, :] * offsets[None, :, None])
            carrier = None
        tips = table @ coef
        tips = tips.real
        tips += tip_forced[:, None, :, 0].real
        tips *= 2.0
    new_states = np.matmul(operator.vectors, end[:, :, None])[:, :, 0].real
    new_states *= 2.0
    return tips, new_states, carrier


def augmented_states(a: np.ndarray, state: np.ndarray, b: np.ndarray, g: np.ndarray,
                     omega: float, phase0: float, tau: np.ndarray) -> np.ndarray:
    """Exact states y(tau_k) (K, s) through expm of [[A, g, 0, b], oscillator, 0] (any A)."""
    size = state.size
    aug = np.zeros((size + 3, size + 3))
    aug[:size, :size] = a
    aug[:size, size] = g
    aug[:size, size + 2] = b
    aug[size, size + 1] = omega       # d/dt sin = omega cos
    aug[size + 1, size] = -omega      # d/dt cos = -omega sin
    z0 = np.concatenate([state, [math.sin(phase0), math.cos(phase0), 1.0]])
    tau = np.asarray(tau, dtype=float).reshape(-1)
    return np.array([(expm(aug * t) @ z0)[:size] for t in tau]).reshape(tau.size, size)


class OperatorCache:
    """LRU cache of bank operators keyed by the inputs that set A.

    A decoupled bank (see :meth:`FirstOrderForm.decoupled`) whose every eigenvalue is
    oscillatory gets its eigen-solution in closed form (``_closed_form_operator``:
    exact to rounding, no LAPACK call); anything else (springs coupling the modes,
    overdamped or statically unstable modes, ill-conditioned pairs) goes through the
    batched eigen-decomposition of :func:`decompose`. ``fast = False`` forces the latter.
    """

    def __init__(self, form: FirstOrderForm, max_entries: int = 256, fast: bool = True) -> None:
        self.form = form
        self.max_entries = max_entries
        self.fast = fast
        self._entries: OrderedDict[bytes, object] = OrderedDict()
        self.hits = 0
        self.misses = 0
        self.closed_form = 0

    def get(self, inputs: StepInputs) -> BankOperator | _HalfOperator:
        """The operator for these inputs, built on a miss."""
        return self._get(inputs.angular_velocity, inputs.angular_acceleration, inputs.spring_n_per_m)

    def _get(self, w: np.ndarray, dw: np.ndarray, spring: np.ndarray,
             coeffs: np.ndarray | None = None) -> BankOperator | _HalfOperator:
        key = w.tobytes() + dw.tobytes() + spring.tobytes()
        operator = self._entries.get(key)
        if operator is not None:
            self.hits += 1
            self._entries.move_to_end(key)
            return operator
        self.misses += 1
        form = self.form
        conservative = None
        if form.undamped:
            conservative = dw[:, 0] == 0.0
            if not conservative.any():
                conservative = None
        if self.fast and form.mode_blocks is not None and not spring.any():
            if coeffs is None:
                phi = _features(w, dw, np.zeros((w.shape[0], 2)), np.zeros_like(w), np.zeros((w.shape[0], 2)))
                coeffs = np.einsum("bf,fm->bm", phi, form.linear.matrix[:, :form.linear.n_coeffs])
            operator = _closed_form_operator(form.linear, coeffs, conservative)
            if operator is not None:
                self.closed_form += 1
        if operator is None:
            a = form.a_matrix(w, dw, spring)
            operator = decompose(form, a, form.decoupled(spring), form.conservative(dw))
        self._entries[key] = operator
        if len(self._entries) > self.max_entries:
            self._entries.popitem(last=False)
        return operator


@dataclass(frozen=True, eq=False)
class BankDrive:
    """Harmonic drive of each beam over a step: amplitude_n[b] sin(omega[b] tau + phase0[b]).

    ``phase0_rad`` is the drive phase at the step start (the caller keeps it continuous).
    """

    amplitude_n: np.ndarray
    frequency_rad_s: np.ndarray
    phase0_rad: np.ndarray


class BeamBank:
    """Streaming integrator of B beams of one model: feed constant-input steps, get exact outputs.

    Parameters
    ----------
    model : BeamModel
    count : int
        Number of beams B (3 for a triad).
    start_time_s : float
        Absolute time of the initial states [s].
    initial_states : ndarray (B, 4 n), optional
        [x; x'] of each beam (rest by default).
    cache_entries : int
        Bank operators kept for reuse.
    """

    def __init__(self, model: BeamModel, count: int = 1, start_time_s: float = 0.0,
                 initial_states: np.ndarray | None = None, cache_entries: int = 256) -> None:
        self.model = model
        self.count = positive_int("count", count)
        self.form = FirstOrderForm(model)
        self.cache = OperatorCache(self.form, cache_entries)
        self.time_s = real_scalar("start_time_s", start_time_s)
        shape = (self.count, 4 * model.n_modes)
        states = np.zeros(shape) if initial_states is None else np.array(initial_states, dtype=float)
        if states.shape != shape or not np.all(np.isfinite(states)):
            raise InputError(f"initial_states must be finite with shape {shape}")
        self.states = states

    def step(self, duration_s: float, inputs: StepInputs, drive: BankDrive | None = None,
             sample_offsets_s: np.ndarray | None = None) -> np.ndarray:
        """Advance every beam by ``duration_s`` with its inputs held.

        Parameters
        ----------
        duration_s : float
            Step length h >= 0 [s]; any length, zero included.
        inputs : StepInputs
            One row per beam.
        drive : BankDrive, optional
            Harmonic tip drive of each beam (none by default).
        sample_offsets_s : ndarray (K,), optional
            Offsets in [0, h] from the step start at which tip displacements are wanted.

        Returns
        -------
        ndarray (B, K, 2)
            (u2(L), u3(L)) [m] of each beam at the offsets.
        """
        duration = real_scalar("duration_s", duration_s, non_negative=True)
        offsets = check_offsets(sample_offsets_s, duration)
        if inputs.count != self.count:
            raise InputError(f"inputs have {inputs.count} rows for a bank of {self.count} beams")
        if duration == 0.0:
            return np.repeat(self.tip_displacements()[:, None, :], offsets.size, axis=1)
        if drive is None:
            amplitude = np.zeros((self.count, 2))
            omega = np.zeros(self.count)
            phase0 = np.zeros(self.count)
        else:
            amplitude = _stacked("drive amplitude_n", drive.amplitude_n, 2, self.count)
            omega = np.broadcast_to(np.asarray(drive.frequency_rad_s, dtype=float), (self.count,))
            phase0 = np.broadcast_to(np.asarray(drive.phase0_rad, dtype=float), (self.count,))
        tips, _ = self._advance(duration, inputs.angular_velocity, inputs.angular_acceleration,
                                inputs.specific_force, inputs.tip_force_n, inputs.spring_n_per_m,
                                amplitude, omega, phase0, offsets=offsets)
        return tips

    def _advance(self, duration: float, w: np.ndarray, dw: np.ndarray, specific: np.ndarray,
                 tip: np.ndarray, spring: np.ndarray, amplitude: np.ndarray, omega: np.ndarray,
                 phase0: np.ndarray, offsets: np.ndarray | None = None,
                 grid: tuple[float, float, int] | None = None) -> tuple[np.ndarray, np.ndarray | None]:
        """:meth:`step` on validated float arrays (B, .) and a duration > 0 (no checks).

        Samples at ``offsets`` (K,) or on ``grid`` = (first, spacing, count), offsets
        first + j spacing; with a grid the drive carrier exp(i (phase0 + omega tau_j))
        (B, K) is returned too (else None).
        """
        form = self.form
        linear = form.linear
        # einsum, not BLAS: row by row the same sums whatever B (bank = B single beams, bit for bit)
        out = np.einsum("bf,fm->bm", _features(w, dw, tip, specific, amplitude), linear.matrix)
        n_coeffs = linear.n_coeffs
        size = linear.size
        b = out[:, n_coeffs:n_coeffs + size]
        g = out[:, n_coeffs + size:]
        operator = self.cache._get(w, dw, spring, out[:, :n_coeffs] if n_coeffs else None)
        if isinstance(operator, _HalfOperator):
            tips, new_states, carrier = _propagate_half(operator, self.states, b, g, omega, phase0,
                                                        duration, offsets, grid)
        else:
            if offsets is None:
                offsets = grid[0] + grid[1] * np.arange(grid[2])
            tips, new_states = propagate(form, operator, self.states, b, g, omega, phase0,
                                         offsets, duration)
            carrier = None if grid is None else np.exp(1j * (phase0[:, None] + omega[:, None] * offsets))
        self.states = new_states
        self.time_s += duration
        return tips, carrier

    def tip_displacements(self) -> np.ndarray:
        """(u2(L), u3(L)) [m] of each beam now, shape (B, 2)."""
        return self.states @ self.form.tip_output.T


class BeamEngine:
    """One beam with an open-loop harmonic drive: the simple streaming API.

    ``step`` holds a :class:`BaseMotion` and :class:`TipForces` for a duration and
    returns the tip displacements at sample offsets; the drive phase follows the
    absolute time, sin(omega_d t + phi).
    """

    def __init__(self, model: BeamModel, drive: DriveInput = NO_DRIVE, start_time_s: float = 0.0,
                 initial_state: np.ndarray | None = None) -> None:
        states = None if initial_state is None else np.asarray(initial_state, dtype=float)[None, :]
        self.bank = BeamBank(model, 1, start_time_s, states)
        self.drive = drive

    @property
    def state(self) -> np.ndarray:
        """[x; x'] now."""
        return self.bank.states[0]

    @property
    def time_s(self) -> float:
        """Absolute time of :attr:`state` [s]."""
        return self.bank.time_s

    def step(self, duration_s: float, motion: BaseMotion, forces: TipForces = _NO_FORCES,
             sample_offsets_s: np.ndarray | None = None) -> np.ndarray:
        """Advance by ``duration_s``; (u2(L), u3(L)) [m] at the offsets, shape (K, 2)."""
        drive = BankDrive(np.array([self.drive.amplitude_n]), np.array([self.drive.frequency_rad_s]),
                          np.array([self.drive.phase_at(self.bank.time_s)]))
        return self.bank.step(duration_s, StepInputs.from_motion(motion, forces), drive, sample_offsets_s)[0]

    def advance_to(self, time_s: float, motion: BaseMotion, forces: TipForces = _NO_FORCES,
                   output_times_s: np.ndarray | None = None) -> np.ndarray:
        """Advance to absolute ``time_s``; tips at absolute ``output_times_s`` in [now, time_s]."""
        offsets = None if output_times_s is None else np.asarray(output_times_s, dtype=float) - self.time_s
        return self.step(time_s - self.time_s, motion, forces, offsets)


def raw_sample_times(start_s: float, end_s: float, spacing_s: float, origin_s: float = 0.0) -> np.ndarray:
    """Times origin + j * spacing in [start, end): the global raw-sample grid of a step."""
    spacing = real_scalar("spacing_s", spacing_s, positive=True)
    first = math.ceil((start_s - origin_s) / spacing - 1e-9)
    last = math.ceil((end_s - origin_s) / spacing - 1e-9)
    return origin_s + spacing * np.arange(first, last)


def check_offsets(offsets: np.ndarray | None, duration: float) -> np.ndarray:
    """Validated sample offsets within [0, duration] (empty if None)."""
    if offsets is None:
        return np.zeros(0)
    offsets = np.asarray(offsets, dtype=float).reshape(-1)
    if not np.all(np.isfinite(offsets)) or np.any(offsets < 0.0) or np.any(offsets > duration * (1 + 1e-12) + 1e-15):
        raise InputError("sample offsets must be finite and within [0, duration]")
    return np.clip(offsets, 0.0, duration)


def ramp_inputs(initial: BaseMotion, step_edges_s: np.ndarray) -> StepInputs:
    """Piecewise-constant inputs for a motion whose dV/dt and d omega/dt are constant.

    Each step holds the motion at its midpoint (second-order accurate in the step
    length for V and omega; dV/dt and d omega/dt are exact). ``initial`` is the
    motion at ``step_edges_s[0]``.
    """
    edges = np.asarray(step_edges_s, dtype=float)
    mid = 0.5 * (edges[:-1] + edges[1:]) - edges[0]
    velocity = initial.velocity + mid[:, None] * initial.acceleration
    rate = initial.angular_velocity + mid[:, None] * initial.angular_acceleration
    specific = initial.acceleration + np.cross(rate, velocity) - initial.gravity
    count = mid.size
    return StepInputs(rate, np.broadcast_to(initial.angular_acceleration, (count, 3)), specific)


_TRACK_CHUNK = 32768      # steps decomposed and propagated together in the batch path


def simulate_track(model: BeamModel, step_edges_s: np.ndarray, inputs: StepInputs,
                   drive: DriveInput = NO_DRIVE, sample_times_s: np.ndarray | None = None,
                   initial_state: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Batch path: one beam through a known piecewise-constant input history.

    Distinct steps are decomposed together (batched LAPACK), each step's exact
    transition y_{k+1} = Phi_k y_k + r_k is formed vectorised, and only that
    recursion runs step by step. Work proceeds in chunks of ``_TRACK_CHUNK`` steps
    so that memory stays bounded on hour-long tracks.

    Parameters
    ----------
    step_edges_s : ndarray (N + 1,)
        Non-decreasing step boundaries [s]; step k holds ``inputs`` row k on
        [edges[k], edges[k+1]).
    inputs : StepInputs
        N rows, one per step.
    drive : DriveInput
        Open-loop drive, sin(omega_d t + phi) in absolute time.
    sample_times_s : ndarray, optional
        Non-decreasing times in [edges[0], edges[-1]] for tip outputs.
    initial_state : ndarray (4 n,), optional
        State at edges[0] (rest by default).

    Returns
    -------
    (tips, states) : ndarray (M, 2), ndarray (N + 1, 4 n)
        Tip displacements at the sample times and the state at every edge.
    """
    edges = np.asarray(step_edges_s, dtype=float).reshape(-1)
    if edges.size < 2 or not np.all(np.isfinite(edges)) or np.any(np.diff(edges) < 0):
        raise InputError("step_edges_s must be finite, non-decreasing, with at least 2 entries")
    n_steps = edges.size - 1
    if inputs.count != n_steps:
        raise InputError(f"inputs have {inputs.count} rows for {n_steps} steps")
    times = np.zeros(0) if sample_times_s is None else np.asarray(sample_times_s, dtype=float).reshape(-1)
    if times.size and (not np.all(np.isfinite(times)) or np.any(np.diff(times) < 0)
                       or times[0] < edges[0] or times[-1] > edges[-1]):
        raise InputError("sample_times_s must be finite, non-decreasing and within the track")
    form = FirstOrderForm(model)
    size = 4 * model.n_modes
    states = np.empty((n_steps + 1, size))
    states[0] = np.zeros(size) if initial_state is None else _checked_state(initial_state, size)
    step_of_sample = np.clip(np.searchsorted(edges, times, side="right") - 1, 0, n_steps - 1)
    tips = np.empty((times.size, 2))
    for start in range(0, n_steps, _TRACK_CHUNK):
        stop = min(start + _TRACK_CHUNK, n_steps)
        chunk = _TrackChunk(form, edges[start:stop + 1], inputs.rows(start, stop), drive)
        chunk.propagate(states[start:stop + 1])
        picked = (step_of_sample >= start) & (step_of_sample < stop)
        if np.any(picked):
            tips[picked] = chunk.samples(states[start:stop + 1], step_of_sample[picked] - start,
                                         times[picked])
    return tips, states


def _checked_state(state: np.ndarray, size: int) -> np.ndarray:
    state = np.asarray(state, dtype=float)
    if state.shape != (size,) or not np.all(np.isfinite(state)):
        raise InputError(f"initial_state must be {size} finite numbers")
    return state


class _TrackChunk:
    """Exact per-step operators of a run of consecutive steps (batch path)."""

    def __init__(self, form: FirstOrderForm, edges: np.ndarray, inputs: StepInputs,
                 drive: DriveInput) -> None:
        keys = np.concatenate([inputs.angular_velocity, inputs.angular_acceleration,
                               inputs.spring_n_per_m], axis=1)
        unique, which = np.unique(keys, axis=0, return_inverse=True)
        self.form = form
        self.edges = edges
        self.which = which.reshape(-1)
        self.operator = _closed_form_full(form, unique[:, :3], unique[:, 3:6], unique[:, 6:8])
        if self.operator is None:
            self.operator = decompose(form, form.a_matrix(unique[:, :3], unique[:, 3:6], unique[:, 6:8]),
                                      form.decoupled(unique[:, 6:8]), form.conservative(unique[:, 3:6]))
        self.b = form.b_vector(inputs)
        self.g = np.broadcast_to(np.array(drive.amplitude_n) @ form.g_terms, self.b.shape)
        count = len(self.which)
        self.omega = np.full(count, drive.frequency_rad_s)
        self.phase0 = np.fmod(drive.frequency_rad_s * edges[:-1] + drive.phase_rad, 2.0 * math.pi)

    def _modal(self, steps: np.ndarray, eta0: np.ndarray, offsets: np.ndarray) -> np.ndarray:
        op = self.which[steps]
        inverse = self.operator.inverse[op]
        beta = np.einsum("kij,kj->ki", inverse, self.b[steps])
        gamma = np.einsum("kij,kj->ki", inverse, self.g[steps])
        return bank_modal(self.operator.rates[op], eta0, beta, gamma, self.omega[steps],
                          self.phase0[steps], offsets[:, None])[:, 0, :]

    def propagate(self, states: np.ndarray) -> None:
        """Fill states[1:] from states[0], step by step (exact transitions).

        Transitions Phi = V e^{Lambda h} V^-1 are formed once per distinct
        (operator, step length) pair; the forced part r only where b or g act.
        """
        count = len(self.which)
        durations = np.diff(self.edges)
        pairs, pair_of_step = np.unique(np.column_stack([self.which, durations]), axis=0,
                                        return_inverse=True)
        pair_of_step = pair_of_step.reshape(-1)
        op = pairs[:, 0].astype(int)
        vectors, inverse = self.operator.vectors[op], self.operator.inverse[op]
        decay = np.exp(self.operator.rates[op] * pairs[:, 1:2])
        transition = np.einsum("kis,ks,ksj->kij", vectors, decay, inverse).real[pair_of_step]
        forced = np.zeros((count, vectors.shape[1]))
        if np.any(self.b) or np.any(self.g):
            steps = np.arange(count)
            step_vectors = self.operator.vectors[self.which]
            response = self._modal(steps, np.zeros((count, vectors.shape[1]), complex), durations)
            forced = np.einsum("kis,ks->ki", step_vectors, response).real
        defective = self.operator.defective[self.which]
        if np.any(defective):
            for k in range(count):
                states[k + 1] = (self._dense(k, states[k], durations[k:k + 1])[0] if defective[k]
                                 else transition[k] @ states[k] + forced[k])
            return
        state = states[0]
        for k in range(count):
            state = transition[k] @ state + forced[k]
            states[k + 1] = state

    def samples(self, states: np.ndarray, steps: np.ndarray, times: np.ndarray) -> np.ndarray:
        """Tip displacements at ``times`` in ``steps`` of this chunk.

        Per step, the harmonic-coefficient form (see :func:`propagate`) turns each
        sample into one exponential per mode; steps near an undamped resonance use
        the exprel form, defective ones the exponential.
        """
        offsets = times - self.edges[steps]
        op = self.which[steps]
        regular, a, forced_tips = self._coefficients(states)
        tips = np.empty((times.size, 2))
        fine = regular[steps]
        if np.any(fine):
            k, o = steps[fine], op[fine]
            decay = np.exp(self.operator.rates[o] * offsets[fine, None]) * a[k]
            turn = np.exp(1j * self.omega[k] * offsets[fine])[:, None]
            tips[fine] = (np.einsum("ks,kos->ko", decay, self.operator.tip_vectors[o])
                          + forced_tips[k, 0] + turn * forced_tips[k, 1] + forced_tips[k, 2] / turn).real
        if not np.all(fine):
            rest = ~fine
            eta0 = np.einsum("kij,kj->ki", self.operator.inverse[op[rest]], states[steps[rest]])
            tips[rest] = np.einsum("ks,kos->ko", self._modal(steps[rest], eta0, offsets[rest]),
                                   self.operator.tip_vectors[op[rest]]).real
        for k in np.nonzero(self.operator.defective[op])[0]:
            tips[k] = self._dense(steps[k], states[steps[k]], offsets[k:k + 1])[0] @ self.form.tip_output.T
        return tips

    def _coefficients(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per step: regular flag, A (steps, s) and the tip images of C, P, N (steps, 3, 2)."""
        op = self.which
        inverse = self.operator.inverse[op]
        rates = self.operator.rates[op]
        eta0 = np.einsum("kij,kj->ki", inverse, states[:-1])
        beta = np.einsum("kij,kj->ki", inverse, self.b)
        gamma = np.einsum("kij,kj->ki", inverse, self.g)
        spin = 1j * self.omega[:, None]
        scale = np.diff(self.edges)[:, None]
        regular = np.all(((beta == 0) | (np.abs(rates) * scale > _REGULAR)) & (
            (gamma == 0) | ((np.abs(spin - rates) * scale > _REGULAR)
                            & (np.abs(spin + rates) * scale > _REGULAR))), axis=1)
        rot = np.exp(1j * self.phase0)[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            c = np.where(beta == 0, 0.0, -beta / rates)
            p = np.where(gamma == 0, 0.0, gamma * rot / (2j * (spin - rates)))
            n = np.where(gamma == 0, 0.0, gamma / rot / (2j * (spin + rates)))
        a = np.where(regular[:, None], eta0 - c - p - n, 0.0)
        forced = np.stack([c, p, n], axis=1)                                   # (steps, 3, s)
        forced_tips = np.einsum("kcs,kos->kco", np.where(regular[:, None, None], forced, 0.0),
                                self.operator.tip_vectors[op])
        return regular, a, forced_tips

    def _dense(self, step: int, state: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return augmented_states(self.operator.generator[self.which[step]], state, self.b[step],
                                self.g[step], self.omega[step], self.phase0[step], tau)
