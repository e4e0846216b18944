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

Steps 2.-4. run in one numba kernel per sub-step (``gyro_sim_ros.sensor.kernels``, the same
operations sample by sample; the random draws stay here, same Generator calls in the same
order); the numpy code below is kept as the fallback (numba missing, GYRO_SIM_NO_NUMBA=1,
or ``SensorChain.use_numba = False`` before the first step). The two paths agree to rounding.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import butter, sosfilt

try:                                   # the compiled kernel of scipy.signal.sosfilt (in place)
    from scipy.signal._sosfilt import _sosfilt as _sosfilt_kernel
except ImportError:                    # pragma: no cover - other scipy layouts
    _sosfilt_kernel = None

from gyro_sim_ros.physics.acceleration import resolve_kernels
from gyro_sim_ros.physics.engine import BeamBank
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


_KERNELS = None   # None: not resolved yet; False: numpy path; else gyro_sim_ros.sensor.kernels


def _kernel_module(use_numba: bool | None = None):
    """The sensor kernels module, or False for the numpy path (``use_numba`` None: the default,
    numba unless it is missing or GYRO_SIM_NO_NUMBA=1; imported lazily, on the first sub-step)."""
    global _KERNELS
    module, _KERNELS = resolve_kernels(_KERNELS, "gyro_sim_ros.sensor.kernels", use_numba)
    return module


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
        self._pending_clip = None                   # ADC clipped since the last ODR instant (None: no)
        self._pending_defl = None                   # max |u| / L since the last ODR instant (None: 0)
        self._last_amplitude = np.zeros(count)
        self._full_scale_min = float(np.min(full_scale))
        self._scale_h = None                        # h of the cached thermomechanical force scales
        self._scales = None
        self.use_numba = None                       # None: default dispatch; False/True: force a path
        self._kernels = None                        # resolved on the first sub-step
        self._params = None                         # scalar parameters of the kernel path
        self._no_noise = np.zeros((0, 0, 2))
        self._z_state = self._z_views = None        # kernel path: state arrays and their row views
        self._drive_state = self._drive_views = None

    def advance(self, end_s: float, angular_velocity: np.ndarray, angular_acceleration: np.ndarray,
                specific_force: np.ndarray, collect_raw: bool = True) -> ChainOutput:
        """Hold the beam-frame inputs (B, 3) from now to ``end_s``; outputs at ODR instants."""
        outs, raw_t, raw_u = self._advance_outs(end_s, angular_velocity, angular_acceleration,
                                                specific_force, collect_raw)
        b = self.count
        if len(outs) == 1:
            o = outs[0]                 # fresh arrays of one instant: views with a leading axis
            stamps = np.array([o[0]])
            arrays = [o[k][None] for k in range(1, 7)]
        elif outs:
            stamps = np.array([o[0] for o in outs])
            arrays = [np.array([o[k] for o in outs]) for k in range(1, 7)]
        else:
            stamps = np.zeros(0)
            arrays = [np.zeros((0, b), complex), np.zeros((0, b)), np.zeros((0, b)),
                      np.zeros((0, b), bool), np.zeros((0, b), bool), np.zeros((0, b))]
        return ChainOutput(stamps, *arrays, raw_t, raw_u)

    def _advance_outs(self, end_s: float, angular_velocity, angular_acceleration, specific_force,
                      collect_raw: bool = True):
        """:meth:`advance` without the stacking: (list of per-instant tuples, raw_t, raw_u)."""
        total = end_s - self.time_s
        n_sub = max(1, math.ceil(total / self.config.drive.loop_period_s - 1e-9)) if total > 0 else 0
        b = self.count
        if not n_sub:
            return [], np.zeros(0), np.zeros((b, 0, 2))
        w = np.asarray(angular_velocity, float)
        dw = np.asarray(angular_acceleration, float)
        f = np.asarray(specific_force, float)
        if n_sub == 1:
            out, t, u = self._substep(end_s, w, dw, f)
            if collect_raw:
                return out, t, u
            return out, np.zeros(0), np.zeros((b, 0, 2))
        outs = []
        raws_t, raws_u = [], []
        edges = self.time_s + total * np.arange(1, n_sub + 1) / n_sub
        edges[-1] = end_s
        for edge in edges.tolist():
            out, t, u = self._substep(edge, w, dw, f)
            outs.extend(out)
            if collect_raw:
                raws_t.append(t)
                raws_u.append(u)
        raw_t = np.concatenate(raws_t) if raws_t else np.zeros(0)
        raw_u = np.concatenate(raws_u, axis=1) if raws_u else np.zeros((b, 0, 2))
        return outs, raw_t, raw_u

    def _force_scales(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        """sqrt(S / 2h), sqrt(2 S / 2h) of the thermomechanical forces (cached per h)."""
        if h != self._scale_h:
            self._scale_h = h
            self._scales = (np.sqrt(self.thermal_psd / (2.0 * h)),
                            np.sqrt(2.0 * self.thermal_psd / (2.0 * h)))
        return self._scales

    def _substep(self, end_s: float, w: np.ndarray, dw: np.ndarray, f: np.ndarray):
        b = self.count
        start = self.time_s
        h = end_s - start
        # raw sample grid: global index j, time origin + j * spacing, in [start, end)
        origin = self.origin_s
        spacing = self.raw_spacing_s
        last = math.ceil((end_s - origin) * self.raw_rate_hz - 1e-9)
        first_index = self.raw_index
        k = max(last - first_index, 0)
        self.raw_index = first_index + k
        kernels = self._kernels
        if kernels is None:
            kernels = self._kernels = _kernel_module(self.use_numba)
        if not kernels:
            times = origin + np.arange(first_index, first_index + k) * spacing
        first_offset = max(origin + first_index * spacing - start, 0.0)
        # forces: drive + thermomechanical
        if self.thermal_on and h > 0:
            draws = self.rng.standard_normal((2, b, 2))
            s_static, s_band = self._force_scales(h)
            tip_force = draws[0] * s_static
            amplitude = draws[1] * s_band
            amplitude[:, 1] += self.force
        else:
            tip_force = np.zeros((b, 2))
            amplitude = np.zeros((b, 2))
            amplitude[:, 1] = self.force
        tips, carrier = self.bank._advance(h, w, dw, f, tip_force, self.spring, amplitude, self.omega,
                                           self.theta, grid=(first_offset, spacing, k))
        if not (carrier.dtype == np.complex128 and carrier.flags.c_contiguous):
            carrier = np.ascontiguousarray(carrier, dtype=complex)
        self.theta = np.mod(self.theta + self.omega * h, _TWO_PI)
        self.time_s = end_s
        self.steps += 1
        if kernels:
            return self._substep_kernel(kernels, h, end_s, first_index, tips, carrier)
        # pick-off, ADC
        if self.pickoff_sigma > 0 and tips.size:
            measured = self.rng.standard_normal(tips.shape)
            measured *= self.pickoff_sigma
            measured += tips
        else:
            measured = np.array(tips, dtype=float)          # own copy (modified in place below)
        full_scale = self.adc_full_scale
        k = times.size
        clipped_sample = None                           # None: no sample clipped in this step
        if k:
            peak = max(measured.max(), -measured.min())
            if peak > self._full_scale_min:
                clipped_sample = np.any(np.abs(measured) > full_scale, axis=2)    # (B, K)
                np.clip(measured, -full_scale, full_scale, out=measured)
        if self.adc_lsb is not None:
            lsb = self.adc_lsb
            np.divide(measured, lsb, out=measured)
            np.rint(measured, out=measured)
            np.multiply(measured, lsb, out=measured)
        # demodulation + low-pass
        if k:
            abs_tips = np.abs(tips).reshape(b, 2 * k)        # (B, 2K): max over a window / L
            sc = np.empty((2, b, k))                          # 2 sin, 2 cos of the NCO
            np.multiply(2.0, carrier.imag, out=sc[0])
            np.multiply(2.0, carrier.real, out=sc[1])
            planar = np.ascontiguousarray(measured.transpose(2, 0, 1))    # (2, B, K): u2, u3
            x = np.empty((4 * b, k))                          # rows: u2 sin, u2 cos, u3 sin, u3 cos
            np.multiply(planar[:, None], sc[None], out=x.reshape(2, 2, b, k))
            drive_f = x[2 * b:].copy()
            if _sosfilt_kernel is not None:
                _sosfilt_kernel(self.sos_sense, x, self.zi_sense)
                _sosfilt_kernel(self.sos_drive, drive_f, self.zi_drive)
                sense_f = x
            else:                                          # pragma: no cover
                sense_f = _filter_rows(self.sos_sense, x, self.zi_sense)
                drive_f = _filter_rows(self.sos_drive, drive_f, self.zi_drive)
            sense4 = sense_f.reshape(2, 2, b, k)
            drive2 = drive_f.reshape(2, b, k)
        # ODR instants in (start, end]: the filtered value at the last raw sample <= t_o
        outs = []
        pos = 0
        ready = self.ready
        at_end = None
        while True:
            t_o = origin + self.odr_index * self.odr_period_s
            if t_o > end_s + 1e-12:
                break
            j = int(times.searchsorted(t_o + 1e-12, side="right")) - 1 if k else -1
            if j >= 0:
                col = sense4[:, :, :, j]
                zsr = col[:, 0] + 1j * col[:, 1]
                dcol = drive2[:, :, j]
                zs, zr, zd = zsr[0], zsr[1], dcol[0] + 1j * dcol[1]
                end_instant = j == k - 1
            else:
                zs, zd, zr = self.z_sense, self.z_drive, self.z_ref
                end_instant = False
            # the pending arrays are handed over (never modified in place afterwards)
            clip_win, defl_win = self._pending_clip, self._pending_defl
            if j >= pos:
                if clipped_sample is not None:
                    window = np.any(clipped_sample[:, pos:j + 1], axis=1)
                    clip_win = window if clip_win is None else clip_win | window
                window = abs_tips[:, 2 * pos:2 * j + 2].max(axis=1) / self.length_m
                defl_win = window if defl_win is None else np.maximum(defl_win, window)
                pos = j + 1
            if clip_win is None:
                clip_win = np.zeros(b, bool)
            if defl_win is None:
                defl_win = np.zeros(b)
            self._pending_clip = None
            self._pending_defl = None
            amp_r = np.abs(zr)
            ref = np.conj(zr) / np.where(amp_r > 0, amp_r, 1.0)
            amp_d = np.abs(zd)
            if end_instant:
                at_end = (zs, zd, zr, amp_d)
            outs.append((t_o, zs * ref, amp_d, np.abs(zs), ready.copy(), clip_win, defl_win))
            self.odr_index += 1
        amplitude_d = None
        if k:
            if pos < k:
                if clipped_sample is not None:
                    tail = np.any(clipped_sample[:, pos:], axis=1)
                    self._pending_clip = tail if self._pending_clip is None else self._pending_clip | tail
                window = abs_tips[:, 2 * pos:].max(axis=1) / self.length_m
                self._pending_defl = (window if self._pending_defl is None
                                      else np.maximum(self._pending_defl, window))
            if at_end is not None:
                self.z_sense, self.z_drive, self.z_ref, amplitude_d = at_end
            else:
                zsr = sense4[:, 0, :, -1] + 1j * sense4[:, 1, :, -1]
                self.z_sense, self.z_ref = zsr[0], zsr[1]
                self.z_drive = drive2[0, :, -1] + 1j * drive2[1, :, -1]
        self._loop_update(h, amplitude_d)
        return outs, times, measured

    def _kernel_params(self, kernels) -> np.ndarray:
        """Scalar parameters of ``kernels.substep_outputs`` (built on the first kernel sub-step)."""
        params = self._params
        if params is None:
            drv = self.config.drive
            lsb = (1.0, 1.0) if self.adc_lsb is None else tuple(float(v) for v in self.adc_lsb)
            values = {
                kernels.P_SIGMA: self.pickoff_sigma, kernels.P_FS2: self.adc_full_scale[0],
                kernels.P_FS3: self.adc_full_scale[1], kernels.P_LSB2: lsb[0], kernels.P_LSB3: lsb[1],
                kernels.P_QUANTISE: float(self.adc_lsb is not None), kernels.P_LENGTH: self.length_m,
                kernels.P_ORIGIN: self.origin_s, kernels.P_SPACING: self.raw_spacing_s,
                kernels.P_ODR_PERIOD: self.odr_period_s, kernels.P_CLOSED: float(self.closed_loop),
                kernels.P_SETPOINT: drv.amplitude_setpoint_m, kernels.P_AGC_KI: self.agc_ki,
                kernels.P_AGC_KP: self.agc_kp, kernels.P_PLL_KI: self.pll_ki, kernels.P_PLL_KP: self.pll_kp,
                kernels.P_U_MAX: drv.max_force_factor, kernels.P_FORCE_NOMINAL: self.force_nominal,
                kernels.P_OMEGA_NOMINAL: self.omega_nominal,
                kernels.P_PULL: drv.pull_range * self.omega_nominal,
                kernels.P_TOL_A: drv.ready_amplitude_tolerance, kernels.P_TOL_P: drv.ready_phase_tolerance_rad,
                kernels.P_READY_COUNT: drv.ready_count}
            params = np.zeros(kernels.N_PARAMS)
            for index, value in values.items():
                params[index] = value
            self._params = params
        return params

    def _substep_kernel(self, kernels, h: float, end_s: float, first_index: int, tips: np.ndarray,
                        carrier: np.ndarray):
        """Steps 2.-4. and the ODR outputs of :meth:`_substep` in one kernel call (same operations)."""
        params = self._kernel_params(kernels)
        if self.pickoff_sigma > 0 and tips.size:
            noise = self.rng.standard_normal(tips.shape)       # the draw of the numpy path
        else:
            noise = self._no_noise
        views = self._z_views                  # state arrays the kernel made (rebuilt if replaced)
        if (views is None or self.z_sense is not views[0] or self.z_drive is not views[1]
                or self.z_ref is not views[2]):
            self._z_state = np.array([self.z_sense, self.z_drive, self.z_ref], dtype=complex)
        views = self._drive_views
        if (views is None or self.phase_error is not views[0] or self.agc_integral is not views[1]
                or self.pll_integral is not views[2] or self.force is not views[3]
                or self.omega is not views[4] or self._last_amplitude is not views[5]):
            self._drive_state = np.array([self.phase_error, self.agc_integral, self.pll_integral,
                                          self.force, self.omega, self._last_amplitude], dtype=float)
        b = self.count
        pending_defl = np.zeros(b) if self._pending_defl is None else self._pending_defl
        pending_clip = np.zeros(b, bool) if self._pending_clip is None else self._pending_clip
        (times, measured, stamps, z, amp, defl, clip, ready_out, drive, run,
         ready) = kernels.substep_outputs(params, first_index, self.odr_index, end_s, h, tips, noise, carrier,
                                          self.sos_sense, self.zi_sense, self.sos_drive, self.zi_drive,
                                          self._z_state, pending_defl, pending_clip, self.ready,
                                          self._drive_state, self.ready_run)
        stamp_list = stamps.tolist()
        n = len(stamp_list)
        self.odr_index += n
        outs = [(stamp_list[r], z[r, 3], amp[r, 0], amp[r, 1], ready_out[r], clip[r], defl[r])
                for r in range(n)]
        # the new state: fresh arrays (rows of the kernel outputs), never modified in place
        self._pending_defl, self._pending_clip = defl[n], clip[n]
        state = z[n, :3]
        self._z_state = state
        self.z_sense, self.z_drive, self.z_ref = self._z_views = (state[0], state[1], state[2])
        self._drive_state = drive
        (self.phase_error, self.agc_integral, self.pll_integral, self.force, self.omega,
         self._last_amplitude) = self._drive_views = (drive[0], drive[1], drive[2], drive[3], drive[4], drive[5])
        self.ready_run = run
        self.ready = ready
        return outs, times, measured

    def _loop_update(self, h: float, amplitude: np.ndarray | None = None) -> None:
        """AGC + PLL (closed loop) and the drive_ready logic, once per sub-step.

        ``amplitude``: |z_drive| if already known. Scalar Python floats per beam
        (the same IEEE operations as the array form, bit for bit).
        """
        drv = self.config.drive
        zd = self.z_drive
        if amplitude is None:
            amplitude = np.abs(zd)
        amps = amplitude.tolist()
        pi = math.pi
        half_pi = 0.5 * pi
        phase = [(a + half_pi + pi) % _TWO_PI - pi for a in np.arctan2(zd.imag, zd.real).tolist()]
        self.phase_error = np.array(phase)
        setpoint = drv.amplitude_setpoint_m
        b = self.count
        if self.closed_loop and h > 0:
            agc_ki, agc_kp, pll_ki, pll_kp = self.agc_ki, self.agc_kp, self.pll_ki, self.pll_kp
            u_max = drv.max_force_factor
            force_nominal = self.force_nominal
            omega_nominal = self.omega_nominal
            pull = drv.pull_range * omega_nominal
            usable_level = 0.01 * setpoint
            agc_int = self.agc_integral.tolist()
            pll_int = self.pll_integral.tolist()
            force = [0.0] * b
            omega = [0.0] * b
            for i in range(b):
                a = amps[i]
                # AGC: relative force u = F / F_nominal, PI with anti-windup (clamping)
                error = (setpoint - a) / setpoint
                integral = agc_int[i] + agc_ki * error * h
                u = agc_kp * error + integral
                if not ((u > u_max) | (u < 0.0)):
                    agc_int[i] = integral
                force[i] = (0.0 if u < 0.0 else (u_max if u > u_max else u)) * force_nominal
                # PLL: PI on the phase error, gated until the pick-off amplitude is usable
                e = phase[i] if a > usable_level else 0.0
                p = pll_int[i] + pll_ki * e * h
                p = -pull if p < -pull else (pull if p > pull else p)
                pll_int[i] = p
                q = pll_kp * e + p
                omega[i] = omega_nominal + (-pull if q < -pull else (pull if q > pull else q))
            self.agc_integral = np.array(agc_int)
            self.pll_integral = np.array(pll_int)
            self.force = np.array(force)
            self.omega = np.array(omega)
        run = self.ready_run.tolist()
        if self.closed_loop:
            tol_a, tol_p = drv.ready_amplitude_tolerance, drv.ready_phase_tolerance_rad
            for i in range(b):
                ok = abs(amps[i] / setpoint - 1.0) < tol_a and abs(phase[i]) < tol_p
                run[i] = run[i] + 1 if ok else 0
        else:
            # open loop: the amplitude is not regulated; ready once it has settled
            last = self._last_amplitude.tolist()
            for i in range(b):
                a = amps[i]
                change = abs(a - last[i]) / max(a, 1e-30)
                ok = change < 1e-4 and a > 0.0
                run[i] = run[i] + 1 if ok else 0
        self._last_amplitude = amplitude
        self.ready_run = np.array(run, dtype=self.ready_run.dtype)
        self.ready = self.ready_run >= drv.ready_count
