"""Cross-axis notes of a scenario: which gyro axis sees which cross-axis input, and the rate error it causes.

Beam k of the triad senses about a1 = IMU axis k; its sense direction a2 is the next axis
cyclically (x -> y, y -> z, z -> x). Per gyro axis, the peak over the scenario of each input:

* ``omega_dot``: the angular acceleration on its own axis, |d omega_k/dt|. The rate channel
  lags by its group delay tau_g, an error of tau_g |d omega/dt| (the error budget's
  "angular acceleration" line, docs/PAPER_REPRODUCTION.md: the triad's ramp error within
  0.1 % of it in the aerospace envelope). For tones near the bandwidth it is the order of
  magnitude only: there the error is the rate response's amplitude and phase.
* ``V_dot``: the linear acceleration along a2, |dV_a2/dt|: the steady g-sensitivity times it
  in g, and the sense ring a step of it would cause (the transient g-sensitivity peak).
* ``omega_x_V``: the Coriolis specific force along a2, |(omega x V)_a2|: a static sense
  deflection the demodulator rejects; what is left, the 16-bit ADC's quantisation of the
  shifted signal, at the worse of the two V x omega figures of ``sensor.characterize`` (per
  m/s^2 of a2 force). Quantisation is not linear in the force: the figure is a scale, not a
  law, and the notes say "up to".
* ``g``: gravity along a2 (the body-frame gravity of the scenario's attitude), at the steady
  g-sensitivity.

The peaks come from :func:`~gyro_sim_ros.scenarios.iter_scenario` at :data:`PEAK_RATE_HZ`
over the first :data:`PEAK_WINDOW_S` (the scenario's own grid, as ``scenario record`` samples
it); an input that is exactly zero throughout gets no note. The sensor figures are
:class:`CrossAxisFigures`: the ``table3`` values as the notes print them, and
:meth:`CrossAxisFigures.of_sensor` derives them from the model (the small-signal group delay;
the noise-free triad's g and V x omega step tests, ``gyro-sim characterize``'s settings).
``python -m gyro_sim_ros.paper.scenario_cross_axis NAME|PATH`` prints a scenario's
``cross_axis:`` block (docs/SCENARIOS.md); test/test_scenario_cross_axis.py checks every
shipped file against it.
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
import textwrap
from dataclasses import dataclass

import numpy as np

from gyro_sim_ros.errors import InputError
from gyro_sim_ros.physics.motion import STANDARD_GRAVITY_M_S2
from gyro_sim_ros.scenarios import Scenario, get_scenario, iter_scenario

PEAK_RATE_HZ = 2000.0
"""Sample rate of the peak search [Hz]."""
PEAK_WINDOW_S = 60.0
"""Longest stretch searched [s] (``highway_drive``'s 600 s: its first minute, the same statistics)."""
TERMS = ("omega_dot", "V_dot", "omega_x_V", "g")
"""The cross-axis inputs, in the order of a gyro axis' notes."""
AXES = "xyz"
ZERO_PEAK = 1e-9
"""A peak at or below this (rad/s^2 or m/s^2) is an input the scenario does not have."""
DEG = 180.0 / math.pi


def sense_axis(gyro_axis: str) -> str:
    """Return the a2 (sense) axis of gyro ``gyro_axis``: the next IMU axis cyclically."""
    return AXES[(AXES.index(gyro_axis) + 1) % 3]


@dataclass(frozen=True)
class CrossAxisFigures:
    """The sensor figures that turn a cross-axis input into a rate error (the ``table3`` defaults).

    Attributes
    ----------
    group_delay_s : float
        tau_g of the rate channel [s].
    g_sensitivity_deg_s_per_g : float
        Largest steady output change per g of specific force [deg/s/g].
    g_step_peak_deg_s_per_g : float
        Largest transient output peak after a 1 g step [deg/s/g].
    v_cross_omega_deg_s_per_m_s2 : float
        Worse rate error of the two V x omega cases per m/s^2 of a2 force [deg/s per m/s^2].
    """

    group_delay_s: float = 2.26e-3
    g_sensitivity_deg_s_per_g: float = 1.65e-3
    g_step_peak_deg_s_per_g: float = 17.2
    v_cross_omega_deg_s_per_m_s2: float = 7.3e-3

    @classmethod
    def of_sensor(cls, config=None) -> CrossAxisFigures:
        """Derive the figures of ``config`` (default ``table3``) from the model, unrounded.

        tau_g from the small-signal response (``SmallSignal.group_delay_s``); the g and V x omega
        figures from the noise-free step tests of ``sensor.characterize`` with the settling
        ``gyro-sim characterize`` uses (0.3 s), under the device's own calibration.
        """
        from gyro_sim_ros.paper.device_response import OperatingPoint, SmallSignal
        from gyro_sim_ros.sensor import SensorConfig, calibrate
        from gyro_sim_ros.sensor.characterize import g_sensitivity, settling_times, v_cross_omega
        config = SensorConfig.preset("table3") if config is None else config
        cal = calibrate(config)
        warmup_s = settling_times(config)["short_warmup_s"]
        gs = g_sensitivity(config, cal, settle_s=0.3, warmup_s=warmup_s)
        vw = v_cross_omega(config, cal, settle_s=0.3)
        per_m_s2 = max(abs(case["rate_error_rad_s"] / case["specific_force_a2_m_s2"]) for case in vw.values())
        steady = float(np.max(np.abs(gs["steady_rad_s_per_m_s2"])))
        peak = float(np.max(gs["peak_rad_s_per_m_s2"]))
        return cls(group_delay_s=SmallSignal(OperatingPoint.from_sensor(config)).group_delay_s(),
                   g_sensitivity_deg_s_per_g=steady * STANDARD_GRAVITY_M_S2 * DEG,
                   g_step_peak_deg_s_per_g=peak * STANDARD_GRAVITY_M_S2 * DEG,
                   v_cross_omega_deg_s_per_m_s2=per_m_s2 * DEG)

    def errors_deg_s(self, term: str, peak: float) -> tuple[float, ...]:
        """Rate errors [deg/s] of an input peak (rad/s^2 or m/s^2): one, or (steady, step ring) for V_dot."""
        if term == "omega_dot":
            return (self.group_delay_s * peak * DEG,)
        if term == "omega_x_V":
            return (self.v_cross_omega_deg_s_per_m_s2 * peak,)
        if term == "g":
            return (self.g_sensitivity_deg_s_per_g * peak / STANDARD_GRAVITY_M_S2,)
        if term == "V_dot":
            return (self.g_sensitivity_deg_s_per_g * peak / STANDARD_GRAVITY_M_S2,
                    self.g_step_peak_deg_s_per_g * peak / STANDARD_GRAVITY_M_S2)
        raise ValueError(f"unknown cross-axis term {term!r}; one of {TERMS}")


def input_peaks(scenario: Scenario, rate_hz: float = PEAK_RATE_HZ,
                window_s: float = PEAK_WINDOW_S) -> dict[tuple[str, str], float]:
    """Return {(gyro axis, term): peak} of the scenario's cross-axis inputs (module docstring).

    Peaks in rad/s^2 (``omega_dot``) or m/s^2; every pair is present, zero where the input is.
    """
    peaks = np.zeros((4, 3))                      # TERMS x IMU axes of the quantity
    states = iter_scenario(scenario, rate_hz, min(scenario.duration_s, window_s))
    while chunk := [(s.angular_velocity, s.angular_acceleration, s.linear_velocity, s.linear_acceleration,
                     s.specific_force) for s in itertools.islice(states, 20000)]:
        w, w_dot, v, v_dot, force = np.array(chunk).transpose(1, 0, 2)
        coriolis = np.cross(w, v)
        gravity = force - v_dot - coriolis        # specific force = dV/dt + omega x V - R^T g
        np.maximum(peaks, np.abs([w_dot, v_dot, coriolis, gravity]).max(axis=1), out=peaks)
    found = {}
    for gyro in AXES:
        own, a2 = AXES.index(gyro), AXES.index(sense_axis(gyro))
        for row, term in enumerate(TERMS):
            found[(gyro, term)] = float(peaks[row, own if term == "omega_dot" else a2])
    return found


def _sci(value: float) -> str:
    """2-digit scientific form as the notes print a coefficient: 7.3e-3."""
    mantissa, exponent = f"{value:.2e}".split("e")
    return f"{float(mantissa):g}e{int(exponent)}"


def note_text(gyro_axis: str, term: str, peak: float, figures: CrossAxisFigures) -> str:
    """Return the note of one input of one gyro axis: the input's peak and the error it causes."""
    a2 = sense_axis(gyro_axis)
    errors = figures.errors_deg_s(term, peak)
    gs = _sci(figures.g_sensitivity_deg_s_per_g)
    peak_g = peak / STANDARD_GRAVITY_M_S2
    if term == "omega_dot":
        return (f"d omega_{gyro_axis}/dt up to {peak:.3g} rad/s^2 on its own axis: the output lags by the group "
                f"delay tau_g = {figures.group_delay_s * 1e3:.3g} ms, an error of up to tau_g |d omega/dt| = "
                f"{errors[0]:.3g} deg/s")
    if term == "omega_x_V":
        return (f"(omega x V)_{a2} (its a2 axis) up to {peak:.3g} m/s^2: a static sense deflection the "
                f"demodulator rejects; the rest, ADC quantisation, is up to {errors[0]:.2g} deg/s "
                f"({_sci(figures.v_cross_omega_deg_s_per_m_s2)} deg/s per m/s^2, the worse V x omega figure "
                f"of docs/SENSOR.md)")
    if term == "g":
        return (f"gravity along its a2 axis ({a2}) up to {peak:.3g} m/s^2 = {peak_g:.3g} g: {errors[0]:.2g} "
                f"deg/s at {gs} deg/s/g")
    return (f"dV_{a2}/dt (its a2 axis) up to {peak:.3g} m/s^2 = {peak_g:.3g} g: steady g-sensitivity {gs} "
            f"deg/s/g gives {errors[0]:.2g} deg/s (a step would ring up to "
            f"{figures.g_step_peak_deg_s_per_g:.3g} deg/s/g, {errors[1]:.3g} deg/s; these smooth onsets "
            f"excite far less)")


def cross_axis_notes(scenario: Scenario, figures: CrossAxisFigures | None = None,
                     peaks: dict[tuple[str, str], float] | None = None) -> list[dict]:
    """Return the scenario's ``cross_axis`` entries: per gyro axis, one per input it has.

    ``peaks``: :func:`input_peaks` of the scenario when already computed.
    """
    figures = CrossAxisFigures() if figures is None else figures
    peaks = input_peaks(scenario) if peaks is None else peaks
    return [{"gyro_axis": gyro, "term": term, "note": note_text(gyro, term, peaks[(gyro, term)], figures)}
            for gyro in AXES for term in TERMS if peaks[(gyro, term)] > ZERO_PEAK]


def notes_yaml(notes: list[dict]) -> str:
    """Return the ``cross_axis:`` block of a scenario file, folded as the shipped files write it."""
    lines = ["cross_axis:"]
    for note in notes:
        lines += [f"  - gyro_axis: {note['gyro_axis']}", f"    term: {note['term']}", "    note: >-",
                  textwrap.fill(note["note"], width=96, initial_indent=" " * 6, subsequent_indent=" " * 6)]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    """Print the ``cross_axis:`` block of each scenario named (a built-in name or a file's path)."""
    parser = argparse.ArgumentParser(description="the cross_axis notes of a scenario, from its motion and "
                                                 "the table3 sensor's figures")
    parser.add_argument("scenarios", nargs="+", metavar="NAME|PATH")
    for name in parser.parse_args(argv).scenarios:
        try:
            scenario = get_scenario(name)
        except InputError as error:
            print(f"error: {error}", file=sys.stderr)
            return 2
        print(f"# {name}\n{notes_yaml(cross_axis_notes(scenario))}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())


__all__ = ["AXES", "TERMS", "PEAK_RATE_HZ", "PEAK_WINDOW_S", "ZERO_PEAK", "CrossAxisFigures", "sense_axis",
           "input_peaks", "note_text", "cross_axis_notes", "notes_yaml", "main"]
