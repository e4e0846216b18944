"""Figs. 3-5 tables (printed vs corrected), the response figures' files and the key-number measures."""

from __future__ import annotations

import independent_beam as ib
import numpy as np
import pytest
from numpy.testing import assert_allclose

from gyro_sim_ros.paper.frequency_figures import figure3_4_table, figure5_table, fundamental_shape_amm
from gyro_sim_ros.paper.key_numbers import dominant_frequency_rad_s, growth_rate, period_peaks
from gyro_sim_ros.paper.response_figures import write_response_figure
from gyro_sim_ros.paper.responses import figure, simulate_figure
from gyro_sim_ros.physics.frequency import rotor_frequency_rad_s
from gyro_sim_ros.physics.parameters import TABLE1

T1 = ib.TABLE1_PAPER


def _omega0() -> float:
    return ib.roots(1.0, 1)[0] ** 2 * ib.frequency_scale(T1["E"], T1["I"], T1["m"], T1["L"])


def test_fig3_printed_is_eq11_and_eq13_corrected_is_shifted_by_omega1():
    w1 = np.linspace(0.0, 100.0, 11)
    table = figure3_4_table(TABLE1, w1)
    lo, hi = ib.paper_pair(_omega0(), w1)
    assert_allclose(table["printed_beam_lower"], lo, rtol=1e-10)
    assert_allclose(table["printed_beam_upper"], hi, rtol=1e-10)
    rlo, rhi = ib.rotor_pair(T1["E"], T1["I"], T1["m"], T1["L"], T1["ML"], w1)
    assert_allclose(table["printed_rotor_lower"], rlo, rtol=1e-10)
    clo, chi = ib.complete_pair(_omega0(), w1)
    assert_allclose(table["corrected_beam_lower"], clo, rtol=1e-10, atol=1e-9)
    omega_r = rhi[0]
    assert_allclose(table["corrected_rotor_upper"], omega_r + w1, rtol=1e-12)
    # erratum 6's visible effect on Fig. 4: the printed difference falls with w1, the corrected one does not
    assert np.all(np.diff(table["printed_difference_lower"]) < 0)
    assert_allclose(np.abs(table["corrected_difference_lower"]), _omega0() - omega_r, rtol=1e-9)


def test_rotor_frequency_matches_eq12():
    assert rotor_frequency_rad_s(TABLE1) == pytest.approx(ib.rotor_pair(T1["E"], T1["I"], T1["m"], T1["L"],
                                                                        T1["ML"], 0.0)[0], rel=1e-12)


def test_fig5_rotating_mode_shape_is_the_eq10_shape_for_every_rate():
    """Plain-cantilever Ritz functions.

    The rotating beam's fundamental whirl converges to the tip-mass mode (a different function) and
    does not change with w1; the printed reading's slope falls.

    """
    xi = np.linspace(0.0, 1.0, 21)
    b0 = ib.roots(1.0, 1)[0]
    exact = np.array([float(ib.shape_mp(b0, x)) for x in xi])
    exact /= exact[-1]
    shapes = [fundamental_shape_amm(TABLE1, w1, xi)[0] for w1 in (0.0, 60.0)]
    assert_allclose(shapes[0], exact, atol=2e-4)          # 8 Ritz modes
    assert_allclose(shapes[1], shapes[0], atol=1e-12)
    columns = figure5_table(TABLE1, rates_rad_s=(0.0, 50.0, 100.0), points=11)
    tips = [columns[f"printed_slope[w1={w:g}]"][-1] for w in (0.0, 50.0, 100.0)]
    assert tips[0] > tips[1] > tips[2]


def test_frequency_of_rotating_whirl_is_omega0_minus_omega1():
    _, _, freq = fundamental_shape_amm(TABLE1, 20.0, np.array([1.0]))
    assert freq == pytest.approx(_omega0() - 20.0, rel=2e-4)


def test_key_number_measures_on_known_signals():
    t = np.linspace(0.0, 10.0, 10 * 48 + 1)
    envelope = 2.0 + 0.5 * t
    signal = envelope * np.sin(2 * np.pi * t + 0.3)
    assert 6.7 < period_peaks(signal)[-1] <= envelope[-1]          # the peak in the last period
    assert growth_rate(t, signal) == pytest.approx(0.5, rel=1e-2)
    assert dominant_frequency_rad_s(t, np.sin(3.3 * t)) == pytest.approx(3.3, rel=2e-3)
    assert np.isnan(dominant_frequency_rad_s(t, np.ones_like(t)))


def test_response_figure_files_in_panel_layout(tmp_path):
    data = simulate_figure(figure(11))
    written = write_response_figure(data, tmp_path)
    assert written["png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    header = written["csv"].read_text().splitlines()[0].split(",")
    assert header[0] == "t"
    assert {f"u{d}[{v}|dV2/dt = 50 m/s^2]" for d in (2, 3) for v in ("printed", "corrected", "corrected_q")} \
        == set(header[1:])


def test_the_printed_envelope_gap_bounds_the_end_peak_difference():
    """Fig. 9: the printed Eq. (17) has w1' twice; its envelope stays within 1 % of the corrected one.

    The legend states the gap (the printed curve lies under the corrected one); the gap is the
    largest envelope difference, so it bounds the difference of the end-of-window peaks too.
    """
    from gyro_sim_ros.paper.response_figures import envelope_gap
    data = simulate_figure(figure(9))
    gap = envelope_gap(data, "printed")
    label = data.fig.cases[0].label
    printed, corrected = (period_peaks(data.u2_m[(v, label)]) for v in ("printed", "corrected"))
    end_gap = abs(printed[-1] - corrected[-1]) / corrected.max()
    assert 1e-4 < gap < 0.01
    assert end_gap <= gap + 1e-15
    assert envelope_gap(data, "corrected") == 0.0
