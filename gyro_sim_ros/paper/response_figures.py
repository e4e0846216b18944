"""Figs.

6-13 as PNG + CSV in the paper's panel layout: one row per case, sense (u2) left, drive (u3) right;
the three variants overlaid.

The corrected undamped response is drawn in full; every variant also as its envelope
(the per-period peak |u|, dashed for the printed equations, dotted for Q = 1000), so
the three stay readable where the oscillations overlap.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gyro_sim_ros.paper import VARIANT_LABELS
from gyro_sim_ros.paper.key_numbers import period_peaks
from gyro_sim_ros.paper.plotting import pyplot, write_csv
from gyro_sim_ros.paper.responses import SAMPLES_PER_PERIOD, FigureData

_STYLE = {"printed": ("C3", "--"), "corrected": ("C0", "-"), "corrected_q": ("C2", ":")}


def envelope_gap(data: FigureData, variant: str) -> float | None:
    """Largest |envelope(variant) - envelope(corrected)| over the figure, relative to the case's peak.

    None where the figure has no case in both variants. The legend states it, so a variant drawn
    under another one is still read.
    """
    gaps = []
    for store in (data.u2_m, data.u3_m):
        for (name, label), values in store.items():
            base = store.get(("corrected", label))
            if name != variant or base is None:
                continue
            peaks, base_peaks = period_peaks(values), period_peaks(base)
            scale = base_peaks.max()
            if scale > 0:
                gaps.append(float(np.abs(peaks - base_peaks).max() / scale))
    return max(gaps) if gaps else None


def _variant_label(data: FigureData, variant: str) -> str:
    label = f"{VARIANT_LABELS[variant]}, w0 = {data.omega0_rad_s[variant]:.0f} rad/s"
    gap = envelope_gap(data, variant) if variant == "printed" else None
    if gap is not None and gap < 0.01:
        label += f"\n(envelope within {100 * gap:.2g} % of corrected: drawn over it)"
    return label


def plot_response_figure(data: FigureData, path: Path) -> Path:
    """Return the PNG of one response figure (module docstring)."""
    plt = pyplot()
    cases = data.fig.cases
    height_in = 2.1 * len(cases) + 1.3
    fig, axes = plt.subplots(len(cases), 2, figsize=(11, height_in), squeeze=False)
    t_ms = data.time_s * 1e3
    centres = t_ms[SAMPLES_PER_PERIOD // 2::SAMPLES_PER_PERIOD]
    letters = "abcdefgh"
    # rounding noise of the coupled-mode solve (~1e-13 of the drive) must not fill a panel
    floor_um = 1e-6 * max(np.abs(v).max() for v in data.u3_m.values()) * 1e6
    for row, case in enumerate(cases):
        for col, (what, store) in enumerate((("sense u2(L)", data.u2_m), ("drive u3(L)", data.u3_m))):
            ax = axes[row, col]
            base = store.get(("corrected", case.label))
            if base is not None:
                ax.plot(t_ms, base * 1e6, color="C0", lw=0.4, alpha=0.35)
            for variant in _STYLE:
                values = store.get((variant, case.label))
                if values is None:
                    continue
                color, style = _STYLE[variant]
                peaks = period_peaks(values) * 1e6
                label = _variant_label(data, variant) if row == 0 and col == 0 else None
                # the printed curve on top: where it coincides with the corrected one its dashes still show
                layer = 3 if variant == "printed" else 2
                ax.plot(centres[:len(peaks)], peaks, style, color=color, lw=1.4, label=label, zorder=layer)
                ax.plot(centres[:len(peaks)], -peaks, style, color=color, lw=1.4, zorder=layer)
            panel = letters[2 * row + col] if len(cases) > 1 else letters[col]
            ax.set_title(f"({panel}) {what}: {case.label}", fontsize=9)
            ax.set_ylabel("tip displacement [µm]", fontsize=8)
            ax.grid(True, alpha=0.3)
            low, high = ax.get_ylim()
            ax.set_ylim(min(low, -floor_um), max(high, floor_um))
            ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
    for ax in axes[-1]:
        ax.set_xlabel("t [ms]")
    fig.legend(loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle(f"Fig. {data.fig.number}: {data.fig.caption} (Table 3; envelopes = per-period peak |u|)",
                 fontsize=10)
    fig.tight_layout(rect=(0, 0.6 / height_in, 1, 1))     # 0.6 in at the bottom: a two-line legend
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_response_figure(data: FigureData, out_dir: Path) -> dict:
    """PNG + CSV of ``data`` into ``out_dir``; {'png', 'csv'}."""
    out_dir.mkdir(parents=True, exist_ok=True)
    name = data.fig.name
    return {"png": plot_response_figure(data, out_dir / f"{name}.png"),
            "csv": write_csv(out_dir / f"{name}.csv", data.columns())}
