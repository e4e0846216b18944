"""Exact-discretisation engine: the beam model stepped in real time (streaming API).

A ``BeamBank`` holds B beams of one model (B = 3 for a triad) and advances them by
steps in which the base motion, static tip forces and drive amplitude/frequency are
held: any step length, zero included, solved exactly (``propagation.py``) with step
operators from ``operators.py``, cached by the inputs that set A, so repeated inputs
cost no new decomposition. With numba, a step of a decoupled bank is one kernel call
(``kernels.bank_advance``: feature rows, closed-form operator, propagation; the same
operations as the numpy code, which stays the reference and takes every step the closed
form does not cover). ``BeamEngine`` is the one-beam, open-loop-drive convenience;
``track.simulate_track`` is the batch path for a known history.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gyro_sim_ros.errors import InputError
from gyro_sim_ros.physics.equations import BeamModel
from gyro_sim_ros.physics.forces import TipForces
from gyro_sim_ros.physics.motion import BaseMotion
from gyro_sim_ros.physics.validation import finite_vector, positive_int, real_scalar
from gyro_sim_ros.physics.first_order import FirstOrderForm, _features
from gyro_sim_ros.physics.operators import OperatorCache, _HalfOperator, _kernel_module, closed_form_kernel_ready
from gyro_sim_ros.physics.propagation import _REGULAR, _propagate_half, _propagate_half_numpy, propagate

_NO_FORCES = TipForces()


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
        linear = self.form.linear
        # kernel path (decoupled banks): scratch of kernels.bank_advance, made on first use
        self._kernel_ready = closed_form_kernel_ready(self.count, linear)
        self._kernel_scratch = None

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
            omega = _per_beam(drive.frequency_rad_s, self.count)
            phase0 = _per_beam(drive.phase0_rad, self.count)
        tips, _ = self._advance(duration, inputs.angular_velocity, inputs.angular_acceleration,
                                inputs.specific_force, inputs.tip_force_n, inputs.spring_n_per_m,
                                amplitude, omega, phase0, offsets=offsets)
        return tips

    def _advance(self, duration: float, w: np.ndarray, dw: np.ndarray, specific: np.ndarray,
                 tip: np.ndarray, spring: np.ndarray, amplitude: np.ndarray, omega: np.ndarray,
                 phase0: np.ndarray, offsets: np.ndarray | None = None,
                 grid: tuple[float, float, int] | None = None,
                 use_kernel: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """:meth:`step` on validated float arrays (B, .) and a duration > 0 (no checks).

        Samples at ``offsets`` (K,) or on ``grid`` = (first, spacing, count), offsets
        first + j spacing; with a grid the drive carrier exp(i (phase0 + omega tau_j))
        (B, K) is returned too (else None). ``use_kernel`` False: the numpy code only.
        """
        if use_kernel and self._kernel_ready and self.cache.fast:
            kernels = _kernel_module()
            if kernels:
                done = self._advance_kernel(kernels, duration, w, dw, specific, tip, spring, amplitude, omega,
                                            phase0, offsets, grid)
                if done is not None:
                    return done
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

    def _advance_kernel(self, kernels, duration, w, dw, specific, tip, spring, amplitude, omega, phase0,
                        offsets, grid):
        """:meth:`_advance` in one ``kernels.bank_advance`` call, with the operator cache kept as
        ``OperatorCache._get`` keeps it; None: take the numpy code (nothing changed)."""
        cache = self.cache
        key = w.tobytes() + dw.tobytes() + spring.tobytes()
        operator = cache._entries.get(key)
        if operator is not None and not isinstance(operator, _HalfOperator):
            return None                            # an eigen-decomposition: the numpy propagation
        scratch = self._kernel_scratch
        if scratch is None:
            linear = self.form.linear
            scratch = self._kernel_scratch = (
                np.ascontiguousarray(linear.matrix, dtype=float), linear.n_coeffs,
                np.ascontiguousarray(linear.scales, dtype=float), np.ascontiguousarray(linear.blocks, dtype=np.int64),
                np.ascontiguousarray(linear.tip_output, dtype=float), np.zeros((self.count, 8)), np.zeros(2))
        matrix, n_coeffs, scales, blocks, tip_output, key_scratch, info = scratch
        states = self.states
        count, size = states.shape
        half = size // 2
        if operator is None:
            mode = kernels.OP_BUILD
            packed = np.empty((count, 2 * size + 4, half), dtype=complex)
        else:
            mode = kernels.OP_GIVEN
            packed = operator.packed if operator.packed is not None else operator.packed_form()
            info[1] = operator.min_rate
        if grid is None:
            n_samples = offsets.shape[0]
            first = spacing = 0.0
            carrier = None
            carrier_out = _NO_CARRIER
        else:
            first, spacing, n_samples = float(grid[0]), float(grid[1]), int(grid[2])
            carrier = carrier_out = np.empty((count, n_samples), dtype=complex)
            offsets = _NO_OFFSETS
        tips = np.empty((count, n_samples, 2))
        new_states = np.empty((count, size))
        status = kernels.bank_advance(matrix, n_coeffs, scales, blocks, tip_output, self.form.undamped,
                                      _c(w), _c(dw), _c(tip), _c(specific), _c(amplitude), _c(spring), _c(omega),
                                      _c(phase0), float(duration), _c(offsets), grid is not None, first, spacing,
                                      n_samples, _REGULAR, mode, packed, key_scratch, info, states, new_states,
                                      tips, carrier_out)
        if status == kernels.BANK_NO_CLOSED_FORM:
            return None                            # (a miss: numpy's _get builds the eigen-solution)
        if operator is None:                       # the bookkeeping of OperatorCache._get
            cache.misses += 1
            cache.closed_form += 1
            operator = _HalfOperator.__new__(_HalfOperator)
            operator.packed = packed
            operator.min_rate = float(info[1])
            cache._entries[key] = operator
            if len(cache._entries) > cache.max_entries:
                cache._entries.popitem(last=False)
        else:
            cache.hits += 1
            cache._entries.move_to_end(key)
        if status == kernels.BANK_IRREGULAR:      # near-resonant: the exprel path in numpy
            linear = self.form.linear
            out = np.einsum("bf,fm->bm", _features(w, dw, tip, specific, amplitude), linear.matrix)
            tips, new_states, carrier = _propagate_half_numpy(
                operator, states, out[:, n_coeffs:n_coeffs + size], out[:, n_coeffs + size:], omega, phase0,
                duration, None if grid is not None else offsets, grid)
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


_NO_OFFSETS = np.zeros(0)
_NO_CARRIER = np.zeros((0, 0), dtype=complex)


def _c(array: np.ndarray) -> np.ndarray:
    """``array`` as a C-contiguous float64 array (the kernels' layout; no copy if it is one)."""
    if array.dtype == _FLOAT and array.flags.c_contiguous:
        return array
    return np.ascontiguousarray(array, dtype=float)


_FLOAT = np.dtype(float)


def _per_beam(value, count: int) -> np.ndarray:
    """``value`` as float (count,): as given when it has that shape, else broadcast (read-only)."""
    array = np.asarray(value, dtype=float)
    return array if array.shape == (count,) else np.broadcast_to(array, (count,))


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
    if not offsets.size:
        return np.zeros(0)
    low, high = offsets.min(), offsets.max()          # NaN in either when any is NaN: rejected
    if not (low >= 0.0 and high <= duration * (1 + 1e-12) + 1e-15):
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
