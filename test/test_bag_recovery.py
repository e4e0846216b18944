"""Crashes and truncated bags: signals during a real recording, truncation at several offsets.

The expected counts come from the intact file read by the ``mcap`` package (its chunk
index and each chunk's own records), not from the recovery code: a cut at byte X keeps
exactly the messages of the chunks that end at or before X.
"""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from gyro_sim_ros import bag
from gyro_sim_ros.bag.recover import RecoveredReader
from gyro_sim_ros.errors import InputError

#: Uncompressed chunks of 768 KiB: ~3400 samples (two messages each) per chunk.
CHUNK_BYTES = 768 * 1024


def _mcap(folder: Path) -> Path:
    return next(folder.glob("*.mcap"))


def _chunk_spans(path: Path) -> list[tuple[int, int]]:
    """(end offset [bytes], message count) of each chunk of an intact MCAP file."""
    from mcap.reader import make_reader
    from mcap.records import Chunk, Message
    from mcap.stream_reader import StreamReader, breakup_chunk
    data = path.read_bytes()
    with path.open("rb") as f:
        indexes = make_reader(f).get_summary().chunk_indexes
    spans = []
    for index in indexes:
        record = data[index.chunk_start_offset:index.chunk_start_offset + index.chunk_length]
        chunk = next(r for r in StreamReader(io.BytesIO(record), skip_magic=True,
                                             emit_chunks=True).records if isinstance(r, Chunk))
        spans.append((index.chunk_start_offset + index.chunk_length,
                      sum(isinstance(r, Message) for r in breakup_chunk(chunk))))
    return spans


def _intact_messages(folder: Path):
    from rosbags.rosbag2 import Reader
    with Reader(folder) as reader:
        return [(c.topic, ns, bytes(d)) for c, ns, d in reader.messages()]


@pytest.fixture(scope="module")
def multi_chunk(tmp_path_factory):
    folder = bag.record_scenario("coning", tmp_path_factory.mktemp("multi") / "bag",
                                 duration_s=12.0, compression="none")
    spans = _chunk_spans(_mcap(folder))
    assert len(spans) >= 3, spans
    return folder, spans


def _cut(src: Path, dst: Path, size: int) -> Path:
    dst.mkdir()
    data = _mcap(src).read_bytes()[:size]
    (dst / "bag.mcap").write_bytes(data)        # no metadata.yaml: as a killed recorder
    return dst


def test_truncation_at_several_offsets_recovers_every_complete_chunk(tmp_path, multi_chunk):
    folder, spans = multi_chunk
    intact = _intact_messages(folder)
    ends = [end for end, _ in spans]
    offsets = [ends[0] - 1, ends[0], (ends[0] + ends[1]) // 2, ends[1] + 7, ends[-1],
               _mcap(folder).stat().st_size - 1]
    for k, size in enumerate(offsets):
        expected = sum(n for end, n in spans if end <= size)
        cut = _cut(folder, tmp_path / f"cut{k}", size)
        if expected == 0:
            with pytest.raises(InputError, match="no complete chunk could be recovered"):
                bag.replay_bag(cut, tmp_path / f"out{k}")
            continue
        reader = RecoveredReader(_mcap(cut))
        got = [(c.topic, ns, bytes(d)) for c, ns, d in reader.messages()]
        assert reader.recovery.messages == expected == len(got), (size, spans)
        assert got == intact[:expected]          # the first chunks' messages, unchanged
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert sum(counts.values()) == expected


def test_strict_refuses_and_empty_or_foreign_files_keep_clear_errors(tmp_path, multi_chunk):
    folder, spans = multi_chunk
    cut = _cut(folder, tmp_path / "cut", spans[1][0] + 3)
    with pytest.raises(InputError, match="is truncated .*refused .--strict"):
        bag.replay_bag(cut, tmp_path / "out", strict=True)
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "empty.mcap").write_bytes(b"")
    with pytest.raises(InputError, match="no metadata.yaml"):
        bag.replay_bag(empty, tmp_path / "out")
    foreign = tmp_path / "foreign.mcap"
    foreign.write_bytes(b"PK\x03\x04 a zip file, not a bag" * 10)
    with pytest.raises(InputError, match="cannot read the bag"):
        bag.replay_bag(foreign, tmp_path / "out")
    magic_only = tmp_path / "magic"
    magic_only.mkdir()
    (magic_only / "m.mcap").write_bytes(b"\x89MCAP0\r\n\x01\x00")
    with pytest.raises(InputError, match="truncated and no complete chunk"):
        bag.replay_bag(magic_only, tmp_path / "out")
    assert not (tmp_path / "out").exists()


# --------------------------------------------------------------------------- #
# Signals during a real recording
# --------------------------------------------------------------------------- #
def _start_recording(out: Path) -> subprocess.Popen:
    exe = Path(sys.executable).with_name("gyro-sim")
    return subprocess.Popen([str(exe), "scenario", "record", "coning", "--out", str(out),
                             "--duration", "3000"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _wait_for_chunks(proc: subprocess.Popen, out: Path, chunks: int, timeout_s: float = 600):
    """Wait until the recording's file holds ``chunks`` zstd chunks' worth of samples."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        files = list(out.glob("*.mcap")) if out.is_dir() else []
        if files and len(_chunks_on_disk(files[0])) >= chunks:
            return
        time.sleep(0.2)              # polling the file itself, not a fixed wait
    proc.kill()
    raise AssertionError("the recording wrote no chunks in time")


def _chunks_on_disk(path: Path) -> list:
    """Complete chunk records in a (growing) MCAP file, read with the mcap package."""
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader
    found = []
    with path.open("rb") as f:
        try:
            for record in StreamReader(f, emit_chunks=True).records:
                if isinstance(record, Chunk):
                    found.append(record)
        except Exception:        # the incomplete record at the end
            pass
    return found


def _interrupt_after_chunks(proc: subprocess.Popen, out: Path, signum: int) -> str:
    """Send ``signum`` once ``out`` holds two chunks; the process's stderr (it must exit 130)."""
    try:
        _wait_for_chunks(proc, out, 2)
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err
    return err


def _finished_bag_counts(out: Path) -> dict[str, int]:
    """Messages per topic of a finished bag, checked against its metadata.yaml (counts, duration)."""
    info = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    messages = _intact_messages(out)             # rosbags reads it whole: it is finished
    assert len(messages) == info["message_count"]
    counts = {}
    for topic, _, _ in messages:
        counts[topic] = counts.get(topic, 0) + 1
    assert counts == {t["topic_metadata"]["name"]: t["message_count"]
                      for t in info["topics_with_message_count"]}
    stamps = [ns for _, ns, _ in messages]
    assert info["duration"]["nanoseconds"] == max(stamps) - min(stamps)
    return counts


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_recording_finalizes_its_bag(tmp_path, signum):
    out = tmp_path / "rec"
    _interrupt_after_chunks(_start_recording(out), out, signum)
    counts = _finished_bag_counts(out)
    assert sum(counts.values()) > 2 * 3000
    assert counts["/base_motion"] == counts["/scenario/angular_acceleration"]


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_replay_finalizes_its_bag(tmp_path, signum):
    source = bag.record_scenario("coning", tmp_path / "in", duration_s=300.0)
    out = tmp_path / "out"
    exe = Path(sys.executable).with_name("gyro-sim")
    proc = subprocess.Popen([str(exe), "bag", "replay", str(source), "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    err = _interrupt_after_chunks(proc, out, signum)
    assert f"bag {str(out)!r} finalized" in err
    counts = _finished_bag_counts(out)
    # stopped part-way, between two inputs: every input copied has its reading (the first
    # only sets the model time origin), every reading its three Vector3 topics
    inputs = counts["/base_motion"]
    assert 2 < inputs < 300 * 1000
    assert counts["/gyro/true_rate"] == counts["/gyro/in_phase"] == counts["/gyro/quadrature"] == inputs - 1
    assert 0 < counts["/imu/data_raw"] <= inputs - 1


@pytest.mark.slow
def test_killed_recording_leaves_every_complete_chunk_recoverable(tmp_path):
    out = tmp_path / "rec"
    proc = _start_recording(out)
    try:
        _wait_for_chunks(proc, out, 2)
        os.kill(proc.pid, signal.SIGKILL)
        proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert not (out / "metadata.yaml").exists()
    on_disk = _chunks_on_disk(_mcap(out))
    from mcap.records import Message
    from mcap.stream_reader import breakup_chunk
    expected = sum(sum(isinstance(r, Message) for r in breakup_chunk(c)) for c in on_disk)
    reader = RecoveredReader(_mcap(out))
    assert reader.recovery.messages == expected > 0
    # the same prefix as an intact recording of the same scenario (deterministic)
    got = [(c.topic, ns, bytes(d)) for c, ns, d in reader.messages()]
    span_s = (got[-1][1] - got[0][1]) / 1e9
    intact = bag.record_scenario("coning", tmp_path / "intact", duration_s=span_s + 1.0)
    assert got == _intact_messages(intact)[:expected]


@pytest.mark.slow
def test_cli_replay_of_a_truncated_bag_says_so(tmp_path, multi_chunk):
    folder, spans = multi_chunk
    cut = _cut(folder, tmp_path / "cut", spans[0][0] + 100)
    exe = Path(sys.executable).with_name("gyro-sim")
    done = subprocess.run([str(exe), "bag", "replay", str(cut), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr
    assert f"recovered {spans[0][1]} messages from the truncated file" in done.stdout
    strict = subprocess.run([str(exe), "bag", "replay", str(cut), "--out",
                             str(tmp_path / "o2"), "--strict"],
                            capture_output=True, text=True, timeout=300)
    assert strict.returncode == 2 and "refused (--strict)" in strict.stderr
    assert "Traceback" not in strict.stderr and not (tmp_path / "o2").exists()


def test_an_interrupt_waits_for_the_end_of_a_batch():
    from gyro_sim_ros.bag.batched_writes import BatchedWriter
    from gyro_sim_ros.bag.interrupts import Interrupted, deferred_interrupts, raise_if_interrupted

    class Sink:                                 # a writer without write_many: one write per message
        storage = None

        def __init__(self):
            self.written = []

        def write(self, connection, log_ns, data):
            self.written.append(data)
    sink = Sink()
    batches = BatchedWriter(sink)
    with pytest.raises(Interrupted):
        with deferred_interrupts():
            batches.write("motion", 1, b"motion")
            os.kill(os.getpid(), signal.SIGINT)
            batches.write("truth", 1, b"truth")
            batches.flush()                     # the sample's pair is written, then it raises
            batches.write("motion", 2, b"next sample")
    assert sink.written == [b"motion", b"truth"]
    raise_if_interrupted()                      # and the signal is not raised twice
