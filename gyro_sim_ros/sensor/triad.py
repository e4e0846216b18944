"""The three-axis gyroscope: three beams along x, y, z of the IMU frame.

Beam k has a1 along IMU axis k; a2, a3 follow cyclically ((x,y,z), (y,z,x), (z,x,y)),
so each beam frame is right-handed. With R_k = [a1 a2 a3] (IMU components), a
lever arm r_k of its root and the IMU motion (omega, omega_dot, specific force f
at the IMU origin, f = dV/dt + omega x V - g), beam k sees

    omega_k = R_k^T omega,  omega_dot_k = R_k^T omega_dot,
    f_k = R_k^T (f + omega_dot x r_k + omega x (omega x r_k)).

Every cross-axis effect (centrifugal detuning, omega2 omega3 and omega1_dot
quadrature, V x omega specific forces of Section 5.6, g sensitivity) then comes
out of the beam physics of each axis.

With numba, one ``update`` sub-step is one kernel call (``sensor.kernels.triad_substep``:
the beam inputs above, the chain's sub-step, the readings); the numpy code here and in
``chain.py`` is the reference and the fallback (GYRO_SIM_NO_NUMBA=1).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from gyro_sim_ros.errors import InputError, ParameterError
from gyro_sim_ros.physics.motion import BaseMotion
from gyro_sim_ros.sensor.calibration import Calibration, calibrate
from gyro_sim_ros.sensor.chain import SensorChain
from gyro_sim_ros.sensor.chain import _kernel_module as _chain_kernels
from gyro_sim_ros.sensor.chain import bit_generator_pointers
from gyro_sim_ros.sensor.config import SensorConfig, arw_to_rad_sqrt_s, deg_h_to_rad_s
from gyro_sim_ros.sensor.rate_noise import (rate_noise_correlation_time_s, rate_noise_transfers,  # noqa: F401
                                          small_signal_gain, thermomechanical_rate_psd,
                                          white_rate_psds, white_rate_variance_rad2_s2)


_NO_RAW = (np.zeros(0), np.zeros((3, 0, 2)))
_POOL = 64            # readings per block of the kernel path
_EVENTS = 4 | 8       # kernels.S_COUNTS | kernels.S_WARN (checked at the kernel setup)


def _cross_matrix(v: np.ndarray) -> np.ndarray:
    """[v]x: the matrix of v x (.)."""
    x, y, z = v.tolist()
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


class LargeDeflectionWarning(UserWarning):
    """A beam's tip deflection exceeded the small-deflection limit of the linear model."""


@dataclass(frozen=True, eq=False)
class GyroReading:
    """One output-data-rate sample of the triad (IMU frame, axis k = beam k).

    Attributes
    ----------
    stamp_s : float
        Time of the sample [s].
    rate_rad_s : ndarray (3,)
        Calibrated emulated rate [rad/s]: (in-phase - ZRO) / SF plus the bias
        terms (turn-on, instability, random walk), clipped to the range.
    in_phase, quadrature : ndarray (3,)
        The two demodulator channels divided by SF [rad/s-equivalent]; in_phase is
        before ZRO removal, bias terms and clipping.
    true_rate_rad_s : ndarray (3,)
        The angular velocity held by the engine at that time [rad/s].
    drive_amplitude_m, sense_amplitude_m : ndarray (3,)
        Demodulated tip amplitudes |u3|, |u2| at the drive frequency [m].
    drive_ready, saturated, large_deflection : ndarray (3,) bool
        Drive locked; output clipped at the range or ADC clipped since the last
        sample; some |u| > small_deflection_limit * L since the last sample.
    """

    stamp_s: float
    rate_rad_s: np.ndarray
    in_phase: np.ndarray
    quadrature: np.ndarray
    true_rate_rad_s: np.ndarray
    drive_amplitude_m: np.ndarray
    sense_amplitude_m: np.ndarray
    drive_ready: np.ndarray
    saturated: np.ndarray
    large_deflection: np.ndarray


def _gm_allan_peak() -> float:
    """max over x of AVAR/sigma^2 of a first-order Gauss-Markov process, x = tau / T."""
    x = np.linspace(0.2, 10.0, 20001)
    f = (2 * x - 3 + 4 * np.exp(-x) - np.exp(-2 * x)) / x**2
    return float(f.max())


_GM_PEAK = _gm_allan_peak()          # ~0.3788 at x ~ 1.89


def gauss_markov_sigma_rad_s(config: SensorConfig) -> float:
    """Stationary sigma of the GM bias whose Allan-deviation peak is 0.664 B [rad/s]."""
    return 0.664 * deg_h_to_rad_s(config.noise.bias_instability_deg_h) / math.sqrt(_GM_PEAK)


class BiasModel:
    """Turn-on bias + Gauss-Markov bias instability + rate random walk, per axis [rad/s].

    The three terms are the rows of ``state`` (3, count) (the triad kernel updates it in
    place); ``turn_on``, ``gm`` and ``walk`` read fresh copies of them.
    """

    def __init__(self, config: SensorConfig, rng: np.random.Generator, count: int = 3) -> None:
        noise = config.noise
        self.state = np.zeros((3, count))
        self.dt = 1.0 / config.electronics.output_rate_hz
        self.turn_on = rng.standard_normal(count) * deg_h_to_rad_s(noise.turn_on_bias_deg_h)
        self.sigma_gm = gauss_markov_sigma_rad_s(config)
        self.phi = math.exp(-self.dt / noise.bias_correlation_time_s)
        self.gm = rng.standard_normal(count) * self.sigma_gm
        self.rrw = deg_h_to_rad_s(noise.rate_random_walk_deg_h_sqrt_h) / 60.0     # rad/s/sqrt(s)
        self.walk = np.zeros(count)
        self.rng = rng
        self.active = self.sigma_gm > 0 or self.rrw > 0
        # the scalar factors of next() (the same left-to-right products as written out there)
        self.gm_scale = math.sqrt(1 - self.phi**2) * self.sigma_gm
        self.walk_scale = self.rrw * math.sqrt(self.dt)

    def _row(index: int, doc: str):          # noqa: N805  (class-body helper)
        def get(self) -> np.ndarray:
            return self.state[index].copy()

        def set_(self, value) -> None:
            self.state[index] = value

        return property(get, set_, doc=doc)

    turn_on = _row(0, "Turn-on bias (count,) [rad/s].")
    gm = _row(1, "Gauss-Markov bias instability (count,) [rad/s].")
    walk = _row(2, "Rate random walk (count,) [rad/s].")
    del _row

    def next(self) -> np.ndarray:
        """Bias of the next ODR sample (advances the processes by one ODR period)."""
        if self.active:
            w = self.rng.standard_normal((2, self.turn_on.size))
            # the scalar factors are the same left-to-right products as written out
            self.gm = self.phi * self.gm + (math.sqrt(1 - self.phi**2) * self.sigma_gm) * w[0]
            self.walk = self.walk + (self.rrw * math.sqrt(self.dt)) * w[1]
        return self.turn_on + self.gm + self.walk


class GyroTriad:
    """Emulated three-axis vibrating-beam gyroscope (see module docstring and docs/SENSOR.md).

    Parameters
    ----------
    config : SensorConfig
    seed : int
        Seed of every random process (bit-for-bit reproducible for a given seed
        and the same sequence of update calls).
    start_time_s : float
        Power-on time; the drive starts from rest (start-up transient emulated).
    calibration : Calibration or None
        Factory calibration; None runs :func:`calibrate` (cached per config).

    Attributes
    ----------
    rate_noise_density_rad_s_sqrt_hz : ndarray (3,)
        One-sided low-frequency white rate-noise density sqrt(S_th + S_ro) (the ARW line; what
        long averages see) [rad/s/sqrt(Hz)].
    rate_variance_rad2_s2 : ndarray (3,)
        Per-sample variance of the rate output about its mean (the REP 145 covariance diagonal
        the node publishes): :func:`white_rate_variance_rad2_s2` (white sources through the sense
        mode, with its split peak, and the low-pass, for sub-steps of ``loop_period_s``) plus the
        stationary Gauss-Markov variance. The turn-on bias (constant per run) is not included.
    """

    def __init__(self, config: SensorConfig | None = None, seed: int = 0, start_time_s: float = 0.0,
                 calibration: Calibration | None = None) -> None:
        config = SensorConfig() if config is None else config
        if calibration is None:
            calibration = calibrate(config)
        elif not calibration.matches(config):
            raise ParameterError("calibration was made for a different device/drive/electronics config")
        self.config = config
        self.calibration = calibration
        chain_seq, bias_seq = np.random.SeedSequence(seed).spawn(2)
        self.chain = SensorChain(config, 3, np.random.default_rng(chain_seq), start_time_s)
        self.bias = BiasModel(config, np.random.default_rng(bias_seq))
        self.rotations = config.mounting.rotations()
        self.lever_arms = np.array(config.mounting.lever_arm_m)
        self._rotations_t = np.ascontiguousarray(np.transpose(self.rotations, (0, 2, 1)))
        self._no_lever_arms = not np.any(self.lever_arms)
        self.motion = BaseMotion()
        self.time_s = float(start_time_s)
        self.output_rate_hz = config.electronics.output_rate_hz
        self.counters = {"updates": 0, "readings": 0, "saturations": 0, "adc_clips": 0,
                         "large_deflections": 0, "drive_not_ready": 0}
        self._raw = _NO_RAW                      # (t (K,), measured (3, K, 2)) of the last update
        self._large_prev = np.zeros(3, bool)
        self._kernel = None                      # kernel-path constants (made on the first update)
        self._pool = (np.empty((0, 6, 3)),)      # kernel path: blocks of the next readings (see _new_pool)
        self._pool_at = 0
        self._loop_period_s = config.drive.loop_period_s
        psds = white_rate_psds(config, calibration.scale_factor_m_per_rad_s)
        self.rate_noise_density_rad_s_sqrt_hz = np.full(3, math.sqrt(sum(psds)))
        self.rate_variance_rad2_s2 = np.full(3, white_rate_variance_rad2_s2(
            config, calibration.scale_factor_m_per_rad_s, calibration.drive_frequency_rad_s, _psds=psds)
            + gauss_markov_sigma_rad_s(config) ** 2)

    def __getstate__(self) -> dict:
        """Pickle / deepcopy without the kernel setup (it holds the address of the bias Generator's
        state); the copy builds its own on its first kernel update."""
        state = dict(self.__dict__)
        state["_kernel"] = None
        state["_pool"] = (np.empty((0, 6, 3)),)
        state["_pool_at"] = 0
        return state

    # ------------------------------------------------------------------ inputs
    def beam_inputs(self, motion: BaseMotion) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(omega_k, omega_dot_k, f_k) of the three beams (3, 3) for an IMU-frame motion."""
        w, dw = motion.angular_velocity, motion.angular_acceleration
        rt = self._rotations_t                                       # R_k^T
        if self._no_lever_arms:
            # f_root = f for every beam: R_k^T f (the same products as the stacked form)
            return rt @ w, rt @ dw, rt @ motion.specific_force
        # f_root = f + dw x r + w x (w x r), with the cross products as matrices (np.cross is slow)
        f_root = motion.specific_force + self.lever_arms @ (_cross_matrix(w) @ _cross_matrix(w)
                                                            + _cross_matrix(dw)).T
        return rt @ w, rt @ dw, np.matmul(rt, f_root[:, :, None])[:, :, 0]

    def set_electrostatic_springs(self, sense_n_per_m: float, drive_n_per_m: float) -> None:
        """Change the tip springs (f_D2, f_D3) of all beams from now on (e.g. a tuning step)."""
        self.chain.spring[:, 0] = sense_n_per_m
        self.chain.spring[:, 1] = drive_n_per_m

    # ------------------------------------------------------------------ stepping
    def hold(self, motion: BaseMotion, duration_s: float, step_s: float = 1e-3) -> list[GyroReading]:
        """Feed ``motion`` every ``step_s`` for ``duration_s`` from now; all readings (test rigs)."""
        readings: list[GyroReading] = []
        t = self.time_s
        for _ in range(int(round(duration_s / step_s))):
            t += step_s
            readings += self.update(t, motion)
        return readings

    def update(self, stamp_s: float, motion: BaseMotion) -> list[GyroReading]:
        """Hold the previous motion up to ``stamp_s``, then hold ``motion``; readings crossed."""
        return self._advance(stamp_s, motion, rows=False)

    def update_rows(self, stamp_s: float, motion: BaseMotion) -> tuple[list, list, list]:
        """:meth:`update` as plain Python values (no arrays or :class:`GyroReading` per reading):
        the per-input path of the ROS node.

        Returns
        -------
        stamps : list of float
            The readings' ``stamp_s``.
        floats : list
            Per reading ``[rate_rad_s, in_phase, quadrature, true_rate_rad_s, drive_amplitude_m,
            sense_amplitude_m]``, each a list of 3 floats (the GyroReading fields, same values).
        flags : list
            Per reading ``[drive_ready, saturated, large_deflection]``, each a list of 3 bools.
        """
        return self._advance(stamp_s, motion, rows=True)

    def _advance(self, stamp_s: float, motion: BaseMotion, rows: bool):
        """:meth:`update`'s stepping; the readings as GyroReadings, or (``rows``) as the lists of
        :meth:`update_rows`."""
        materialise = self._rows_of_segments if rows else self._readings_of_segments
        if not isinstance(motion, BaseMotion):
            raise InputError("motion must be a BaseMotion")
        stamp = float(stamp_s)
        if not math.isfinite(stamp) or stamp < self.time_s - 1e-12:
            raise InputError(f"stamp {stamp!r} is before the triad time {self.time_s!r}")
        result = None
        if stamp > self.time_s:
            chain = self.chain
            kernels = chain._kernels
            if kernels is None:
                kernels = chain._kernels = _chain_kernels(chain.use_numba)
            if kernels:
                result = materialise(self._kernel_segments(kernels, stamp))
            else:
                w, dw, f = self.beam_inputs(self.motion)
                outs, raw_t, raw_u = chain._advance_outs(stamp, w, dw, f)
                self._raw = (raw_t, raw_u)
                if outs:
                    readings = self._readings_of(outs)
                    result = self._rows_of_readings(readings) if rows else readings
        else:
            self._raw = _NO_RAW
        self.time_s = max(stamp, self.time_s)
        self.motion = motion
        self.counters["updates"] += 1
        return materialise(()) if result is None else result

    def _kernel_setup(self, kernels) -> tuple:
        """(the triad's arenas for ``kernels.triad_substep`` (TF, TI, TB: mounting, readout constants
        and state, the bias Generator's pointers), the (3, B, 3) beam-input buffer, the bias-draw
        scratch, bias draws by numpy), made on the first kernel update (after the chain's);
        ``bias.state`` and the warning state are rebound to views of the arenas."""
        setup = self._kernel
        if setup is None:
            assert _EVENTS == kernels.S_COUNTS | kernels.S_WARN
            cal = self.calibration
            ele = self.config.electronics
            bias = self.bias
            values = {kernels.T_ROT_RE: math.cos(cal.demod_phase_rad), kernels.T_ROT_IM: -math.sin(cal.demod_phase_rad),
                      kernels.T_SF: cal.scale_factor_m_per_rad_s, kernels.T_ZRO: cal.zero_rate_output_m,
                      kernels.T_LIMIT: ele.range_rad_s, kernels.T_DEFL_LIMIT: ele.small_deflection_limit,
                      kernels.T_PHI: bias.phi, kernels.T_GM_SCALE: bias.gm_scale,
                      kernels.T_WALK_SCALE: bias.walk_scale, kernels.T_BIAS_ACTIVE: float(bias.active)}
            tparams = np.zeros(kernels.N_TRIAD_PARAMS)
            for index, value in values.items():
                tparams[index] = value
            lever = np.zeros((0, 3)) if self._no_lever_arms else self.lever_arms
            triad_f = np.concatenate([np.ravel(self._rotations_t), np.ravel(lever), tparams, np.ravel(bias.state)])
            bias.state = triad_f[triad_f.size - bias.state.size:].reshape(bias.state.shape)
            bitgen = bit_generator_pointers(bias.rng).astype(np.int64)
            triad_i = np.zeros(kernels.TI_BITGEN + 3, dtype=np.int64)
            triad_i[kernels.TI_LEVER] = lever.shape[0]
            triad_i[kernels.TI_BITGEN:] = bitgen
            self._large_prev = np.array(self._large_prev, dtype=bool)
            setup = self._kernel = ((triad_f, triad_i, self._large_prev), np.zeros((3, 3, 3)),
                                    np.empty(6 * self.chain._max_instants), not bitgen[0])
        return setup

    def _kernel_segments(self, kernels, stamp: float) -> list[tuple]:
        """:meth:`update`'s stepping (``stamp`` > now) through ``kernels.triad_substep``, one call
        per sub-step: per sub-step with readings, (first ODR index, its output blocks (see
        :meth:`_new_pool`), first row, number of readings)."""
        chain = self.chain
        fused = chain._kernel_setup(kernels)
        (triad_f, triad_i, large_prev), inputs, bias_draws, numpy_bias_draws = (self._kernel
                                                                               or self._kernel_setup(kernels))
        start = chain.time_s
        total = stamp - start
        # (total <= loop period: one sub-step, as max(1, ceil(total / period - 1e-9)) says)
        n_sub = 1 if total <= self._loop_period_s else max(1, math.ceil(total / self._loop_period_s - 1e-9))
        if n_sub == 1:
            edges = (stamp,)
        else:                                   # the sub-step edges of SensorChain._advance_outs
            edges = start + total * np.arange(1, n_sub + 1) / n_sub
            edges[-1] = stamp
            edges = edges.tolist()
        motion = self.motion
        out = []
        segments = []
        raw_at = 0
        rows = chain._max_instants
        for edge in edges:
            at = self._pool_at
            pool = self._pool
            if at + rows > pool[0].shape[0]:
                pool = self._new_pool(rows)
                at = 0
            fout, bout, extra = pool
            if numpy_bias_draws:
                bias = self.bias
                if bias.active:
                    bias.rng.standard_normal(out=bias_draws[:6 * chain._grid(edge)[5]])
            if not fused[1]:                    # every engine step in numpy: it needs the beam inputs first
                inputs[0], inputs[1], inputs[2] = self.beam_inputs(motion)
            odr_index = chain.odr_index
            bits, k, n_odr = chain._kernel_step(
                kernels, kernels.triad_substep, fused, inputs, edge, raw_at,
                (motion.velocity, motion.acceleration, motion.angular_velocity, motion.angular_acceleration,
                 motion.gravity, triad_f, triad_i, large_prev, bias_draws, fout, bout, extra, at))
            segments.append((raw_at, k))
            raw_at += k * (1 + 2 * chain.count)       # times (K,), measured (B, K, 2)
            if not n_odr:
                continue
            self._pool_at = at + n_odr
            self.counters["readings"] += n_odr
            if bits & _EVENTS:
                self._kernel_events(kernels, bits, triad_i[kernels.TI_INCR:kernels.TI_INCR + 4],
                                    extra[at:at + n_odr])
            out.append((odr_index, pool, at, n_odr))
        self._raw = None                        # made from the chain's raw scratch when asked for
        self._raw_segments = segments
        return out

    def _readings_of_segments(self, segments) -> list[GyroReading]:
        """GyroReadings of :meth:`_kernel_segments`' blocks: each field its own (3,) row of the
        blocks (written once, by the kernel)."""
        readings: list[GyroReading] = []
        origin, period = self.chain.origin_s, self.chain.odr_period_s
        new = object.__new__
        set_dict = object.__setattr__
        for odr_index, (fout, bout, _), at, n_odr in segments:
            floats = list(fout[at:at + n_odr].reshape(-1, 3))
            flags = list(bout[at:at + n_odr].reshape(-1, 3))
            for r in range(n_odr):
                rate, in_phase, quad, true_rate, drive_amp, sense_amp = floats[6 * r:6 * r + 6]
                ready, saturated, large = flags[3 * r:3 * r + 3]
                reading = new(GyroReading)          # frozen dataclass: its fields set directly
                set_dict(reading, "__dict__", {
                    "stamp_s": origin + (odr_index + r) * period,     # the kernel's stamp (same operations)
                    "rate_rad_s": rate, "in_phase": in_phase, "quadrature": quad,
                    "true_rate_rad_s": true_rate, "drive_amplitude_m": drive_amp, "sense_amplitude_m": sense_amp,
                    "drive_ready": ready, "saturated": saturated, "large_deflection": large})
                readings.append(reading)
        return readings

    def _rows_of_segments(self, segments) -> tuple[list, list, list]:
        """:meth:`update_rows`' lists of :meth:`_kernel_segments`' blocks."""
        if len(segments) == 1:                 # the usual case: one sub-step
            ((odr_index, (fout, bout, _), at, n_odr),) = segments
            chain = self.chain
            return ([chain.origin_s + (odr_index + r) * chain.odr_period_s for r in range(n_odr)],
                    fout[at:at + n_odr].tolist(), bout[at:at + n_odr].tolist())
        stamps: list = []
        floats: list = []
        flags: list = []
        for segment in segments:
            s, f, b = self._rows_of_segments((segment,))
            stamps += s
            floats += f
            flags += b
        return stamps, floats, flags

    @staticmethod
    def _rows_of_readings(readings: list[GyroReading]) -> tuple[list, list, list]:
        """:meth:`update_rows`' lists of GyroReadings (the numpy path)."""
        return ([r.stamp_s for r in readings],
                [[np.asarray(v, dtype=float).tolist() for v in (
                    r.rate_rad_s, r.in_phase, r.quadrature, r.true_rate_rad_s, r.drive_amplitude_m,
                    r.sense_amplitude_m)] for r in readings],
                [[np.asarray(v, dtype=bool).tolist() for v in (r.drive_ready, r.saturated, r.large_deflection)]
                 for r in readings])

    def _new_pool(self, rows: int) -> tuple:
        """Output blocks for the next ``_POOL`` (at least ``rows``) readings of the kernel path:
        (R, 6, 3) float fields, (R, 3, 3) flags, (R, 5) extra (see kernels.X_*)."""
        size = max(rows, _POOL)
        pool = self._pool = (np.empty((size, 6, 3)), np.empty((size, 3, 3), dtype=bool), np.empty((size, 5)))
        return pool

    def _kernel_events(self, kernels, result: int, incr: np.ndarray, extra: np.ndarray) -> None:
        """The rarer outcomes of a ``triad_substep``: counts (saturation, ADC clips, large
        deflections, drive not ready) and large-deflection warnings."""
        counters = self.counters
        if result & kernels.S_COUNTS:
            saturations, clips, large, not_ready = incr.tolist()
            counters["saturations"] += saturations
            counters["adc_clips"] += clips
            counters["large_deflections"] += large
            counters["drive_not_ready"] += not_ready
        if result & kernels.S_WARN:
            limit = self.config.electronics.small_deflection_limit
            for row in extra:
                if row[kernels.X_WARN]:
                    warnings.warn(f"tip deflection {row[kernels.X_DEFL:kernels.X_DEFL + 3].max():.3g} L exceeds "
                                  f"the small-deflection limit {limit} L (linear beam model)",
                                  LargeDeflectionWarning, stacklevel=5)

    def _readings(self, out) -> list[GyroReading]:
        """Readings of a :class:`ChainOutput` (arrays over ODR instants)."""
        return self._readings_of([(out.stamps[i], out.z_rel[i], out.drive_amplitude[i], out.sense_amplitude[i],
                                   out.ready[i], out.adc_clipped[i], out.max_deflection[i])
                                  for i in range(len(out.stamps))])

    def _readings_of(self, outs) -> list[GyroReading]:
        """Readings of the per-instant tuples of :meth:`SensorChain._advance_outs`."""
        readings = []
        cal = self.calibration
        limit = self.config.electronics.range_rad_s
        true_rate = self.motion.angular_velocity
        defl_limit = self.config.electronics.small_deflection_limit
        # Calibration.rate_rad_s, inlined (same operations)
        rotation = complex(math.cos(cal.demod_phase_rad), -math.sin(cal.demod_phase_rad))
        sf = cal.scale_factor_m_per_rad_s
        zro = cal.zero_rate_output_m
        counters = self.counters
        new = object.__new__
        for stamp, z_rel, drive_amp, sense_amp, ready, adc_clipped, max_defl in outs:
            z = z_rel * rotation
            real = z.real
            rate = (real - zro) / sf
            in_phase = real / sf
            quad = z.imag / sf
            rate = rate + self.bias.next()
            rate_list = rate.tolist()
            clip_list = adc_clipped.tolist()
            sat_list = [abs(r) > limit or c for r, c in zip(rate_list, clip_list)]
            saturated = np.array(sat_list)
            if any(abs(r) > limit for r in rate_list):
                rate = np.clip(rate, -limit, limit)
            large_list = [d > defl_limit for d in max_defl.tolist()]
            large = np.array(large_list)
            if any(large_list) and any(a and not p for a, p in zip(large_list, self._large_prev.tolist())):
                warnings.warn(f"tip deflection {max_defl.max():.3g} L exceeds the "
                              f"small-deflection limit {defl_limit} L (linear beam model)",
                              LargeDeflectionWarning, stacklevel=4)
            self._large_prev = large
            counters["readings"] += 1
            counters["saturations"] += sum(sat_list)
            counters["adc_clips"] += sum(clip_list)
            counters["large_deflections"] += sum(large_list)
            counters["drive_not_ready"] += len(ready) - sum(ready.tolist())
            reading = new(GyroReading)          # frozen dataclass: fill its fields directly
            reading.__dict__.update(
                stamp_s=float(stamp), rate_rad_s=rate, in_phase=in_phase, quadrature=quad,
                true_rate_rad_s=true_rate.copy(), drive_amplitude_m=drive_amp.copy(),
                sense_amplitude_m=sense_amp.copy(), drive_ready=ready.copy(),
                saturated=saturated, large_deflection=large)
            readings.append(reading)
        return readings

    def raw_tips(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Raw measured (t [s], u2 [m], u3 [m]) samples of the last update, one tuple per axis."""
        if self._raw is None:                   # kernel path: copied out of the chain's raw scratch
            raw = self.chain._raw_scratch
            b = self.chain.count
            self._raw = (np.concatenate([raw[at:at + k] for at, k in self._raw_segments]),
                         np.concatenate([raw[at + k:at + k * (1 + 2 * b)].reshape(b, k, 2)
                                         for at, k in self._raw_segments], axis=1))
        t, u = self._raw
        return [(t, u[k, :, 0], u[k, :, 1]) for k in range(3)]

    @property
    def drive_ready(self) -> np.ndarray:
        """Current drive_ready flags (3,)."""
        return self.chain.ready.copy()

    def arw_deg_sqrt_h(self) -> np.ndarray:
        """Predicted ARW from the white rate noise density [deg/sqrt(h)]."""
        return self.rate_noise_density_rad_s_sqrt_hz / math.sqrt(2) / (math.pi / 180) * 60


__all__ = ["GyroTriad", "GyroReading", "BiasModel", "LargeDeflectionWarning",
           "thermomechanical_rate_psd", "gauss_markov_sigma_rad_s", "arw_to_rad_sqrt_s",
           "white_rate_psds", "rate_noise_transfers", "small_signal_gain", "white_rate_variance_rad2_s2",
           "rate_noise_correlation_time_s"]
