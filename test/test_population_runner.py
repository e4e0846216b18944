"""The chunked runner: same table whatever the workers / chunking, killed worker retried, resume."""

import functools
import os
import signal
import sys
from pathlib import Path

import cloudpickle
import pytest

from gyro_sim_ros.errors import InputError
from gyro_sim_ros.population.commands import sample_population
from gyro_sim_ros.population.runner import PopulationInterruptedError, chunk_path, chunk_ranges, run_population
from gyro_sim_ros.population.sampling import sample_rows
from gyro_sim_ros.population.tolerances import load_tolerances
from gyro_sim_ros.sensor.config import SensorConfig

NOMINAL = SensorConfig()
# The workers of a local cluster cannot import this test module: ship its functions by value.
cloudpickle.register_pickle_by_value(sys.modules[__name__])


def test_chunk_ranges_cover_the_devices_once():
    chunks = chunk_ranges(10, 4)
    assert chunks == [range(0, 4), range(4, 8), range(8, 10)]
    with pytest.raises(InputError):
        chunk_ranges(0, 4)
    with pytest.raises(InputError):
        chunk_ranges(4, 0)


def squares(indices):
    return [{"index": i, "square": float(i) ** 0.5} for i in indices]


def interrupt_at(stop_start, calls, indices):
    calls.append(indices.start)
    if indices.start == stop_start:
        raise KeyboardInterrupt
    return squares(indices)


def test_interrupted_run_keeps_its_chunks_and_resumes(tmp_path):
    identity = {"table": "t"}
    calls = []
    with pytest.raises(PopulationInterruptedError, match="2 of 4 chunks kept"):
        run_population(functools.partial(interrupt_at, 6, calls), 10, tmp_path, "t", identity,
                       chunk_size=3, progress=False)
    assert calls == [0, 3, 6]
    assert not list((tmp_path / "chunks").glob("*.tmp"))
    calls.clear()
    rows = run_population(functools.partial(interrupt_at, -1, calls), 10, tmp_path, "t", identity,
                          chunk_size=3, progress=False)
    assert calls == [6, 9]          # only the missing chunks
    assert rows == squares(range(10))
    with pytest.raises(InputError, match="different population run"):
        run_population(squares, 10, tmp_path, "t", {"table": "other"}, chunk_size=3, progress=False)


def test_no_progress_bar_when_stderr_is_not_a_terminal(tmp_path, capsys):
    # the rule of every bar (issue 11): off in pipes, logs and tests; pytest's stderr is no tty
    rows = run_population(squares, 5, tmp_path, "t", {"table": "t"}, chunk_size=2, progress=True)
    assert rows == squares(range(5))
    assert capsys.readouterr().err == ""


def _sample_table(out: Path, **runner) -> bytes:
    tolerances = load_tolerances("surface_micromachined")
    sample_population(tolerances, NOMINAL, 23, 5, out, **runner)
    return (out / "devices.csv").read_bytes()


@pytest.mark.slow
def test_table_is_bit_identical_whatever_the_workers_and_chunking(tmp_path):
    in_process = _sample_table(tmp_path / "a", workers=0, chunk_size=23)
    two_workers = _sample_table(tmp_path / "b", workers=2, chunk_size=4)
    one_worker = _sample_table(tmp_path / "c", workers=1, chunk_size=7)
    assert in_process == two_workers == one_worker
    assert (tmp_path / "a" / "devices_summary.csv").read_bytes() == \
        (tmp_path / "b" / "devices_summary.csv").read_bytes()


def kill_worker_once(marker_dir, indices):
    """First attempt at the chunk starting at 4: SIGKILL this worker's own process."""
    marker = Path(marker_dir) / f"attempt_{indices.start}"
    if indices.start == 4 and not marker.exists():
        marker.write_text(str(os.getpid()))
        os.kill(os.getpid(), signal.SIGKILL)
    return sample_rows(load_tolerances("surface_micromachined"), NOMINAL, 5, indices)


@pytest.mark.slow
def test_a_killed_workers_chunk_is_retried_not_lost(tmp_path):
    task = functools.partial(kill_worker_once, str(tmp_path))
    rows = run_population(task, 12, tmp_path / "out", "devices", {"table": "devices"}, chunk_size=4,
                          workers=2, progress=False)
    assert (tmp_path / "attempt_4").exists()        # the kill happened
    assert rows == sample_rows(load_tolerances("surface_micromachined"), NOMINAL, 5, range(12))
    assert chunk_path(tmp_path / "out", "devices", range(4, 8)).exists()


@pytest.mark.slow
def test_a_local_cluster_leaves_the_dashboard_port_alone():
    """Two clusters at once (tests, a user's own): the second one does not warn over port 8787."""
    import socket
    import warnings

    from gyro_sim_ros.population.runner import dask_client
    holder = socket.socket()
    try:
        holder.bind(("127.0.0.1", 8787))
    except OSError:
        pass                       # already held by something else: the same situation
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            with dask_client(1, None) as client:
                assert client.submit(sum, [41, 1]).result() == 42
    finally:
        holder.close()
    assert not [w for w in caught if "8787" in str(w.message)]


def test_the_default_chunking_gives_every_worker_chunks(tmp_path):
    """64 per chunk from 256 devices per worker on, else 4 chunks per worker (a small run uses them all)."""
    from gyro_sim_ros.population.runner import default_chunk_size
    assert default_chunk_size(10_000, 2) == 64
    assert default_chunk_size(512, 2) == 64
    assert default_chunk_size(64, 2) == 8
    assert default_chunk_size(64, 0) == 16                 # in this process: as one worker
    assert default_chunk_size(3, 8) == 1
    rows = run_population(squares, 20, tmp_path, "sq", {"kind": "squares"}, workers=0, progress=False)
    assert [r["index"] for r in rows] == list(range(20))
    assert len(list((tmp_path / "chunks").iterdir())) == 4  # chunks of 5 = ceil(20 / 4)


def test_a_run_on_an_existing_cluster_keeps_chunks_of_64(tmp_path, monkeypatch):
    """With --scheduler the cluster's size is unknown here: the default chunks are 64 devices."""
    from gyro_sim_ros.population import runner
    seen = []

    def in_process(task, missing, out_dir, name, bar, workers, scheduler, retries):
        seen.extend(missing)
        runner._run_in_process(task, missing, out_dir, name, bar)
    monkeypatch.setattr(runner, "_run_on_dask", in_process)
    rows = run_population(squares, 100, tmp_path, "sq", {"kind": "squares"}, scheduler="tcp://nowhere:8786",
                          progress=False)
    assert [r["index"] for r in rows] == list(range(100))
    assert seen == [range(0, 64), range(64, 100)]
