"""``bag record``'s block path: the pipeline in blocks, the bag written by a second process.

Checked: :meth:`InputPipeline.push_block` gives the readings, stamps and state of pushing
the samples one by one, through resets, skips, rejections and undecodable inputs; the bag is
byte-identical to ``scenario record`` + ``bag replay --copy-others`` (the per-input path,
which the one-step record was before); errors on either side remove the bag; interrupts
finalize it; the writer process never outlives the recording.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import multiprocessing
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from gyro_sim_ros import bag
from gyro_sim_ros.bag.replay import node_pipeline
from gyro_sim_ros.errors import InputError
from gyro_sim_ros.motion_input import RawSample, Rejection, SampleBlock
from gyro_sim_ros.pipeline import MODEL_T0_NS
from gyro_sim_ros.sensor import SensorConfig, calibrate

START_NS = 1_700_000_000_000_000_000


@pytest.fixture(scope="module")
def calibration():
    return calibrate(SensorConfig.preset("table3"))


def _awkward_inputs() -> list:
    """(RawSample or None, stamp ns) at 1 kHz with every non-plain case in it."""
    samples, ns = [], START_NS
    for k in range(400):
        ns += 1_000_000
        if k == 60:
            ns += 300_000_000                      # a pause longer than max_step_s: a skip
        if k == 150:
            ns -= 5_000_000_000                    # a jump back: a reset
        w = (0.1 * math.sin(k / 9.0), 0.2, -0.05 * k / 400)
        v = (12.0 + 0.01 * k, 0.0, 0.0)
        if k == 90:
            w = (math.nan, 0.0, 0.0)               # non-finite: rejected
        if k == 200:
            samples.append((RawSample(stamp_s=ns / 1e9, frame_id="base_link", angular_velocity=w,
                                      linear_velocity=v), ns - 1_000_000 * 5))   # out of order
            continue
        if k in (250, 251):
            samples.append((None, ns))             # did not decode
            continue
        samples.append((RawSample(stamp_s=ns / 1e9, frame_id="base_link", angular_velocity=w,
                                  linear_velocity=v), ns))
        if k == 300:
            samples.append(samples[-1])            # a duplicate stamp
    return samples


@pytest.mark.slow
def test_push_block_equals_push_one_by_one(calibration):
    config = SensorConfig.preset("table3")
    samples = _awkward_inputs()
    one = node_pipeline(config, calibration, 4)
    one.spare = one.make_triad(MODEL_T0_NS / 1e9)
    stamps, floats, flags, per_input = [], [], [], []
    for raw, ns in samples:
        result = None if raw is None else one.push(raw, ns)
        made = 0 if result is None or isinstance(result, Rejection) else len(result.stamps)
        if made:
            stamps += [one.stamp_ns(s) for s in result.stamps]
            floats += result.floats
            flags += result.flags
        per_input.append(made)
    block = node_pipeline(config, calibration, 4)
    block.spare = block.make_triad(MODEL_T0_NS / 1e9)
    parts, at = [], 0
    for size in (1, 37, 100, 2, 120, 1000):         # blocks of several sizes, cut anywhere
        parts.append(block.push_block(SampleBlock.of_raw(samples[at:at + size])))
        at += size
    ends = np.concatenate([p.ends + sum(len(q.stamps_ns) for q in parts[:i])
                           for i, p in enumerate(parts)])
    assert np.diff(ends, prepend=0).tolist() == per_input
    assert np.concatenate([p.stamps_ns for p in parts]).tolist() == stamps
    got = np.concatenate([p.floats for p in parts])
    assert got.tobytes() == np.array(floats).tobytes()           # bit for bit
    assert np.concatenate([p.flags for p in parts]).tolist() == flags
    assert (block.resets, block.skips, block.skipped_ns) == (one.resets, one.skips, one.skipped_ns) == \
        (1, 1, one.skipped_ns)
    assert block.estimator.counts == one.estimator.counts
    assert sum(block.estimator.counts.values()) == 3
    assert (block.period_ema, block.origin_ns, block.last_model_t) == \
        (one.period_ema, one.origin_ns, one.last_model_t)
    assert block.triad.counters == one.triad.counters


def _digests(folder: Path) -> dict:
    return {f.name: hashlib.sha256(f.read_bytes()).hexdigest() for f in sorted(folder.iterdir())}


@pytest.mark.slow
@pytest.mark.parametrize("compression", ["none", "zstd_fast"])
@pytest.mark.parametrize(("name", "scenario_seed", "message_type"), [
    ("roll_maneuver", None, "twist_stamped"),
    ("multirotor_hover", 11, "imu"),              # seeded random vibration
    ("lane_change", None, "odometry"),
])
def test_one_step_bag_is_byte_identical_to_the_per_input_path(tmp_path, calibration, compression,
                                                              name, scenario_seed, message_type):
    one = bag.record_scenario_bag(name, tmp_path / "one" / "bag", duration_s=0.7, seed=2,
                                  message_type=message_type, compression=compression,
                                  calibration=calibration, scenario_seed=scenario_seed)
    bag.record_scenario(name, tmp_path / "in", duration_s=0.7, message_type=message_type,
                        compression="none", scenario_seed=scenario_seed)
    two = bag.replay_bag(tmp_path / "in", tmp_path / "two" / "bag", seed=2, compression=compression,
                         calibration=calibration, copy_others=True)
    assert _digests(tmp_path / "one" / "bag") == _digests(tmp_path / "two" / "bag")
    assert one.lines()[2:] == two.lines()[2:]
    # every count and the rms error, exactly
    assert dataclasses.replace(one, input_path="", output_path="") == \
        dataclasses.replace(two, input_path="", output_path="")
    assert one.outputs > 0


def _fail_after(monkeypatch, n: int, error: BaseException) -> None:
    """Make the MCAP storage's n-th batched write raise ``error`` (in the writer process too)."""
    from gyro_sim_ros.bag.mcap_storage import McapStorage
    write_frames = McapStorage.write_frames
    calls = [0]

    def failing(self, frames):
        calls[0] += 1
        if calls[0] >= n:
            raise error
        return write_frames(self, frames)
    monkeypatch.setattr(McapStorage, "write_frames", failing)


def _no_children_left(timeout_s: float = 30.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while multiprocessing.active_children() and time.monotonic() < deadline:
        time.sleep(0.05)
    return not multiprocessing.active_children()


@pytest.mark.slow
def test_errors_on_either_side_remove_the_bag_and_end_the_writer(tmp_path, monkeypatch, calibration):
    _fail_after(monkeypatch, 2, OSError(28, "No space left on device"))
    with pytest.raises(InputError, match="cannot write the bag .*No space left"):
        bag.record_scenario_bag("coning", tmp_path / "full", duration_s=3.0, calibration=calibration)
    assert not (tmp_path / "full").exists() and _no_children_left()
    monkeypatch.undo()

    from gyro_sim_ros.pipeline import InputPipeline
    push_block = InputPipeline.push_block
    calls = [0]

    def failing(self, samples, push_one=None):
        calls[0] += 1
        if calls[0] == 3:
            raise RuntimeError("a bug in the main process")
        return push_block(self, samples, push_one)
    monkeypatch.setattr(InputPipeline, "push_block", failing)
    with pytest.raises(RuntimeError, match="a bug"):
        bag.record_scenario_bag("coning", tmp_path / "bug", duration_s=3.0, calibration=calibration)
    assert not (tmp_path / "bug").exists() and _no_children_left()


def _children_of(pid: int) -> list[int]:
    found = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        found += [int(c) for c in (task / "children").read_text().split()]
    return found


def _gone(pid: int, timeout_s: float = 60.0) -> bool:
    """Tell whether process ``pid`` ended (a zombie counts as ended) within the timeout."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except (FileNotFoundError, ProcessLookupError):
            return True
        if state in ("Z", "X"):
            return True
        time.sleep(0.1)
    return False


def _start_bag_record(out: Path) -> subprocess.Popen:
    exe = Path(sys.executable).with_name("gyro-sim")
    return subprocess.Popen([str(exe), "bag", "record", "coning", "--out", str(out),
                             "--duration", "3000"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _wait_for_writer(proc: subprocess.Popen, out: Path, timeout_s: float = 600) -> list[int]:
    """Wait until the recording wrote some MCAP bytes; return its child processes."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        files = list(out.glob("*.mcap")) if out.is_dir() else []
        if files and files[0].stat().st_size > 200_000:
            return _children_of(proc.pid)
        time.sleep(0.2)              # polling the file, not a fixed wait
    proc.kill()
    raise AssertionError("the recording wrote nothing in time")


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL])
def test_signals_finalize_the_bag_and_leave_no_process(tmp_path, signum):
    out = tmp_path / "rec"
    proc = _start_bag_record(out)
    try:
        children = _wait_for_writer(proc, out)
        assert children, "no writer process"
        os.kill(proc.pid, signum)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert all(_gone(pid) for pid in children)
    if signum != signal.SIGKILL:
        assert proc.returncode == 130, err
        assert "Traceback" not in err and "interrupted" in err
    else:                           # the writer finalizes what it was sent, then exits
        deadline = time.monotonic() + 60
        while not (out / "metadata.yaml").exists() and time.monotonic() < deadline:
            time.sleep(0.1)
    from rosbags.rosbag2 import Reader
    info = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    with Reader(out) as reader:             # rosbags reads it whole: it is finished
        counts: dict = {}
        for conn, _, _ in reader.messages():
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
    assert counts == {t["topic_metadata"]["name"]: t["message_count"]
                      for t in info["topics_with_message_count"]}
    assert counts["/base_motion"] == counts["/scenario/angular_acceleration"] > 500
    assert counts["/gyro/true_rate"] > 0


@pytest.mark.parametrize("message_type", ["twist_stamped", "imu", "odometry"])
def test_block_inputs_are_the_decoders_and_the_templates_bytes(message_type):
    from gyro_sim_ros.bag.record import serialized_samples
    from gyro_sim_ros.bag.replay import INPUT_TYPES
    from gyro_sim_ros.bag.scenario_blocks import BlockEncoder, input_blocks, raw_samples
    from gyro_sim_ros.bag.topics import MESSAGE_TYPES
    args = ("multirotor_hover", 1000.0, 0.9, message_type, "imu_base", "/motion", START_NS, 5)
    per_sample = list(serialized_samples(*args).samples)
    scenario_input = input_blocks(*args, size=128)           # blocks cut inside the 4096 chunks
    encoder = BlockEncoder(message_type, "imu_base")
    got_raw, got_motion, got_truth, stamps = [], [], [], []
    for block in scenario_input.blocks:
        got_raw += raw_samples(message_type, "imu_base", block)
        motion, truth = encoder.encode(block)
        got_motion += motion
        got_truth += truth
        stamps += block.log_ns
    assert stamps == [ns for ns, _, _ in per_sample]
    assert got_motion == [m for _, m, _ in per_sample]        # the same bytes
    assert got_truth == [t for _, _, t in per_sample]
    decode = INPUT_TYPES[MESSAGE_TYPES[message_type]]
    decoded = [decode(m) for _, m, _ in per_sample]
    assert [ns for _, ns in got_raw] == [ns for ns, _ in decoded]

    def bits(raw):                 # every float by its bytes (signed zeros too), the rest as is
        return tuple(v if not isinstance(v, tuple) else np.array(v).tobytes()
                     for v in (raw.stamp_s, raw.angular_velocity, raw.linear_velocity,
                               raw.specific_force, raw.orientation, raw.frame_id))
    assert [bits(r) for r, _ in got_raw] == [bits(r) for _, r in decoded]


def test_template_encode_many_is_encode_per_row():
    import struct

    from gyro_sim_ros.bag.record import motion_template
    template = motion_template("imu", "base_link")
    rng = np.random.default_rng(3)
    values = rng.normal(size=(50, 10)) * 10.0 ** rng.integers(-300, 300, size=(50, 10))
    values[0, :3] = [-0.0, math.inf, math.nan]
    sec = rng.integers(0, 2**31, 50)
    nanosec = rng.integers(0, 10**9, 50)
    assert template.encode_many(sec, nanosec, values) == [
        template.encode(int(s), int(n), v.tolist()) for s, n, v in zip(sec, nanosec, values, strict=True)]
    with pytest.raises(struct.error):
        template.encode_many(np.array([2**31]), np.array([0]), values[:1])


def test_block_writes_and_counts_equal_write_reading_per_reading():
    from gyro_sim_ros.bag.replay import ReplayOutput, write_reading
    from gyro_sim_ros.bag.summary import ReplayTally
    from gyro_sim_ros.bag.topics import OUTPUT_FRAME_ID, OUTPUT_TOPICS
    from gyro_sim_ros.bag.writer_process import Block, OutputTemplates, write_block
    from gyro_sim_ros.ros.cdr import ImuEncoder, Vector3StampedEncoder

    class Collector:                               # a BatchedWriter that keeps what it is given
        def __init__(self):
            self.pending, self.written = [], []

        def write(self, connection, log_ns, data):
            self.pending.append((connection.id, log_ns, data))

        def flush(self):
            self.written += self.pending
            self.pending = []

        def write_frames(self, frames):
            self.flush()
            self.written += frames.messages()

    def connection(conn_id):
        return type("C", (), {"id": conn_id})()

    def sink():
        return ReplayOutput(Collector(), {1: connection(11), 2: connection(12)},
                            {t: connection(20 + i) for i, t in enumerate(OUTPUT_TOPICS)},
                            ImuEncoder(OUTPUT_FRAME_ID, [1e-6, 0, 0, 0, 2e-6, 0, 0, 0, 3e-6], None),
                            Vector3StampedEncoder(OUTPUT_FRAME_ID))
    rng = np.random.default_rng(8)
    n_inputs, n_readings = 40, 70
    ends = np.sort(rng.integers(0, n_readings + 1, n_inputs))
    ends[-1] = n_readings
    floats = rng.normal(size=(n_readings, 6, 3)) * 0.1
    floats[5, 2, 1] = math.nan                      # not finite: counted, not written
    floats[9, 4, 0] = math.inf
    flags = rng.random((n_readings, 3, 3)) < np.array([0.97, 0.05, 0.05])[None, :, None]
    stamps = START_NS + np.arange(n_readings, dtype=np.int64) * 1_000_000
    stamps[:3] = [-5, -1, 0]                        # before the epoch: not written (0 is)
    log = [START_NS + 10 * i for i in range(n_inputs)]
    motion = rng.integers(0, 256, (n_inputs, 5), dtype=np.uint8)     # CDR rows
    truth = rng.integers(0, 256, (n_inputs, 9), dtype=np.uint8)
    motion_conn, truth_conn = connection(1), connection(2)

    one, one_tally = sink(), ReplayTally()
    start = 0
    for i, end in enumerate(ends.tolist()):        # the per-reading path, as replay's loop
        one.copy_input(motion_conn, log[i], motion[i].tobytes())
        for r in range(start, end):
            write_reading(one, one_tally, log[i], int(stamps[r]), floats[r].tolist(), flags[r].tolist())
        one.copy_input(truth_conn, log[i], truth[i].tobytes())
        start = end
    one.writer.flush()
    block, block_tally = sink(), ReplayTally(squared_error=[0.0, 0.0, 0.0])
    write_block(block, block_tally, motion_conn, truth_conn,
                Block(None, ends, stamps, floats, flags), lambda _: (log, motion, truth),
                OutputTemplates.of(block))
    assert block.writer.written == one.writer.written
    assert dataclasses.asdict(block_tally) == dataclasses.asdict(one_tally)
    assert one_tally.non_finite == 2 and 0 < one_tally.unlocked and 0 < one_tally.outputs


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="F_GETPIPE_SZ is Linux's")
def test_the_block_pipe_holds_several_blocks(tmp_path):
    """The main process hands a block over without waiting for the writer to be in recv.

    A block of 500 inputs pickles to ~170 KB: the default 64 KiB pipe made the main process
    wait whenever the writer was busy (0.45 s of a 30 s record's 1.9 s wall, measured).
    """
    import fcntl

    from gyro_sim_ros.bag._rosbag2 import prepare_out_dir
    from gyro_sim_ros.bag.replay import ReplayInput
    from gyro_sim_ros.bag.scenario_bag import scenario_connection
    from gyro_sim_ros.bag.topics import TRUTH_TOPIC, VECTOR3STAMPED
    from gyro_sim_ros.bag.writer_process import PIPE_BYTES, WriterProcess
    source = ReplayInput.of_connections(Path("scenario:x"), [scenario_connection(1, "/base_motion",
                                                                                 "geometry_msgs/msg/TwistStamped")],
                                        [scenario_connection(2, TRUTH_TOPIC, VECTOR3STAMPED)], 0)
    out = prepare_out_dir(tmp_path / "bag")
    with WriterProcess(out, source, np.zeros(3), "none", lambda inputs: None) as writer:
        size = fcntl.fcntl(writer.conn.fileno(), fcntl.F_GETPIPE_SZ)
        limit = int(Path("/proc/sys/fs/pipe-max-size").read_text())
        assert size >= min(PIPE_BYTES, limit) >= 3 * 170_000
        writer.abort()
    assert not writer.process.is_alive()
    assert not out.exists() or not any(out.iterdir())
