"""The population operations behind ``gyro-sim population ...``: run, merge, write ``--out``.

Each operation writes into ``OUT``: ``run.json`` (what the rows depend on), ``chunks/``
(the finished chunks, for resuming), the merged per-device table and its summary. No
column depends on timing or on the number of workers.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

from gyro_sim_ros.population.plots import plot_histograms
from gyro_sim_ros.population.runner import run_population
from gyro_sim_ros.population.sampling import sample_rows
from gyro_sim_ros.population.tables import summary_rows, write_rows
from gyro_sim_ros.population.tolerances import ToleranceSet
from gyro_sim_ros.sensor.config import SensorConfig

SAMPLE_HISTOGRAMS = (("f_drive_hz", "first drive frequency [Hz]"), ("f_sense_hz", "first sense frequency [Hz]"),
                     ("split_hz", "split f_sense - f_drive [Hz]"))
"""The histograms of ``OUT/devices_frequencies.png`` (closed-form figures of the sample)."""


def fingerprint(*objects: object) -> str:
    """SHA-256 of the objects' reprs (frozen dataclasses and arrays have deterministic reprs)."""
    text = "\n".join(repr(o) for o in objects)
    return hashlib.sha256(text.encode()).hexdigest()


def population_identity(table: str, tolerances: ToleranceSet, nominal: SensorConfig, seed: int) -> dict:
    """Return what a population table's rows depend on (the ``run.json`` of its folder)."""
    return {"table": table, "tolerances": tolerances.name, "seed": seed,
            "tolerances_sha256": fingerprint(tolerances.scalars, tolerances.misalignment,
                                             tolerances.correlation.tolist()),
            "nominal_sha256": fingerprint(nominal)}


def sample_population(tolerances: ToleranceSet, nominal: SensorConfig, n_devices: int, seed: int,
                      out_dir: Path, *, workers: int = 0, scheduler: str | None = None,
                      chunk_size: int | None = None, progress: bool = False) -> list[dict]:
    """Sample ``n_devices`` devices; write ``OUT/devices.csv``, ``devices_summary.csv``, ``devices_frequencies.png``.

    Returns
    -------
    list of dict
        The rows of ``devices.csv`` (index, sampled values, closed-form f_drive / f_sense / split).
    """
    out_dir = Path(out_dir)
    task = functools.partial(sample_rows, tolerances, nominal, seed)
    identity = population_identity("devices", tolerances, nominal, seed)
    rows = run_population(task, n_devices, out_dir, "devices", identity, chunk_size=chunk_size,
                          workers=workers, scheduler=scheduler, progress=progress)
    write_rows(out_dir / "devices.csv", rows)
    write_rows(out_dir / "devices_summary.csv", summary_rows(rows))
    plot_histograms(rows, SAMPLE_HISTOGRAMS, out_dir / "devices_frequencies.png",
                    f"{len(rows)} devices, {tolerances.name}, seed {seed}")
    return rows
