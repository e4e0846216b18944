"""Named base-motion scenarios (gyro_sim_ros.scenarios): kinematic consistency.

The references here are independent of the module: rotation matrices from
scipy, derivatives from np.gradient of the sampled values, the coning geometry
from its definition.
"""
import dataclasses
import functools
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from gyro_sim_ros.errors import InputError, ParameterError
from gyro_sim_ros.scenarios import (
    Scenario,
    ScenarioState,
    get_scenario,
    integrate_orientation,
    iter_scenario,
    sample_scenario,
    scenario_names,
)

G = 9.80665
RATE_HZ = 2000.0
EXPECTED = {'yaw_at_speed': 'automotive', 'lane_change': 'automotive',
            'rough_road': 'automotive', 'coning': 'aerospace',
            'roll_maneuver': 'aerospace', 'launch_vibration': 'aerospace'}


@functools.lru_cache(maxsize=None)
def sampled(name, rate_hz=RATE_HZ):
    """Arrays of one scenario sampled over its default duration."""
    states = sample_scenario(get_scenario(name), rate_hz)
    arrays = {f.name: np.array([getattr(s, f.name) for s in states], dtype=float)
              for f in dataclasses.fields(ScenarioState)}
    arrays['states'] = states
    return arrays


def quat_close(a, b):
    """Max component difference of two quaternions up to sign (q and -q are one rotation)."""
    a, b = np.asarray(a), np.asarray(b)
    return min(np.abs(a - b).max(), np.abs(a + b).max())


# --------------------------------------------------------------------------- #
# Registry
# --------------------------------------------------------------------------- #
def test_names_sorted_and_complete():
    names = scenario_names()
    assert names == sorted(names)
    assert set(EXPECTED) <= set(names)
    for name in names:
        scenario = get_scenario(name)
        assert scenario.name == name
        assert scenario.domain in ('automotive', 'aerospace')
        assert len(scenario.description) > 40
        assert 0.0 < scenario.duration_s <= 3600.0
    for name, domain in EXPECTED.items():
        assert get_scenario(name).domain == domain


def test_unknown_name_lists_the_known_ones():
    with pytest.raises(InputError) as info:
        get_scenario('barrel_roll')
    for name in scenario_names():
        assert name in str(info.value)
    with pytest.raises(InputError):
        get_scenario(None)


@pytest.mark.parametrize('rate', [0.0, -1.0, 1e5 * (1 + 1e-9), math.nan, math.inf, True, 'x'])
def test_bad_rate(rate):
    with pytest.raises(ParameterError):
        sample_scenario(get_scenario('coning'), rate, 0.1)


@pytest.mark.parametrize('duration', [0.0, -1.0, math.nan, math.inf, 3600.001, '1'])
def test_bad_duration(duration):
    with pytest.raises(ParameterError):
        sample_scenario(get_scenario('coning'), 10.0, duration)


def test_limits_are_inclusive():
    assert len(sample_scenario(get_scenario('coning'), 1e5, 1e-4)) == 11
    states = sample_scenario(get_scenario('yaw_at_speed'), 0.01, 3600.0)
    assert len(states) == 37 and states[-1].t_s == 3600.0


def test_grid_end_survives_rounding():
    assert 2.3 * 100.0 < 230.0                            # the float product rounds down
    states = sample_scenario(get_scenario('lane_change'), 100.0, 2.3)
    assert len(states) == 231 and states[-1].t_s == 230 / 100.0
    assert len(sample_scenario(get_scenario('lane_change'), 100.0, 2.295)) == 230


def test_iter_checks_arguments_eagerly():
    with pytest.raises(ParameterError):
        iter_scenario(get_scenario('coning'), 0.0)       # no next() needed


# --------------------------------------------------------------------------- #
# Every scenario
# --------------------------------------------------------------------------- #
@pytest.mark.parametrize('name', sorted(EXPECTED))
def test_grid_finite_unit_and_level_start(name):
    scenario = get_scenario(name)
    data = sampled(name)
    n = len(data['states'])
    assert n == math.floor(scenario.duration_s * RATE_HZ + 1e-9) + 1
    assert all(s.t_s == k / RATE_HZ for k, s in enumerate(data['states']))   # exact grid
    for key, value in data.items():
        if key != 'states':
            assert np.all(np.isfinite(value)), key
    assert np.abs(np.linalg.norm(data['orientation'], axis=1) - 1.0).max() < 1e-12
    assert data['states'][0].orientation == (0.0, 0.0, 0.0, 1.0)
    # the profile starts from a steady initial state and matches kinematics()
    first = data['states'][0]
    assert np.allclose(first.angular_acceleration, 0.0, atol=1e-12)
    assert np.allclose(first.linear_acceleration, 0.0, atol=1e-12)
    for k in (0, n // 3, n - 1):
        w, v = scenario.kinematics(k / RATE_HZ)
        assert np.allclose(w, data['angular_velocity'][k], rtol=0, atol=1e-15)
        assert np.allclose(v, data['linear_velocity'][k], rtol=0, atol=1e-12)
    # types: plain float tuples
    assert all(type(c) is float for c in first.specific_force + first.orientation)


@pytest.mark.parametrize('name', sorted(EXPECTED))
def test_specific_force_is_kinematic(name):
    d = sampled(name)
    rotation = Rotation.from_quat(d['orientation']).as_matrix()        # body -> world
    gravity_body = np.einsum('nji,j->ni', rotation, [0.0, 0.0, -G])    # R^T g_world
    expected = (d['linear_acceleration'] + np.cross(d['angular_velocity'], d['linear_velocity'])
                - gravity_body)
    assert np.abs(d['specific_force'] - expected).max() < 1e-9


@pytest.mark.parametrize('name', sorted(EXPECTED))
def test_rates_match_numerical_derivatives(name):
    d = sampled(name)
    t = d['t_s']
    for value, rate in (('angular_velocity', 'angular_acceleration'),
                        ('linear_velocity', 'linear_acceleration')):
        numeric = np.gradient(d[value], t, axis=0)[1:-1]
        analytic = d[rate][1:-1]
        scale = np.abs(analytic).max()
        # central differences at 2 kHz: (2 pi f h)^2 / 6 < 0.7 % at 64 Hz
        assert np.abs(numeric - analytic).max() <= 0.01 * scale + 1e-9, (value, scale)
    # the profile is C1: the rates are continuous, so their largest sample-to-sample
    # step halves with the sample spacing (a jump would not shrink)
    for rate in ('angular_acceleration', 'linear_acceleration'):
        fine = np.abs(np.diff(d[rate], axis=0)).max()
        coarse = np.abs(np.diff(d[rate][::2], axis=0)).max()
        assert fine <= 0.6 * coarse + 1e-12, rate


@pytest.mark.parametrize('name', sorted(EXPECTED))
def test_central_difference_fallback_agrees(name):
    exact = get_scenario(name)
    numeric = dataclasses.replace(exact, analytic=False)
    a = sample_scenario(exact, 200.0)
    b = sample_scenario(numeric, 200.0)
    assert len(a) == len(b)
    for key in ('angular_acceleration', 'linear_acceleration', 'specific_force'):
        x = np.array([getattr(s, key) for s in a])
        y = np.array([getattr(s, key) for s in b])
        # h = 1e-5 s: truncation ~1e-6 relative; across a ramp edge (a jump in the
        # second derivative) the error is ~h times that jump
        assert np.abs(x - y).max() <= 1e-4 * np.abs(x).max() + 1e-6, key
    for sa, sb in zip(a, b, strict=False):
        assert sa.angular_velocity == sb.angular_velocity
        assert sa.orientation == sb.orientation


# --------------------------------------------------------------------------- #
# Scenario specifics
# --------------------------------------------------------------------------- #
def test_coning_traces_a_cone():
    beta, omega = 0.02, 2.0 * math.pi * 5.0
    d = sampled('coning')
    t = d['t_s']
    body_x = Rotation.from_quat(d['orientation']).as_matrix()[:, :, 0]   # R e_x in world
    after = t >= 0.6                                                      # ramp long over
    # cone axis: the mean of body x over whole periods (15 periods of 0.2 s)
    window = after & (t < 3.6)
    axis = body_x[window].mean(axis=0)
    axis /= np.linalg.norm(axis)
    angle = np.arccos(np.clip(body_x[after] @ axis, -1.0, 1.0))
    assert np.abs(angle - beta).max() < 1e-6
    assert np.arccos(min(axis[0], 1.0)) < 1e-6             # the fixed axis is world x
    # body x goes round the axis once per period: azimuth advances at omega
    azimuth = np.unwrap(np.arctan2(body_x[after, 2], body_x[after, 1]))
    slope = np.polyfit(t[after], azimuth, 1)[0]
    assert abs(abs(slope) - omega) < 1e-6 * omega
    # the rectified coning rate about body x, and the transverse rates in quadrature
    w = d['angular_velocity'][after]
    assert np.abs(w[:, 0] + omega * (1.0 - math.cos(beta))).max() < 1e-12
    assert np.abs(np.hypot(w[:, 1], w[:, 2]) - omega * math.sin(beta)).max() < 1e-12
    assert np.abs(d['linear_velocity']).max() == 0.0
    # the orientation is the coning rotation itself: beta about u(t) = (0, cos, sin)(omega t)
    tc = t[after]
    closed = np.stack([np.zeros_like(tc), math.sin(beta / 2) * np.cos(omega * tc),
                       math.sin(beta / 2) * np.sin(omega * tc),
                       np.full_like(tc, math.cos(beta / 2))], axis=1)
    q = d['orientation'][after]
    assert np.minimum(np.abs(q - closed).max(1), np.abs(q + closed).max(1)).max() < 1e-6


def coning_error(sign, dt=0.0005, duration=2.0):
    """Integrate the coning rates (x rate sign * Omega (1 - cos beta)) from t = 0.

    Start from the coning rotation at t = 0; return the largest deviation from the
    coning rotation and from the half-angle beta.
    """
    beta, omega = 0.02, 2.0 * math.pi * 5.0
    q = (0.0, math.sin(beta / 2.0), 0.0, math.cos(beta / 2.0))
    worst_q = worst_angle = 0.0
    for k in range(int(round(duration / dt)) + 1):
        t = k * dt
        closed = (0.0, math.sin(beta / 2) * math.cos(omega * t),
                  math.sin(beta / 2) * math.sin(omega * t), math.cos(beta / 2))
        worst_q = max(worst_q, quat_close(q, closed))
        body_x = Rotation.from_quat(q).apply([1.0, 0.0, 0.0])
        worst_angle = max(worst_angle, abs(math.acos(min(1.0, body_x[0])) - beta))
        m = t + 0.5 * dt
        w = (sign * omega * (1.0 - math.cos(beta)),
             -omega * math.sin(beta) * math.sin(omega * m),
             omega * math.sin(beta) * math.cos(omega * m))
        q = integrate_orientation(q, w, dt)
    return worst_q, worst_angle


def test_coning_sign_convention():
    """Check omega_x = -Omega (1 - cos beta): the coning rotation integrates to it.

    The opposite sign drifts away from it (2 Omega (1 - cos beta) = 0.0126 rad/s of roll).
    """
    right_q, right_angle = coning_error(-1.0)
    wrong_q, wrong_angle = coning_error(+1.0)
    assert right_q < 1e-6 and right_angle < 1e-6
    assert wrong_q > 1e-3 and wrong_angle > 5e-6


def test_yaw_at_speed_steady_turn():
    d = sampled('yaw_at_speed')
    after = d['t_s'] >= 2.0
    assert np.allclose(d['angular_velocity'][after], [0.0, 0.0, 0.5], rtol=0, atol=1e-12)
    assert np.allclose(d['linear_velocity'][after], [20.0, 0.0, 0.0], rtol=0, atol=1e-12)
    force = d['specific_force'][after]
    assert np.allclose(force[:, 0], 0.0, atol=1e-9)
    assert np.allclose(force[:, 1], 0.5 * 20.0, rtol=0, atol=1e-9)     # w x V, centripetal +y
    assert np.allclose(force[:, 2], G, rtol=0, atol=1e-9)              # still level
    # the heading really turns: yaw angle grows at 0.5 rad/s
    yaw = np.unwrap(Rotation.from_quat(d['orientation'][after]).as_euler('xyz')[:, 2])
    assert abs(np.polyfit(d['t_s'][after], yaw, 1)[0] - 0.5) < 1e-9


def test_lane_change_returns_to_heading_and_level():
    d = sampled('lane_change')
    w = d['angular_velocity']
    assert np.allclose(w[:, 0], -0.1 * w[:, 2], rtol=0, atol=1e-15)
    assert 0.2 <= np.abs(w[:, 2]).max() <= 0.3
    # both lane changes end straight and level (heading and roll back to 0)
    assert quat_close(d['orientation'][-1], [0, 0, 0, 1]) < 1e-6
    # lateral offset of each lane change: integrate the world-frame velocity
    rotation = Rotation.from_quat(d['orientation']).as_matrix()
    velocity_world = np.einsum('nij,nj->ni', rotation, d['linear_velocity'])
    y = np.concatenate([[0.0], np.cumsum(0.5 * (velocity_world[1:, 1] + velocity_world[:-1, 1]))
                        / RATE_HZ])
    middle = (d['t_s'] > 3.2) & (d['t_s'] < 4.3)
    assert 2.5 < y[middle].mean() < 4.0                    # one lane over
    assert abs(y[-1]) < 0.1                                # and back


def test_roll_maneuver_and_launch_magnitudes():
    roll = sampled('roll_maneuver')
    assert abs(np.abs(roll['angular_velocity'][:, 0]).max() - 1.5) < 1e-12
    assert np.allclose(roll['linear_velocity'], [80.0, 0.0, 0.0])
    launch = sampled('launch_vibration')
    final = launch['states'][-1]
    assert abs(final.linear_acceleration[0] - 3.0 * G) < 1e-9    # 3 g axial at the end
    assert 0.02 < np.abs(launch['angular_velocity']).max(axis=0).min()   # all axes vibrate
    rough = sampled('rough_road')
    assert np.allclose(rough['linear_velocity'][:, 0], 15.0)
    spectrum = np.abs(np.fft.rfft(rough['angular_velocity'][rough['t_s'] > 1.0, 1]))
    freqs = np.fft.rfftfreq(int((rough['t_s'] > 1.0).sum()), 1.0 / RATE_HZ)
    assert spectrum[(freqs > 10) & (freqs < 14)].max() > 0.2 * spectrum.max()   # ~12 Hz content


def test_scenario_validation():
    profile = get_scenario('coning').profile
    with pytest.raises(ParameterError):
        Scenario('x', 'marine', 'd', 1.0, profile)
    with pytest.raises(ParameterError):
        Scenario('x', 'aerospace', 'd', 0.0, profile)
    with pytest.raises(ParameterError):
        Scenario('', 'aerospace', 'd', 1.0, profile)
    with pytest.raises(InputError):
        get_scenario('coning').kinematics(math.nan)


# --------------------------------------------------------------------------- #
# Golden values (seeded outputs of the code before the structure refactor)
# --------------------------------------------------------------------------- #
def test_sampled_values_match_golden():
    # The scenarios are YAML files since issue 11: a sum of terms rounds differently from the
    # Python expressions they replaced (a (b + c) -> a b + a c), so this is to rounding
    # (1e-12 of the column's scale), not bit for bit; test_scenarios_yaml.py has the
    # 1 kHz comparison of every state.
    from golden_motion import GOLDEN_PATH, scenario_golden
    stored = np.load(GOLDEN_PATH)
    current = scenario_golden()
    assert set(current) == {k for k in stored.files if k.startswith('scenario/')}
    for key, values in current.items():
        scale = np.maximum(1.0, np.abs(stored[key]).max(axis=0))
        assert np.all(np.abs(values - stored[key]) <= 1e-12 * scale), key


def test_state_blocks_without_attitude_keep_every_other_field():
    """``iter_state_blocks(..., attitude=False)``: the rates and velocities unchanged, no orientation."""
    from gyro_sim_ros.scenarios import get_scenario, iter_state_blocks
    scenario = get_scenario("coning")
    full = list(iter_state_blocks(scenario, 1000.0, 5.0))
    bare = list(iter_state_blocks(scenario, 1000.0, 5.0, attitude=False))
    assert len(full) == len(bare) > 1
    for a, b in zip(full, bare, strict=True):
        for name in ("t_s", "angular_velocity", "angular_acceleration", "linear_velocity", "linear_acceleration"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name
        assert np.isnan(b.orientation).all() and np.isnan(b.specific_force).all()
        assert b.orientation.shape == a.orientation.shape and b.specific_force.shape == a.specific_force.shape
