"""A base-motion scenario and its sampling on a time grid.

A :class:`Scenario` is a smooth body-frame profile of the angular velocity
omega(t) [rad/s] and the base velocity V(t) [m/s] (REP 103 body axes: x forward,
y left, z up), with a default length. :func:`sample_scenario` (or the generator
:func:`iter_scenario`) turns one into :class:`ScenarioState` on the grid
``t_k = k / rate``, adding what the beam model and an accelerometer need:

* the rates d omega/dt and dV/dt (derivatives of the body-frame components),
  exact: a profile written in terms of :mod:`~gyro_sim_ros.scenarios.jets` and
  :mod:`~gyro_sim_ros.scenarios.shapes` differentiates itself when called with a
  jet. A profile marked ``analytic=False`` is differentiated by central
  differences of step ``DIFF_STEP_S`` instead;
* the orientation q (x, y, z, w), body -> level world frame (z up, as in
  :mod:`gyro_sim_ros.motion_input.frames`), starting at the scenario's initial
  orientation (level by default) and integrated from
  omega (:mod:`~gyro_sim_ros.scenarios.attitude`: exact exponential map of the
  midpoint rate per step);
* the specific force ``f = dV/dt + omega x V - R(q)^T g_world`` with
  ``g_world = (0, 0, -9.80665)`` m/s^2, what an accelerometer at the body origin
  reads (:attr:`~gyro_sim_ros.physics.motion.BaseMotion.specific_force`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np

from gyro_sim_ros.errors import InputError, ParameterError
from gyro_sim_ros.physics.motion import STANDARD_GRAVITY_M_S2
from gyro_sim_ros.physics.validation import real_scalar
from gyro_sim_ros.scenarios.attitude import integrate_orientation_floats
from gyro_sim_ros.scenarios.jets import Jet, Time

DOMAINS = ("automotive", "aerospace")
"""The domains a scenario belongs to."""
MAX_RATE_HZ = 1.0e5
"""Largest sample rate :func:`sample_scenario` accepts [Hz]."""
MAX_DURATION_S = 3600.0
"""Longest duration :func:`sample_scenario` accepts [s]."""
DIFF_STEP_S = 1.0e-5
"""Central-difference step for profiles without jets (``analytic=False``) [s]."""

_CHUNK = 4096             # grid points evaluated together (vectorised) per chunk
_GRID_SLACK = 1e-9        # floor(duration * rate + slack): 2.3 s at 100 Hz is 231 points

Vector3 = tuple[float, float, float]


# --------------------------------------------------------------------------- #
# Scenario and state
# --------------------------------------------------------------------------- #
@dataclass(frozen=True, slots=True)
class ScenarioState:
    """The base motion at one grid point of a sampled scenario (SI, body frame).

    Attributes
    ----------
    t_s : float
        Time since the scenario start [s].
    angular_velocity : (3,)
        omega, body-frame components [rad/s].
    angular_acceleration : (3,)
        d/dt of the body-frame components of omega [rad/s^2].
    linear_velocity : (3,)
        V, velocity of the body origin, body-frame components [m/s].
    linear_acceleration : (3,)
        d/dt of the body-frame components of V [m/s^2] (not the inertial
        acceleration; that is ``dV/dt + omega x V``).
    orientation : (x, y, z, w)
        Unit quaternion of the body relative to the level world frame (z up).
    specific_force : (3,)
        Accelerometer reading ``dV/dt + omega x V - R^T g_world``,
        ``g_world = (0, 0, -9.80665)`` [m/s^2]; ``(0, 0, +9.80665)`` at rest, level.
    """

    t_s: float
    angular_velocity: Vector3
    angular_acceleration: Vector3
    linear_velocity: Vector3
    linear_acceleration: Vector3
    orientation: tuple[float, float, float, float]
    specific_force: Vector3


Profile = Callable[[Time], tuple[tuple, tuple]]
"""t -> ((omega_x, omega_y, omega_z), (V_x, V_y, V_z)); components numbers or arrays
(or jets when t is a jet)."""


@dataclass(frozen=True)
class Scenario:
    """A named base-motion profile.

    Attributes
    ----------
    name : str
        Identifier (``get_scenario(name)``).
    domain : str
        ``"automotive"`` or ``"aerospace"``.
    description : str
        The motion with its magnitudes and the cross-axis effect it exercises.
    duration_s : float
        Default length [s] (0 < duration_s <= 3600).
    profile : callable
        ``profile(t) -> (omega components, V components)`` for an array of times
        ``t`` [s] (defined for every real t; constant before the start). With
        ``analytic`` true it must also accept a jet (it is built from
        :mod:`~gyro_sim_ros.scenarios.jets` and :mod:`~gyro_sim_ros.scenarios.shapes`)
        and then returns exact derivatives; otherwise the rates are central
        differences.
    analytic : bool
        Whether ``profile`` accepts jets.
    initial_orientation : (x, y, z, w)
        Orientation at t = 0, body -> level world (default level).
    cross_axis : tuple of dict
        Notes ``{"gyro_axis", "term", "note"}``: which gyro axis sees which cross-axis
        input and how large the error it causes is (docs/SCENARIOS.md).
    source : str
        The file it was read from ("" for one built in code).
    definition : dict or None
        The checked file contents with defaults filled in (``gyro-sim scenario show``).
    """

    name: str
    domain: str
    description: str
    duration_s: float
    profile: Profile = field(repr=False)
    analytic: bool = True
    initial_orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    cross_axis: tuple[dict, ...] = ()
    source: str = ""
    definition: dict | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError(f"Scenario.name must be a non-empty string, got {self.name!r}")
        if self.domain not in DOMAINS:
            raise ParameterError(f"Scenario.domain must be one of {DOMAINS}, got {self.domain!r}")
        object.__setattr__(self, "duration_s", _duration("Scenario.duration_s", self.duration_s))
        if not callable(self.profile):
            raise ParameterError(f"Scenario.profile must be callable, got {self.profile!r}")
        q = tuple(float(c) for c in self.initial_orientation)
        if len(q) != 4 or not abs(math.fsum(c * c for c in q) - 1.0) < 1e-9:
            raise ParameterError(f"Scenario.initial_orientation must be a unit quaternion "
                                 f"(x, y, z, w), got {self.initial_orientation!r}")
        object.__setattr__(self, "initial_orientation", q)

    def kinematics(self, t_s: float) -> tuple[Vector3, Vector3]:
        """(angular velocity [rad/s], linear velocity [m/s]) at ``t_s``, body frame."""
        w, _, v, _ = self._evaluate(np.array([_time(t_s)]))
        return _vector(w[0]), _vector(v[0])

    def accelerations(self, t_s: float) -> tuple[Vector3, Vector3]:
        """Return (d omega/dt [rad/s^2], dV/dt [m/s^2]) at ``t_s``.

        They are the derivatives of the body-frame components of :meth:`kinematics`.
        """
        _, w_dot, _, v_dot = self._evaluate(np.array([_time(t_s)]))
        return _vector(w_dot[0]), _vector(v_dot[0])

    def _evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """omega, d omega/dt, V, dV/dt at the times ``t`` (N,), each (N, 3)."""
        if self.analytic:
            w, v = self.profile(Jet(t, np.ones_like(t)))
            (w, w_dot), (v, v_dot) = _columns(w, len(t)), _columns(v, len(t))
            return w, w_dot, v, v_dot
        w, v = self._rates(t)
        w_plus, v_plus = self._rates(t + DIFF_STEP_S)
        w_minus, v_minus = self._rates(t - DIFF_STEP_S)
        scale = 0.5 / DIFF_STEP_S
        return w, (w_plus - w_minus) * scale, v, (v_plus - v_minus) * scale

    def _rates(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Omega and V (values only) at the times ``t`` (N,), each (N, 3)."""
        w, v = self.profile(t)
        return _columns(w, len(t))[0], _columns(v, len(t))[0]


def _columns(components: tuple, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Three components (numbers, arrays or jets) -> values (n, 3), slopes (n, 3)."""
    values = np.zeros((n, 3))
    slopes = np.zeros((n, 3))
    for i, c in enumerate(components):
        if isinstance(c, Jet):
            values[:, i] = c.value
            slopes[:, i] = c.slope
        else:
            values[:, i] = c
    return values, slopes


def _vector(row: np.ndarray) -> Vector3:
    return tuple(row.tolist())  # type: ignore[return-value]


def _time(t_s: object) -> float:
    try:
        return real_scalar("t_s", t_s)
    except ParameterError as exc:   # a time is an input, not a parameter
        raise InputError(str(exc)) from None


def _duration(name: str, value: object) -> float:
    number = real_scalar(name, value, positive=True)
    if not number <= MAX_DURATION_S:
        raise ParameterError(f"{name} must be <= {MAX_DURATION_S:g} s, got {number!r}")
    return number


# --------------------------------------------------------------------------- #
# Sampling
# --------------------------------------------------------------------------- #
def _grid(scenario: Scenario, rate_hz: object, duration_s: object) -> tuple[float, int]:
    """(rate [Hz], number of grid points) after checking the arguments."""
    if not isinstance(scenario, Scenario):
        raise ParameterError(f"scenario must be a Scenario, got {type(scenario).__name__}")
    rate = real_scalar("rate_hz", rate_hz, positive=True)
    if not rate <= MAX_RATE_HZ:
        raise ParameterError(f"rate_hz must be <= {MAX_RATE_HZ:g} Hz, got {rate!r}")
    duration = scenario.duration_s if duration_s is None else _duration("duration_s", duration_s)
    return rate, math.floor(duration * rate + _GRID_SLACK) + 1


def iter_scenario(scenario: Scenario, rate_hz: float,
                  duration_s: float | None = None) -> Iterator[ScenarioState]:
    """:func:`sample_scenario` as a generator (memory bounded for long runs).

    The arguments are checked when it is called, before the first state.
    """
    rate, count = _grid(scenario, rate_hz, duration_s)
    return _states(scenario, rate, count)


def iter_state_blocks(scenario: Scenario, rate_hz: float, duration_s: float | None = None,
                      attitude: bool = True) -> Iterator[StateBlock]:
    """:func:`iter_scenario`'s states as arrays, up to 4096 consecutive ones per block.

    The same values (:meth:`StateBlock.states` gives the states of :func:`iter_scenario`).
    ``attitude=False`` skips the orientation integration (a recurrence on floats, most of
    the sampling's cost): ``orientation`` and ``specific_force`` (which needs it, for
    gravity) are NaN, the other fields unchanged — for a consumer that uses neither (a
    TwistStamped recording).
    """
    rate, count = _grid(scenario, rate_hz, duration_s)
    return _state_blocks(scenario, rate, count, attitude)


@dataclass(frozen=True)
class StateBlock:
    """Consecutive :class:`ScenarioState` s as arrays: one row per state, the fields' names.

    ``t_s`` (N,); ``orientation`` (N, 4); the other fields (N, 3).
    """

    t_s: np.ndarray
    angular_velocity: np.ndarray
    angular_acceleration: np.ndarray
    linear_velocity: np.ndarray
    linear_acceleration: np.ndarray
    orientation: np.ndarray
    specific_force: np.ndarray

    def states(self) -> Iterator[ScenarioState]:
        """Yield the rows as ScenarioStates (tuples of Python floats)."""
        rows = zip(self.t_s.tolist(), *(getattr(self, name).tolist() for name in _STATE_ARRAYS),
                   strict=True)
        for t, w, w_dot, v, v_dot, q, force in rows:
            yield ScenarioState(t, tuple(w), tuple(w_dot), tuple(v), tuple(v_dot), tuple(q),
                                tuple(force))


_STATE_ARRAYS = ("angular_velocity", "angular_acceleration", "linear_velocity",
                 "linear_acceleration", "orientation", "specific_force")


def _states(scenario: Scenario, rate: float, count: int) -> Iterator[ScenarioState]:
    for block in _state_blocks(scenario, rate, count):
        yield from block.states()


def _state_blocks(scenario: Scenario, rate: float, count: int, attitude: bool = True) -> Iterator[StateBlock]:
    g = STANDARD_GRAVITY_M_S2
    dt = 1.0 / rate
    q = scenario.initial_orientation
    for start in range(0, count, _CHUNK):
        k = np.arange(start, min(start + _CHUNK, count), dtype=float)
        times = k / rate
        w, w_dot, v, v_dot = scenario._evaluate(times)
        if not attitude:
            unknown = np.full((len(k), 4), np.nan)
            yield StateBlock(times, w, w_dot, v, v_dot, unknown, unknown[:, :3])
            continue
        w_mid = scenario._rates((k + 0.5) / rate)[0].tolist()   # step k -> k + 1
        # the orientation at each grid point, then the next one (sequential, on floats)
        orientations = []
        for wm in w_mid:
            orientations.append(q)
            q = integrate_orientation_floats(q, wm, dt)
        qa = np.array(orientations, dtype=float).reshape(-1, 4)
        x, y, z, qw = qa[:, 0], qa[:, 1], qa[:, 2], qa[:, 3]
        # dV/dt + omega x V - R^T g_world: the gravity term is g times the third row of R, the
        # level-world z axis in body components (motion_input's gravity_in_body_floats without
        # its renormalisation: q is unit); elementwise, the operations of the float formula
        inertial = v_dot + np.cross(w, v)
        force = np.stack([inertial[:, 0] + g * 2.0 * (x * z - qw * y),
                          inertial[:, 1] + g * 2.0 * (y * z + qw * x),
                          inertial[:, 2] + g * (1.0 - 2.0 * (x * x + y * y))], axis=1)
        yield StateBlock(times, w, w_dot, v, v_dot, qa, force)


def sample_scenario(scenario: Scenario, rate_hz: float,
                    duration_s: float | None = None) -> list[ScenarioState]:
    """Sample the scenario on the grid ``t_k = k / rate_hz``, ``k = 0 .. floor(duration * rate_hz)``.

    Parameters
    ----------
    scenario : Scenario
    rate_hz : float
        Sample rate, 0 < rate_hz <= 1e5 [Hz].
    duration_s : float, optional
        Length [s], 0 < duration_s <= 3600; default ``scenario.duration_s``. The
        last point is the last grid time not after it (to within 1e-9 samples,
        so that 2.3 s at 100 Hz ends at 2.3 s despite rounding).

    Returns
    -------
    list of ScenarioState
        ``floor(duration * rate) + 1`` states. The orientation starts at
        ``scenario.initial_orientation`` (level by default), and each step applies
        :func:`~gyro_sim_ros.scenarios.attitude.integrate_orientation` with
        the rate at the step's midpoint ``(k + 1/2) / rate_hz`` (second order).

    Raises
    ------
    ParameterError
        For a rate or duration out of range, or ``scenario`` not a Scenario.
    """
    return list(iter_scenario(scenario, rate_hz, duration_s))


