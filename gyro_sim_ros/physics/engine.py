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


def _convolution(rates: np.ndarray, exp_rates_tau: np.ndarray, c: np.ndarray,
                 tau: np.ndarray) -> np.ndarray:
    """E(lambda_j, c, tau_k) of the module docstring for a bank, shape (B, K, s).

    ``rates`` (B, s), ``exp_rates_tau`` (B, K, s), ``c`` (B,) complex, ``tau`` (K,) or (B, K).
    """
    tau = np.broadcast_to(tau, exp_rates_tau.shape[:2])
    diff = rates - c[:, None]                                   # (B, s)
    exp_c = np.exp(c[:, None] * tau)[:, :, None]                # (B, K, 1)
    near = np.abs(diff) * np.max(tau, axis=1, initial=0.0)[:, None] < _EXPREL_SWITCH
    with np.errstate(divide="ignore", invalid="ignore"):
        direct = (exp_rates_tau - exp_c) / np.where(near, 1.0, diff)[:, None, :]
    if not np.any(near):
        return direct
    series = tau[:, :, None] * exp_c * exprel(diff[:, None, :] * tau[:, :, None])
    return np.where(near[:, None, :], series, direct)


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


def _state_scale(model: BeamModel) -> np.ndarray:
    """Per-state scale [omega_i for displacements, 1 for velocities]."""
    frequencies = np.sqrt(np.diag(model.structural_stiffness) / np.diag(model.mass))
    return np.concatenate([frequencies, np.ones_like(frequencies)])


def _stacked(name: str, value: object, width: int, count: int | None) -> np.ndarray:
    """``value`` as a finite float array of shape (count, width) (broadcast from (width,))."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be numbers, got {value!r}") from exc
    if array.ndim == 1:
        array = array[None, :]
    if array.ndim != 2 or array.shape[1] != width or (count is not None and array.shape[0] not in (1, count)):
        raise InputError(f"{name} must have shape (B, {width}), got {np.shape(value)}")
    if count is not None and array.shape[0] == 1 and count > 1:
        array = np.repeat(array, count, axis=0)
    if not np.all(np.isfinite(array)):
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


def decompose(form: FirstOrderForm, a: np.ndarray) -> BankOperator:
    """Batched eigen-decomposition of A (B, s, s) in frequency-scaled states."""
    scale = form.scale
    scaled = (a * scale[:, None]) / scale[None, :]
    rates, vectors_scaled = np.linalg.eig(scaled)
    with np.errstate(all="ignore"):
        inverse_scaled = np.linalg.inv(vectors_scaled)
    condition = (np.abs(vectors_scaled).sum(axis=1).max(axis=1)
                 * np.abs(inverse_scaled).sum(axis=1).max(axis=1))
    defective = ~np.isfinite(condition) | (condition > _DEFECTIVE_CONDITION)
    vectors = vectors_scaled / scale[None, :, None]
    inverse = inverse_scaled * scale[None, None, :]
    return BankOperator(rates, vectors, inverse, form.tip_output @ vectors, a, defective)


def bank_modal(rates: np.ndarray, eta0: np.ndarray, beta: np.ndarray, gamma: np.ndarray,
               omega: np.ndarray, phase0: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Exact modal coordinates eta(tau) of every beam (module docstring), shape (B, K, s).

    ``tau`` is (K,) shared offsets or (B, K) per beam.
    """
    tau_b = np.broadcast_to(tau, (rates.shape[0], np.shape(tau)[-1]))
    exp_rates = np.exp(rates[:, None, :] * tau_b[:, :, None])
    eta = exp_rates * eta0[:, None, :]
    if np.any(beta != 0.0):
        eta += beta[:, None, :] * _convolution(rates, exp_rates, np.zeros(rates.shape[0], complex), tau_b)
    if np.any(gamma != 0.0):
        w = 1j * np.asarray(omega, dtype=float)
        plus = _convolution(rates, exp_rates, w, tau_b)
        minus = _convolution(rates, exp_rates, -w, tau_b)
        rot = np.exp(1j * np.asarray(phase0, dtype=float))[:, None, None]
        eta += (gamma / 2j)[:, None, :] * (rot * plus - minus / rot)
    return eta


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
    """LRU cache of :class:`BankOperator` keyed by the inputs that set A."""

    def __init__(self, form: FirstOrderForm, max_entries: int = 256) -> None:
        self.form = form
        self.max_entries = max_entries
        self._entries: OrderedDict[bytes, BankOperator] = OrderedDict()
        self.hits = 0
        self.misses = 0

    def get(self, inputs: StepInputs) -> BankOperator:
        """The operator for these inputs, built on a miss."""
        key = inputs.a_key()
        operator = self._entries.get(key)
        if operator is not None:
            self.hits += 1
            self._entries.move_to_end(key)
            return operator
        self.misses += 1
        a = self.form.a_matrix(inputs.angular_velocity, inputs.angular_acceleration,
                               inputs.spring_n_per_m)
        operator = decompose(self.form, a)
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
        operator = self.cache.get(inputs)
        b = self.form.b_vector(inputs)
        if drive is None:
            g = np.zeros_like(b)
            omega = np.zeros(self.count)
            phase0 = np.zeros(self.count)
        else:
            g = _stacked("drive amplitude_n", drive.amplitude_n, 2, self.count) @ self.form.g_terms
            omega = np.broadcast_to(np.asarray(drive.frequency_rad_s, dtype=float), (self.count,))
            phase0 = np.broadcast_to(np.asarray(drive.phase0_rad, dtype=float), (self.count,))
        taus = np.append(offsets, duration)
        eta0 = np.einsum("bij,bj->bi", operator.inverse, self.states)
        beta = np.einsum("bij,bj->bi", operator.inverse, b)
        gamma = np.einsum("bij,bj->bi", operator.inverse, g)
        eta = bank_modal(operator.rates, eta0, beta, gamma, omega, phase0, taus)
        tips = np.einsum("bks,bos->bko", eta[:, :-1, :], operator.tip_vectors).real
        new_states = np.einsum("bis,bs->bi", operator.vectors, eta[:, -1, :]).real
        for beam in np.nonzero(operator.defective)[0]:
            exact = augmented_states(operator.generator[beam], self.states[beam], b[beam], g[beam],
                                     omega[beam], phase0[beam], taus)
            tips[beam] = exact[:-1] @ self.form.tip_output.T
            new_states[beam] = exact[-1]
        self.states = new_states
        self.time_s += duration
        return tips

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


def simulate_track(model: BeamModel, step_edges_s: np.ndarray, inputs: StepInputs,
                   drive: DriveInput = NO_DRIVE, sample_times_s: np.ndarray | None = None,
                   initial_state: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Batch path: one beam through a known piecewise-constant input history.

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
    form = FirstOrderForm(model)
    size = 4 * model.n_modes
    state = np.zeros(size) if initial_state is None else np.asarray(initial_state, dtype=float)
    keys = np.concatenate([inputs.angular_velocity, inputs.angular_acceleration,
                           inputs.spring_n_per_m], axis=1)
    unique, which = np.unique(keys, axis=0, return_inverse=True)
    which = which.reshape(-1)
    operator = decompose(form, form.a_matrix(unique[:, :3], unique[:, 3:6], unique[:, 6:8]))
    durations = np.diff(edges)
    rates, vectors, inverse = operator.rates[which], operator.vectors[which], operator.inverse[which]
    b = form.b_vector(inputs)
    g = np.broadcast_to(np.array(drive.amplitude_n) @ form.g_terms, b.shape)
    omega = np.full(n_steps, drive.frequency_rad_s)
    phase0 = np.fmod(drive.frequency_rad_s * edges[:-1] + drive.phase_rad, 2.0 * math.pi)
    beta = np.einsum("kij,kj->ki", inverse, b)
    gamma = np.einsum("kij,kj->ki", inverse, g)
    # y_{k+1} = Phi_k y_k + r_k, exact per step
    zero = np.zeros_like(beta)
    response = bank_modal(rates, zero, beta, gamma, omega, phase0, durations[:, None])[:, 0, :]
    forced = np.einsum("kis,ks->ki", vectors, response).real
    decay = np.exp(rates * durations[:, None])
    transition = np.einsum("kis,ks,ksj->kij", vectors, decay, inverse).real
    states = np.empty((n_steps + 1, size))
    states[0] = state
    for k in range(n_steps):
        if operator.defective[which[k]]:
            states[k + 1] = augmented_states(operator.generator[which[k]], states[k], b[k], g[k],
                                             omega[k], phase0[k], durations[k:k + 1])[0]
        else:
            states[k + 1] = transition[k] @ states[k] + forced[k]
    tips = np.zeros((0, 2))
    if sample_times_s is not None:
        tips = _track_samples(form, operator, which, edges, states, b, g, omega, phase0,
                              np.asarray(sample_times_s, dtype=float).reshape(-1))
    return tips, states


def _track_samples(form: FirstOrderForm, operator: BankOperator, which: np.ndarray,
                   edges: np.ndarray, states: np.ndarray, b: np.ndarray, g: np.ndarray,
                   omega: np.ndarray, phase0: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Tip displacements at ``times`` from the edge states of :func:`simulate_track`."""
    if times.size and (np.any(np.diff(times) < 0) or times[0] < edges[0] or times[-1] > edges[-1]
                       or not np.all(np.isfinite(times))):
        raise InputError("sample_times_s must be finite, non-decreasing and within the track")
    step = np.clip(np.searchsorted(edges, times, side="right") - 1, 0, edges.size - 2)
    offsets = times - edges[step]
    op = which[step]
    inverse = operator.inverse[op]
    eta0 = np.einsum("kij,kj->ki", inverse, states[step])
    beta = np.einsum("kij,kj->ki", inverse, b[step])
    gamma = np.einsum("kij,kj->ki", inverse, g[step])
    eta = bank_modal(operator.rates[op], eta0, beta, gamma, omega[step], phase0[step], offsets[:, None])
    tips = np.einsum("ks,kos->ko", eta[:, 0, :], operator.tip_vectors[op]).real
    for k in np.nonzero(operator.defective[op])[0]:
        exact = augmented_states(operator.generator[op[k]], states[step[k]], b[step[k]], g[step[k]],
                                 omega[step[k]], phase0[step[k]], offsets[k:k + 1])
        tips[k] = exact[0] @ form.tip_output.T
    return tips
