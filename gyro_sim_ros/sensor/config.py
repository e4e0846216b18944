"""Configuration of the emulated gyroscope triad (frozen dataclasses, SI units inside).

Datasheet quantities are given in datasheet units where that is what an engineer
reads off a datasheet (deg/h, deg/sqrt(h), deg/s); the ``*_rad_s`` properties
convert them. Everything else is SI. See docs/SENSOR.md for the derivations.

Conventions
-----------
* Noise densities are ONE-SIDED (power per hertz over 0..inf). A white rate noise
  of one-sided density d [rad/s/sqrt(Hz)] has the Allan coefficient (angle random
  walk) N = d / sqrt(2) [rad/sqrt(s)], and ARW [deg/sqrt(h)] = N * (180/pi) * 60.
* The beam of axis k lies along IMU axis k (a1); the cyclic choice
  (a1, a2, a3) = (x, y, z), (y, z, x), (z, x, y) keeps each beam frame right-handed.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from gyro_sim_ros.errors import ParameterError
from gyro_sim_ros.physics.damping import ModalDamping
from gyro_sim_ros.physics.modes import exact_basis, natural_frequencies_rad_s
from gyro_sim_ros.physics.parameters import TABLE3, BeamParameters

DEG = math.pi / 180.0
#: Boltzmann constant [J/K]
K_BOLTZMANN = 1.380649e-23


def arw_to_rad_sqrt_s(arw_deg_sqrt_h: float) -> float:
    """Angle random walk deg/sqrt(h) -> rad/sqrt(s) (the Allan coefficient N)."""
    return arw_deg_sqrt_h * DEG / 60.0


def rad_sqrt_s_to_arw(n_rad_sqrt_s: float) -> float:
    """Allan coefficient N [rad/sqrt(s)] -> deg/sqrt(h)."""
    return n_rad_sqrt_s / DEG * 60.0


def deg_h_to_rad_s(value_deg_h: float) -> float:
    """deg/h -> rad/s."""
    return value_deg_h * DEG / 3600.0


def rad_s_to_deg_h(value_rad_s: float) -> float:
    """rad/s -> deg/h."""
    return value_rad_s / DEG * 3600.0


def _check_positive(obj: object, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ParameterError(f"{type(obj).__name__}.{name} must be a finite number > 0, got {value!r}")


def _check_non_negative(obj: object, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
            raise ParameterError(f"{type(obj).__name__}.{name} must be a finite number >= 0, got {value!r}")


@dataclass(frozen=True)
class DeviceConfig:
    """The mechanical element: one beam of the paper (Table 3) with damping and a mode split.

    Attributes
    ----------
    beam : BeamParameters
        Geometry and material; ``i22_m4`` sets the drive (u3, a3) stiffness. The
        sense (u2, a2) second moment ``i33_m4`` is replaced according to
        ``frequency_split_hz`` / ``i33_over_i22`` (see :attr:`params`).
    quality_factor_drive, quality_factor_sense : float
        Q of the u3 (drive) and u2 (sense) modes; zeta = 1/(2Q).
    frequency_split_hz : float
        f_sense - f_drive of the first modes [Hz] (0 = mode-matched). It sets
        I33 = I22 (1 + split/f_drive)^2. Default 300 Hz (sense above drive, ~2.9 %):
        a mode-split device with ~100 Hz rate bandwidth and a wide linear range.
    i33_over_i22 : float or None
        If given, overrides ``frequency_split_hz`` with this ratio directly.
    n_modes : int
        Assumed modes per bending direction in the engine (2: first mode + one
        higher mode, 685 krad/s, for the quasi-static compliance).
    temperature_k : float
        Temperature of the thermomechanical (Brownian) noise [K].
    drive_spring_n_per_m, sense_spring_n_per_m : float
        Electrostatic springs f_D3, f_D2 at the tip [N/m] (positive softens;
        Eq. 17). A drive spring detunes the drive resonance, which the PLL tracks.
    """

    beam: BeamParameters = TABLE3
    quality_factor_drive: float = 1000.0
    quality_factor_sense: float = 1000.0
    frequency_split_hz: float = 300.0
    i33_over_i22: float | None = None
    n_modes: int = 2
    temperature_k: float = 300.0
    drive_spring_n_per_m: float = 0.0
    sense_spring_n_per_m: float = 0.0

    def __post_init__(self) -> None:
        _check_positive(self, "quality_factor_drive", "quality_factor_sense", "temperature_k")
        if not isinstance(self.n_modes, int) or self.n_modes < 1:
            raise ParameterError(f"DeviceConfig.n_modes must be an int >= 1, got {self.n_modes!r}")
        if self.i33_over_i22 is not None:
            _check_positive(self, "i33_over_i22")
        if not math.isfinite(self.frequency_split_hz):
            raise ParameterError("DeviceConfig.frequency_split_hz must be finite")

    @property
    def drive_design_frequency_rad_s(self) -> float:
        """First u3 natural frequency of ``beam`` (no springs) [rad/s]."""
        return float(natural_frequencies_rad_s(self.beam, 1, direction=3)[0])

    @property
    def params(self) -> BeamParameters:
        """The simulated beam: ``beam`` with I33 set by the mode split."""
        ratio = self.i33_over_i22
        if ratio is None:
            f_drive = self.drive_design_frequency_rad_s / (2 * math.pi)
            ratio = ((f_drive + self.frequency_split_hz) / f_drive) ** 2
        return self.beam.replace(i33_m4=self.beam.i22_m4 * ratio)

    @property
    def damping(self) -> ModalDamping:
        """Modal damping of the engine model."""
        return ModalDamping(self.quality_factor_sense, self.quality_factor_drive)

    def modal_tip(self) -> tuple[float, float]:
        """(m_eff, phi1(L)): tip-referred effective mass of mode 1 [kg] and its tip shape value."""
        basis = exact_basis(self.params, 1)
        phi = float(basis.tip_shape[0])
        return float(basis.mass[0, 0]) / phi**2, phi

    def natural_frequencies_rad_s(self) -> tuple[float, float]:
        """(omega_drive, omega_sense) of the first modes, springs included [rad/s]."""
        m_eff, _ = self.modal_tip()
        w3 = float(natural_frequencies_rad_s(self.params, 1, 3)[0])
        w2 = float(natural_frequencies_rad_s(self.params, 1, 2)[0])
        w3 = math.sqrt(max(w3**2 - self.drive_spring_n_per_m / m_eff, 0.0))
        w2 = math.sqrt(max(w2**2 - self.sense_spring_n_per_m / m_eff, 0.0))
        return w3, w2

    def tip_damping_n_s_m(self) -> tuple[float, float]:
        """Tip-referred damping coefficients (c_drive, c_sense) = m_eff omega / Q [N s/m]."""
        m_eff, _ = self.modal_tip()
        w3, w2 = self.natural_frequencies_rad_s()
        return m_eff * w3 / self.quality_factor_drive, m_eff * w2 / self.quality_factor_sense


@dataclass(frozen=True)
class DriveConfig:
    """Drive electronics: open loop (the paper's) or closed loop (AGC + PLL).

    Attributes
    ----------
    mode : str
        ``"closed_loop"`` (default) or ``"open_loop"`` (fixed force, fixed frequency).
    amplitude_setpoint_m : float
        u3 tip amplitude set-point [m]; 2 um = 0.5 % of L for Table 3.
    nominal_frequency_rad_s : float or None
        Drive (NCO) start frequency = open-loop frequency; None = the first u3
        resonance of the design (:attr:`DeviceConfig.drive_design_frequency_rad_s`).
    open_loop_force_n : float or None
        Open-loop force amplitude [N]; None = the force that gives the set-point
        at the design resonance, F = A m_eff omega^2 / Q.
    agc_bandwidth_hz, pll_bandwidth_hz : float
        Unity-gain frequencies of the amplitude and phase loops (PI zeros cancel
        the drive envelope pole 2Q/omega0, so each loop is an integrator).
    max_force_factor : float
        Force limit of the AGC as a multiple of the nominal force (start-up kick).
    pull_range : float
        Largest relative frequency excursion of the PLL from nominal.
    detector_bandwidth_hz : float
        Cut-off of the 2nd-order low-pass on the drive I/Q detectors.
    loop_period_s : float
        Largest engine sub-step = loop update period [s] (update() splits longer
        intervals); 1 ms = 1 kHz, >30x the loop bandwidths.
    ready_amplitude_tolerance, ready_phase_tolerance_rad, ready_count : float, float, int
        drive_ready when |A/A_set - 1| < tol and |phase error| < tol for
        ``ready_count`` consecutive loop updates.
    """

    mode: str = "closed_loop"
    amplitude_setpoint_m: float = 2e-6
    nominal_frequency_rad_s: float | None = None
    open_loop_force_n: float | None = None
    agc_bandwidth_hz: float = 10.0
    pll_bandwidth_hz: float = 20.0
    max_force_factor: float = 4.0
    pull_range: float = 0.05
    detector_bandwidth_hz: float = 200.0
    loop_period_s: float = 1e-3
    ready_amplitude_tolerance: float = 0.01
    ready_phase_tolerance_rad: float = 0.01
    ready_count: int = 20

    def __post_init__(self) -> None:
        if self.mode not in ("closed_loop", "open_loop"):
            raise ParameterError(f"DriveConfig.mode must be 'closed_loop' or 'open_loop', got {self.mode!r}")
        _check_positive(self, "amplitude_setpoint_m", "agc_bandwidth_hz", "pll_bandwidth_hz",
                        "max_force_factor", "pull_range", "detector_bandwidth_hz", "loop_period_s",
                        "ready_amplitude_tolerance", "ready_phase_tolerance_rad")
        if self.nominal_frequency_rad_s is not None:
            _check_positive(self, "nominal_frequency_rad_s")
        if self.open_loop_force_n is not None:
            _check_positive(self, "open_loop_force_n")
        if not isinstance(self.ready_count, int) or self.ready_count < 1:
            raise ParameterError("DriveConfig.ready_count must be an int >= 1")


@dataclass(frozen=True)
class ElectronicsConfig:
    """Pick-off, ADC, demodulator, filter and output stage.

    Attributes
    ----------
    samples_per_period : int
        Raw pick-off samples per nominal drive period (uniform grid); >= 4.
    lpf_bandwidth_hz : float
        Cut-off of the Butterworth low-pass after the sense demodulator [Hz].
        100 Hz: above the wanted rate bandwidth, below the 300 Hz split
        resonance of the rate response, -28 dB at the 500 Hz Nyquist of a 1 kHz ODR.
    lpf_order : int
        Butterworth order (2).
    output_rate_hz : float
        Output data rate (ODR) [Hz].
    sense_adc_full_scale_m, drive_adc_full_scale_m : float
        ADC input ranges of the u2 and u3 tip pick-offs, +-FS [m] (clip beyond).
    adc_bits : int or None
        ADC resolution (LSB = 2 FS / 2^bits); None = ideal (no quantisation).
    range_deg_s : float
        Measurement range +- [deg/s]; outputs saturate (clip) beyond.
    small_deflection_limit : float
        |u| / L above which a sample is flagged ``large_deflection`` (5 %).
    """

    samples_per_period: int = 8
    lpf_bandwidth_hz: float = 100.0
    lpf_order: int = 2
    output_rate_hz: float = 1000.0
    sense_adc_full_scale_m: float = 0.25e-6
    drive_adc_full_scale_m: float = 5e-6
    adc_bits: int | None = 16
    range_deg_s: float = 2000.0
    small_deflection_limit: float = 0.05

    def __post_init__(self) -> None:
        if not isinstance(self.samples_per_period, int) or self.samples_per_period < 4:
            raise ParameterError("ElectronicsConfig.samples_per_period must be an int >= 4")
        if not isinstance(self.lpf_order, int) or not 1 <= self.lpf_order <= 8:
            raise ParameterError("ElectronicsConfig.lpf_order must be an int in 1..8")
        if self.adc_bits is not None and (not isinstance(self.adc_bits, int) or not 2 <= self.adc_bits <= 32):
            raise ParameterError("ElectronicsConfig.adc_bits must be None or an int in 2..32")
        _check_positive(self, "lpf_bandwidth_hz", "output_rate_hz", "sense_adc_full_scale_m",
                        "drive_adc_full_scale_m", "range_deg_s", "small_deflection_limit")

    @property
    def range_rad_s(self) -> float:
        """Measurement range [rad/s]."""
        return self.range_deg_s * DEG

    @property
    def lpf_noise_bandwidth_hz(self) -> float:
        """Equivalent noise bandwidth of the Butterworth low-pass, f_c (pi/2n)/sin(pi/2n) [Hz]."""
        x = math.pi / (2 * self.lpf_order)
        return self.lpf_bandwidth_hz * x / math.sin(x)


@dataclass(frozen=True)
class NoiseConfig:
    """Noise and bias errors (all seedable; off = 0 / False).

    Attributes
    ----------
    thermomechanical : bool
        Brownian tip force on each beam, one-sided PSD 4 k_B T c (c = m_eff omega/Q,
        the tip-referred modal damping). Gives the physical ARW floor.
    pickoff_noise_m_sqrt_hz : float
        One-sided white noise density of the displacement reading [m/sqrt(Hz)],
        both pick-offs.
    turn_on_bias_deg_h : float
        1-sigma run-to-run (turn-on) bias, constant over a run [deg/h].
    bias_instability_deg_h : float
        Bias instability B [deg/h]: the flicker floor of the Allan deviation,
        sigma_A,min = 0.664 B, emulated by a first-order Gauss-Markov process of
        correlation time ``bias_correlation_time_s`` whose Allan peak equals 0.664 B.
    bias_correlation_time_s : float
        Gauss-Markov correlation time [s] (Allan peak at ~1.89 times this).
    rate_random_walk_deg_h_sqrt_h : float
        Rate random walk K [deg/h/sqrt(h)] (Allan slope +1/2: sigma_A = K sqrt(tau/3)).
    """

    thermomechanical: bool = True
    pickoff_noise_m_sqrt_hz: float = 1e-14
    turn_on_bias_deg_h: float = 20.0
    bias_instability_deg_h: float = 10.0
    bias_correlation_time_s: float = 100.0
    rate_random_walk_deg_h_sqrt_h: float = 0.0

    def __post_init__(self) -> None:
        _check_non_negative(self, "pickoff_noise_m_sqrt_hz", "turn_on_bias_deg_h",
                            "bias_instability_deg_h", "rate_random_walk_deg_h_sqrt_h")
        _check_positive(self, "bias_correlation_time_s")

    @classmethod
    def none(cls) -> "NoiseConfig":
        """Every noise and bias term off (deterministic, noise-free device)."""
        return cls(thermomechanical=False, pickoff_noise_m_sqrt_hz=0.0, turn_on_bias_deg_h=0.0,
                   bias_instability_deg_h=0.0, rate_random_walk_deg_h_sqrt_h=0.0)


def _identity3() -> tuple:
    return ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


@dataclass(frozen=True)
class MountingConfig:
    """Mounting of the three beams in the IMU frame.

    Attributes
    ----------
    misalignment_rad : tuple (3, 3)
        Small rotation vector of each beam's frame about the IMU axes [rad]
        (row k: beam k). Zero = the nominal cyclic frames.
    lever_arm_m : tuple (3, 3)
        Position of each beam root in the IMU frame [m] (row k: beam k).
    """

    misalignment_rad: tuple = ((0.0, 0.0, 0.0),) * 3
    lever_arm_m: tuple = ((0.0, 0.0, 0.0),) * 3

    def __post_init__(self) -> None:
        for name in ("misalignment_rad", "lever_arm_m"):
            array = np.array(getattr(self, name), dtype=float)
            if array.shape != (3, 3) or not np.all(np.isfinite(array)):
                raise ParameterError(f"MountingConfig.{name} must be 3x3 finite numbers")
            object.__setattr__(self, name, tuple(tuple(float(v) for v in row) for row in array))

    def rotations(self) -> np.ndarray:
        """R_k (3, 3, 3): columns are a1, a2, a3 of beam k in IMU components."""
        from scipy.spatial.transform import Rotation
        nominal = np.array([np.eye(3)[:, [k, (k + 1) % 3, (k + 2) % 3]] for k in range(3)])
        tilt = Rotation.from_rotvec(np.array(self.misalignment_rad)).as_matrix()
        return np.einsum("kij,kjl->kil", tilt, nominal)


@dataclass(frozen=True)
class SensorConfig:
    """The whole emulated triad: device, drive, electronics, noise, mounting."""

    device: DeviceConfig = field(default_factory=DeviceConfig)
    drive: DriveConfig = field(default_factory=DriveConfig)
    electronics: ElectronicsConfig = field(default_factory=ElectronicsConfig)
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    mounting: MountingConfig = field(default_factory=MountingConfig)

    @classmethod
    def preset(cls, name: str = "table3") -> "SensorConfig":
        """Return a named preset.

        ``table3`` (default device), ``table3_matched`` (mode-matched, no split),
        ``table3_ideal`` (table3 without any noise or bias).
        """
        if name == "table3":
            return cls()
        if name == "table3_matched":
            return cls(device=DeviceConfig(frequency_split_hz=0.0))
        if name == "table3_ideal":
            return cls(noise=NoiseConfig.none())
        raise ParameterError(f"unknown sensor preset {name!r}; choose table3, table3_matched, table3_ideal")

    def replace(self, **changes: object) -> "SensorConfig":
        """Copy with sub-configs replaced."""
        return dataclasses.replace(self, **changes)

    def calibration_key(self) -> tuple:
        """Return what a calibration depends on (device, drive, electronics; not noise or mounting)."""
        return (self.device, self.drive, self.electronics)

    @property
    def nominal_drive_frequency_rad_s(self) -> float:
        """The NCO start (and open-loop) frequency [rad/s]."""
        if self.drive.nominal_frequency_rad_s is not None:
            return self.drive.nominal_frequency_rad_s
        return self.device.drive_design_frequency_rad_s

    @property
    def nominal_drive_force_n(self) -> float:
        """Force amplitude giving the set-point amplitude at the design resonance [N]."""
        m_eff, _ = self.device.modal_tip()
        w0 = self.device.drive_design_frequency_rad_s
        return self.drive.amplitude_setpoint_m * m_eff * w0**2 / self.device.quality_factor_drive

    @property
    def raw_sample_rate_hz(self) -> float:
        """Raw pick-off sample rate = samples_per_period x nominal drive frequency [Hz]."""
        return self.electronics.samples_per_period * self.nominal_drive_frequency_rad_s / (2 * math.pi)

    def check_sampling(self) -> None:
        """Raise ParameterError unless the electronics fit the raw sampling the drive frequency sets.

        The raw rate is ``samples_per_period`` x the drive frequency: the sense and drive
        low-passes must lie below its Nyquist frequency (a digital Butterworth filter needs it)
        and the output data rate must not exceed it (a reading comes from raw samples). Each
        field is valid alone, so only the whole configuration can say this (a 1e9 Hz ODR or a
        beam so long that it resonates at a few Hz would otherwise hang or crash the chain).
        """
        raw_hz = self.raw_sample_rate_hz
        where = (f"the raw sample rate (samples_per_period {self.electronics.samples_per_period} x "
                 f"drive frequency {self.nominal_drive_frequency_rad_s / (2 * math.pi):.6g} Hz = {raw_hz:.6g} Hz)")
        for name, value in (("electronics.lpf_bandwidth_hz", self.electronics.lpf_bandwidth_hz),
                            ("drive.detector_bandwidth_hz", self.drive.detector_bandwidth_hz)):
            if not value < raw_hz / 2.0:
                raise ParameterError(f"{name} {value:g} Hz must be below half {where}")
        if not self.electronics.output_rate_hz <= raw_hz:
            raise ParameterError(f"electronics.output_rate_hz {self.electronics.output_rate_hz:g} Hz "
                                 f"must not exceed {where}")
