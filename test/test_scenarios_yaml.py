"""Scenario files (gyro_sim_ros.scenarios.definition / catalogue / vibration).

References are independent of the loader: the golden samples the Python catalogue wrote
before the scenarios became YAML files (test/scenario_yaml_golden.py), closed-form PSD
integrals, periodograms, scipy rotations, np.gradient.
"""
import math
from pathlib import Path

import numpy as np
import pytest
from cli_harness import run
from scenario_yaml_golden import BUILT_IN, GOLDEN_PATH, builtin_golden
from scipy.signal import periodogram
from scipy.spatial.transform import Rotation

from gyro_sim_ros.errors import InputError
from gyro_sim_ros.scenarios import RandomVibration, get_scenario, load_scenario_file, sample_scenario, scenario_names
from gyro_sim_ros.scenarios.jets import Jet

G = 9.80665
MINIMAL = "domain: automotive\ndescription: a test scenario\nduration_s: 1.0\n"


def write(tmp_path, text, name='user.yaml'):
    path = tmp_path / name
    path.write_text(text)
    return path


# --------------------------------------------------------------------------- #
# The six built-ins moved unchanged
# --------------------------------------------------------------------------- #
def test_builtin_files_reproduce_the_python_catalogue():
    stored = np.load(GOLDEN_PATH)
    current = builtin_golden()
    assert set(current) == set(stored.files)
    for key, values in current.items():
        assert values.shape == stored[key].shape, key
        scale = np.maximum(1.0, np.abs(stored[key]).max(axis=0))
        # a sum of terms rounds differently from the expression it replaced: 1e-12 of scale
        assert np.all(np.abs(values - stored[key]) <= 1e-12 * scale), key


def test_builtins_are_files_of_their_name():
    assert set(BUILT_IN) <= set(scenario_names())
    for name in scenario_names():
        scenario = get_scenario(name)
        assert Path(scenario.source).name == f'{name}.yaml'
        assert scenario.name == name


# --------------------------------------------------------------------------- #
# Name or path
# --------------------------------------------------------------------------- #
def test_a_users_file_by_path(tmp_path):
    path = write(tmp_path, MINIMAL + "angular_velocity:\n  z: [{kind: constant, value: 0.3}]\n"
                 "linear_velocity:\n  x: [{kind: constant, value: 5.0}]\n")
    for ref in (str(path), path):
        scenario = get_scenario(ref)
        assert scenario.name == 'user'
        assert scenario.kinematics(0.4) == ((0.0, 0.0, 0.3), (5.0, 0.0, 0.0))
    last = sample_scenario(scenario, 100.0)[-1]
    assert last.specific_force == pytest.approx((0.0, 1.5, G))   # omega x V = 0.3 * 5 along +y


def test_unknown_name_and_missing_file(tmp_path):
    with pytest.raises(InputError, match=r"unknown scenario 'nope'.*path of a \.yaml"):
        get_scenario('nope')
    with pytest.raises(InputError, match='cannot read'):
        get_scenario(str(tmp_path / 'absent.yaml'))


# --------------------------------------------------------------------------- #
# Validation: file, key, reason
# --------------------------------------------------------------------------- #
TERM = "angular_velocity:\n  z: [{kind: ramp, amplitude: 1.0, start_s: 0.0, width_s: 1.0}]\n"
BAD = [
    ("domain: [unclosed\n", "line 2, column 1", "not valid YAML"),
    ("- a list\n", "(top level)", "must be a mapping"),
    (MINIMAL + "colour: red\n", "colour", "unknown key"),
    ("domain: automotive\nduration_s: 1.0\n", "description", "missing"),
    (MINIMAL.replace("automotive", "marine"), "domain", "must be one of"),
    (MINIMAL.replace("1.0", "'long'"), "duration_s", "must be a number"),
    (MINIMAL.replace("1.0", "4000"), "duration_s", "<= 3600"),
    (MINIMAL.replace("1.0", "true"), "duration_s", "must be a number"),
    (MINIMAL + TERM.replace("width_s: 1.0", "width_s: -1"), "angular_velocity.z[0].width_s",
     "must be > 0"),
    (MINIMAL + TERM.replace("amplitude: 1.0, ", ""), "angular_velocity.z[0].amplitude", "missing"),
    (MINIMAL + TERM.replace("ramp,", "spike,"), "angular_velocity.z[0].kind", "must be one of"),
    (MINIMAL + TERM.replace("start_s: 0.0", "start: 0.0"), "angular_velocity.z[0].start",
     "unknown key"),
    (MINIMAL + TERM.replace("  z:", "  w:"), "angular_velocity.w", "unknown key"),
    (MINIMAL + "angular_velocity:\n  z: {kind: constant, value: 1}\n", "angular_velocity.z",
     "list of terms"),
    (MINIMAL + "angular_velocity:\n  z: [{kind: sine, amplitude: 1, frequency_hz: 2.0e4}]\n",
     "angular_velocity.z[0].frequency_hz", "Hz"),
    (MINIMAL + "angular_velocity:\n  z: [{kind: window, amplitude: 1, start_s: 0, end_s: 1, "
     "edge_s: 0.6}]\n", "angular_velocity.z[0]", "end_s - start_s >= 2 edge_s"),
    (MINIMAL + "angular_velocity:\n  z: [{kind: constant, value: 1, envelope: {kind: sine, "
     "amplitude: 1, frequency_hz: 1}}]\n", "angular_velocity.z[0].envelope.kind", "must be one of"),
    (MINIMAL + "angular_velocity:\n  z: [{kind: constant, value: 1, envelope: {kind: ramp, "
     "amplitude: 2, start_s: 0, width_s: 1}}]\n", "envelope.amplitude", "height 1"),
    (MINIMAL + "angular_velocity:\n  z: [{kind: random, psd: [[10, 1e-4], [5, 1e-4]]}]\n",
     "angular_velocity.z[0].psd[1]", "must increase"),
    (MINIMAL + "angular_velocity:\n  z: [{kind: random, psd: [[10, 1e-4]]}]\n",
     "angular_velocity.z[0].psd", "at least two"),
    (MINIMAL + "angular_velocity:\n  z: [{kind: random, psd: [[10, -1], [20, 1]]}]\n",
     "angular_velocity.z[0].psd[0]", ">= 0"),
    (MINIMAL + "angular_velocity:\n  z: [{kind: random, tones: 0, psd: [[10, 1], [20, 1]]}]\n",
     "angular_velocity.z[0].tones", "must be in"),
    (MINIMAL + "angular_velocity:\n  z: [{kind: random, seed: 1.5, psd: [[10, 1], [20, 1]]}]\n",
     "angular_velocity.z[0].seed", "integer"),
    (MINIMAL + "angular_velocity:\n  z: [{kind: random, of: speed, psd: [[10, 1], [20, 1]]}]\n",
     "angular_velocity.z[0].of", "must be one of"),
    (MINIMAL + "initial_attitude: {pitch_rad: 2.0}\n", "initial_attitude.pitch_rad", "rad"),
    (MINIMAL + "coning: {half_angle_rad: 0.02, frequency_hz: 5}\n", "coning.ramp_s", "missing"),
    (MINIMAL + "cross_axis: [{gyro_axis: q, term: g, note: n}]\n", "cross_axis[0].gyro_axis",
     "must be one of"),
    (MINIMAL + "cross_axis: [{gyro_axis: x, term: gravity, note: n}]\n", "cross_axis[0].term",
     "must be one of"),
    # finite but absurd: their squares overflow in the attitude integration
    (MINIMAL + TERM.replace("amplitude: 1.0", "amplitude: 1e300"), "angular_velocity.z[0].amplitude",
     "|x| <= 1e+06"),
    (MINIMAL + "linear_velocity:\n  x: [{kind: constant, value: -2.0e6}]\n",
     "linear_velocity.x[0].value", "|x| <= 1e+06"),
    (MINIMAL + "linear_velocity:\n  x: [{kind: ramp_integral, slope: 1e200, start_s: 0, width_s: 1}]\n",
     "linear_velocity.x[0].slope", "|x| <= 1e+06"),
    (MINIMAL + "angular_velocity:\n  z: [{kind: random, psd: [[10, 1e300], [20, 1e300]]}]\n",
     "angular_velocity.z[0].psd[0]", "psd must be <= 1e+12"),
    (MINIMAL + "angular_velocity:\n  z: [{kind: random, psd: [[10, 1e11], [9000, 1e11]]}]\n",
     "angular_velocity.z[0].psd", "rms"),
]


@pytest.mark.parametrize('text, key, reason', BAD)
def test_bad_files_name_file_key_and_reason(tmp_path, text, key, reason):
    path = write(tmp_path, text)
    with pytest.raises(InputError) as info:
        load_scenario_file(path)
    message = str(info.value)
    assert message.startswith(f'{path}: ')
    assert key in message and reason in message, message


def test_bad_file_through_the_cli_exits_2(tmp_path, capsys):
    path = write(tmp_path, MINIMAL + "duration: 3\n")
    code, out, err = run(['scenario', 'show', str(path)], capsys)
    assert code == 2 and out == ''
    assert f'{path}: duration: unknown key' in err and 'Traceback' not in err


def test_absurd_amplitude_through_bag_record_exits_2(tmp_path, capsys):
    # a finite 1e300 rad/s used to pass the checks and crash the attitude integration
    path = write(tmp_path, MINIMAL + TERM.replace("amplitude: 1.0", "amplitude: 1e300"))
    code, out, err = run(['bag', 'record', str(path), '--out', str(tmp_path / 'bag')], capsys)
    assert code == 2, err
    assert f'{path}: angular_velocity.z[0].amplitude' in err and 'Traceback' not in err
    assert not (tmp_path / 'bag').exists() or not any((tmp_path / 'bag').iterdir())


# --------------------------------------------------------------------------- #
# Primitives
# --------------------------------------------------------------------------- #
def test_sinusoids_envelopes_and_ramp_integral(tmp_path):
    path = write(tmp_path, MINIMAL + """
angular_velocity:
  x: [{kind: sine, amplitude: 0.2, frequency_hz: 3.0, phase_rad: 0.5}]
  y: [{kind: cosine, amplitude: 0.1, frequency_hz: 2.0,
       envelope: {kind: window, start_s: 0.1, end_s: 0.9, edge_s: 0.2}}]
linear_velocity:
  x: [{kind: constant, value: 3.0}, {kind: ramp_integral, slope: 2.0, start_s: 0.0, width_s: 0.5}]
""")
    scenario = get_scenario(path)
    t = 0.7
    (wx, wy, _), (vx, _, _) = scenario.kinematics(t)
    (dwx, _, _), (dvx, _, _) = scenario.accelerations(t)
    assert wx == pytest.approx(0.2 * math.sin(2 * math.pi * 3 * t + 0.5), abs=1e-15)
    edge = 0.5 + 0.5 * math.cos(math.pi * (t - 0.7) / 0.2)          # falling edge 0.7..0.9
    assert wy == pytest.approx(0.1 * math.cos(4 * math.pi * t) * edge, abs=1e-15)
    assert vx == pytest.approx(3.0 + 2.0 * (t - 0.25), abs=1e-14)   # slope 2 after the ramp
    assert dwx == pytest.approx(0.2 * 6 * math.pi * math.cos(6 * math.pi * t + 0.5), abs=1e-13)
    assert dvx == pytest.approx(2.0, abs=1e-14)


def test_coning_plus_terms_adds(tmp_path):
    cone = "coning: {half_angle_rad: 0.02, frequency_hz: 5.0, ramp_s: 0.4}\n"
    plain = get_scenario(write(tmp_path, MINIMAL + cone, 'a.yaml'))
    more = get_scenario(write(tmp_path, MINIMAL + cone
                              + "angular_velocity:\n  z: [{kind: constant, value: 0.1}]\n", 'b.yaml'))
    w0, w1 = np.array(plain.kinematics(0.63)[0]), np.array(more.kinematics(0.63)[0])
    assert np.allclose(w1 - w0, (0.0, 0.0, 0.1), atol=1e-15)


def test_initial_attitude(tmp_path):
    path = write(tmp_path, MINIMAL + "initial_attitude: {roll_rad: 0.3, pitch_rad: -0.2, yaw_rad: 1.0}\n")
    first = sample_scenario(get_scenario(path), 10.0)[0]
    rotation = Rotation.from_euler('xyz', (0.3, -0.2, 1.0))
    assert quat_distance(first.orientation, rotation.as_quat()) < 1e-12
    # at rest: f = -R^T g_world, g_world = (0, 0, -g)
    assert np.allclose(first.specific_force, rotation.inv().apply((0.0, 0.0, G)), atol=1e-12)


def quat_distance(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return min(np.abs(a - b).max(), np.abs(a + b).max())


# --------------------------------------------------------------------------- #
# Random vibration from a PSD
# --------------------------------------------------------------------------- #
PSD = ((20.0, 1e-5), (80.0, 4e-5), (200.0, 4e-5), (400.0, 1e-5))   # (rad/s)^2/Hz


def psd_integral(f_lo, f_hi, breakpoints=PSD):
    """Closed-form integral of the log-log interpolated PSD over [f_lo, f_hi]."""
    total = 0.0
    for (f1, s1), (f2, s2) in zip(breakpoints[:-1], breakpoints[1:], strict=True):
        a, b = max(f1, f_lo), min(f2, f_hi)
        if a >= b:
            continue
        k = math.log(s2 / s1) / math.log(f2 / f1)
        total += s1 * f1 / (k + 1.0) * ((b / f1) ** (k + 1.0) - (a / f1) ** (k + 1.0))
    return total


def test_random_vibration_variance_and_band_powers_match_the_psd():
    signal = RandomVibration(PSD, seed=7, tones=760)
    assert signal.rms ** 2 == pytest.approx(psd_integral(20.0, 400.0), rel=2e-3)
    rate = 2000.0
    period_s = 2.0 / signal.cell_hz        # 20 Hz = 80 df/2: tones are odd multiples of df/2
    t = np.arange(int(round(period_s * rate))) / rate                # one period: 4 s
    x = signal(t)
    assert x.var() == pytest.approx(signal.rms ** 2, rel=1e-9)
    f, pxx = periodogram(x, rate, window='boxcar')
    df = f[1] - f[0]
    for lo, hi in ((20, 50), (50, 80), (80, 200), (200, 300), (300, 400)):
        band = (f >= lo) & (f < hi)
        assert pxx[band].sum() * df == pytest.approx(psd_integral(lo, hi), rel=0.02), (lo, hi)
    assert pxx[(f < 20.0) | (f > 400.0)].sum() * df < 1e-12 * x.var()


def test_random_vibration_is_seeded_smooth_and_its_derivative_psd_option():
    t = np.linspace(0.0, 0.5, 20001)
    a, b = RandomVibration(PSD, seed=3), RandomVibration(PSD, seed=3)
    assert np.array_equal(a(t), b(t))
    assert not np.allclose(a(t), RandomVibration(PSD, seed=4)(t))
    jet = a(Jet(t, np.ones_like(t)))
    assert np.allclose(jet.slope[1:-1], np.gradient(a(t), t)[1:-1],
                       atol=2e-3 * np.abs(jet.slope).max())
    rate_psd = RandomVibration(PSD, seed=3, of='derivative')
    slope = rate_psd(Jet(t, np.ones_like(t))).slope
    assert math.sqrt(0.5 * np.sum((rate_psd.amplitudes * 2 * np.pi * rate_psd.frequencies_hz) ** 2)) \
        == pytest.approx(math.sqrt(psd_integral(20.0, 400.0)), rel=2e-3)
    assert np.isfinite(slope).all()


def test_file_seed_and_override(tmp_path):
    path = write(tmp_path, MINIMAL + "seed: 5\nlinear_velocity:\n  z: [{kind: random, seed: 1, "
                 "psd: [[1.0, 1e-3], [10.0, 1e-3]], tones: 64}]\n")
    same = [get_scenario(path).kinematics(0.3)[1][2] for _ in range(2)]
    assert same[0] == same[1] != 0.0
    assert get_scenario(path, seed=5).kinematics(0.3) == get_scenario(path).kinematics(0.3)
    assert get_scenario(path, seed=6).kinematics(0.3) != get_scenario(path).kinematics(0.3)
    assert get_scenario(path, seed=6).definition['seed'] == 6


# --------------------------------------------------------------------------- #
# CLI: list / show / record NAME|PATH
# --------------------------------------------------------------------------- #
def test_cli_list_show_and_record_a_users_file(tmp_path, capsys):
    path = write(tmp_path, MINIMAL + "linear_velocity:\n  x: [{kind: constant, value: 5.0}]\n"
                 "cross_axis: [{gyro_axis: z, term: omega_x_V, note: 'none here: omega is zero'}]\n")
    code, out, _ = run(['scenario', 'list', str(path)], capsys)
    assert code == 0 and 'user' in out and 'a test scenario' in out
    code, out, _ = run(['scenario', 'list'], capsys)
    assert code == 0 and all(name in out for name in scenario_names())
    code, out, _ = run(['scenario', 'show', str(path)], capsys)
    assert code == 0 and str(path) in out and 'value: 5.0' in out
    assert 'gyro z <- omega_x_V: none here: omega is zero' in out
    code, out, _ = run(['scenario', 'show', 'roll_maneuver'], capsys)
    assert code == 0 and 'edge_s: 0.3' in out
    code, out, err = run(['scenario', 'record', str(path), '--out', str(tmp_path / 'bag'),
                          '--rate', '100'], capsys)
    assert code == 0, err
    assert (tmp_path / 'bag' / 'metadata.yaml').is_file()


# --------------------------------------------------------------------------- #
# The engineering scenarios of issue 11
# --------------------------------------------------------------------------- #
NEW = {'hard_braking': 'automotive', 'sweeping_curve': 'automotive',
       'highway_drive': 'automotive', 'coordinated_turn': 'aerospace',
       'multirotor_hover': 'aerospace', 'climb_structural': 'aerospace'}


@pytest.mark.parametrize('name', sorted(NEW))
def test_new_scenarios_have_cross_axis_notes_with_numbers(name):
    scenario = get_scenario(name)
    assert scenario.domain == NEW[name]
    assert scenario.cross_axis
    for note in scenario.cross_axis:
        assert 'deg/s' in note['note']                  # every note states the error it causes


def test_coordinated_turn_is_coordinated_and_braking_stops():
    phi = math.pi / 6
    turn = sample_scenario(get_scenario('coordinated_turn'), 200.0)
    steady = [s for s in turn if s.t_s > 4.0]
    roll = Rotation.from_quat(steady[-1].orientation).as_euler('xyz')[0]
    # banked 30 deg; the ramped-in q, r only approximate the roll-in: 0.06 deg off after 20 s
    assert roll == pytest.approx(phi, abs=2e-3)
    for s in steady[::50]:                                        # no side force, g / cos(phi)
        assert abs(s.specific_force[1]) < 0.01 * G
        assert s.specific_force[2] == pytest.approx(G / math.cos(phi), rel=2e-3)
    braking = sample_scenario(get_scenario('hard_braking'), 200.0)
    assert braking[-1].linear_velocity[0] == pytest.approx(0.0, abs=1e-9)
    assert min(s.linear_acceleration[0] for s in braking) == pytest.approx(-9.0, abs=1e-9)
    pitch = [Rotation.from_quat(s.orientation).as_euler('xyz')[1] for s in braking]
    assert max(pitch) == pytest.approx(0.03, rel=1e-3) and abs(pitch[-1]) < 1e-9


def test_highway_drive_is_ten_minutes_of_the_stated_vibration():
    highway = get_scenario('highway_drive')
    assert highway.duration_s == 600.0
    t = np.arange(20000, 80000) / 1000.0                    # 20-80 s, after the switch-on
    w, v = highway._rates(t)
    assert w[:, 0].std() == pytest.approx(0.02, rel=0.15)    # the files' rms, finite record
    assert w[:, 2].std() == pytest.approx(0.01, rel=0.5)     # 0.02-0.5 Hz: few cycles in 60 s
