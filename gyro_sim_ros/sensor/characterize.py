"""Datasheet characterisation of the emulated triad (``gyro-sim characterize``).

Each function runs the emulated device the way a test lab would and returns plain
numbers; :func:`characterize` runs them all, prints a table and writes PNGs.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from gyro_sim_ros.physics.motion import STANDARD_GRAVITY_M_S2, BaseMotion
from gyro_sim_ros.sensor.bias import gauss_markov_sigma_rad_s
from gyro_sim_ros.sensor.calibration import Calibration, calibrate, lock_drive
from gyro_sim_ros.sensor.chain import SensorChain
from gyro_sim_ros.sensor.config import NoiseConfig, SensorConfig, rad_s_to_deg_h, rad_sqrt_s_to_arw
from gyro_sim_ros.sensor.rate_noise import rate_noise_correlation_time_s
from gyro_sim_ros.sensor.triad import GyroTriad


def bandwidth(config: SensorConfig, cal: Calibration, freqs_hz=None, amplitude_rad_s: float = 0.5,
              step_s: float = 2.5e-4, backend: str | None = None, settle_s: float = 0.12) -> dict:
    """Sine-sweep gain |out/in| and phase of the in-phase channel of one noise-free beam.

    Each frequency is fitted after ``settle_s`` of the sine, once the sense transient has decayed.
    """
    freqs = np.array([2, 10, 30, 60, 90, 120, 150, 200, 300] if freqs_hz is None else freqs_hz, float)
    quiet = config.replace(noise=NoiseConfig.none())
    gains, phases = [], []
    for f in freqs:
        chain = SensorChain(quiet, 1, None, backend=backend)
        lock_drive(chain)
        periods = max(2, int(math.ceil(0.1 * f)))
        settle = settle_s
        n = int(round((settle + periods / f) / step_s))
        t0 = chain.time_s
        stamps, outs = [], []
        for i in range(n):
            tm = (i + 0.5) * step_s
            w = amplitude_rad_s * math.sin(2 * math.pi * f * tm)
            dw = amplitude_rad_s * 2 * math.pi * f * math.cos(2 * math.pi * f * tm)
            o = chain.advance(t0 + (i + 1) * step_s, np.array([[w, 0, 0]]), np.array([[dw, 0, 0]]),
                              np.zeros((1, 3)), collect_raw=False)
            stamps.extend(o.stamps - t0)
            outs.extend(cal.rate_rad_s(o.z_rel[:, 0])[0])
        stamps, outs = np.array(stamps), np.array(outs)
        keep = stamps > settle
        ts, ys = stamps[keep], outs[keep]
        design = np.column_stack([np.sin(2 * math.pi * f * ts), np.cos(2 * math.pi * f * ts), np.ones_like(ts)])
        a, b, _ = np.linalg.lstsq(design, ys, rcond=None)[0]
        gains.append(math.hypot(a, b) / amplitude_rad_s)
        phases.append(math.degrees(math.atan2(b, a)))
    gains_db = 20 * np.log10(np.array(gains))
    below = np.nonzero(gains_db < -3.0)[0]
    f3 = float("nan")
    if below.size and below[0] > 0:
        k = below[0]
        f3 = float(np.interp(-3.0, [gains_db[k], gains_db[k - 1]], [freqs[k], freqs[k - 1]]))
    return {"freqs_hz": freqs, "gain_db": gains_db, "phase_deg": np.array(phases), "f3db_hz": f3}


def allan(config: SensorConfig, cal: Calibration, record_s: float, seed: int = 0, backend: str | None = None,
          warmup_s: float = 0.2) -> dict:
    """Zero-rate record of the triad (all configured noise) and its Allan deviation (allantools).

    The record starts ``warmup_s`` after power-on.
    """
    import allantools
    triad = GyroTriad(config, seed=seed, calibration=cal, backend=backend)
    triad.hold(BaseMotion(), warmup_s)
    rates = np.array([o.rate_rad_s for o in triad.hold(BaseMotion(), record_s)])
    rate_hz = config.electronics.output_rate_hz
    taus = np.logspace(math.log10(2.0 / rate_hz), math.log10(record_s / 5), 30)
    curves = []
    for k in range(3):
        tau_out, ad, _, _ = allantools.oadev(rates[:, k], rate=rate_hz, data_type="freq", taus=taus)
        curves.append(ad)
    ad = np.mean(curves, axis=0)
    # ARW: sigma(tau) sqrt(tau) averaged where the slope is -1/2 (0.05 s .. 1 s)
    sel = (tau_out >= 0.05) & (tau_out <= min(1.0, record_s / 10))
    arw = float(np.mean(ad[sel] * np.sqrt(tau_out[sel])))
    k_min = int(np.argmin(ad))
    # per-sample noise: the record's variance about its mean (turn-on bias removed) against the
    # published covariance; relative sigma of the record's value sqrt(2 T_c / T) / sqrt(3)
    sample_variance = float(np.mean(np.var(rates, axis=0, ddof=1)))
    t_c = rate_noise_correlation_time_s(config, cal.scale_factor_m_per_rad_s, cal.drive_frequency_rad_s)
    return {"taus_s": tau_out, "adev_rad_s": ad, "arw_rad_sqrt_s": arw,
            "sample_std_rad_s": math.sqrt(sample_variance),
            "sample_std_rel_sigma": 0.5 * math.sqrt(2.0 * t_c / record_s / 3.0),
            "published_std_rad_s": float(np.sqrt(np.mean(triad.rate_variance_rad2_s2))),
            "arw_deg_sqrt_h": rad_sqrt_s_to_arw(arw),
            "floor_deg_h": rad_s_to_deg_h(ad[k_min]) / 0.664, "floor_at_end": k_min >= len(ad) - 2,
            "predicted_arw_deg_sqrt_h": float(triad.arw_deg_sqrt_h()[0]),
            "rates": rates, "triad": triad}


def bias_model_allan(config: SensorConfig, hours: float = 6.0, dt_s: float = 0.1, seed: int = 0) -> dict:
    """Allan deviation of the configured bias-instability + RRW processes alone (cheap, long).

    The GM process is tuned so that its Allan PEAK equals 0.664 B (the flicker floor a
    datasheet quotes), so B is recovered as max(sigma_A) / 0.664.
    """
    import allantools
    rng = np.random.default_rng(seed)
    n = int(hours * 3600 / dt_s)
    taus = np.logspace(0, math.log10(hours * 3600 / 5), 30)
    tau_out, ad, _, _ = allantools.oadev(bias_model_series(config, n, dt_s, rng), rate=1 / dt_s,
                                         data_type="freq", taus=taus)
    return {"taus_s": tau_out, "adev_rad_s": ad, "bias_instability_deg_h": rad_s_to_deg_h(ad.max()) / 0.664}


def bias_model_series(config: SensorConfig, n: int, dt_s: float, rng: np.random.Generator) -> np.ndarray:
    """Draw ``n`` samples every ``dt_s`` of the configured bias processes [rad/s].

    The Gauss-Markov bias instability + rate random walk of the triad, stationary start, drawn
    from ``rng``.
    """
    from scipy.signal import lfilter
    sigma = gauss_markov_sigma_rad_s(config)
    phi = math.exp(-dt_s / config.noise.bias_correlation_time_s)
    gm = lfilter([math.sqrt(1 - phi**2) * sigma], [1, -phi], rng.standard_normal(n))
    rrw = config.noise.rate_random_walk_deg_h_sqrt_h * math.pi / 180 / 3600 / 60
    walk = np.cumsum(rng.standard_normal(n)) * rrw * math.sqrt(dt_s)
    return gm + walk


def _settled_triad(config: SensorConfig, cal: Calibration, backend: str | None,
                   warmup_s: float = 0.15) -> tuple[GyroTriad, np.ndarray]:
    """Return a triad powered on at rest for ``warmup_s`` (drive locked), and its zero-rate output (3,)."""
    triad = GyroTriad(config, calibration=cal, backend=backend)
    triad.hold(BaseMotion(), warmup_s)
    return triad, np.mean([o.rate_rad_s for o in triad.hold(BaseMotion(), 0.03)], axis=0)


def cross_axis(config: SensorConfig, cal: Calibration, rate_rad_s: float = 1.0, settle_s: float = 0.3,
               backend: str | None = None, warmup_s: float = 0.15) -> np.ndarray:
    """Output matrix S[i, j] = d out_i / d omega_j (noise-free triad); cross-axis = off-diagonal."""
    quiet = config.replace(noise=NoiseConfig.none())
    matrix = np.zeros((3, 3))
    for j in range(3):
        triad, base = _settled_triad(quiet, cal, backend, warmup_s)
        w = np.zeros(3)
        w[j] = rate_rad_s
        triad.hold(BaseMotion(angular_velocity=w), settle_s)
        out = np.mean([o.rate_rad_s for o in triad.hold(BaseMotion(angular_velocity=w), 0.05)], axis=0)
        matrix[:, j] = (out - base) / rate_rad_s
    return matrix


def g_sensitivity(config: SensorConfig, cal: Calibration, settle_s: float = 0.3, backend: str | None = None,
                  warmup_s: float = 0.15) -> dict:
    """Rate output change per g of specific force along each IMU axis: steady and peak transient."""
    quiet = config.replace(noise=NoiseConfig.none())
    steady, peak = np.zeros((3, 3)), np.zeros((3, 3))
    for j in range(3):
        triad, base = _settled_triad(quiet, cal, backend, warmup_s)
        acc = np.zeros(3)
        acc[j] = STANDARD_GRAVITY_M_S2
        rates = np.array([o.rate_rad_s for o in triad.hold(BaseMotion(acceleration=acc), settle_s + 0.05)])
        steady[:, j] = (rates[-50:].mean(axis=0) - base) / STANDARD_GRAVITY_M_S2
        peak[:, j] = np.max(np.abs(rates - base), axis=0) / STANDARD_GRAVITY_M_S2
    return {"steady_rad_s_per_m_s2": steady, "peak_rad_s_per_m_s2": peak}


def v_cross_omega(config: SensorConfig, cal: Calibration, speed_m_s: float = 10.0, rate_rad_s: float = 1.0,
                  settle_s: float = 0.3, backend: str | None = None) -> dict:
    """Section 5.6 terms V1 x omega3 and V3 x omega1 on one beam: static u2 shift and rate error."""
    quiet = config.replace(noise=NoiseConfig.none())
    results = {}
    cases = {"V1*omega3": ((0.0, 0.0, rate_rad_s), (speed_m_s, 0.0, 0.0)),
             "V3*omega1": ((rate_rad_s, 0.0, 0.0), (0.0, 0.0, speed_m_s))}
    for name, (w, v) in cases.items():
        outs = {}
        for with_v in (False, True):
            chain = SensorChain(quiet, 1, None, backend=backend)
            lock_drive(chain)
            motion = BaseMotion(velocity=v if with_v else (0, 0, 0), angular_velocity=w)
            args = (motion.angular_velocity[None, :], np.zeros((1, 3)), motion.specific_force[None, :])
            chain.advance(chain.time_s + settle_s, *args)
            o = chain.advance(chain.time_s + 0.05, *args)
            outs[with_v] = (np.mean(o.raw_u[0, :, 0]), np.mean(cal.rate_rad_s(o.z_rel[:, 0])[0]))
        results[name] = {"static_u2_shift_m": outs[True][0] - outs[False][0],
                         "rate_error_rad_s": outs[True][1] - outs[False][1],
                         "specific_force_a2_m_s2": float(np.cross(w, v)[1])}
    return results


def startup(config: SensorConfig, cal: Calibration, duration_s: float = 0.3, backend: str | None = None) -> dict:
    """Power-on transient: drive amplitude, ready flag and rate output of axis x."""
    triad = GyroTriad(config.replace(noise=NoiseConfig.none()), calibration=cal, backend=backend)
    out = triad.hold(BaseMotion(), duration_s)
    t = np.array([o.stamp_s for o in out])
    ready = np.array([o.drive_ready[0] for o in out])
    return {"t": t, "amplitude": np.array([o.drive_amplitude_m[0] for o in out]), "ready": ready,
            "ready_time_s": float(t[np.argmax(ready)]) if ready.any() else float("nan")}


def settling_times(config: SensorConfig) -> dict:
    """Warm-up and settling windows [s] of the measurements, from the envelope time constants.

    tau = 2 Q / omega of the drive and sense modes: 3 (tau_d + tau_s) after power-on for the drive
    to lock and the sense noise to become stationary; 4 tau_s for a sweep's transient; 6 tau_d to
    show the start-up; never shorter than the windows sized for the Table 3 device (which they
    equal for it).
    """
    w_drive, w_sense = config.device.natural_frequencies_rad_s()
    tau_d = 2.0 * config.device.quality_factor_drive / w_drive
    tau_s = 2.0 * config.device.quality_factor_sense / w_sense
    return {"warmup_s": max(0.2, 3.0 * (tau_d + tau_s)), "short_warmup_s": max(0.15, 2.4 * (tau_d + tau_s)),
            "sweep_settle_s": max(0.12, 4.0 * tau_s), "startup_s": max(0.3, 6.0 * tau_d)}


def characterize(preset: str = "table3", out_dir: str | Path = "out/sensor", seed: int = 0,
                 quick: bool = False, plots: bool = True, backend: str | None = None,
                 config: SensorConfig | None = None, label: str | None = None) -> dict:
    """Run the whole characterisation; print a table; write PNGs into ``out_dir``.

    ``backend``: of every chain and triad run (``SensorChain``; None: the process-wide default).
    ``config`` (e.g. from a device file, named ``label``) replaces the preset.
    """
    if config is None:
        config, label = SensorConfig.preset(preset), f"preset {preset}"
    timing = settling_times(config)
    t_start = time.perf_counter()
    cal = calibrate(config, backend=backend)
    t_cal = time.perf_counter() - t_start
    bw = bandwidth(config, cal, freqs_hz=[2, 50, 100, 150, 300] if quick else None, backend=backend,
                   settle_s=timing["sweep_settle_s"])
    al = allan(config, cal, record_s=4.0 if quick else 40.0, seed=seed, backend=backend,
               warmup_s=timing["warmup_s"])
    bias = bias_model_allan(config, hours=1.0 if quick else 6.0, seed=seed)
    settle = 0.2 if quick else 0.3
    xaxis = cross_axis(config, cal, settle_s=settle, backend=backend, warmup_s=timing["short_warmup_s"])
    gs = g_sensitivity(config, cal, settle_s=settle, backend=backend, warmup_s=timing["short_warmup_s"])
    vw = v_cross_omega(config, cal, settle_s=settle, backend=backend)
    su = startup(config, cal, duration_s=timing["startup_s"], backend=backend)
    t_update = al["triad"].counters["updates"]
    diag = np.diag(xaxis)
    cross = (xaxis - np.diag(diag)) / diag[None, :] * 100
    per_g_deg = STANDARD_GRAVITY_M_S2 * 180 / math.pi  # [rad/s per m/s^2] -> [deg/s per g]
    rows = [
        ("drive frequency (locked)", f"{cal.drive_frequency_rad_s / (2 * math.pi):.2f}", "Hz"),
        ("sense - drive split", f"{config.device.frequency_split_hz:.1f}", "Hz"),
        ("drive amplitude set-point", f"{config.drive.amplitude_setpoint_m * 1e6:.2f}", "um"),
        ("start-up to drive_ready", f"{su['ready_time_s'] * 1e3:.0f}", "ms"),
        ("scale factor", f"{cal.scale_factor_m_per_rad_s * 1e9:.4f}", "nm/(rad/s)"),
        ("scale factor", f"{cal.scale_factor_m_per_rad_s * math.pi / 180 * 1e12:.3f}", "pm/(deg/s)"),
        ("zero-rate output", f"{math.degrees(cal.zero_rate_output_m / cal.scale_factor_m_per_rad_s):.4f}", "deg/s"),
        ("range", f"+-{config.electronics.range_deg_s:.0f}", "deg/s"),
        ("SF nonlinearity (BFSL)", f"{cal.nonlinearity_pct_fs:.4f}", "% FS"),
        ("-3 dB bandwidth", f"{bw['f3db_hz']:.1f}", "Hz"),
        ("ARW (Allan, tau 0.05-1 s)", f"{al['arw_deg_sqrt_h']:.3f}", "deg/sqrt(h)"),
        ("ARW predicted (k_B T, Q, m)", f"{al['predicted_arw_deg_sqrt_h']:.3f}", "deg/sqrt(h)"),
        ("per-sample noise std (record)",
         f"{al['sample_std_rad_s']:.5f}+-{al['sample_std_rel_sigma'] * al['sample_std_rad_s']:.5f}", "rad/s"),
        ("per-sample noise std (published)", f"{al['published_std_rad_s']:.5f}", "rad/s"),
        ("Allan floor in physics record", f"{al['floor_deg_h']:.1f}{' (not reached)' if al['floor_at_end'] else ''}",
         "deg/h (min/0.664)"),
        ("bias instability (bias model, Allan)", f"{bias['bias_instability_deg_h']:.2f}", "deg/h"),
        ("bias instability configured", f"{config.noise.bias_instability_deg_h:.2f}", "deg/h"),
        ("max cross-axis sensitivity", f"{np.max(np.abs(cross)):.2e}", "%"),
        ("g-sensitivity steady (max)", f"{np.max(np.abs(gs['steady_rad_s_per_m_s2'])) * per_g_deg:.2e}",
         "deg/s/g"),
        ("g-sensitivity transient peak (max)", f"{np.max(gs['peak_rad_s_per_m_s2']) * per_g_deg:.2e}",
         "deg/s/g"),
    ]
    for name, r in vw.items():
        rows.append((f"{name} (10 m/s, 1 rad/s): u2 shift", f"{r['static_u2_shift_m'] * 1e9:.3f}", "nm"))
        rows.append((f"{name}: rate error", f"{math.degrees(r['rate_error_rad_s']):.2e}", "deg/s"))
    print(f"gyro-sim characterize: {label}, seed {seed}{' (quick)' if quick else ''}")
    width = max(len(r[0]) for r in rows)
    for name, value, unit in rows:
        print(f"  {name:<{width}}  {value:>16}  {unit}")
    print("  cross-axis sensitivity d out_i / d omega_j [%] (row i = output axis; off-diagonal only:")
    print("  the diagonal, the scale factor itself, is shown as 0):")
    for row in cross:
        print("    " + "  ".join(f"{v:10.2e}" for v in row))
    print(f"  (calibration {t_cal:.1f} s; total {time.perf_counter() - t_start:.1f} s; "
          f"{t_update} triad updates in the Allan record)")
    paths = []
    if plots:
        paths = _plots(Path(out_dir), config, cal, bw, al, bias, su)
        for path in paths:
            print(path)
    return {"rows": rows, "calibration": cal, "bandwidth": bw, "allan": al, "bias": bias,
            "cross_axis": xaxis, "g": gs, "v_cross_omega": vw, "startup": su, "paths": paths}


def _plots(out: Path, config, cal, bw, al, bias, su) -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    rates = np.degrees(np.array(cal.rates_rad_s))
    order = np.argsort(rates)
    sf = cal.scale_factor_m_per_rad_s
    resid = (np.array(cal.in_phase_m) - (sf * np.array(cal.rates_rad_s) + cal.zero_rate_output_m)) / (
        sf * config.electronics.range_rad_s) * 100
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].plot(rates[order], np.array(cal.in_phase_m)[order] * 1e9, "o-", label="in-phase")
    ax[0].plot(rates[order], np.array(cal.quadrature_m)[order] * 1e9, "s-", label="quadrature")
    ax[0].set(xlabel="applied rate omega1 [deg/s]", ylabel="demodulated sense amplitude [nm]",
              title=f"Rate table: SF = {sf * 1e9:.4f} nm/(rad/s)")
    ax[0].legend()
    ax[0].grid(True)
    ax[1].plot(rates[order], resid[order], "o-")
    ax[1].set(xlabel="applied rate [deg/s]", ylabel="BFSL residual [% FS]",
              title=f"Nonlinearity {cal.nonlinearity_pct_fs:.4f} % FS")
    ax[1].grid(True)
    fig.tight_layout()
    paths.append(out / "scale_factor.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(2, 1, figsize=(6, 6), sharex=True)
    ax[0].semilogx(bw["freqs_hz"], bw["gain_db"], "o-")
    ax[0].axhline(-3, color="k", ls="--", lw=0.8)
    ax[0].set(ylabel="gain [dB]", title=f"Rate response, -3 dB at {bw['f3db_hz']:.1f} Hz")
    ax[0].grid(True, which="both")
    ax[1].semilogx(bw["freqs_hz"], bw["phase_deg"], "o-")
    ax[1].set(xlabel="rate frequency [Hz]", ylabel="phase [deg]")
    ax[1].grid(True, which="both")
    fig.tight_layout()
    paths.append(out / "bandwidth.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 5))
    ax.loglog(al["taus_s"], np.degrees(al["adev_rad_s"]) * 3600, "o-", label="emulated triad (mean of 3 axes)")
    n = al["predicted_arw_deg_sqrt_h"] / 60 * 3600       # deg/h sqrt(s)
    ax.loglog(al["taus_s"], n / np.sqrt(al["taus_s"]), "k--", label="thermomechanical prediction")
    ax.loglog(bias["taus_s"], np.degrees(bias["adev_rad_s"]) * 3600, "-", label="bias model alone (long record)")
    ax.set(xlabel="tau [s]", ylabel="Allan deviation [deg/h]", title=f"ARW {al['arw_deg_sqrt_h']:.2f} deg/sqrt(h)")
    ax.legend()
    ax.grid(True, which="both")
    fig.tight_layout()
    paths.append(out / "allan.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(su["t"] * 1e3, su["amplitude"] * 1e6, label="drive amplitude |u3| [um]")
    ax.plot(su["t"] * 1e3, su["ready"] * 1.0, label="drive_ready")
    ax.axhline(config.drive.amplitude_setpoint_m * 1e6, color="k", ls="--", lw=0.8)
    ax.set(xlabel="time since power-on [ms]", title="Closed-loop drive start-up (AGC + PLL)")
    ax.legend()
    ax.grid(True)
    fig.tight_layout()
    paths.append(out / "startup.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths
