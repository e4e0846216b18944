"""Signal chain of a bank of beams: drive loops, pick-off, ADC, demodulator, low-pass.

One :class:`SensorChain` steps B identical beams (B = 3 for the triad, 1 for the
calibration) through the exact engine with ONE ``BeamBank.step`` call per loop
period (<= ``DriveConfig.loop_period_s``). Per sub-step h:

1. Drive force F_b sin(theta_b) along a3 of each beam, theta_b the NCO phase
   (continuous: theta += omega h). Thermomechanical noise enters as tip forces:
   a baseband part (static tip force, one-sided PSD 4 k T c up to 1/(2h)) and the
   band-pass part around the drive frequency written as n_s(t) sin(theta) - its
   in-phase-with-Coriolis quadrature, which is the only part that reaches the rate
   channel (docs/SENSOR.md, "Thermomechanical noise").
2. Tip displacements at the raw-sample grid t_j = t0 + j / fs (fs = N f_nominal),
   plus pick-off noise, ADC clip and quantisation.
3. I/Q demodulation against each beam's own NCO: 2 u sin(theta), 2 u cos(theta);
   2nd-order Butterworth low-pass at fs (sense: lpf_bandwidth_hz, drive detector:
   detector_bandwidth_hz) with state carried across steps; this rejects 2 omega.
4. Loop update (closed loop): AGC (PI on |Z_drive|) and PLL (PI on the phase of
   Z_drive relative to -90 deg) set F and omega of the next sub-step.

The sense phasor is referred to the measured drive displacement phasor,
Z_rel = Z_sense conj(Z_ref) / |Z_ref| (Z_ref: the drive I/Q through the same
low-pass as the sense I/Q, so both have the same group delay), so the demodulation reference is the
drive pick-off (as in a real gyro), independent of the NCO-to-resonator phase.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import butter, sosfilt

try:                                   # the compiled kernel of scipy.signal.sosfilt (in place)
    from scipy.signal._sosfilt import _sosfilt as _sosfilt_kernel
except ImportError:                    # pragma: no cover - other scipy layouts
    _sosfilt_kernel = None

from gyro_sim_ros.physics.engine import BankDrive, BeamBank, StepInputs
from gyro_sim_ros.physics.equations import BeamModel
from gyro_sim_ros.sensor.config import K_BOLTZMANN, SensorConfig

_TWO_PI = 2.0 * math.pi


def _filter_rows(sos: np.ndarray, x: np.ndarray, zi: np.ndarray) -> np.ndarray:
    """Filter each row of x (C, K) in place with state zi (C, sections, 2), updated in place."""
    if _sosfilt_kernel is not None:
        x = np.ascontiguousarray(x, dtype=float)
        _sosfilt_kernel(sos, x, zi)
        return x
    y, zf = sosfilt(sos, x, axis=-1, zi=np.moveaxis(zi, 1, 0))
    zi[...] = np.moveaxis(zf, 0, 1)
    return y


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + math.pi) % _TWO_PI - math.pi


_MODEL_CACHE: dict = {}


def build_model(config: SensorConfig) -> BeamModel:
    """Engine model of the configured device (cached per device)."""
    device = config.device
    model = _MODEL_CACHE.get(device)
    if model is None:
        model = BeamModel.build(device.params, device.n_modes, damping=device.damping)
        _MODEL_CACHE[device] = model
    return model


class ChainOutput:
    """Outputs of one :meth:`SensorChain.advance` call (arrays over ODR instants, beams)."""

    __slots__ = ("stamps", "z_rel", "drive_amplitude", "sense_amplitude", "ready",
                 "adc_clipped", "max_deflection", "raw_t", "raw_u")

    def __init__(self, stamps, z_rel, drive_amplitude, sense_amplitude, ready, adc_clipped,
                 max_deflection, raw_t, raw_u):
        self.stamps = stamps                    # (R,)
        self.z_rel = z_rel                      # (R, B) complex [m]
        self.drive_amplitude = drive_amplitude  # (R, B) [m]
        self.sense_amplitude = sense_amplitude  # (R, B) [m]
        self.ready = ready                      # (R, B) bool
        self.adc_clipped = adc_clipped          # (R, B) bool (since the previous instant)
        self.max_deflection = max_deflection    # (R, B) max |u| / L since the previous instant
        self.raw_t = raw_t                      # (K,) sample times of the call
        self.raw_u = raw_u                      # (B, K, 2) measured (u2, u3) [m]


class SensorChain:
    """B beams with their drive loops and demodulators (module docstring).

    Parameters
    ----------
    config : SensorConfig
    count : int
        Number of beams B.
    rng : numpy.random.Generator or None
        Source of the thermomechanical and pick-off noise; None = noise off.
    start_time_s : float
        Absolute start time; the raw-sample and ODR grids are anchored here.
    """

    def __init__(self, config: SensorConfig, count: int, rng: np.random.Generator | None,
                 start_time_s: float = 0.0) -> None:
        self.config = config
        self.count = count
        self.rng = rng
        self.model = build_model(config)
        self.bank = BeamBank(self.model, count, start_time_s)
        self.origin_s = float(start_time_s)
        self.time_s = float(start_time_s)
        dev, drv, ele = config.device, config.drive, config.electronics
        self.length_m = dev.params.length_m
        self.omega_nominal = config.nominal_drive_frequency_rad_s
        self.force_nominal = config.nominal_drive_force_n
        self.closed_loop = drv.mode == "closed_loop"
        if self.closed_loop or drv.open_loop_force_n is None:
            open_force = self.force_nominal
        else:
            open_force = drv.open_loop_force_n
        self.raw_rate_hz = config.raw_sample_rate_hz
        self.raw_spacing_s = 1.0 / self.raw_rate_hz
        self.raw_index = 0                          # next global raw-sample index
        self.odr_period_s = 1.0 / ele.output_rate_hz
        self.odr_index = 1                          # next ODR instant = origin + index / ODR
        # drive state
        self.theta = np.zeros(count)
        self.omega = np.full(count, self.omega_nominal)
        self.force = np.full(count, 0.0 if self.closed_loop else open_force)
        self.agc_integral = np.zeros(count)
        self.pll_integral = np.zeros(count)
        self.ready_run = np.zeros(count, dtype=int)
        self.ready = np.zeros(count, dtype=bool)
        self.phase_error = np.zeros(count)
        tau = 2.0 * dev.quality_factor_drive / self.omega_nominal    # drive envelope time constant
        self.envelope_tau_s = tau
        self.agc_ki = _TWO_PI * drv.agc_bandwidth_hz                # per second, relative units
        self.agc_kp = self.agc_ki * tau
        self.pll_kp = _TWO_PI * drv.pll_bandwidth_hz                # rad/s per rad
        self.pll_ki = self.pll_kp / tau                             # rad/s^2 per rad
        # noise levels
        m_eff, _ = dev.modal_tip()
        c_drive, c_sense = dev.tip_damping_n_s_m()
        self.thermal_psd = np.array([4 * K_BOLTZMANN * dev.temperature_k * c_sense,
                                     4 * K_BOLTZMANN * dev.temperature_k * c_drive])   # one-sided [N^2/Hz]
        noise = config.noise
        self.thermal_on = rng is not None and noise.thermomechanical
        self.pickoff_sigma = (noise.pickoff_noise_m_sqrt_hz * math.sqrt(self.raw_rate_hz / 2.0)
                              if rng is not None else 0.0)
        full_scale = np.array([ele.sense_adc_full_scale_m, ele.drive_adc_full_scale_m])
        self.adc_full_scale = full_scale
        self.adc_lsb = None if ele.adc_bits is None else 2.0 * full_scale / 2.0**ele.adc_bits
        # filters: sense I/Q (2B rows) and drive I/Q detector (2B rows)
        self.sos_sense = butter(ele.lpf_order, ele.lpf_bandwidth_hz, fs=self.raw_rate_hz, output="sos")
        self.sos_drive = butter(2, drv.detector_bandwidth_hz, fs=self.raw_rate_hz, output="sos")
        self.zi_sense = np.zeros((4 * count, self.sos_sense.shape[0], 2))   # sense I/Q + reference I/Q
        self.zi_drive = np.zeros((2 * count, self.sos_drive.shape[0], 2))
        self.z_ref = np.zeros(count, complex)       # drive phasor through the SENSE low-pass [m]
        self.z_sense = np.zeros(count, complex)     # last filtered sense phasor (vs NCO) [m]
        self.z_drive = np.zeros(count, complex)     # last filtered drive phasor (vs NCO) [m]
        self.spring = np.tile([dev.sense_spring_n_per_m, dev.drive_spring_n_per_m], (count, 1)).astype(float)
        self.steps = 0
        self._pending_clip = np.zeros(count, bool)
        self._pending_defl = np.zeros(count)
        self._last_amplitude = np.zeros(count)

    # ------------------------------------------------------------------ stepping
    def advance(self, end_s: float, angular_velocity: np.ndarray, angular_acceleration: np.ndarray,
                specific_force: np.ndarray, collect_raw: bool = True) -> ChainOutput:
        """Hold the beam-frame inputs (B, 3) from now to ``end_s``; outputs at ODR instants."""
        total = end_s - self.time_s
        n_sub = max(1, math.ceil(total / self.config.drive.loop_period_s - 1e-9)) if total > 0 else 0
        outs = []
        raws_t, raws_u = [], []
        if n_sub:
            inputs_base = (np.asarray(angular_velocity, float), np.asarray(angular_acceleration, float),
                           np.asarray(specific_force, float))
            edges = self.time_s + total * np.arange(1, n_sub + 1) / n_sub
            edges[-1] = end_s
            for edge in edges:
                out, t, u = self._substep(edge, *inputs_base)
                outs.extend(out)
                if collect_raw:
                    raws_t.append(t)
                    raws_u.append(u)
        b = self.count
        if outs:
            stamps = np.array([o[0] for o in outs])
            arrays = [np.array([o[k] for o in outs]) for k in range(1, 7)]
        else:
            stamps = np.zeros(0)
            arrays = [np.zeros((0, b), complex), np.zeros((0, b)), np.zeros((0, b)),
                      np.zeros((0, b), bool), np.zeros((0, b), bool), np.zeros((0, b))]
        raw_t = np.concatenate(raws_t) if raws_t else np.zeros(0)
        raw_u = np.concatenate(raws_u, axis=1) if raws_u else np.zeros((b, 0, 2))
        return ChainOutput(stamps, *arrays, raw_t, raw_u)

    def _substep(self, end_s: float, w: np.ndarray, dw: np.ndarray, f: np.ndarray):
        b = self.count
        start = self.time_s
        h = end_s - start
        # raw sample grid: global index j, time origin + j * spacing, in [start, end)
        last = math.ceil((end_s - self.origin_s) * self.raw_rate_hz - 1e-9)
        first_index = self.raw_index
        k = max(last - first_index, 0)
        self.raw_index = first_index + k
        times = self.origin_s + np.arange(first_index, first_index + k) * self.raw_spacing_s
        first_offset = max(self.origin_s + first_index * self.raw_spacing_s - start, 0.0)
        # forces: drive + thermomechanical
        amplitude = np.zeros((b, 2))
        amplitude[:, 1] = self.force
        if self.thermal_on and h > 0:
            draws = self.rng.standard_normal((2, b, 2))
            tip_force = draws[0] * np.sqrt(self.thermal_psd / (2.0 * h))
            amplitude += draws[1] * np.sqrt(2.0 * self.thermal_psd / (2.0 * h))
        else:
            tip_force = np.zeros((b, 2))
        tips, carrier = self.bank._advance(h, w, dw, f, tip_force, self.spring, amplitude, self.omega,
                                           self.theta, grid=(first_offset, self.raw_spacing_s, k))
        self.theta = np.mod(self.theta + self.omega * h, _TWO_PI)
        self.time_s = end_s
        self.steps += 1
        # pick-off, ADC
        measured = tips
        if self.pickoff_sigma > 0 and tips.size:
            measured = tips + self.rng.standard_normal(tips.shape) * self.pickoff_sigma
        clipped_sample = np.any(np.abs(measured) > self.adc_full_scale, axis=2)    # (B, K)
        measured = np.clip(measured, -self.adc_full_scale, self.adc_full_scale)
        if self.adc_lsb is not None:
            measured = np.round(measured / self.adc_lsb) * self.adc_lsb
        deflection = np.max(np.abs(tips), axis=2) / self.length_m                # (B, K)
        # demodulation + low-pass
        k = times.size
        if k:
            s, c = 2.0 * carrier.imag, 2.0 * carrier.real                     # 2 sin, 2 cos of the NCO
            u2, u3 = measured[:, :, 0], measured[:, :, 1]
            drive_in = np.concatenate([u3 * s, u3 * c])                        # (2B, K)
            sense_f = _filter_rows(self.sos_sense, np.concatenate([u2 * s, u2 * c, drive_in]),
                                   self.zi_sense)
            drive_f = _filter_rows(self.sos_drive, drive_in, self.zi_drive)
            zs_all = sense_f[:b] + 1j * sense_f[b:2 * b]                        # (B, K)
            zr_all = sense_f[2 * b:3 * b] + 1j * sense_f[3 * b:]
            zd_all = drive_f[:b] + 1j * drive_f[b:]
        # ODR instants in (start, end]: the filtered value at the last raw sample <= t_o
        outs = []
        pos = 0
        while True:
            t_o = self.origin_s + self.odr_index * self.odr_period_s
            if t_o > end_s + 1e-12:
                break
            j = int(np.searchsorted(times, t_o + 1e-12, side="right")) - 1 if k else -1
            if j >= 0:
                zs, zd, zr = zs_all[:, j], zd_all[:, j], zr_all[:, j]
            else:
                zs, zd, zr = self.z_sense, self.z_drive, self.z_ref
            clip_win, defl_win = self._pending_clip, self._pending_defl
            if j >= pos:
                clip_win = clip_win | np.any(clipped_sample[:, pos:j + 1], axis=1)
                defl_win = np.maximum(defl_win, np.max(deflection[:, pos:j + 1], axis=1))
                pos = j + 1
            self._pending_clip = np.zeros(b, bool)
            self._pending_defl = np.zeros(b)
            amp_r = np.abs(zr)
            ref = np.conj(zr) / np.where(amp_r > 0, amp_r, 1.0)
            outs.append((t_o, zs * ref, np.abs(zd), np.abs(zs), self.ready.copy(), clip_win, defl_win))
            self.odr_index += 1
        if k:
            if pos < k:
                self._pending_clip = self._pending_clip | np.any(clipped_sample[:, pos:], axis=1)
                self._pending_defl = np.maximum(self._pending_defl, np.max(deflection[:, pos:], axis=1))
            self.z_sense, self.z_drive, self.z_ref = zs_all[:, -1], zd_all[:, -1], zr_all[:, -1]
        self._loop_update(h)
        return outs, times, measured

    def _loop_update(self, h: float) -> None:
        """AGC + PLL (closed loop) and the drive_ready logic, once per sub-step."""
        drv = self.config.drive
        zd = self.z_drive
        amplitude = np.abs(zd)
        setpoint = drv.amplitude_setpoint_m
        self.phase_error = _wrap(np.angle(zd) + 0.5 * math.pi)
        if self.closed_loop and h > 0:
            # AGC: relative force u = F / F_nominal, PI with anti-windup (clamping)
            error = (setpoint - amplitude) / setpoint
            integral = self.agc_integral + self.agc_ki * error * h
            u = self.agc_kp * error + integral
            u_max = drv.max_force_factor
            saturated = (u > u_max) | (u < 0.0)
            self.agc_integral = np.where(saturated, self.agc_integral, integral)
            self.force = np.clip(u, 0.0, u_max) * self.force_nominal
            # PLL: PI on the phase error, gated until the pick-off amplitude is usable
            usable = amplitude > 0.01 * setpoint
            e = np.where(usable, self.phase_error, 0.0)
            pull = drv.pull_range * self.omega_nominal
            self.pll_integral = np.clip(self.pll_integral + self.pll_ki * e * h, -pull, pull)
            self.omega = self.omega_nominal + np.clip(self.pll_kp * e + self.pll_integral, -pull, pull)
        ok = ((np.abs(amplitude / setpoint - 1.0) < drv.ready_amplitude_tolerance)
              & (np.abs(self.phase_error) < drv.ready_phase_tolerance_rad))
        if not self.closed_loop:
            # open loop: the amplitude is not regulated; ready once it has settled
            change = np.abs(amplitude - self._last_amplitude) / np.maximum(amplitude, 1e-30)
            ok = (change < 1e-4) & (amplitude > 0.0)
        self._last_amplitude = amplitude
        self.ready_run = np.where(ok, self.ready_run + 1, 0)
        self.ready = self.ready_run >= drv.ready_count
