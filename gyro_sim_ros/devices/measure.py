"""The datasheet figures of a device measured on the emulator, with their uncertainties.

The measurements are those a lab makes (and ``gyro-sim characterize`` makes):

* ARW: Allan deviation of a seeded zero-rate record of the triad (all physics noise),
  sigma(tau) sqrt(tau) averaged over tau = 0.05-1 s (``characterize.allan``). 1-sigma: each
  tau's overlapping-Allan uncertainty 1 / sqrt(2 edf) (Greenhall's edf, white rate noise),
  averaged over the taus as if fully correlated (an upper bound: neighbouring taus share
  data), divided by sqrt(3) for the three independent axes.
* Bias instability: the flat point of the Allan deviation of a long record (hundreds of
  correlation times, hours to days: far beyond what the physics can run). Its low-frequency
  content is the device's white rate noise (density of the triad, which the ARW check above
  verifies against the physics record) plus the triad's bias processes
  (``characterize.bias_model_series``): three independent records, the flattest point of
  their mean Allan curve (``bias_floor.flat_point``) / 0.664. 1-sigma: Greenhall's edf there
  for flicker rate noise (the flat region's type), / sqrt(3).
* Bandwidth: noise-free sine sweep around the predicted -3 dB point (``characterize.bandwidth``).
* Range: the rate table over +-range (``calibrate``): its BFSL nonlinearity.
* g-sensitivity (optional): steady output change per g, largest over axes
  (``characterize.g_sensitivity``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from gyro_sim_ros.devices.bias_floor import FLICKER_FLOOR, allan_relative_sigma, flat_point
from gyro_sim_ros.devices.electronics import minus_3db_hz
from gyro_sim_ros.physics.motion import STANDARD_GRAVITY_M_S2
from gyro_sim_ros.sensor.calibration import Calibration, calibrate
from gyro_sim_ros.sensor.characterize import allan, bandwidth, bias_model_series, g_sensitivity, settling_times
from gyro_sim_ros.sensor.config import SensorConfig, rad_s_to_deg_h

ARW_TAUS_S = (0.05, 1.0)
SWEEP_POINTS = (0.1, 0.6, 0.85, 0.95, 1.0, 1.05, 1.15, 1.4)
BIAS_RECORD_SAMPLES = 20000
BIAS_RECORD_CORRELATION_TIMES = 400.0


@dataclass(frozen=True)
class MeasuredFigures:
    """Figures from the emulated characterisation (datasheet units).

    With their 1-sigma relative statistical uncertainties.
    """

    seed: int
    record_s: float
    arw_deg_sqrt_h: float
    arw_relative_sigma: float
    arw_predicted_deg_sqrt_h: float
    bias_instability_deg_h: float
    bias_instability_relative_sigma: float
    bias_instability_tau_s: float
    bias_flat_slope: float
    bandwidth_hz: float
    range_deg_s: float
    nonlinearity_pct_fs: float
    scale_factor_m_per_rad_s: float
    drive_frequency_hz: float
    lock_time_s: float
    g_sensitivity_deg_s_g: float | None = None


def _arw_relative_sigma(taus_s: np.ndarray, rate_hz: float, n_samples: int) -> float:
    sigmas = [allan_relative_sigma(t, rate_hz, n_samples, alpha=0) for t in taus_s]
    return float(np.mean(sigmas)) / math.sqrt(3.0)


def bias_instability(config: SensorConfig, white_arw_rad_sqrt_s: float, seed: int,
                     curves: dict | None = None) -> tuple[float, float, float, float]:
    """Return (B [deg/h], its relative 1-sigma, the flat point's tau [s] and log-log slope).

    From the long record of the module docstring. A slope far from 0 means the curve has no flat
    region (white noise hides the bias instability): B is then only the curve's value / 0.664 there.
    ``curves`` (a dict) receives the record's Allan curve (``bias_taus_s``, ``bias_adev_rad_s``).
    """
    import allantools
    dt = config.noise.bias_correlation_time_s * BIAS_RECORD_CORRELATION_TIMES / BIAS_RECORD_SAMPLES
    rng = np.random.default_rng(seed)
    duration = dt * BIAS_RECORD_SAMPLES
    taus = np.geomspace(2.0 * dt, duration / 20.0, 40)
    records = []
    for _ in range(3):
        white = rng.standard_normal(BIAS_RECORD_SAMPLES) * (white_arw_rad_sqrt_s / math.sqrt(dt))
        series = white + bias_model_series(config, BIAS_RECORD_SAMPLES, dt, rng)
        tau_out, adev, _, _ = allantools.oadev(series, rate=1.0 / dt, data_type="freq", taus=taus)
        records.append(adev)
    mean_curve = np.mean(records, axis=0)
    if curves is not None:
        curves.update(bias_taus_s=tau_out, bias_adev_rad_s=mean_curve)
    tau, value, slope = flat_point(tau_out, mean_curve)
    sigma = allan_relative_sigma(tau, 1.0 / dt, BIAS_RECORD_SAMPLES, alpha=-1) / math.sqrt(3.0)
    return rad_s_to_deg_h(value) / FLICKER_FLOOR, sigma, tau, slope


def measure_figures(config: SensorConfig, seed: int = 0, record_s: float = 30.0, g_sensitivity_check: bool = False,
                    calibration: Calibration | None = None, progress: Callable[[str], None] | None = None,
                    curves: dict | None = None) -> MeasuredFigures:
    """Characterise ``config`` on the emulator (module docstring).

    ``progress(stage)`` is called after each step; ``curves`` (a dict) receives the Allan curves
    (``taus_s``, ``adev_rad_s`` of the physics record; those of :func:`bias_instability`) and the
    white-noise ``white_arw_rad_sqrt_s``.
    """
    step = progress or (lambda stage: None)
    timing = settling_times(config)
    cal = calibrate(config) if calibration is None else calibration
    step("calibration")
    record = allan(config, cal, record_s=record_s, seed=seed, warmup_s=timing["warmup_s"])
    rate_hz = config.electronics.output_rate_hz
    taus = record["taus_s"]
    taus = taus[(taus >= ARW_TAUS_S[0]) & (taus <= min(ARW_TAUS_S[1], record_s / 10))]
    arw_sigma = _arw_relative_sigma(taus, rate_hz, int(round(record_s * rate_hz)))
    white_n = float(np.mean(record["triad"].rate_noise_density_rad_s_sqrt_hz)) / math.sqrt(2.0)
    if curves is not None:
        curves.update(taus_s=record["taus_s"], adev_rad_s=record["adev_rad_s"], white_arw_rad_sqrt_s=white_n)
    step("allan record")
    bi, bi_sigma, bi_tau, bi_slope = bias_instability(config, white_n, seed, curves)
    step("bias instability")
    freqs = minus_3db_hz(config) * np.array(SWEEP_POINTS)
    sweep = bandwidth(config, cal, freqs_hz=freqs, settle_s=timing["sweep_settle_s"])
    step("bandwidth sweep")
    g_value = None
    if g_sensitivity_check:
        steady = g_sensitivity(config, cal, settle_s=max(0.3, timing["sweep_settle_s"]),
                               warmup_s=timing["short_warmup_s"])["steady_rad_s_per_m_s2"]
        g_value = math.degrees(float(np.max(np.abs(steady)))) * STANDARD_GRAVITY_M_S2
        step("g-sensitivity")
    return MeasuredFigures(
        seed=int(seed), record_s=float(record_s), arw_deg_sqrt_h=float(record["arw_deg_sqrt_h"]),
        arw_relative_sigma=arw_sigma, arw_predicted_deg_sqrt_h=float(record["predicted_arw_deg_sqrt_h"]),
        bias_instability_deg_h=float(bi), bias_instability_relative_sigma=float(bi_sigma),
        bias_instability_tau_s=float(bi_tau), bias_flat_slope=float(bi_slope), bandwidth_hz=float(sweep["f3db_hz"]),
        range_deg_s=float(config.electronics.range_deg_s), nonlinearity_pct_fs=float(cal.nonlinearity_pct_fs),
        scale_factor_m_per_rad_s=float(cal.scale_factor_m_per_rad_s),
        drive_frequency_hz=float(cal.drive_frequency_rad_s / (2.0 * math.pi)), lock_time_s=float(cal.lock_time_s),
        g_sensitivity_deg_s_g=g_value)
