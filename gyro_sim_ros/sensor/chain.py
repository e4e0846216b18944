"""Signal chain of a bank of beams: drive loops, pick-off, ADC, demodulator, low-pass.

One :class:`SensorChain` steps B identical beams (B = 3 for the triad, 1 for the
calibration) through the exact engine with ONE ``BeamBank.step`` call per loop
period (<= ``DriveConfig.loop_period_s``). Per sub-step h:

1. Drive force F_b sin(theta_b) along a3 of each beam, theta_b the NCO phase
   (continuous: theta += omega h). Thermomechanical noise enters as tip forces:
   a baseband part (static tip force, one-sided PSD 4 k T c up to 1/(2h)) and the
   band-pass part around the drive frequency written as n_s(t) sin(theta) - its
   in-phase-with-Coriolis quadrature, which is the only part that reaches the rate
   channel (docs/SENSOR.md, "Thermomechanical discretisation").
2. Tip displacements at the raw-sample grid t_j = t0 + j / fs (fs = N f_nominal),
   plus pick-off noise, ADC clip and quantisation.
3. I/Q demodulation against each beam's own NCO: 2 u sin(theta), 2 u cos(theta);
   2nd-order Butterworth low-pass at fs (sense: lpf_bandwidth_hz, drive detector:
   detector_bandwidth_hz) with state carried across steps; this rejects 2 omega.
4. Loop update (closed loop): AGC (PI on |Z_drive|) and PLL (PI on the phase of
   Z_drive relative to -90 deg) set F and omega of the next sub-step (``drive_loop.py``).

The sense phasor is referred to the measured drive displacement phasor,
Z_rel = Z_sense conj(Z_ref) / |Z_ref| (Z_ref: the drive I/Q through the same low-pass
as the sense I/Q, so both have the same group delay), so the demodulation reference is
the drive pick-off (as in a real gyro), independent of the NCO-to-resonator phase.

``backend`` chooses how a sub-step runs: ``"numpy"`` is the reference
(``_reference_step.py`` and ``drive_loop.py``), ``"numba"`` does the whole sub-step in one
compiled call (``_chain_kernel.py`` running ``kernels.chain_substep``; the same operations,
the random draws taken from the same Generator in the same order). The two agree to
rounding. The state (drive loops, phasors, flags, low-pass states) lives in a few arrays
(``drive_state``, ``flags``, ``ready_runs``, ``z_state``; rows in ``_kernel_layout.py``)
that both paths update in place; the attributes (``force``, ``omega``, ``theta``,
``ready``, ``z_drive``, ...) read fresh copies of them.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy.signal import butter

from gyro_sim_ros.physics.backend import resolve_backend
from gyro_sim_ros.physics.engine import BeamBank
from gyro_sim_ros.physics.equations import BeamModel
from gyro_sim_ros.sensor._chain_kernel import ChainKernel
from gyro_sim_ros.sensor._kernel_layout import (
    D_AGC,
    D_FORCE,
    D_LAST,
    D_OMEGA,
    D_PHASE,
    D_PLL,
    D_ROWS,
    D_THETA,
    F_READY,
    F_ROWS,
    Z_DRIVE,
    Z_REF,
    Z_ROWS,
    Z_SENSE,
)
from gyro_sim_ros.sensor._reference_step import ReferenceStep
from gyro_sim_ros.sensor.config import K_BOLTZMANN, DeviceConfig, SensorConfig
from gyro_sim_ros.sensor.drive_loop import DriveLoopGains


def build_model(config: SensorConfig) -> BeamModel:
    """Engine model of the configured device (cached per device)."""
    return _device_model(config.device)


@functools.lru_cache(maxsize=32)
def _device_model(device: DeviceConfig) -> BeamModel:
    return BeamModel.build(device.params, device.n_modes, damping=device.damping)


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


def _row_property(array: str, row: int, doc: str) -> property:
    """Make a property reading a fresh copy of row ``row`` of the state array ``array`` (and writing it)."""
    def get(self) -> np.ndarray:
        return getattr(self, array)[row].copy()

    def set_(self, value) -> None:
        getattr(self, array)[row] = value

    return property(get, set_, doc=doc)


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
    backend : {"numba", "numpy"} or None
        How the sub-steps (and the engine bank) run; None: the process-wide default
        (``physics.backend.default_backend``: numba unless GYRO_SIM_NO_NUMBA=1 or missing).
    """

    def __init__(self, config: SensorConfig, count: int, rng: np.random.Generator | None,
                 start_time_s: float = 0.0, backend: str | None = None) -> None:
        config.check_sampling()
        self.backend = resolve_backend(backend)
        self.config = config
        self.count = count
        self.rng = rng
        self.model = build_model(config)
        self.bank = BeamBank(self.model, count, start_time_s, backend=self.backend)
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
        # state arrays (both paths update them in place; the properties below read copies)
        self.drive_state = np.zeros((D_ROWS, count))
        self.flags = np.zeros((F_ROWS, count), dtype=bool)
        self.ready_runs = np.zeros(count, dtype=np.int64)
        self.z_state = np.zeros((Z_ROWS, count), dtype=complex)
        self.theta = np.zeros(count)
        self.omega = np.full(count, self.omega_nominal)
        self.force = np.full(count, 0.0 if self.closed_loop else open_force)
        self.gains = DriveLoopGains.of(config)
        self._set_noise_and_adc()
        self._set_filters()
        self.spring = np.tile([dev.sense_spring_n_per_m, dev.drive_spring_n_per_m], (count, 1)).astype(float)
        self.steps = 0
        self._scale_h = None                        # h of the cached thermomechanical force scales
        self._scales = None
        # the sub-step of the backend: the numba path imports its kernels on the first sub-step
        self.path = ChainKernel(self) if self.backend == "numba" else ReferenceStep(self)

    def _set_noise_and_adc(self) -> None:
        """Thermomechanical force PSDs (one-sided, 4 k_B T c [N^2/Hz]), pick-off sigma per sample, ADC."""
        dev, ele, noise = self.config.device, self.config.electronics, self.config.noise
        c_drive, c_sense = dev.tip_damping_n_s_m()
        self.thermal_psd = np.array([4 * K_BOLTZMANN * dev.temperature_k * c_sense,
                                     4 * K_BOLTZMANN * dev.temperature_k * c_drive])
        self.thermal_on = self.rng is not None and noise.thermomechanical
        self.pickoff_sigma = (noise.pickoff_noise_m_sqrt_hz * math.sqrt(self.raw_rate_hz / 2.0)
                              if self.rng is not None else 0.0)
        full_scale = np.array([ele.sense_adc_full_scale_m, ele.drive_adc_full_scale_m])
        self.adc_full_scale = full_scale
        self.adc_lsb = None if ele.adc_bits is None else 2.0 * full_scale / 2.0**ele.adc_bits

    def _set_filters(self) -> None:
        """Low-passes: sense I/Q + reference I/Q (4B rows), drive I/Q detector (2B rows); zero state."""
        ele, drv = self.config.electronics, self.config.drive
        self.sos_sense = butter(ele.lpf_order, ele.lpf_bandwidth_hz, fs=self.raw_rate_hz, output="sos")
        self.sos_drive = butter(2, drv.detector_bandwidth_hz, fs=self.raw_rate_hz, output="sos")
        self.zi_sense = np.zeros((4 * self.count, self.sos_sense.shape[0], 2))
        self.zi_drive = np.zeros((2 * self.count, self.sos_drive.shape[0], 2))

    # ------------------------------------------------------------------ state (fresh copies)
    phase_error = _row_property("drive_state", D_PHASE, "Drive phase error relative to -90 deg (B,) [rad].")
    agc_integral = _row_property("drive_state", D_AGC, "AGC integrator (B,) [relative force].")
    pll_integral = _row_property("drive_state", D_PLL, "PLL integrator (B,) [rad/s].")
    force = _row_property("drive_state", D_FORCE, "Drive force amplitude (B,) [N].")
    omega = _row_property("drive_state", D_OMEGA, "NCO (drive) frequency (B,) [rad/s].")
    last_amplitude = _row_property("drive_state", D_LAST, "|z_drive| at the last loop update (B,) [m].")
    theta = _row_property("drive_state", D_THETA, "NCO phase (B,) [rad].")
    ready = _row_property("flags", F_READY, "drive_ready flags (B,).")
    z_sense = _row_property("z_state", Z_SENSE, "Last filtered sense phasor vs the NCO (B,) [m].")
    z_drive = _row_property("z_state", Z_DRIVE, "Last filtered drive phasor vs the NCO (B,) [m].")
    z_ref = _row_property("z_state", Z_REF, "Drive phasor through the sense low-pass (B,) [m].")

    @property
    def ready_run(self) -> np.ndarray:
        """Consecutive loop updates within the drive_ready tolerances (B,)."""
        return self.ready_runs.copy()

    @ready_run.setter
    def ready_run(self, value) -> None:
        self.ready_runs[:] = value

    # ------------------------------------------------------------------ stepping
    def advance(self, end_s: float, angular_velocity: np.ndarray, angular_acceleration: np.ndarray,
                specific_force: np.ndarray, collect_raw: bool = True) -> ChainOutput:
        """Hold the beam-frame inputs (B, 3) from now to ``end_s``; outputs at ODR instants."""
        outs, raw_t, raw_u = self.advance_outs(end_s, angular_velocity, angular_acceleration,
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

    def advance_outs(self, end_s: float, angular_velocity, angular_acceleration, specific_force,
                     collect_raw: bool = True):
        """Do :meth:`advance` without the stacking.

        Returns (list of per-instant tuples (stamp, z_rel, drive amplitude, sense amplitude,
        ready, ADC clipped, max deflection), raw_t, raw_u).
        """
        total = end_s - self.time_s
        n_sub = max(1, math.ceil(total / self.config.drive.loop_period_s - 1e-9)) if total > 0 else 0
        b = self.count
        if not n_sub:
            return [], np.zeros(0), np.zeros((b, 0, 2))
        w = np.asarray(angular_velocity, float)
        dw = np.asarray(angular_acceleration, float)
        f = np.asarray(specific_force, float)
        if self.backend == "numba":
            inputs = np.empty((3, b, 3))
            inputs[0], inputs[1], inputs[2] = w, dw, f
            w = dw = f = inputs               # one (3, B, 3) array: what the kernel reads
        if n_sub == 1:
            out, t, u = self.path.substep(end_s, w, dw, f)
            if collect_raw:
                return out, t, u
            return out, np.zeros(0), np.zeros((b, 0, 2))
        outs = []
        raws_t, raws_u = [], []
        for edge in self.substep_edges(end_s, n_sub):
            out, t, u = self.path.substep(edge, w, dw, f)
            outs.extend(out)
            if collect_raw:
                raws_t.append(t)
                raws_u.append(u)
        raw_t = np.concatenate(raws_t) if raws_t else np.zeros(0)
        raw_u = np.concatenate(raws_u, axis=1) if raws_u else np.zeros((b, 0, 2))
        return outs, raw_t, raw_u

    def substep_edges(self, end_s: float, n_sub: int) -> list[float]:
        """Return the ends of ``n_sub`` equal sub-steps from now to ``end_s`` (the last one exactly)."""
        edges = self.time_s + (end_s - self.time_s) * np.arange(1, n_sub + 1) / n_sub
        edges[-1] = end_s
        return edges.tolist()

    def raw_samples(self, end_s: float) -> tuple[int, int, float]:
        """Return (global index of the first, count K, offset of the first from now [s]).

        Of the raw samples origin + j / fs in [now, end_s) (step 2 of the module docstring).
        """
        origin = self.origin_s
        last = math.ceil((end_s - origin) * self.raw_rate_hz - 1e-9)
        first_index = self.raw_index
        k = max(last - first_index, 0)
        return first_index, k, max(origin + first_index * self.raw_spacing_s - self.time_s, 0.0)

    def thermal_force_scales(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        """sqrt(S / 2h), sqrt(2 S / 2h) of the thermomechanical forces (cached per h)."""
        if h != self._scale_h:
            self._scale_h = h
            self._scales = (np.sqrt(self.thermal_psd / (2.0 * h)),
                            np.sqrt(2.0 * self.thermal_psd / (2.0 * h)))
        return self._scales

    def tip_forces(self, h: float, draws: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """Return (static tip force (B, 2), harmonic drive amplitude (B, 2)) [N] of a sub-step.

        The drive force on a3 plus, with ``draws`` (2, B, 2) standard normals, the baseband and
        band-pass thermomechanical forces of a sub-step of length h (module docstring, step 1).
        """
        b = self.count
        if draws is not None:
            s_static, s_band = self.thermal_force_scales(h)
            tip_force = draws[0] * s_static
            amplitude = draws[1] * s_band
            amplitude[:, 1] += self.force
        else:
            tip_force = np.zeros((b, 2))
            amplitude = np.zeros((b, 2))
            amplitude[:, 1] = self.force
        return tip_force, amplitude
