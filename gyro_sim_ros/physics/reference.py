"""Reference time-domain solver: scipy ``solve_ivp`` (DOP853) on the modal equations.

Slow but simple and tightly toleranced: the accuracy baseline that the fast
engine is measured against. The base motion may change with time (a callable),
the drive is any function of time.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from gyro_sim_ros.errors import GyroSimError, InputError
from gyro_sim_ros.physics.equations import BeamModel
from gyro_sim_ros.physics.forces import HarmonicDrive, TipForces
from gyro_sim_ros.physics.motion import BaseMotion

MotionAt = Callable[[float], BaseMotion]
ForcesAt = Callable[[float], TipForces]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Solution samples: times [s], states y = [x; x'] (rows), tip displacements [m]."""

    time_s: np.ndarray
    state: np.ndarray
    tip_u2_m: np.ndarray
    tip_u3_m: np.ndarray


def ramp_motion(initial: BaseMotion, start_time_s: float = 0.0) -> MotionAt:
    """Motion whose dV/dt and d omega/dt stay constant from ``initial`` at ``start_time_s``."""
    return lambda t: initial.advanced(t - start_time_s)


def held_motion(motion: BaseMotion) -> MotionAt:
    """Motion frozen at ``motion`` (rates enter the equations but do not integrate)."""
    return lambda _t: motion


def drive_forces(drive: HarmonicDrive | None) -> ForcesAt:
    """Tip forces of a harmonic drive (or none)."""
    if drive is None:
        return lambda _t: TipForces()
    return drive.tip_forces


def tip_displacements(model: BeamModel, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """u2(L), u3(L) [m] from states of shape (..., 4 n)."""
    n = model.n_modes
    tip = model.basis.tip_shape
    return state[..., :n] @ tip, state[..., n:2 * n] @ tip


def simulate_reference(model: BeamModel, time_s: np.ndarray, motion_at: MotionAt,
                       forces_at: ForcesAt, initial_state: np.ndarray | None = None,
                       rtol: float = 1e-11, atol_m: float | None = None) -> Trajectory:
    """Integrate M x'' + (G + C) x' + K x = F with DOP853 and return samples at ``time_s``.

    Parameters
    ----------
    model : BeamModel
    time_s : ndarray
        Increasing sample times [s]; integration starts at ``time_s[0]``.
    motion_at, forces_at : callables of time
        Base motion and tip forces.
    initial_state : ndarray (4 n,), optional
        [x; x'] at ``time_s[0]`` (zero by default).
    rtol, atol_m : float
        Tolerances; ``atol_m`` defaults to 1e-12 of the static tip deflection
        under 1 nN, scaled per state by the mode's frequency for velocities.
    """
    time_s = np.asarray(time_s, dtype=float)
    if time_s.ndim != 1 or time_s.size < 1 or np.any(np.diff(time_s) < 0) or not np.all(np.isfinite(time_s)):
        raise InputError("time_s must be a finite, non-decreasing 1-D array")
    size = 2 * model.n_modes
    y0 = np.zeros(2 * size) if initial_state is None else np.asarray(initial_state, dtype=float)
    if y0.shape != (2 * size,):
        raise InputError(f"initial_state must have shape ({2 * size},)")
    inv_mass = np.linalg.inv(model.mass)

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        system = model.system(motion_at(t), forces_at(t))
        x, xd = y[:size], y[size:]
        xdd = inv_mass @ (system.force - system.stiffness @ x
                          - (system.gyroscopic + system.damping) @ xd)
        return np.concatenate([xd, xdd])

    atol = _default_atol(model, atol_m)
    if time_s[-1] == time_s[0]:
        state = np.tile(y0, (time_s.size, 1))
    else:
        distinct, repeat = np.unique(time_s, return_inverse=True)
        result = solve_ivp(rhs, (time_s[0], time_s[-1]), y0, method="DOP853", t_eval=distinct,
                           rtol=rtol, atol=atol, dense_output=False)
        if not result.success:
            raise GyroSimError(f"reference solver failed: {result.message}")
        state = result.y.T[repeat.reshape(-1)]
    u2, u3 = tip_displacements(model, state)
    return Trajectory(time_s, state, u2, u3)


def _default_atol(model: BeamModel, atol_m: float | None) -> np.ndarray:
    """Per-state absolute tolerance: displacement scale and displacement x frequency."""
    stiffness = np.diag(model.structural_stiffness)
    frequencies = np.sqrt(stiffness / np.diag(model.mass))
    scale = atol_m if atol_m is not None else 1e-12 * 1e-9 / stiffness.min()
    return np.concatenate([np.full(stiffness.size, scale), scale * frequencies])
