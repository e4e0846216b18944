"""``gyro-sim population characterize``: run, merge and write a population's datasheet figures.

Writes into ``OUT``: ``characterize.csv`` (one row per device: index, the figures of
:func:`~gyro_sim_ros.population.characterize.device_figures`, ``within_limits`` when limits
are given), ``characterize_summary.csv`` (per figure count, mean, std, min, percentiles
1/5/50/95/99, max, the limit and the fraction of devices within it; a last row ``yield``:
the fraction within every limit), ``characterize_nominal.csv`` (the nominal device through
the same path) and ``characterize_histograms.png``. No column depends on timing, chunking or
the number of workers; the limits act on the merged table only, so a run can be re-summarised
with other limits from its kept chunks (same ``--out``).
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Sequence

from gyro_sim_ros.population.characterize import MODES, Protocol, characterize_rows, device_figures, figure_columns
from gyro_sim_ros.population.characterize_limits import Limit, check_limits, device_passes, yield_fraction
from gyro_sim_ros.population.characterize_plots import plot_characterization
from gyro_sim_ros.population.commands import fingerprint, population_identity
from gyro_sim_ros.population.runner import run_population
from gyro_sim_ros.population.tables import summary_rows, write_rows
from gyro_sim_ros.population.tolerances import ToleranceSet
from gyro_sim_ros.sensor.calibration import calibrate
from gyro_sim_ros.sensor.config import SensorConfig

YIELD_ROW = "yield"
"""``quantity`` of the summary's last row: the fraction of devices within every limit."""


def limited_summary(rows: Sequence[dict], limits: Sequence[Limit]) -> list[dict]:
    """Return the summary rows, each with ``limit_min``, ``limit_max``, ``within_fraction`` ("" where no limit).

    A quantity with several limits gets the tightest interval's columns of each; the last row
    (``quantity`` = ``yield``) holds the fraction of devices within every limit.
    """
    summary = summary_rows(rows, skip=("index", "within_limits"))
    for entry in summary:
        own = [limit for limit in limits if limit.quantity == entry["quantity"]]
        lows = [limit.minimum for limit in own if limit.minimum is not None]
        highs = [limit.maximum for limit in own if limit.maximum is not None]
        entry["limit_min"] = max(lows) if lows else ""
        entry["limit_max"] = min(highs) if highs else ""
        entry["within_fraction"] = yield_fraction(rows, own) if own else ""
    if summary:
        last = dict.fromkeys(summary[0], "")
        last.update(quantity=YIELD_ROW, count=len(rows), within_fraction=yield_fraction(rows, limits))
        summary.append(last)
    return summary


def characterize_population(tolerances: ToleranceSet, nominal: SensorConfig, n_devices: int, seed: int,
                            out_dir: Path, *, limits: Sequence[Limit] = (), protocol: Protocol | None = None,
                            workers: int = 0, scheduler: str | None = None,
                            chunk_size: int | None = None, progress: bool = False,
                            label: str = "") -> dict:
    """Characterise ``n_devices`` sampled devices; write the tables and histograms into ``out_dir``.

    Returns
    -------
    dict
        ``rows`` (the per-device table), ``summary``, ``nominal`` (the nominal device's row),
        ``yield`` (fraction within every limit) and ``paths``.

    Raises
    ------
    InputError
        A limit on an unknown quantity (before anything runs), or a folder holding another run.
    """
    check_limits(limits, figure_columns())
    protocol = protocol or Protocol()
    out_dir = Path(out_dir)
    nominal_calibration = calibrate(nominal)
    identity = population_identity("characterize", tolerances, nominal, seed)
    identity["protocol_sha256"] = fingerprint(protocol)
    task = functools.partial(characterize_rows, tolerances, nominal, seed, protocol, nominal_calibration)
    rows = run_population(task, n_devices, out_dir, "characterize", identity, chunk_size=chunk_size,
                          workers=workers, scheduler=scheduler, progress=progress)
    if limits:
        rows = [{**row, "within_limits": int(device_passes(row, limits))} for row in rows]
    nominal_row = {"index": "nominal", **device_figures(nominal, nominal_calibration, protocol)}
    summary = limited_summary(rows, limits)
    paths = {"table": out_dir / "characterize.csv", "summary": out_dir / "characterize_summary.csv",
             "nominal": out_dir / "characterize_nominal.csv"}
    write_rows(paths["table"], rows)
    write_rows(paths["summary"], summary)
    write_rows(paths["nominal"], [nominal_row])
    title = f"{len(rows)} devices, {tolerances.name}, seed {seed}" + (f", nominal {label}" if label else "")
    paths["histograms"] = plot_characterization(rows, MODES, limits, out_dir / "characterize_histograms.png",
                                                title)
    return {"rows": rows, "summary": summary, "nominal": nominal_row, "yield": summary[-1]["within_fraction"],
            "paths": paths}


__all__ = ["YIELD_ROW", "limited_summary", "characterize_population"]
