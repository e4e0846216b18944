"""Figures the paper shows, redrawn from the model (matplotlib, Agg backend, PNG)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from gyro_sim_ros.physics.frequency import figure3_table
from gyro_sim_ros.physics.parameters import BeamParameters


def write_csv(path: Path, columns: dict[str, np.ndarray]) -> None:
    """Write equal-length ``columns`` to ``path`` with a header row."""
    names = list(columns)
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(names)
        for row in zip(*(columns[name] for name in names)):
            writer.writerow([f"{value:.12g}" for value in row])


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def figures_3_4(params: BeamParameters, out_dir: Path, omega1_max: float = 100.0,
                points: int = 201) -> list[Path]:
    """Figs. 3 and 4 for ``params`` (the paper uses Table 1): CSV + two PNGs; returns paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    table = figure3_table(params, np.linspace(0.0, omega1_max, points))
    csv_path = out_dir / "fig3_fig4_frequencies.csv"
    write_csv(csv_path, table)
    plt = _pyplot()
    w1 = table["omega1"]
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for key, style, label in (("beam", "-", "beam, Eq. (11)"), ("rotor", "--", "rigid rotor, Eq. (13)"),
                              ("complete", ":", "beam with centrifugal term")):
        ax.plot(w1, table[f"{key}_lower"], style, color="C0" if key == "beam" else
                ("C1" if key == "rotor" else "C2"), label=label)
        ax.plot(w1, table[f"{key}_upper"], style, color="C0" if key == "beam" else
                ("C1" if key == "rotor" else "C2"))
    ax.set_xlabel(r"base rotation rate $\omega_1$ [rad/s]")
    ax.set_ylabel(r"fundamental frequency $\omega$ [rad/s]")
    ax.set_title("Fig. 3: fundamental frequencies vs base rotation")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig3 = out_dir / "fig3_frequencies.png"
    fig.tight_layout()
    fig.savefig(fig3, dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(w1, table["difference_lower"], label="lower branch")
    ax.plot(w1, table["difference_upper"], "--", label="upper branch")
    ax.set_xlabel(r"base rotation rate $\omega_1$ [rad/s]")
    ax.set_ylabel(r"beam $-$ rotor frequency [rad/s]")
    ax.set_title("Fig. 4: difference between the beam and rotor models")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig4 = out_dir / "fig4_difference.png"
    fig.tight_layout()
    fig.savefig(fig4, dpi=120)
    plt.close(fig)
    return [csv_path, fig3, fig4]
