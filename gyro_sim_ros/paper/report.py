"""``gyro-sim paper --out DIR``: every reproduction artefact, with a progress bar.

Writes Figs. 3-13 (PNG + CSV), key_numbers.{csv,md}, the error budgets of the default
preset and of the paper's open-loop device in both envelopes, the sensitivity table and heat map, and claims.{csv,md}.
"""

from __future__ import annotations

import csv
import sys
import time
from pathlib import Path

from gyro_sim_ros.paper import claims as claim_checks
from gyro_sim_ros.paper.budget import error_budget, write_budget
from gyro_sim_ros.paper.device_response import OperatingPoint
from gyro_sim_ros.paper.envelopes import ENVELOPES
from gyro_sim_ros.paper.frequency_figures import write_figures_3_5
from gyro_sim_ros.paper.key_numbers import COLUMNS, figure_key_numbers, format_value
from gyro_sim_ros.paper.plotting import markdown_table
from gyro_sim_ros.paper.response_figures import write_response_figure
from gyro_sim_ros.paper.responses import FIGURES, VARIANTS, simulate_figure, variant_model
from gyro_sim_ros.paper.sensitivity import OUTPUTS, PARAMETERS, plot_heat_map, sensitivity_table
from gyro_sim_ros.physics.parameters import TABLE1
from gyro_sim_ros.sensor.config import SensorConfig

BUDGET_PRESET = "table3"
BUDGET_PRESETS = (BUDGET_PRESET, "paper_open_loop")    # the default sensor, the paper's device


def _progress(total: int):
    from tqdm import tqdm
    return tqdm(total=total, desc="gyro-sim paper", unit="step", disable=not sys.stderr.isatty(),
                file=sys.stderr)


def write_paper(out_dir: Path) -> dict:
    """Run the whole reproduction into ``out_dir``; returns {'claims', 'paths', 'seconds'}."""
    start = time.perf_counter()
    out_dir.mkdir(parents=True, exist_ok=True)
    results = claim_checks.Results()
    paths = []
    bar = _progress(3 + len(FIGURES) + len(BUDGET_PRESETS) * len(ENVELOPES))
    with bar:
        bar.set_postfix_str("Figs. 3-5")
        figures = write_figures_3_5(TABLE1, out_dir)
        results.fig3, results.fig5 = figures["fig3"]["data"], figures["fig5"]["data"]
        paths += [entry[k] for entry in figures.values() for k in ("png", "csv")]
        bar.update()
        models = {variant: variant_model(variant) for variant in VARIANTS}
        for fig in FIGURES:
            bar.set_postfix_str(f"Fig. {fig.number}")
            data = simulate_figure(fig, models=models)
            paths += list(write_response_figure(data, out_dir).values())
            results.key_numbers += figure_key_numbers(data)
            bar.update()
        for preset in BUDGET_PRESETS:
            for name, envelope in ENVELOPES.items():
                bar.set_postfix_str(f"budget {preset} {name}")
                lines = error_budget(preset, envelope)
                results.budgets[(preset, name)] = lines
                written = write_budget(lines, preset, envelope, out_dir)
                paths += [written["csv"], written["md"], written["png"]]
                bar.update()
        bar.set_postfix_str("sensitivity")
        results.sensitivity = sensitivity_table(OperatingPoint.from_sensor(SensorConfig.preset(BUDGET_PRESET)))
        paths += _write_sensitivity(results.sensitivity, out_dir)
        bar.update()
        bar.set_postfix_str("claims")
        claims = claim_checks.evaluate(results)
        paths += _write_key_numbers(results.key_numbers, out_dir) + _write_claims(claims, out_dir)
        bar.update()
    return {"claims": claims, "paths": paths, "seconds": time.perf_counter() - start, "results": results}


def _write_key_numbers(rows: list[dict], out_dir: Path) -> list[Path]:
    csv_path = out_dir / "key_numbers.csv"
    with csv_path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    shown = ("figure", "case", "variant", "omega0_rad_s", "u2_end_peak_m", "u3_end_peak_m", "u2_growth_m_s",
             "u3_growth_m_s", "u2_end_mean_m", "u3_frequency_rad_s", "u2_steady_amplitude_m",
             "u3_steady_amplitude_m", "u2_steady_mean_m")
    md_path = out_dir / "key_numbers.md"
    md_path.write_text("Key numbers of Figs. 6-13 (measured on the data; window = 60 periods of 65617 rad/s)\n\n"
                       + markdown_table(list(shown), [[format_value(row[k]) for k in shown] for row in rows]))
    return [csv_path, md_path]


def _write_claims(claims: list, out_dir: Path) -> list[Path]:
    csv_path = out_dir / "claims.csv"
    with csv_path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["key", "where", "statement", "verdict", "number", "reason"])
        for c in claims:
            writer.writerow([c.key, c.where, c.statement, c.verdict, c.number, c.reason])
    md_path = out_dir / "claims.md"
    md_path.write_text(markdown_table(["#", "where", "statement", "corrected model", "number", "why"],
                                      [[c.key, c.where, c.statement, c.verdict, c.number, c.reason]
                                       for c in claims]))
    return [csv_path, md_path]


def _write_sensitivity(table: dict, out_dir: Path) -> list[Path]:
    csv_path = out_dir / "sensitivity.csv"
    with csv_path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["parameter", *OUTPUTS])
        for p in PARAMETERS:
            writer.writerow([p, *(f"{table['values'][p][y]:.6g}" for y in OUTPUTS)])
    md_path = out_dir / "sensitivity.md"
    nominal = ", ".join(f"{y} = {format_value(v)}" for y, v in table["nominal"].items())
    md_path.write_text(f"d log y / d log p (central differences, step {table['step']:g}; largest change when the "
                       f"step is doubled {table['richardson']:.1e}); nominal: {nominal} (SI)\n\n"
                       + markdown_table(["p \\ y", *OUTPUTS],
                                        [[p, *("0 (identically)" if y == "ZRO" else f"{table['values'][p][y]:.4g}"
                                               for y in OUTPUTS)] for p in PARAMETERS]))
    return [csv_path, md_path, plot_heat_map(table, out_dir / "sensitivity_heat_map.png")]
