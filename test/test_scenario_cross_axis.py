"""Cross-axis notes of the shipped scenarios (gyro_sim_ros/paper/scenario_cross_axis.py).

Every file under config/scenarios has notes; each names the inputs its motion has on each
gyro axis (and only those), and every number a note states -- the input's peak and the rate
error(s) it causes -- agrees with the error-budget computation from the scenario's motion and
the sensor's figures: to half a unit of the last digit the note prints plus 0.5 % (the
figures are printed to 3 digits: 1.65e-3 deg/s/g is +-0.3 %). The figures themselves are
derived from the model (the small-signal group delay, the noise-free triad's g and V x omega
step tests), and a noise-free replay of a scenario shows the stated angular-acceleration
lag. Each file's notes are also word for word what the generator writes. The shipped bags'
README lists the same terms.
"""

import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from gyro_sim_ros import scenarios
from gyro_sim_ros.bag.examples import cross_axis_terms
from gyro_sim_ros.paper.scenario_cross_axis import (
    TERMS,
    ZERO_PEAK,
    CrossAxisFigures,
    cross_axis_notes,
    input_peaks,
    main,
    note_text,
    sense_axis,
)

BAGS = Path(__file__).resolve().parents[1] / "bags"
NUMBER = r"(\d+(?:\.\d+)?(?:e[+-]?\d+)?)"
EXPENSIVE = {"climb_structural", "highway_drive"}     # 512 / 256 tones per component: 10-18 s CPU each
NAMES = [pytest.param(n, marks=pytest.mark.slow) if n in EXPENSIVE else n for n in scenarios.scenario_names()]


def stated_tolerance(text: str) -> float:
    """Half a unit of the last digit of a printed number (3 digits: 2.26 -> 0.005; 4.2e-07 -> 5e-09)."""
    mantissa, _, exponent = text.partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 0.5 * 10.0 ** (-decimals + (int(exponent) if exponent else 0))


def close(text: str, computed: float) -> bool:
    return abs(float(text) - computed) <= stated_tolerance(text) + 0.005 * abs(computed)


def stated_numbers(note: str) -> tuple[str, list[str]]:
    """Return (the input's peak, the rate errors [deg/s]) a note prints; not its coefficients (deg/s/g, per m/s^2)."""
    peak = re.search(rf"up to {NUMBER} (?:rad/s\^2|m/s\^2)", note).group(1)
    errors = re.findall(rf"{NUMBER} deg/s(?!/| per)", note)
    return peak, errors


def test_stated_numbers_are_read_back():
    note = note_text("y", "V_dot", 17.73, CrossAxisFigures())
    peak, errors = stated_numbers(note)
    assert peak == "17.7" and errors == ["0.003", "31.1"]
    assert stated_tolerance("2.26") == pytest.approx(0.005) and stated_tolerance("4.2e-07") == pytest.approx(5e-9)
    assert close("0.0016", 0.00165) and close("0.0017", 0.00165) and not close("0.0018", 0.00165)
    assert [sense_axis(a) for a in "xyz"] == ["y", "z", "x"]


@pytest.mark.parametrize("name", NAMES)
def test_every_shipped_scenario_has_the_notes_its_motion_gives(name):
    scenario = scenarios.get_scenario(name)
    assert scenario.cross_axis, f"{name}: no cross_axis notes"
    peaks = input_peaks(scenario)
    stated = {(n["gyro_axis"], n["term"]) for n in scenario.cross_axis}
    present = {key for key, peak in peaks.items() if peak > ZERO_PEAK}
    assert stated == present, f"{name}: notes for {sorted(stated)}, inputs {sorted(present)}"
    figures = CrossAxisFigures()
    for note in scenario.cross_axis:
        peak_text, error_texts = stated_numbers(note["note"])
        peak = peaks[(note["gyro_axis"], note["term"])]
        assert close(peak_text, peak), (name, note, peak)
        computed = figures.errors_deg_s(note["term"], peak)
        assert len(error_texts) == len(computed), (name, note)
        for text, value in zip(error_texts, computed, strict=True):
            assert close(text, value), (name, note, value)
    # and word for word what the generator writes (the six engineering files predate it)
    assert [dict(n) for n in scenario.cross_axis] == cross_axis_notes(scenario, figures, peaks)


def test_the_generator_prints_a_files_block(capsys):
    assert main(["yaw_at_speed"]) == 0
    block = yaml.safe_load(capsys.readouterr().out)
    assert block["cross_axis"] == [dict(n) for n in scenarios.get_scenario("yaw_at_speed").cross_axis]
    assert main(["no_such_scenario"]) == 2
    assert "unknown scenario 'no_such_scenario'" in capsys.readouterr().err


def test_peaks_against_closed_forms():
    # yaw_at_speed: 0.5 rad/s yaw at 20 m/s -> (omega x V)_y = 10 m/s^2 on the x gyro's a2; a raised-cosine
    # ramp of 0.5 rad/s over 1 s peaks at pi/2 * 0.5 rad/s^2; level, so g is along z (the y gyro's a2) only
    peaks = input_peaks(scenarios.get_scenario("yaw_at_speed"))
    assert peaks[("x", "omega_x_V")] == pytest.approx(10.0, rel=1e-9)
    assert peaks[("z", "omega_dot")] == pytest.approx(math.pi / 2 * 0.5, rel=1e-6)
    assert peaks[("y", "g")] == pytest.approx(9.80665, rel=1e-12)
    assert peaks[("x", "g")] < ZERO_PEAK and peaks[("z", "g")] < ZERO_PEAK
    assert all(peaks[(a, "V_dot")] < ZERO_PEAK for a in "xyz")
    assert set(TERMS) == {"omega_dot", "V_dot", "omega_x_V", "g"}


def test_the_bags_readme_lists_the_notes_terms():
    readme = (BAGS / "README.md").read_text()
    for name in scenarios.scenario_names():
        row = next(line for line in readme.splitlines() if line.startswith(f"| `{name}` |"))
        assert f"| {cross_axis_terms(scenarios.get_scenario(name))} |" in row, name


@pytest.mark.slow
def test_the_notes_figures_are_the_models():
    """tau_g, the g-sensitivities and the V x omega figure, derived from the table3 model, round to the notes'."""
    model = CrossAxisFigures.of_sensor()
    stated = CrossAxisFigures()
    assert model.group_delay_s * 1e3 == pytest.approx(stated.group_delay_s * 1e3, abs=0.005)
    assert model.g_sensitivity_deg_s_per_g == pytest.approx(stated.g_sensitivity_deg_s_per_g, abs=0.005e-3)
    assert model.g_step_peak_deg_s_per_g == pytest.approx(stated.g_step_peak_deg_s_per_g, abs=0.05)
    assert model.v_cross_omega_deg_s_per_m_s2 == pytest.approx(stated.v_cross_omega_deg_s_per_m_s2, abs=0.05e-3)


@pytest.mark.slow
def test_a_replay_shows_the_stated_angular_acceleration_lag():
    """hard_braking through a noise-free triad: the y gyro's error is -tau_g d omega_y/dt, as its note says.

    The pitch pulses (0.15 rad/s over 0.4 s, 1.18 rad/s^2 peak) are slow against the 114 Hz
    bandwidth, so the error is the lag. As the error budget's ramp (paper/budget.py) each 1 ms
    update holds the motion of its interval's midpoint and the truth is the continuous rate
    at the reading's stamp (against the held rate a replay's error is (tau_g - h/2) d omega/dt:
    the hold itself delays by h/2). Fitted e = -tau d omega/dt + c over the record, tau times
    the peak |d omega_y/dt| is the note's figure to 3 % (measured: tau = 2.256 ms against the
    model's 2.260 ms, 0.152 against 0.153 deg/s; the budget's ramp: within 0.1 % at 20 rad/s^2,
    8 % low at 5 rad/s^2, where quantisation weighs more). The 16-bit ADC's quantisation without dither
    (~1e-3 rad/s) rides on top: a single error is up to 0.06 deg/s above the lag, so the
    fit is compared, not a peak.
    """
    from gyro_sim_ros.physics.motion import BaseMotion
    from gyro_sim_ros.sensor import GyroTriad, SensorConfig, calibrate
    from gyro_sim_ros.sensor.config import NoiseConfig
    scenario = scenarios.get_scenario("hard_braking")
    note = next(n for n in scenario.cross_axis if (n["gyro_axis"], n["term"]) == ("y", "omega_dot"))
    stated_deg_s = float(stated_numbers(note["note"])[1][0])
    config = SensorConfig.preset("table3").replace(noise=NoiseConfig.none())
    triad = GyroTriad(config, calibration=calibrate(config))
    states = scenarios.sample_scenario(scenario, 2000.0, 1.6)    # even: the 1 ms grid, odd: midpoints
    truth = {round(s.t_s * 1e3): s for s in states[::2]}
    errors, accelerations = [], []
    for grid, middle in zip(states[::2], states[1::2], strict=False):     # the last point has no interval
        motion = BaseMotion(angular_velocity=middle.angular_velocity,
                            angular_acceleration=middle.angular_acceleration)
        for reading in triad.update(grid.t_s, motion):
            if reading.stamp_s > 0.5:
                true = truth[round(reading.stamp_s * 1e3)]
                errors.append(reading.rate_rad_s[1] - true.angular_velocity[1])
                accelerations.append(true.angular_acceleration[1])
    design = np.column_stack([accelerations, np.ones(len(errors))])
    lag_s = -np.linalg.lstsq(design, np.array(errors), rcond=None)[0][0]
    peak = input_peaks(scenario)[("y", "omega_dot")]
    assert math.degrees(lag_s * peak) == pytest.approx(stated_deg_s, rel=0.03)
