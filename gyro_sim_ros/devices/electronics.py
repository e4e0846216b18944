"""Rules that size the mode split and the electronics of a fitted device, and its SensorConfig.

* Mode split f_s - f_d (sense above drive): the largest of
  (a) 3 x the requested bandwidth (the split resonance of the rate response stays out of band),
  (b) the split whose resonance peak the low-pass holds to +6 dB: the peak of the rate response
      at f = split is ~ Q_s (split / f_d) |H_L(split)| (a Coriolis sideband on the sense
      resonance, docs/SENSOR.md), with the n-th order Butterworth |H_L| ~ (f_c / split)^n and
      f_c ~ bandwidth: split^(n-1) = Q_s bandwidth^n / (2 f_d),
  (c) 20 Omega_range / (2 pi): the Coriolis coupling of the rate itself (which splits or
      merges the modes) stays 5 % of the split, keeping the scale factor linear over the range.
* Low-pass: 4th-order Butterworth (2nd order, the Table 3 default, lets a high-Q split peak
  through), cut-off tuned so that the -3 dB frequency of the device's rate response
  (sensor.rate_noise.rate_noise_transfers, no zero-order hold) equals the request.
* ODR 1 kHz, or 5 x bandwidth (rounded up to 100 Hz) above 200 Hz.
* Sense ADC full scale: 4 x the Coriolis amplitude at full range (the +6 dB peak and the
  quadrature) plus the static deflection of a 16 g acceleration; drive ADC 2.5 x the drive
  amplitude (the Table 3 ratio); 16 bits; pick-off noise 1e-14 m/sqrt(Hz) (the defaults).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from gyro_sim_ros.devices.datasheet import Datasheet
from gyro_sim_ros.devices.design import BeamDesign
from gyro_sim_ros.devices.model import Mechanics
from gyro_sim_ros.errors import ParameterError
from gyro_sim_ros.physics.motion import STANDARD_GRAVITY_M_S2
from gyro_sim_ros.sensor.config import DeviceConfig, DriveConfig, ElectronicsConfig, NoiseConfig, SensorConfig
from gyro_sim_ros.sensor.rate_noise import rate_noise_transfers

LPF_ORDER = 4
SPLIT_OVER_BANDWIDTH = 3.0
SPLIT_PEAK_POWER = 4.0           # +6 dB
RANGE_OVER_SPLIT = 0.05
STATIC_G = 16.0
SENSE_FULL_SCALE_MARGIN = 4.0
DRIVE_FULL_SCALE_MARGIN = 2.5


def required_split_hz(datasheet: Datasheet, quality_factor_sense: float, drive_frequency_hz: float) -> float:
    """Return the mode split of rules (a)-(c) of the module docstring [Hz]."""
    bw = datasheet.bandwidth_hz
    peak = (quality_factor_sense * bw**LPF_ORDER / (math.sqrt(SPLIT_PEAK_POWER) * drive_frequency_hz)) \
        ** (1.0 / (LPF_ORDER - 1))
    coupling = math.radians(datasheet.range_deg_s) / (RANGE_OVER_SPLIT * 2.0 * math.pi)
    return max(SPLIT_OVER_BANDWIDTH * bw, peak, coupling)


def output_rate_hz(bandwidth_hz: float) -> float:
    """ODR [Hz] for a bandwidth (module docstring)."""
    return 1000.0 if bandwidth_hz <= 200.0 else 100.0 * math.ceil(5.0 * bandwidth_hz / 100.0)


def sense_full_scale_m(scale_factor_m_per_rad_s: float, range_deg_s: float, omega_sense_rad_s: float) -> float:
    """Sense ADC full scale [m] (module docstring)."""
    return (SENSE_FULL_SCALE_MARGIN * scale_factor_m_per_rad_s * math.radians(range_deg_s)
            + STATIC_G * STANDARD_GRAVITY_M_S2 / omega_sense_rad_s**2)


def sensor_config(mech: Mechanics, datasheet: Datasheet, noise: NoiseConfig,
                  lpf_bandwidth_hz: float | None = None) -> SensorConfig:
    """Build the SensorConfig of a designed device.

    Low-pass at ``lpf_bandwidth_hz``, default the requested bandwidth (:func:`tune_lowpass` sets
    it exactly).
    """
    design: BeamDesign = mech.design
    device = DeviceConfig(beam=mech.beam, quality_factor_drive=mech.quality_factor_drive,
                          quality_factor_sense=mech.quality_factor_sense,
                          frequency_split_hz=design.frequency_split_hz, temperature_k=design.temperature_k)
    amplitude = design.drive_amplitude_m
    drive = DriveConfig(amplitude_setpoint_m=amplitude)
    electronics = ElectronicsConfig(
        lpf_bandwidth_hz=datasheet.bandwidth_hz if lpf_bandwidth_hz is None else lpf_bandwidth_hz,
        lpf_order=LPF_ORDER, output_rate_hz=output_rate_hz(datasheet.bandwidth_hz),
        sense_adc_full_scale_m=sense_full_scale_m(mech.small_signal_scale_factor_m_per_rad_s(),
                                                  datasheet.range_deg_s, mech.sense.omega_rad_s),
        drive_adc_full_scale_m=DRIVE_FULL_SCALE_MARGIN * amplitude, range_deg_s=datasheet.range_deg_s)
    return SensorConfig(device=device, drive=drive, electronics=electronics, noise=noise)


def rate_response_power(config: SensorConfig, freqs_hz) -> np.ndarray:
    """|H_Omega(f)|^2: the power gain of a rate at f to the rate output (small signal, no hold)."""
    return rate_noise_transfers(config, freqs_hz, substep_s=0.0)[0]


def response_frequencies_hz(config: SensorConfig) -> np.ndarray:
    """Return a grid that resolves the rate response up to past the split resonance [Hz]."""
    dev = config.device
    w_drive, w_sense = dev.natural_frequencies_rad_s()
    split = abs(w_sense - w_drive) / (2.0 * math.pi)
    half_width = w_sense / (4.0 * math.pi * dev.quality_factor_sense)
    top = min(config.raw_sample_rate_hz / 2.0, 10.0 * max(split, config.electronics.lpf_bandwidth_hz))
    grid = np.concatenate([np.geomspace(0.1, top, 4000), split + half_width * np.geomspace(-1e3, -1e-3, 400),
                           split + half_width * np.geomspace(1e-3, 1e3, 400)])
    return np.unique(grid[(grid > 0.0) & (grid <= top)])


def minus_3db_hz(config: SensorConfig) -> float:
    """First frequency where the rate response falls to -3 dB (interpolated in dB) [Hz]."""
    f = response_frequencies_hz(config)
    gain_db = 10.0 * np.log10(rate_response_power(config, f))
    below = np.nonzero(gain_db < -3.0)[0]
    if not below.size or below[0] == 0:
        raise ParameterError("the rate response does not cross -3 dB on its grid")
    k = below[0]
    return float(np.interp(-3.0, [gain_db[k], gain_db[k - 1]], [f[k], f[k - 1]]))


def peak_gain_db(config: SensorConfig) -> float:
    """Largest gain of the rate response [dB] (the split resonance peak, or 0 dB)."""
    f = response_frequencies_hz(config)
    return float(10.0 * np.log10(np.max(rate_response_power(config, f))))


def tune_lowpass(config: SensorConfig, bandwidth_hz: float) -> SensorConfig:
    """``config`` with the low-pass cut-off whose rate response is -3 dB at ``bandwidth_hz``."""
    def excess_db(cutoff_hz: float) -> float:
        trial = config.replace(electronics=_with_cutoff(config.electronics, cutoff_hz))
        return 10.0 * math.log10(float(rate_response_power(trial, [bandwidth_hz])[0])) + 3.0

    cutoff = brentq(excess_db, 0.3 * bandwidth_hz, 3.0 * bandwidth_hz, xtol=1e-9 * bandwidth_hz)
    return config.replace(electronics=_with_cutoff(config.electronics, cutoff))


def _with_cutoff(electronics: ElectronicsConfig, cutoff_hz: float) -> ElectronicsConfig:
    import dataclasses
    return dataclasses.replace(electronics, lpf_bandwidth_hz=float(cutoff_hz))
