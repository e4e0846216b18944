"""Error budget: the rate error each input source causes, run through the engine and the sensor chain.

The paper's abstract promises "the sources of error in the measurement of input rotational
speed". For the emulated triad (``GyroTriad``: exact beam engine, drive loops, pick-off,
ADC, demodulator, calibration) each source is applied alone at its envelope magnitude
(``envelopes.py``) on top of the measured rate omega1, and its error is the change of the
x gyro's output (steady mean after 0.3 s, averaged 50 ms, noise off). Beside it: the
formula where one exists, and what a raw u2 reading -- the paper's Figs. 10-13, which
plot u2 itself -- would take for rate (static deflection / scale factor, from
``device_response``). Noise is the one run with the configured noise on.

Presets: the sensor layer's (``table3`` etc.) and ``paper_open_loop``: the paper's
symmetric beam (mode-matched, I22 = I33) with the open-loop drive, Q = 1000, range
500 deg/s (its Coriolis splitting omega/(2Q) = 33 rad/s bounds the linear range).
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gyro_sim_ros.errors import InputError
from gyro_sim_ros.paper import BUDGET_PRESETS
from gyro_sim_ros.paper.device_response import OperatingPoint, SmallSignal
from gyro_sim_ros.paper.envelopes import Envelope
from gyro_sim_ros.paper.plotting import markdown_table, pyplot, save
from gyro_sim_ros.physics.motion import BaseMotion
from gyro_sim_ros.sensor.calibration import calibrate
from gyro_sim_ros.sensor.config import DeviceConfig, DriveConfig, MountingConfig, NoiseConfig, SensorConfig
from gyro_sim_ros.sensor.triad import GyroTriad

PRESETS = BUDGET_PRESETS
SETTLE_S, AVERAGE_S = 0.3, 0.05
RAMP_S = 0.2            # >= 6 group delays of the slowest preset (mode-matched: 33 ms)
DEG = 180.0 / math.pi


def sensor_preset(name: str) -> SensorConfig:
    """Return the sensor configuration of a budget preset (module docstring)."""
    if name == "paper_open_loop":
        base = SensorConfig()
        return SensorConfig(device=DeviceConfig(frequency_split_hz=0.0), drive=DriveConfig(mode="open_loop"),
                            electronics=dataclasses.replace(base.electronics, range_deg_s=500.0))
    if name not in PRESETS:
        raise InputError(f"unknown preset {name!r}; choose one of {', '.join(PRESETS)}")
    return SensorConfig.preset(name)


@dataclass(frozen=True)
class BudgetLine:
    """One source: what was applied, the measured error, the formula and the raw-u2 reading [rad/s]."""

    source: str
    applied: str
    error_rad_s: float
    formula: str
    formula_rad_s: float
    raw_reading_rad_s: float = float("nan")


class _Rig:
    """Locked noise-free triads of one configuration, copied for every run."""

    def __init__(self, config: SensorConfig, calibration, lock_s: float) -> None:
        self.triad = GyroTriad(config, calibration=calibration)
        self.triad.hold(BaseMotion(), lock_s)
        self._cache: dict = {}

    def steady(self, motion: BaseMotion) -> float:
        """Mean x output [rad/s] after holding ``motion`` for SETTLE_S."""
        key = tuple(np.concatenate([motion.velocity, motion.acceleration, motion.angular_velocity,
                                    motion.angular_acceleration, motion.gravity]))
        if key not in self._cache:
            triad = copy.deepcopy(self.triad)
            triad.hold(motion, SETTLE_S)
            self._cache[key] = float(np.mean([r.rate_rad_s[0] for r in triad.hold(motion, AVERAGE_S)]))
        return self._cache[key]

    def ramp_error(self, accel_rad_s2: float, duration_s: float = RAMP_S) -> tuple[float, float]:
        """(mean output - true rate [rad/s] over the last AVERAGE_S, final rate) of a ramp from 0.

        The triad holds the motion of an update over the *next* interval, so each update
        passes the ramp at that interval's midpoint; the truth is the continuous ramp.
        """
        triad = copy.deepcopy(self.triad)
        step, t0 = 1e-3, self.triad.time_s
        errors = []
        triad.update(t0, BaseMotion(angular_velocity=(accel_rad_s2 * 0.5 * step, 0, 0),
                                    angular_acceleration=(accel_rad_s2, 0, 0)))
        for k in range(1, int(round((duration_s + AVERAGE_S) / step)) + 1):
            mid = accel_rad_s2 * (k + 0.5) * step
            readings = triad.update(t0 + k * step, BaseMotion(angular_velocity=(mid, 0, 0),
                                                              angular_acceleration=(accel_rad_s2, 0, 0)))
            if k * step > duration_s:
                errors += [r.rate_rad_s[0] - accel_rad_s2 * (r.stamp_s - t0) for r in readings]
        return float(np.mean(errors)), accel_rad_s2 * (duration_s + AVERAGE_S / 2)


def error_budget(preset: str, envelope: Envelope, seed: int = 0) -> list[BudgetLine]:
    """Return the budget of ``preset`` in ``envelope`` (module docstring)."""
    config = sensor_preset(preset)
    quiet = config.replace(noise=NoiseConfig.none())
    cal = calibrate(quiet)
    lock_s = 0.5 if config.drive.mode == "open_loop" else 0.2
    rig = _Rig(quiet, cal, lock_s)
    small = SmallSignal(OperatingPoint.from_sensor(config))
    raw_per_a2 = small.raw_offset_rate_per_specific_force
    e = envelope
    w1, c = e.rate_rad_s, e.cross_rate_rad_s
    spin = BaseMotion(angular_velocity=(w1, 0, 0))
    reference = rig.steady(spin)
    omega_d = cal.drive_frequency_rad_s

    def change(motion: BaseMotion) -> float:
        return rig.steady(motion) - reference

    lines = [BudgetLine("cross-axis rate w2, w3", f"w2 = w3 = {c:g} rad/s",
                        change(BaseMotion(angular_velocity=(w1, c, c))),
                        f"0 (1st order); w2 w3/(2 w_d) = {c * c / (2 * omega_d):.2e} rad/s in quadrature", 0.0)]
    lag = small.group_delay_s()
    ramp, final = rig.ramp_error(e.angular_acceleration_rad_s2)
    held = rig.steady(BaseMotion(angular_velocity=(final, 0, 0))) - final      # static error at that rate
    lines.append(BudgetLine("angular acceleration w1'", f"w1' = {e.angular_acceleration_rad_s2:g} rad/s^2 from 0",
                            ramp - held, f"-w1' tau_g, tau_g = {lag * 1e3:.3f} ms",
                            -e.angular_acceleration_rad_s2 * lag))
    specific = [("V1 x w3", f"V1 = {e.axial_speed_m_s:g} m/s, w3 = {c:g} rad/s",
                 BaseMotion(velocity=(e.axial_speed_m_s, 0, 0), angular_velocity=(w1, 0, c)),
                 BaseMotion(angular_velocity=(w1, 0, c)), e.axial_speed_m_s * c),
                ("V3 x w1", f"V3 = {e.transverse_speed_m_s:g} m/s, w1 = {w1:g} rad/s",
                 BaseMotion(velocity=(0, 0, e.transverse_speed_m_s), angular_velocity=(w1, 0, 0)), spin,
                 e.transverse_speed_m_s * w1),
                ("linear acceleration dV2/dt", f"{e.acceleration_m_s2:g} m/s^2",
                 BaseMotion(acceleration=(0, e.acceleration_m_s2, 0), angular_velocity=(w1, 0, 0)), spin,
                 e.acceleration_m_s2),
                ("gravity along a2 (g-sensitivity)", f"{e.gravity_m_s2:g} m/s^2",
                 BaseMotion(gravity=(0, -e.gravity_m_s2, 0), angular_velocity=(w1, 0, 0)), spin, e.gravity_m_s2)]
    for name, applied, motion, without, a2 in specific:
        lines.append(BudgetLine(name, applied, rig.steady(motion) - rig.steady(without),
                                "0: static u2, rejected by demodulation (rest: ADC quantisation)", 0.0,
                                a2 * raw_per_a2))
    lines.append(_centripetal_line(config, cal, lock_s, e, rig, raw_per_a2))
    lines += _noise_lines(config, cal, lock_s, seed, rig.steady(BaseMotion()))
    return lines


def _centripetal_line(config, cal, lock_s, e: Envelope, rig: _Rig, raw_per_a2: float) -> BudgetLine:
    """Centripetal + tangential acceleration at a lever arm along a3 under all three rates."""
    arms = ((0.0, 0.0, e.lever_arm_m),) + ((0.0, 0.0, 0.0),) * 2
    quiet = config.replace(noise=NoiseConfig.none(), mounting=MountingConfig(lever_arm_m=arms))
    offset = _Rig(quiet, cal, lock_s)
    rates = (e.rate_rad_s, e.cross_rate_rad_s, e.cross_rate_rad_s)
    motion = BaseMotion(angular_velocity=rates)
    a2 = rates[1] * rates[2] * e.lever_arm_m                    # (w x (w x r))_2 for r along a3
    return BudgetLine("centripetal at a lever arm", f"r = {e.lever_arm_m:g} m along a3, all rates",
                      offset.steady(motion) - rig.steady(motion), f"0: static a2 = w2 w3 r = {a2:.3g} m/s^2",
                      0.0, a2 * raw_per_a2)


def _noise_lines(config, cal, lock_s, seed: int, quiet_zero: float) -> list[BudgetLine]:
    """White noise (per-sample std) and the bias terms, from a noisy run at rest."""
    triad = GyroTriad(config, seed=seed, calibration=cal)
    triad.hold(BaseMotion(), lock_s)
    rates = np.array([r.rate_rad_s[0] for r in triad.hold(BaseMotion(), 1.0)])
    noise = config.noise
    bias_sigma = math.hypot(noise.turn_on_bias_deg_h, noise.bias_instability_deg_h * 0.664 / math.sqrt(0.3788))
    return [BudgetLine("white noise (per sample, ODR)", f"{config.electronics.output_rate_hz:g} Hz ODR, 1 s record",
                       float(np.std(rates, ddof=1)), "published sigma (rate_noise)",
                       float(math.sqrt(triad.rate_variance_rad2_s2[0]))),
            BudgetLine("1 s mean: bias + averaged noise", f"seed {seed}", float(rates.mean() - quiet_zero),
                       "1 sigma of the bias terms alone", bias_sigma / 3600.0 / DEG)]


def write_budget(lines: list[BudgetLine], preset: str, envelope: Envelope, out_dir: Path) -> dict:
    """CSV, markdown table and bar chart of a budget into ``out_dir``; returns the paths and the text."""
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = f"budget_{preset}_{envelope.name}"
    columns = {"error_deg_s": np.array([line.error_rad_s * DEG for line in lines]),
               "formula_deg_s": np.array([line.formula_rad_s * DEG for line in lines]),
               "raw_u2_reading_deg_s": np.array([line.raw_reading_rad_s * DEG for line in lines])}
    csv_path = out_dir / f"{stem}.csv"
    with csv_path.open("w") as handle:
        handle.write("source,applied,error_deg_s,formula,formula_deg_s,raw_u2_reading_deg_s\n")
        for line, err, fml, raw in zip(lines, *columns.values(), strict=False):
            handle.write(f'"{line.source}","{line.applied}",{err:.6g},"{line.formula}",{fml:.6g},{raw:.6g}\n')
    rows = [[line.source, line.applied, f"{line.error_rad_s * DEG:.3g}", line.formula,
             f"{line.formula_rad_s * DEG:.3g}",
             "-" if math.isnan(line.raw_reading_rad_s) else f"{line.raw_reading_rad_s * DEG:.3g}"] for line in lines]
    text = (f"Error budget: preset `{preset}`, envelope `{envelope.name}` ({envelope.description})\n\n"
            + markdown_table(["source", "applied", "error [deg/s] (engine + chain)", "formula",
                              "formula [deg/s]", "raw u2 reading [deg/s]"], rows))
    md_path = out_dir / f"{stem}.md"
    md_path.write_text(text)
    return {"csv": csv_path, "md": md_path, "png": _bar_chart(lines, preset, envelope, out_dir / f"{stem}.png"),
            "text": text}


def _bar_chart(lines: list[BudgetLine], preset: str, envelope: Envelope, path: Path) -> Path:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9, 0.45 * len(lines) + 1.8))
    y = np.arange(len(lines))[::-1]
    floor = 1e-9
    ax.barh(y, [max(abs(line.error_rad_s) * DEG, floor) for line in lines], color="C0",
            label="|error| [deg/s], engine + sensor chain")
    formula = [abs(line.formula_rad_s) * DEG for line in lines]
    ax.plot([f if f > floor else np.nan for f in formula], y, "kD", ms=6, mfc="none", label="formula")
    raw = [abs(line.raw_reading_rad_s) * DEG for line in lines]
    ax.plot(raw, y, "r^", ms=7, mfc="none", label="raw u2 reading (the paper's view)")
    ax.set_xscale("log")
    ax.set_xlim(floor, None)
    ax.set_yticks(y, [line.source for line in lines], fontsize=8)
    ax.set_xlabel("rate error [deg/s] (log scale; bars at 1e-9 are below it)")
    ax.grid(True, axis="x", which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title(f"Error budget, preset {preset}, {envelope.name} envelope", fontsize=10)
    return save(fig, path)
