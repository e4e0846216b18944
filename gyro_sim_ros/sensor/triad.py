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

On the ``"numba"`` backend one ``update`` sub-step is one kernel call
(``_triad_kernel.py``: the beam inputs above, the chain's sub-step, the readings); on
``"numpy"`` the chain's reference sub-step and :meth:`GyroTriad._readings_of` here.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from gyro_sim_ros.errors import InputError, ParameterError
from gyro_sim_ros.physics.motion import BaseMotion, MotionBlock
from gyro_sim_ros.sensor._block_kernel import TriadBlock
from gyro_sim_ros.sensor._triad_kernel import TriadKernel
from gyro_sim_ros.sensor.bias import BiasModel, gauss_markov_sigma_rad_s
from gyro_sim_ros.sensor.calibration import Calibration, calibrate
from gyro_sim_ros.sensor.chain import SensorChain
from gyro_sim_ros.sensor.config import SensorConfig
from gyro_sim_ros.sensor.rate_noise import white_rate_psds, white_rate_variance_rad2_s2
from gyro_sim_ros.sensor.readings import GyroReading, LargeDeflectionWarning, large_deflection_message, rows_of_readings

_NO_RAW = (np.zeros(0), np.zeros((3, 0, 2)))


def block_stamps(stamps_s, motions: MotionBlock) -> tuple[np.ndarray, int]:
    """Return (the stamps as a float array (N,), N) of an ``update_block`` call; InputError on a mismatch."""
    if not isinstance(motions, MotionBlock):
        raise InputError("motions must be a MotionBlock")
    try:
        stamps = np.array(stamps_s, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InputError("stamps_s must be an array of N real numbers") from exc
    if np.ndim(stamps_s) != 1 or stamps.shape[0] != len(motions):
        raise InputError(f"stamps_s must have one entry per motion ({len(motions)}), got shape {np.shape(stamps_s)}")
    return stamps, stamps.shape[0]


def _cross_matrix(v: np.ndarray) -> np.ndarray:
    """[v]x: the matrix of v x (.)."""
    x, y, z = v.tolist()
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


class GyroTriad:
    """Emulated three-axis vibrating-beam gyroscope (see module docstring and docs/SENSOR.md).

    Parameters
    ----------
    config : SensorConfig
    seed : int
        Seed of every random process (bit-for-bit reproducible for a given seed, backend
        and the same sequence of update calls).
    start_time_s : float
        Power-on time; the drive starts from rest (start-up transient emulated).
    calibration : Calibration or None
        Factory calibration; None runs :func:`calibrate` (cached per config and backend).
    backend : {"numba", "numpy"} or None
        How the triad steps (``SensorChain``); None: the process-wide default.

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
                 calibration: Calibration | None = None, backend: str | None = None) -> None:
        config = SensorConfig() if config is None else config
        if calibration is None:
            calibration = calibrate(config, backend=backend)
        elif not calibration.matches(config):
            raise ParameterError("calibration was made for a different device/drive/electronics config")
        self.config = config
        self.calibration = calibration
        chain_seq, bias_seq = np.random.SeedSequence(seed).spawn(2)
        self.chain = SensorChain(config, 3, np.random.default_rng(chain_seq), start_time_s, backend=backend)
        self.backend = self.chain.backend
        self.bias = BiasModel(config, np.random.default_rng(bias_seq))
        self.rotations = config.mounting.rotations()
        self.lever_arms = np.array(config.mounting.lever_arm_m)
        self.rotations_t = np.ascontiguousarray(np.transpose(self.rotations, (0, 2, 1)))
        self.no_lever_arms = not np.any(self.lever_arms)
        self.motion = BaseMotion()
        self.time_s = float(start_time_s)
        self.output_rate_hz = config.electronics.output_rate_hz
        self.loop_period_s = config.drive.loop_period_s
        self.counters = {"updates": 0, "readings": 0, "saturations": 0, "adc_clips": 0,
                         "large_deflections": 0, "drive_not_ready": 0}
        self.large_prev = np.zeros(3, bool)          # large_deflection of the last reading (warn on entering)
        self._raw = _NO_RAW                          # (t (K,), measured (3, K, 2)) of the last update
        self._kernel = TriadKernel(self) if self.backend == "numba" else None
        self._block = TriadBlock(self) if self.backend == "numba" else None
        psds = white_rate_psds(config, calibration.scale_factor_m_per_rad_s)
        self.rate_noise_density_rad_s_sqrt_hz = np.full(3, math.sqrt(sum(psds)))
        self.rate_variance_rad2_s2 = np.full(3, white_rate_variance_rad2_s2(
            config, calibration.scale_factor_m_per_rad_s, calibration.drive_frequency_rad_s, psds=psds)
            + gauss_markov_sigma_rad_s(config) ** 2)

    def __getstate__(self) -> dict:
        """Pickle / deepcopy with the last update's raw samples taken out of the kernels' scratch."""
        if self._raw is None:
            self._raw = self._kernel.raw()
        return dict(self.__dict__)

    @property
    def kernel_path(self) -> TriadKernel | None:
        """The numba stepping of this triad (``_triad_kernel.TriadKernel``), None on the numpy backend."""
        return self._kernel

    # ------------------------------------------------------------------ inputs
    def beam_inputs(self, motion: BaseMotion) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(omega_k, omega_dot_k, f_k) of the three beams (3, 3) for an IMU-frame motion."""
        w, dw = motion.angular_velocity, motion.angular_acceleration
        rt = self.rotations_t                                        # R_k^T
        if self.no_lever_arms:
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
        """Do :meth:`update`, the readings as plain Python values (the ROS node's call).

        No arrays or :class:`GyroReading` per reading.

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

    def update_block(self, stamps_s, motions: MotionBlock) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Do ``update_rows(stamps_s[i], motions.motion(i))`` for i = 0..N-1, in one call.

        The same readings, bit for bit, the same state afterwards and the same errors (an
        invalid input raises after the inputs before it were stepped, as the loop would).

        Parameters
        ----------
        stamps_s : array_like (N,)
            Input stamps [s].
        motions : MotionBlock
            The N motions.

        Returns
        -------
        stamps : ndarray (R,)
            The readings' ``stamp_s`` [s].
        floats : ndarray (R, 6, 3)
            The rows of ``update_rows``' floats (rate, in-phase, quadrature, true rate, drive
            and sense amplitude).
        flags : ndarray (R, 3, 3) bool
            drive_ready, saturated, large_deflection.
        ends : ndarray (N,) int64
            Readings made by inputs 0..i (input i made readings ``ends[i-1]:ends[i]``).
        """
        stamps, count = block_stamps(stamps_s, motions)
        block = self._block
        if block is None or not block.ready():
            return self._block_loop(stamps, motions, count)
        return block.run(stamps, motions)

    def book_raw_segments(self, segments: list[tuple[int, int]] | None) -> None:
        """Make the last update's raw samples those of ``segments`` (raw_at, K) in the raw scratch, or none."""
        if segments is None:
            self._raw = _NO_RAW
        else:
            self._kernel.raw_segments = segments
            self._raw = None                    # made from the chain's raw scratch when asked for

    def _block_loop(self, stamps: np.ndarray, motions: MotionBlock, count: int):
        """Do :meth:`update_block` as a loop of :meth:`update_rows` (the numpy backend's way)."""
        out_stamps: list = []
        out_floats: list = []
        out_flags: list = []
        ends = np.zeros(count, dtype=np.int64)
        for i, stamp in enumerate(stamps.tolist()):
            s, f, b = self.update_rows(stamp, motions.motion(i))
            out_stamps += s
            out_floats += f
            out_flags += b
            ends[i] = len(out_stamps)
        return (np.array(out_stamps, dtype=float), np.array(out_floats, dtype=float).reshape(-1, 6, 3),
                np.array(out_flags, dtype=bool).reshape(-1, 3, 3), ends)

    def _advance(self, stamp_s: float, motion: BaseMotion, rows: bool):
        """Do :meth:`update`'s stepping.

        Returns the readings as GyroReadings, or (``rows``) as the lists of :meth:`update_rows`.
        """
        if not isinstance(motion, BaseMotion):
            raise InputError("motion must be a BaseMotion")
        stamp = float(stamp_s)
        if not math.isfinite(stamp) or stamp < self.time_s - 1e-12:
            raise InputError(f"stamp {stamp!r} is before the triad time {self.time_s!r}")
        result = None
        if stamp > self.time_s:
            if self._kernel is not None:
                kernel = self._kernel
                segments = kernel.segments(stamp)
                self._raw = None                # made from the chain's raw scratch when asked for
                if segments:
                    result = kernel.rows(segments) if rows else kernel.readings(segments)
            else:
                w, dw, f = self.beam_inputs(self.motion)
                outs, raw_t, raw_u = self.chain.advance_outs(stamp, w, dw, f)
                self._raw = (raw_t, raw_u)
                if outs:
                    readings = self._readings_of(outs)
                    result = rows_of_readings(readings) if rows else readings
        else:
            self._raw = _NO_RAW
        self.time_s = max(stamp, self.time_s)
        self.motion = motion
        self.counters["updates"] += 1
        if result is None:
            return ([], [], []) if rows else []
        return result

    def _readings_of(self, outs) -> list[GyroReading]:
        """Return the readings of the per-instant tuples of :meth:`SensorChain.advance_outs` (numpy)."""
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
            sat_list = [abs(r) > limit or c for r, c in zip(rate_list, clip_list, strict=True)]
            saturated = np.array(sat_list)
            if any(abs(r) > limit for r in rate_list):
                rate = np.clip(rate, -limit, limit)
            large_list = [d > defl_limit for d in max_defl.tolist()]
            large = np.array(large_list)
            if any(large_list) and any(a and not p for a, p in zip(large_list, self.large_prev.tolist(), strict=True)):
                warnings.warn(large_deflection_message(max_defl.max(), defl_limit), LargeDeflectionWarning,
                              stacklevel=4)
            self.large_prev = large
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

    def raw_pickoff(self) -> tuple[np.ndarray, np.ndarray]:
        """Raw measured samples of the last update: times t (K,) [s] and (u2, u3) (3, K, 2) [m].

        ``u[axis, k]`` is the (sense, drive) pick-off of that axis at ``t[k]``; the same samples as
        :meth:`raw_tips`, as two arrays (the node's raw capture copies them in two operations).
        """
        if self._raw is None:                   # kernel path: copied out of the chain's raw scratch
            self._raw = self._kernel.raw()
        return self._raw

    def raw_tips(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Raw measured (t [s], u2 [m], u3 [m]) samples of the last update, one tuple per axis."""
        t, u = self.raw_pickoff()
        return [(t, u[k, :, 0], u[k, :, 1]) for k in range(3)]

    @property
    def drive_ready(self) -> np.ndarray:
        """Current drive_ready flags (3,)."""
        return self.chain.ready.copy()

    def arw_deg_sqrt_h(self) -> np.ndarray:
        """Predicted ARW from the white rate noise density [deg/sqrt(h)]."""
        return self.rate_noise_density_rad_s_sqrt_hz / math.sqrt(2) / (math.pi / 180) * 60


__all__ = ["GyroTriad", "GyroReading", "LargeDeflectionWarning"]
