"""A virtual test rig: many single-device experiments run as the beams of ONE chain.

:mod:`~gyro_sim_ros.sensor.characterize` runs each experiment (one sweep frequency, one
cross-axis rate, one g direction) on its own fresh noise-free chain or triad, one after the
other. The experiments are independent and start from the same power-on state, so they can
run side by side as the beams of one :class:`~gyro_sim_ros.sensor.chain.SensorChain` of the
same device (the engine's bank steps B beams in one compiled call per loop period): the
same beam physics, inputs and time grid, in one Python loop instead of one per experiment.
The records keep the raw demodulated phasors Z_rel, so any calibration (the device's own or
the nominal device's) is applied afterwards (:meth:`Calibration.rate_rad_s` is affine in Z_rel).

The figures are those of :func:`~gyro_sim_ros.sensor.characterize.bandwidth`,
:func:`~gyro_sim_ros.sensor.characterize.cross_axis` and
:func:`~gyro_sim_ros.sensor.characterize.g_sensitivity` (test/test_sensor_rig.py compares them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gyro_sim_ros.physics.motion import STANDARD_GRAVITY_M_S2, BaseMotion
from gyro_sim_ros.sensor.calibration import Calibration, lock_drive
from gyro_sim_ros.sensor.chain import SensorChain
from gyro_sim_ros.sensor.config import NoiseConfig, SensorConfig

SWEEP_FREQUENCIES_HZ = (2.0, 10.0, 30.0, 60.0, 90.0, 120.0, 150.0, 200.0, 300.0)
"""The default sine-sweep frequencies of :func:`characterize.bandwidth` [Hz]."""


def sine_fit(stamps_s: np.ndarray, values: np.ndarray, frequency_hz: float) -> tuple[float, float]:
    """Least-squares a sin + b cos + c of ``values`` at ``stamps_s``; returns (a, b)."""
    arg = 2 * math.pi * frequency_hz * stamps_s
    design = np.column_stack([np.sin(arg), np.cos(arg), np.ones_like(stamps_s)])
    a, b, _ = np.linalg.lstsq(design, values, rcond=None)[0]
    return float(a), float(b)


def crossing_3db_hz(freqs_hz: np.ndarray, gains_db: np.ndarray) -> float:
    """Frequency where the gain first falls below -3 dB, interpolated linearly (NaN if never / at once)."""
    below = np.nonzero(gains_db < -3.0)[0]
    if below.size and below[0] > 0:
        k = below[0]
        return float(np.interp(-3.0, [gains_db[k], gains_db[k - 1]], [freqs_hz[k], freqs_hz[k - 1]]))
    return float("nan")


@dataclass(frozen=True)
class SweepRecord:
    """Raw records of a batched sine sweep (one beam per frequency).

    Attributes
    ----------
    freqs_hz : ndarray (F,)
    amplitude_rad_s : float
        Sine amplitude about the beam axis a1.
    settle_s : float
        Samples before this time after the sweep start are not fitted.
    stamps_s : tuple of ndarray
        Per frequency: the output instants since the sweep start [s] of its own window.
    z_rel : tuple of ndarray
        Per frequency: the demodulated phasors Z_rel at those instants [m] (complex).
    """

    freqs_hz: np.ndarray
    amplitude_rad_s: float
    settle_s: float
    stamps_s: tuple
    z_rel: tuple

    def response(self, cal: Calibration) -> dict:
        """Gain [dB], phase [deg] and -3 dB frequency of the calibrated rate output (as ``bandwidth``)."""
        gains, phases = [], []
        for f, stamps, z in zip(self.freqs_hz, self.stamps_s, self.z_rel, strict=True):
            keep = stamps > self.settle_s
            a, b = sine_fit(stamps[keep], cal.rate_rad_s(z)[0][keep], f)
            gains.append(math.hypot(a, b) / self.amplitude_rad_s)
            phases.append(math.degrees(math.atan2(b, a)))
        gains_db = 20 * np.log10(np.array(gains))
        return {"freqs_hz": self.freqs_hz, "gain_db": gains_db, "phase_deg": np.array(phases),
                "f3db_hz": crossing_3db_hz(self.freqs_hz, gains_db)}


def sweep(config: SensorConfig, freqs_hz=SWEEP_FREQUENCIES_HZ, amplitude_rad_s: float = 0.5,
          step_s: float = 2.5e-4, settle_s: float = 0.12, backend: str | None = None) -> SweepRecord:
    """Sine-sweep every frequency at once: beam k of one noise-free chain gets the sine at f_k.

    As :func:`characterize.bandwidth`: the chain is locked at rest, then beam k sees
    omega1 = A sin(2 pi f_k t) (held per ``step_s``, with its derivative) for ``settle_s`` plus
    max(2, ceil(0.1 f_k)) periods; its outputs in that window are kept.
    """
    freqs = np.array(freqs_hz, float)
    chain = SensorChain(config.replace(noise=NoiseConfig.none()), len(freqs), None, backend=backend)
    lock_drive(chain)
    periods = np.maximum(2, np.ceil(0.1 * freqs))
    steps = np.rint((settle_s + periods / freqs) / step_s).astype(int)
    t0 = chain.time_s
    zero = np.zeros((len(freqs), 3))
    stamps, z_rows, call = [], [], []
    for i in range(int(steps.max())):
        tm = (i + 0.5) * step_s
        w, dw = zero.copy(), zero.copy()
        w[:, 0] = amplitude_rad_s * np.sin(2 * math.pi * freqs * tm)
        dw[:, 0] = amplitude_rad_s * 2 * math.pi * freqs * np.cos(2 * math.pi * freqs * tm)
        out = chain.advance(t0 + (i + 1) * step_s, w, dw, zero, collect_raw=False)
        stamps.extend(out.stamps - t0)
        z_rows.extend(out.z_rel)
        call.extend([i] * len(out.stamps))
    stamps, z_all, call = np.array(stamps), np.array(z_rows), np.array(call)
    windows = [call < n for n in steps]
    return SweepRecord(freqs, float(amplitude_rad_s), float(settle_s),
                       tuple(stamps[keep] for keep in windows),
                       tuple(z_all[keep, k] for k, keep in enumerate(windows)))


def beam_inputs(config: SensorConfig, motion: BaseMotion) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(omega_k, omega_dot_k, f_k) (3, 3) of the triad's beams k for a held IMU-frame ``motion``.

    As :meth:`GyroTriad.beam_inputs`: R_k^T of the IMU omega, omega_dot and of the root's
    specific force f + omega_dot x r_k + omega x (omega x r_k).
    """
    rt = np.transpose(config.mounting.rotations(), (0, 2, 1))
    w, dw = motion.angular_velocity, motion.angular_acceleration
    levers = np.array(config.mounting.lever_arm_m, float)
    f_root = motion.specific_force + np.cross(dw, levers) + np.cross(w, np.cross(w, levers))
    return rt @ w, rt @ dw, np.einsum("kij,kj->ki", rt, f_root)


@dataclass(frozen=True)
class StepRecord:
    """Raw records of batched triad step tests (one triad, i.e. 3 beams, per case).

    Attributes
    ----------
    base_z : ndarray (Rb, C, 3)
        Z_rel during the zero-rate window before the step [m].
    held_z : ndarray (Rh, C, 3)
        Z_rel from the step on (the settle and the averaging window) [m].
    average_readings : int
        The last ``average_readings`` instants of ``held_z`` are the steady window.
    """

    base_z: np.ndarray
    held_z: np.ndarray
    average_readings: int

    def rates(self, cal: Calibration) -> tuple[np.ndarray, np.ndarray]:
        """(zero-rate output (C, 3), output from the step on (Rh, C, 3)) [rad/s] under ``cal``."""
        base = cal.rate_rad_s(self.base_z)[0].mean(axis=0)
        return base, cal.rate_rad_s(self.held_z)[0]

    def steady_change(self, cal: Calibration) -> np.ndarray:
        """Steady output minus zero-rate output (C, 3) [rad/s]: the mean over the averaging window."""
        base, held = self.rates(cal)
        return held[-self.average_readings:].mean(axis=0) - base

    def peak_change(self, cal: Calibration) -> np.ndarray:
        """Largest |output - zero-rate output| (C, 3) from the step on [rad/s]."""
        base, held = self.rates(cal)
        return np.max(np.abs(held - base), axis=0)


def step_tests(config: SensorConfig, motions: list[BaseMotion], warmup_s: float = 0.15,
               settle_s: float = 0.3, base_s: float = 0.03, average_s: float = 0.05,
               step_s: float = 1e-3, backend: str | None = None) -> StepRecord:
    """Run one noise-free triad per motion, side by side (3 beams each, one chain).

    The sequence of :func:`characterize.cross_axis` / :func:`characterize.g_sensitivity`:
    power on at rest, ``warmup_s``; the zero-rate window ``base_s``; then the held ``motion``
    for ``settle_s`` + ``average_s``. As in ``GyroTriad.update``, each ``step_s`` update holds
    the previous motion up to its stamp, so a motion takes effect one update after it is set.
    """
    cases = len(motions)
    quiet = config.replace(noise=NoiseConfig.none())
    chain = SensorChain(quiet, 3 * cases, None, backend=backend)
    rest = [np.zeros((3 * cases, 3))] * 3
    held = [np.concatenate(parts) for parts in zip(*(beam_inputs(quiet, m) for m in motions), strict=True)]
    phases = ((warmup_s, rest, None), (base_s, rest, "base"), (settle_s + average_s, held, "held"))
    records: dict = {"base": [], "held": []}
    previous = rest
    t = chain.time_s
    for duration, inputs, keep in phases:
        for _ in range(int(round(duration / step_s))):
            t += step_s
            out = chain.advance(t, *previous, collect_raw=False)
            previous = inputs
            if keep:
                records[keep].extend(out.z_rel)
    shape = (-1, cases, 3)
    return StepRecord(np.array(records["base"]).reshape(shape), np.array(records["held"]).reshape(shape),
                      int(round(average_s * chain.config.electronics.output_rate_hz)))


def rate_motions(rate_rad_s: float = 1.0) -> list[BaseMotion]:
    """Return the cross-axis cases: ``rate_rad_s`` about IMU x, y, z."""
    return [BaseMotion(angular_velocity=rate_rad_s * np.eye(3)[j]) for j in range(3)]


def gravity_motions() -> list[BaseMotion]:
    """Return the g-sensitivity cases: 1 g of acceleration along IMU x, y, z."""
    return [BaseMotion(acceleration=STANDARD_GRAVITY_M_S2 * np.eye(3)[j]) for j in range(3)]


__all__ = ["SWEEP_FREQUENCIES_HZ", "SweepRecord", "StepRecord", "sweep", "step_tests", "beam_inputs",
           "rate_motions", "gravity_motions", "sine_fit", "crossing_3db_hz"]
