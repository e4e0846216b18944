"""Per-device datasheet figures of a population, factory- and nominally calibrated.

For each sampled device (docs/POPULATIONS.md, "population characterize"):

* its own factory calibration: :func:`~gyro_sim_ros.sensor.calibration.calibrate` (the
  single-device rate table, 9 points over +-range, settled 12 sense time constants each);
* the bandwidth sweep, cross-axis and g-sensitivity tests of
  :mod:`~gyro_sim_ros.sensor.characterize`, run side by side as the beams of one chain per
  kind (:mod:`~gyro_sim_ros.sensor.rig`), their raw demodulated phasors kept;
* each figure under two calibrations applied to the same records: ``factory`` (the device's
  own) and ``nominal`` (the nominal device's, what a user who skips per-unit calibration
  gets). A calibration maps Z_rel to a rate affinely, so one physical run serves both.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from gyro_sim_ros.population.sampling import closed_form_figures, sample_device
from gyro_sim_ros.population.tolerances import ToleranceSet
from gyro_sim_ros.sensor.calibration import Calibration, CalibrationError, calibrate
from gyro_sim_ros.sensor.characterize import settling_times
from gyro_sim_ros.sensor.config import SensorConfig
from gyro_sim_ros.sensor.rig import (
    SWEEP_FREQUENCIES_HZ,
    SweepRecord,
    crossing_3db_hz,
    gravity_motions,
    rate_motions,
    step_tests,
    sweep,
)

MODES = ("factory", "nominal")
"""The calibrations each figure is given under (column prefixes)."""
DEVICE_COLUMNS = ("f_drive_hz", "f_sense_hz", "split_hz", "drive_frequency_hz", "lock_time_s",
                  "scale_factor_m_per_rad_s", "zro_raw_deg_s", "quadrature_raw_deg_s", "nonlinearity_pct_fs")
"""The calibration-independent columns of a device's row, in order."""
MODE_COLUMNS = ("scale_factor_error_pct", "zro_deg_s", "quadrature_deg_s", "bandwidth_hz", "cross_axis_pct",
                "g_sensitivity_deg_s_g", "g_peak_deg_s_g")
"""The columns given per calibration mode (``factory.<name>``, ``nominal.<name>``), in order."""


def figure_columns() -> list[str]:
    """Return the columns of :func:`device_figures`, in order."""
    return list(DEVICE_COLUMNS) + [f"{mode}.{name}" for mode in MODES for name in MODE_COLUMNS]


@dataclass(frozen=True)
class Protocol:
    """How each device is measured (part of a run's identity).

    Attributes
    ----------
    sweep_freqs_hz : tuple of float
        Sine-sweep frequencies (``characterize.bandwidth``'s by default).
    sweep_step_s : float
        Input update period of the sweep [s] (``characterize.bandwidth``: 2.5e-4).
    coarse_sweep_max_hz : float
        Sweep points at or below this frequency update their sine once per drive-loop period
        instead: the held-sine gain error sinc(pi f h) - 1 is then below 7e-6 (2 Hz, h = 1 ms),
        and those steps run in the compiled kernel (the 2.5e-4 s steps take the numpy engine).
        0 keeps every point at ``sweep_step_s`` (then bit for bit ``characterize.bandwidth``).
    step_settle_s : float
        Settling of the cross-axis and g tests after the step (``characterize``: 0.3; quick 0.2).
    ideal_adc_steps : bool
        Run the cross-axis and g tests with an ideal (unquantised) sense ADC. Noise-free, a
        16-bit ADC (LSB 7.6e-12 m for the Table 3 device) does not resolve the cross-axis beams'
        signal (3 mrad x 1 rad/s x SF ~ 2e-13 m) nor the steady g shift: without dither they
        read exactly 0 or a quantisation artefact. The ideal ADC gives the mechanical and
        mounting figure a datasheet means (measured there with noise as dither, averaged).
    """

    sweep_freqs_hz: tuple = SWEEP_FREQUENCIES_HZ
    sweep_step_s: float = 2.5e-4
    coarse_sweep_max_hz: float = 2.0
    step_settle_s: float = 0.3
    ideal_adc_steps: bool = True

    @classmethod
    def quick(cls) -> "Protocol":
        """Return the sweep and settling of ``gyro-sim characterize --quick``."""
        return cls(sweep_freqs_hz=(2.0, 50.0, 100.0, 150.0, 300.0), step_settle_s=0.2)


def factory_calibration(config: SensorConfig, backend: str | None = None) -> Calibration:
    """Return the device's own calibration: the single-device virtual rate table of ``config``.

    :func:`~gyro_sim_ros.sensor.calibration.calibrate`, not cached (each device is calibrated
    once; 9 points over +-range, settled 12 sense time constants each). What a per-unit
    calibrated product ships with; ``population characterize``'s ``factory`` figures and
    ``population replay --calibration factory`` use it.

    Raises
    ------
    CalibrationError
        When the device's drive does not lock on the rate table.
    """
    return calibrate(config, use_cache=False, backend=backend)


def calibration_figures(own: Calibration, applied: Calibration) -> dict[str, float]:
    """Scale-factor error [%], zero-rate output [deg/s] and quadrature [deg/s] of a device under ``applied``.

    The device's rate-table points (``own``: in-phase and quadrature at its own trimmed phase)
    are demodulated at the phase of ``applied`` and fitted out = SF' omega + ZRO' as
    :func:`~gyro_sim_ros.sensor.calibration.fit_calibration` does; the calibrated output
    (out - ZRO_applied) / SF_applied then has slope SF' / SF_applied (error in %), the
    zero-rate output (ZRO' - ZRO_applied) / SF_applied and the quadrature Q' / SF_applied.
    Under its own calibration a device has rounding-level zeros for the first two.
    """
    rates = np.array(own.rates_rad_s)
    z = (np.array(own.in_phase_m) + 1j * np.array(own.quadrature_m)) * np.exp(1j * own.demod_phase_rad)
    rotated = z * np.exp(-1j * applied.demod_phase_rad)
    design = np.column_stack([rates, np.ones_like(rates)])
    slope, intercept = np.linalg.lstsq(design, rotated.real, rcond=None)[0]
    quadrature = np.linalg.lstsq(design, rotated.imag, rcond=None)[0][1]
    sf = applied.scale_factor_m_per_rad_s
    return {"scale_factor_error_pct": float((slope / sf - 1.0) * 100.0),
            "zro_deg_s": math.degrees((intercept - applied.zero_rate_output_m) / sf),
            "quadrature_deg_s": math.degrees(quadrature / sf)}


def bandwidth_hz(records: list[SweepRecord], cal: Calibration) -> float:
    """-3 dB frequency of the calibrated output relative to its gain at the lowest sweep frequency.

    Relative, not absolute as ``characterize.bandwidth``: under the nominal calibration a
    device's low-frequency gain is 1 + its scale-factor error, and the datasheet bandwidth is
    where the response falls 3 dB below its low-frequency gain (under the device's own
    calibration the two differ by the gain at 2 Hz: +0.0035 dB for the Table 3 device, which
    moves its -3 dB point by 0.05 Hz of 115 Hz).
    """
    responses = [r.response(cal) for r in records]
    freqs = np.concatenate([r["freqs_hz"] for r in responses])
    gains = np.concatenate([r["gain_db"] for r in responses])
    order = np.argsort(freqs, kind="stable")
    return crossing_3db_hz(freqs[order], gains[order] - gains[order][0])


def sweep_records(config: SensorConfig, protocol: Protocol, settle_s: float,
                  backend: str | None = None) -> list[SweepRecord]:
    """Run the bandwidth sweep of ``config``: the coarse (low-frequency) points, then the rest."""
    freqs = np.array(protocol.sweep_freqs_hz, float)
    coarse = freqs <= protocol.coarse_sweep_max_hz
    groups = [(freqs[coarse], config.drive.loop_period_s), (freqs[~coarse], protocol.sweep_step_s)]
    return [sweep(config, f, step_s=step, settle_s=settle_s, backend=backend) for f, step in groups if f.size]


def device_figures(config: SensorConfig, nominal_calibration: Calibration, protocol: Protocol | None = None,
                   backend: str | None = None) -> dict[str, float]:
    """Return the datasheet figures of one device (one table row without its index).

    Device columns: closed-form ``f_drive_hz``, ``f_sense_hz``, ``split_hz``; from its rate
    table ``drive_frequency_hz`` (the locked Omega0), ``lock_time_s``,
    ``scale_factor_m_per_rad_s``, ``zro_raw_deg_s`` and ``quadrature_raw_deg_s`` (its ZRO and
    quadrature in its own scale factor, as ``gyro-sim characterize`` prints them) and
    ``nonlinearity_pct_fs``. Then per mode (``factory.``, ``nominal.``): the
    :func:`calibration_figures`, ``bandwidth_hz`` (-3 dB of the calibrated output),
    ``cross_axis_pct`` (largest off-diagonal |d out_i / d omega_j| / d out_j / d omega_j),
    ``g_sensitivity_deg_s_g`` (largest |steady output change| per g) and
    ``g_peak_deg_s_g`` (largest transient peak per g).
    """
    protocol = protocol or Protocol()
    timing = settling_times(config)
    own = factory_calibration(config, backend)
    records = sweep_records(config, protocol, timing["sweep_settle_s"], backend)
    step_config = config
    if protocol.ideal_adc_steps:
        step_config = config.replace(electronics=dataclasses.replace(config.electronics, adc_bits=None))
    steps = step_tests(step_config, rate_motions() + gravity_motions(), warmup_s=timing["short_warmup_s"],
                       settle_s=protocol.step_settle_s, backend=backend)
    sf = own.scale_factor_m_per_rad_s
    row = dict(closed_form_figures(config))
    row.update({"drive_frequency_hz": own.drive_frequency_rad_s / (2 * math.pi), "lock_time_s": own.lock_time_s,
                "scale_factor_m_per_rad_s": sf, "zro_raw_deg_s": math.degrees(own.zero_rate_output_m / sf),
                "quadrature_raw_deg_s": math.degrees(own.quadrature_offset_m / sf),
                "nonlinearity_pct_fs": own.nonlinearity_pct_fs})
    for mode, cal in zip(MODES, (own, nominal_calibration), strict=True):
        figures = calibration_figures(own, cal)
        figures["bandwidth_hz"] = bandwidth_hz(records, cal)
        steady = steps.steady_change(cal)               # (case, beam): rate x, y, z, then g x, y, z
        sensitivity = steady[:3].T                      # [i, j] = d out_i / d omega_j (1 rad/s steps)
        diagonal = np.diag(sensitivity)
        cross = (sensitivity - np.diag(diagonal)) / diagonal[None, :] * 100.0
        figures["cross_axis_pct"] = float(np.max(np.abs(cross)))
        figures["g_sensitivity_deg_s_g"] = math.degrees(float(np.max(np.abs(steady[3:]))))
        figures["g_peak_deg_s_g"] = math.degrees(float(np.max(steps.peak_change(cal)[3:])))
        row.update({f"{mode}.{name}": value for name, value in figures.items()})
    return row


def characterize_rows(tolerances: ToleranceSet, nominal: SensorConfig, seed: int, protocol: Protocol,
                      nominal_calibration: Calibration, indices: range) -> list[dict]:
    """Return the ``characterize.csv`` rows of ``indices``: index, then :func:`device_figures`.

    A device whose drive does not lock on the rate table (``CalibrationError``) keeps its row:
    its closed-form frequencies and NaN for every measured figure (it fails every limit; the
    summary counts the finite values only).
    """
    rows = []
    for index in indices:
        config, _ = sample_device(tolerances, nominal, seed, index)
        try:
            figures = device_figures(config, nominal_calibration, protocol)
        except CalibrationError:
            figures = dict.fromkeys(figure_columns(), math.nan)
            figures.update(closed_form_figures(config))
        rows.append({"index": index, **figures})
    return rows


__all__ = ["MODES", "DEVICE_COLUMNS", "MODE_COLUMNS", "figure_columns", "Protocol", "factory_calibration",
           "calibration_figures",
           "bandwidth_hz", "sweep_records", "device_figures", "characterize_rows"]
