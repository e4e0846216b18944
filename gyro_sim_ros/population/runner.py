"""The chunked population runner: Dask (``dask.distributed``) by default, resumable, worker-count free.

A population command maps a pure function ``task(indices: range) -> list[dict]`` over the
device indices in fixed-size chunks. Each finished chunk is written at once to
``OUT/chunks/<name>_<start>_<stop>.csv`` (written to a temporary file, then renamed), so
an interrupted run keeps what it finished and the same command with the same ``--out``
computes only the missing chunks. Because every device depends only on the seed and its
index (:mod:`~gyro_sim_ros.population.sampling`), the merged table is the same bit for bit
whatever the number of workers, the chunk size or the order in which chunks finish.

Failures: each chunk is submitted with ``retries``; a worker that dies mid-chunk has its
chunk rescheduled on another worker by the scheduler (``distributed`` reschedules the
tasks of a lost worker up to ``distributed.scheduler.allowed-failures`` times).
"""

from __future__ import annotations

import json
import os
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator, Sequence

from gyro_sim_ros.errors import GyroSimError, InputError
from gyro_sim_ros.population.tables import read_rows, write_rows

Task = Callable[[range], list[dict]]
DEFAULT_CHUNK_SIZE = 64
MANIFEST = "run.json"


class PopulationInterruptedError(GyroSimError):
    """A population run was interrupted; the finished chunks are kept in its output folder."""


def default_chunk_size(n_devices: int, workers: int) -> int:
    """Return the chunk size of a local run that was given none: 64, or ceil(n / (4 workers)) when smaller.

    A small run (fewer than 256 devices per worker) would otherwise leave workers idle (64
    devices in one chunk run on one worker): it gets ~4 chunks per worker (``workers`` 0, in
    this process, counts as one). From 256 devices per worker on it is 64, so a large run's
    chunk files depend on neither ``--n`` nor ``--workers``.
    """
    per_worker = 4 * max(workers, 1)
    return max(1, min(DEFAULT_CHUNK_SIZE, -(-n_devices // per_worker)))


def chunk_ranges(n_devices: int, chunk_size: int) -> list[range]:
    """Split ``range(n_devices)`` into consecutive chunks of ``chunk_size`` (the last may be shorter)."""
    if n_devices < 1:
        raise InputError(f"the number of devices must be >= 1, got {n_devices}")
    if chunk_size < 1:
        raise InputError(f"the chunk size must be >= 1, got {chunk_size}")
    return [range(start, min(start + chunk_size, n_devices)) for start in range(0, n_devices, chunk_size)]


def chunk_path(out_dir: Path, name: str, chunk: range) -> Path:
    """Where the chunk's rows are kept."""
    return out_dir / "chunks" / f"{name}_{chunk.start:07d}_{chunk.stop:07d}.csv"


def check_manifest(out_dir: Path, identity: dict) -> None:
    """Write ``OUT/run.json`` or check that the folder holds the same run (what its rows depend on).

    Raises
    ------
    InputError
        If ``out_dir`` holds the chunks of a different run (another seed, tolerance set, ...).
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / MANIFEST
    if path.exists():
        try:
            previous = json.loads(path.read_text())
        except (OSError, ValueError):
            raise InputError(f"{path} is not a population manifest; use another --out") from None
        if previous != identity:
            changed = sorted(k for k in set(previous) | set(identity) if previous.get(k) != identity.get(k))
            raise InputError(f"{out_dir} holds a different population run (differs in: "
                             f"{', '.join(changed)}); use another --out or delete it")
        return
    path.write_text(json.dumps(identity, indent=1, sort_keys=True) + "\n")


@contextmanager
def dask_client(workers: int, scheduler: str | None) -> Iterator[object]:
    """Yield a ``distributed.Client`` on ``scheduler``, or else on a new local cluster of ``workers`` processes."""
    from distributed import Client, LocalCluster
    if scheduler:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as error:
            raise InputError(f"cannot connect to the Dask scheduler {scheduler!r}: {error}") from None
        with client:
            yield client
        return
    # no dashboard; the scheduler's HTTP routes on a free port, not on 8787 (taken by another cluster: a warning)
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                      scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}, silence_logs=40) as cluster, \
            Client(cluster) as client:
        yield client


def _keep(out_dir: Path, name: str, chunk: range, rows: list[dict]) -> None:
    path = chunk_path(out_dir, name, chunk)
    tmp = path.with_suffix(".tmp")
    write_rows(tmp, rows)
    os.replace(tmp, path)


def _run_in_process(task: Task, chunks: Sequence[range], out_dir: Path, name: str, bar: object) -> None:
    for chunk in chunks:
        _keep(out_dir, name, chunk, task(chunk))
        bar.update(len(chunk))


def _run_on_dask(task: Task, chunks: Sequence[range], out_dir: Path, name: str, bar: object,
                 workers: int, scheduler: str | None, retries: int) -> None:
    from distributed import as_completed
    with dask_client(workers, scheduler) as client:
        futures = {client.submit(task, chunk, key=f"{name}-{chunk.start}-{chunk.stop}",
                                 retries=retries, pure=False): chunk for chunk in chunks}
        try:
            for future in as_completed(futures):
                chunk = futures[future]
                _keep(out_dir, name, chunk, future.result())
                bar.update(len(chunk))
        except BaseException:
            client.cancel(list(futures))
            raise


def run_population(task: Task, n_devices: int, out_dir: Path, name: str, identity: dict, *,
                   chunk_size: int | None = None, workers: int = 0,
                   scheduler: str | None = None, retries: int = 2, progress: bool = True) -> list[dict]:
    """Run ``task`` over devices ``0..n_devices-1`` in chunks; return all rows in index order.

    Parameters
    ----------
    task : callable
        Picklable pure function of a ``range`` of device indices returning one dict per device.
    out_dir : Path
        Output folder: ``run.json``, ``chunks/``; finished chunks found there are reused.
    name : str
        Table name (chunk file prefix).
    identity : dict
        What the rows depend on (JSON-able); a folder holding another identity is refused.
    workers : int
        0: run in this process; >= 1: a local Dask cluster of that many worker processes
        (ignored when ``scheduler`` is given).
    scheduler : str or None
        Address of an existing Dask scheduler (``tcp://host:8786``).
    chunk_size : int or None
        Devices per task; None: :func:`default_chunk_size` (64 with a ``scheduler``).

    Raises
    ------
    PopulationInterruptedError
        On Ctrl-C (KeyboardInterrupt): the finished chunks stay in ``out_dir``.
    """
    from tqdm import tqdm
    out_dir = Path(out_dir)
    check_manifest(out_dir, identity)
    (out_dir / "chunks").mkdir(exist_ok=True)
    if chunk_size is None:                    # (an existing cluster's size is not known here)
        chunk_size = DEFAULT_CHUNK_SIZE if scheduler else default_chunk_size(n_devices, workers)
    chunks = chunk_ranges(n_devices, chunk_size)
    missing = [c for c in chunks if not chunk_path(out_dir, name, c).exists()]
    # a bar only on a terminal, as every bar of the package (cli/progress.py)
    with tqdm(total=n_devices, initial=n_devices - sum(map(len, missing)), unit="device",
              desc=name, file=sys.stderr, disable=not (progress and sys.stderr.isatty())) as bar:
        try:
            if workers == 0 and not scheduler:
                _run_in_process(task, missing, out_dir, name, bar)
            else:
                _run_on_dask(task, missing, out_dir, name, bar, workers, scheduler, retries)
        except KeyboardInterrupt:
            done = sum(chunk_path(out_dir, name, c).exists() for c in chunks)
            raise PopulationInterruptedError(f"interrupted: {done} of {len(chunks)} chunks kept in {out_dir}; "
                                        "run the same command with the same --out to resume") from None
    rows: list[dict] = []
    for chunk in chunks:
        rows.extend(read_rows(chunk_path(out_dir, name, chunk)))
    return rows
