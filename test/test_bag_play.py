"""``gyro-sim bag play``: the schedule (pure), the plan, and the live player over real DDS.

The schedule and plan tests need no ROS. The live tests start ``gyro-sim bag play`` (and
``gyro_node``) as processes on a fresh ROS domain (conftest.make_ros_env: unique
ROS_DOMAIN_ID, LOCALHOST discovery), subscribe from an in-process probe, wait on the graph
and on the messages (never a fixed sleep) and end every process. Expected values come from
the bag read by the ``mcap`` package (not the player's rosbags reader) and from the offline
``gyro-sim bag replay``.
"""

from __future__ import annotations

import signal
import struct
import subprocess
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from gyro_sim_ros import bag
from gyro_sim_ros.bag.play_plan import offered_qos, opened_plan
from gyro_sim_ros.bag.play_report import PlayReport
from gyro_sim_ros.bag.play_schedule import (
    CLOCK,
    MESSAGE,
    PlayOptions,
    play_events,
    play_start_ns,
    publish_tick,
)
from gyro_sim_ros.cli import main
from gyro_sim_ros.errors import InputError

MS = 1_000_000

# The fixture ros: a fresh ROS domain, a probe on it, every process ended after (and a
# gyro_node must end with exit 0, no traceback); the installed package warmed up first.
pytest_plugins = ["node_fixtures"]


def _events(log_ms, options, start_ms=0, passes=None):
    items = [(int(t * MS), f"m{k}") for k, t in enumerate(log_ms)]
    return list(play_events(lambda: iter(items), start_ms * MS, options, passes))


def _messages(events):
    return [(e.wall_ns, e.bag_ns, e.pass_index, e.item) for e in events if e.kind == MESSAGE]


# --------------------------------------------------------------------------- #
# The schedule (pure)
# --------------------------------------------------------------------------- #
def test_schedule_scales_log_time_by_the_rate():
    for rate in (1.0, 2.0, 0.5):
        got = _messages(_events([0, 10, 25, 40], PlayOptions(rate=rate)))
        assert [w for w, *_ in got] == [round(t * MS / rate) for t in (0, 10, 25, 40)]
        assert [item for *_, item in got] == ["m0", "m1", "m2", "m3"]
        assert all(p == 0 for _, _, p, _ in got)


def test_schedule_start_offset_drops_earlier_messages_and_starts_there():
    options = PlayOptions(start_offset_s=0.012)
    start = play_start_ns(0, options)
    assert start == 12 * MS
    got = _messages(_events([0, 10, 12, 25], options, start_ms=12))
    assert got == [(0, 12 * MS, 0, "m2"), (13 * MS, 25 * MS, 0, "m3")]
    with pytest.raises(InputError, match="beyond the end of the bag"):
        play_start_ns(0, PlayOptions(start_offset_s=1.0), bag_end_ns=500 * MS)


def test_schedule_loop_restarts_at_the_end_of_each_pass():
    got = _messages(_events([0, 10, 30], PlayOptions(loop=True, rate=2.0), passes=3))
    # pass k starts where pass k-1 published its last message (rosbag2 restarts at once)
    pass_span = 15 * MS
    expected = [(k * pass_span + w, t * MS, k, f"m{i}")
                for k in range(3) for i, (w, t) in enumerate([(0, 0), (5 * MS, 10), (15 * MS, 30)])]
    assert got == expected
    once = _messages(_events([0, 10, 30], PlayOptions(loop=False), passes=3))
    assert len(once) == 3


def test_schedule_clock_follows_bag_time_scaled_by_the_rate():
    options = PlayOptions(rate=2.0, clock_hz=100.0, start_offset_s=0.0)
    start = 5_000 * MS
    log_ms = [5_000 + 7 * k for k in range(20)]           # 5.000 .. 5.133 s
    events = _events(log_ms, options, start_ms=5_000)
    ticks = [e for e in events if e.kind == CLOCK]
    walls = [e.wall_ns for e in events]
    assert walls == sorted(walls)
    assert events[0].kind == CLOCK and events[0].bag_ns == start     # a clock before any message
    # a tick every 10 ms of wall time carries 20 ms more bag time, up to the last message
    assert [t.wall_ns for t in ticks] == [10 * MS * j for j in range(len(ticks))]
    assert [t.bag_ns for t in ticks] == [start + 20 * MS * j for j in range(len(ticks))]
    last_wall = max(e.wall_ns for e in events if e.kind == MESSAGE)
    assert ticks[-1].wall_ns <= last_wall < ticks[-1].wall_ns + 10 * MS
    # a clock tick carries the time of the messages due with it
    for e in events:
        if e.kind == MESSAGE:
            before = [t for t in ticks if t.wall_ns <= e.wall_ns][-1]
            assert before.bag_ns <= e.bag_ns < before.bag_ns + 20 * MS


def test_schedule_clock_jumps_back_with_each_loop_pass():
    events = _events([0, 10, 20, 30, 40], PlayOptions(loop=True, clock_hz=200.0), passes=2)
    ticks = [(e.wall_ns, e.bag_ns, e.pass_index) for e in events if e.kind == CLOCK]
    first = [t for t in ticks if t[2] == 0]
    second = [t for t in ticks if t[2] == 1]
    assert [b for _, b, _ in first] == [5 * MS * j for j in range(9)]      # 0 .. 40 ms
    assert second[0][1] < first[-1][1]                                     # jumps back
    assert all(b == w - 40 * MS for w, b, _ in second)                     # pass origin 40 ms


def test_an_overdue_clock_tick_goes_out_at_most_once_per_period():
    period = 10 * MS
    assert publish_tick(100 * MS, 105 * MS, 95 * MS, period)           # on time: always
    assert not publish_tick(100 * MS, 115 * MS, 108 * MS, period)      # overdue, one sent 7 ms ago
    assert publish_tick(100 * MS, 115 * MS, 104 * MS, period)          # overdue, none for 11 ms
    assert publish_tick(100 * MS, 500 * MS, None, period)              # the first one


def test_options_reject_bad_values():
    for kwargs, match in [({"rate": 0.0}, "rate"), ({"rate": float("nan")}, "rate"),
                          ({"rate": 1e6}, "rate"), ({"start_offset_s": -1.0}, "start offset"),
                          ({"clock_hz": 0.0}, "clock"), ({"clock_hz": 1e6}, "clock"),
                          ({"topics": ()}, "topics")]:
        with pytest.raises(InputError, match=match):
            PlayOptions(**kwargs)


def test_offered_qos_is_the_recorded_one_unless_none_or_mixed():
    from rosbags.interfaces import QosDurability, QosReliability

    from gyro_sim_ros.bag._rosbag2 import sensor_qos
    recorded = sensor_qos(50)
    assert offered_qos([recorded, sensor_qos(7)]) == (recorded, None)      # depth is local
    default, note = offered_qos([])
    assert (default.reliability, default.durability, default.depth) == (
        QosReliability.RELIABLE, QosDurability.VOLATILE, 10) and "no QoS recorded" in note
    best_effort = sensor_qos(5)._replace(reliability=QosReliability.BEST_EFFORT)
    mixed, note = offered_qos([recorded, best_effort])
    assert mixed.depth == 10 and "2 different recorded QoS" in note


def test_report_lateness_quantiles():
    report = PlayReport()
    for k in range(100):
        report.published("/a" if k % 2 else "/b", k * 100_000)   # 0 .. 9.9 ms
    assert report.per_topic == {"/a": 50, "/b": 50}
    assert report.late_ms(1.0) == pytest.approx(9.9)
    assert 4.9 <= report.late_ms(0.5) <= 5.1
    assert any(line.startswith("lateness:") for line in report.lines())


# --------------------------------------------------------------------------- #
# The plan (a recorded bag, no ROS)
# --------------------------------------------------------------------------- #
@pytest.fixture(scope="module")
def coning_bag(tmp_path_factory):
    return bag.record_scenario("coning", tmp_path_factory.mktemp("play") / "coning",
                               duration_s=2.0)


def _mcap_messages(folder: Path) -> dict:
    """{topic: [(log ns, bytes)]} read by the mcap package (independent of rosbags)."""
    from mcap.reader import make_reader
    out: dict = {}
    with next(Path(folder).glob("*.mcap")).open("rb") as f:
        for _, channel, message in make_reader(f).iter_messages(log_time_order=True):
            out.setdefault(channel.topic, []).append((message.log_time, bytes(message.data)))
    return out


def test_plan_filters_topics_and_keeps_the_recorded_qos(coning_bag):
    stored = _mcap_messages(coning_bag)
    with opened_plan(coning_bag, PlayOptions(topics=("/base_motion",))) as (plan, recovery):
        assert recovery is None
        assert [t.topic for t in plan.topics] == ["/base_motion"]
        topic = plan.topics[0]
        assert topic.msgtype == "geometry_msgs/msg/TwistStamped" and topic.qos_note is None
        assert (topic.qos.reliability.name, topic.qos.depth) == ("RELIABLE", 10)
        got = list(plan.pass_messages())
        assert [(ns, data) for ns, (_, data) in got] == stored["/base_motion"]
    with opened_plan(coning_bag, PlayOptions()) as (plan, _):
        assert {t.topic for t in plan.topics} == set(stored)
    with pytest.raises(InputError, match="has no topic '/nope'"):
        with opened_plan(coning_bag, PlayOptions(topics=("/nope",))):
            pass
    with pytest.raises(InputError, match="beyond the end of the bag"):
        with opened_plan(coning_bag, PlayOptions(start_offset_s=2.5)):
            pass


@pytest.mark.parametrize("argv, message", [
    (["--rate", "0"], "must be finite and > 0"),
    (["--rate", "-2"], "must be finite and > 0"),
    (["--rate", "5000"], "rate must be in"),
    (["--clock", "0"], "must be finite and > 0"),
    (["--clock", "1e6"], "clock rate must be in"),
    (["--start-offset", "-1"], "must be finite and >= 0"),
    (["--start-offset", "9"], "beyond the end of the bag"),
    (["--topics", "/nope"], "has no topic '/nope'"),
])
def test_cli_bad_arguments_exit_2(coning_bag, capsys, argv, message):
    try:
        code = main(["bag", "play", str(coning_bag), *argv])
    except SystemExit as exc:          # argparse's usage errors
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_cli_missing_bag_exits_2(tmp_path, capsys):
    assert main(["bag", "play", str(tmp_path / "none")]) == 2
    assert "no such file or folder" in capsys.readouterr().err


@pytest.mark.ros
def test_player_qos_and_types_in_rclpy_terms():
    """The recorded QoS becomes the same rclpy QoSProfile; a type not installed is an InputError."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, ReliabilityPolicy
    from rosbags.interfaces import QosDurability, QosLiveliness, QosReliability, QosTime

    from gyro_sim_ros.bag._rosbag2 import sensor_qos
    from gyro_sim_ros.ros.bag_player import message_class, rclpy_qos
    recorded = sensor_qos(7)._replace(reliability=QosReliability.BEST_EFFORT,
                                      durability=QosDurability.TRANSIENT_LOCAL,
                                      liveliness=QosLiveliness.MANUAL_BY_TOPIC,
                                      deadline=QosTime(0, 250_000_000),
                                      lifespan=QosTime(2, 5))
    profile = rclpy_qos(recorded)
    assert (profile.history, profile.depth) == (HistoryPolicy.KEEP_LAST, 7)
    assert profile.reliability == ReliabilityPolicy.BEST_EFFORT
    assert profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert profile.liveliness == LivelinessPolicy.MANUAL_BY_TOPIC
    assert profile.deadline.nanoseconds == 250_000_000
    assert profile.lifespan.nanoseconds == 2_000_000_005
    unknown = rclpy_qos(sensor_qos(0)._replace(reliability=QosReliability.UNKNOWN))
    assert unknown.reliability == ReliabilityPolicy.RELIABLE and unknown.depth == 10
    from geometry_msgs.msg import TwistStamped
    assert message_class("geometry_msgs/msg/TwistStamped") is TwistStamped
    with pytest.raises(InputError, match="my_pkg/msg/Thing is not installed"):
        message_class("my_pkg/msg/Thing")


# --------------------------------------------------------------------------- #
# Live, over DDS
# --------------------------------------------------------------------------- #
def _stamp_ns(cdr: bytes) -> int:
    """header.stamp of a serialized stamped message (CDR: 4-byte encapsulation, sec, nanosec)."""
    sec, nanosec = struct.unpack_from("<iI", cdr, 4)
    return sec * 1_000_000_000 + nanosec


def _play_cmd(venv_bin, bag_dir, *args):
    return [venv_bin / "gyro-sim", "bag", "play", bag_dir, *args]


class ReceivedList(list):
    """A list of (sent ns, bytes) with the received timestamps [ns] alongside."""

    def __init__(self) -> None:
        super().__init__()
        self.received: list[int] = []


def _raw_recorder(probe, msg_type, topic, qos):
    """Record (DDS source timestamp [ns], CDR bytes) of ``topic``; ``got.received`` the arrivals.

    The source timestamp is when the publisher sent a message, the received timestamp when
    the middleware here got it: both time the player and DDS, not this probe's (loaded)
    Python callbacks.
    """
    got = ReceivedList()

    def keep(data, info):
        got.append((int(info["source_timestamp"]), data))
        got.received.append(int(info["received_timestamp"]))
    probe.node.create_subscription(msg_type, topic, keep, qos, raw=True)
    return got


@pytest.mark.ros
@pytest.mark.slow
def test_live_play_delivers_every_message_unchanged_on_time_with_clock(ros, coning_bag):
    """Every message, same bytes, reliable QoS; send and arrival timing; /clock; at --rate 2."""
    from geometry_msgs.msg import TwistStamped
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    stored = _mcap_messages(coning_bag)["/base_motion"]
    rate = 2.0
    got = _raw_recorder(ros.probe, TwistStamped, "/base_motion", QoSProfile(depth=5000))
    clock = _raw_recorder(ros.probe, Clock, "/clock",
                          QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT))
    play = ros.start("play", _play_cmd(ros.bin, coning_bag, "--topics", "/base_motion",
                                        "--rate", str(rate), "--clock", "100",
                                        "--wait-for-subscribers"))
    assert ros.probe.wait_publishers("/base_motion", timeout=60, procs=[play])
    info = ros.probe.node.get_publishers_info_by_topic("/base_motion")
    assert [i.qos_profile.reliability.name for i in info] == ["RELIABLE"]   # as recorded
    assert [i.qos_profile.durability.name for i in info] == ["VOLATILE"]
    with _spinning(ros.probe):      # callbacks on a thread: the probe keeps up with 2 kHz
        assert _wait(lambda: len(got) >= len(stored) or not play.alive(), 120, [])
        assert _wait(lambda: len(got) >= len(stored), 10, []), (len(got), play.log())
        assert _wait(lambda: not play.alive(), 60, []), play.log()      # it ends by itself
    assert play.p.returncode == 0, play.log()
    assert [data for _, data in got] == [data for _, data in stored]          # every one, unchanged
    assert "played:     2001 messages" in play.log()
    # timing: send (and arrival) time - the first's vs (log time - first log time) / rate
    log_ns = np.array([ns for ns, _ in stored], dtype=np.int64)
    sent = np.array([t for t, _ in got], dtype=np.int64)
    # tolerances [ms] (median |deviation|, 95 %, total span): one 1 ms timer tick plus the
    # wait for a core on an oversubscribed 2-core machine; arrivals add DDS delivery
    arrived = np.array(got.received, dtype=np.int64)
    for name, times, (median_ms, p95_ms, span_ms) in (("send", sent, (3.0, 25.0, 50.0)),
                                                      ("arrival", arrived, (10.0, 50.0, 100.0))):
        residual_ms = ((times - times[0]) - (log_ns - log_ns[0]) / rate) / 1e6
        spread = residual_ms - np.median(residual_ms)
        print(f"{name} timing vs the bag: median |deviation| {np.median(np.abs(spread)):.3f} ms, "
              f"95 % {np.percentile(np.abs(spread), 95):.3f} ms, max {np.abs(spread).max():.3f} ms")
        assert np.median(np.abs(spread)) <= median_ms, name
        assert np.percentile(np.abs(spread), 95) <= p95_ms, name
        assert abs(residual_ms[-1] - np.median(residual_ms)) <= span_ms, name  # total span
    # /clock: monotonic, the bag time at 2x: 20 ms of bag time per 10 ms tick
    values = np.array([_stamp_ns(data) for _, data in clock], dtype=np.int64)
    assert len(values) >= 20, len(values)
    assert np.all(np.diff(values) > 0)
    assert values[0] >= log_ns[0] and values[-1] <= log_ns[-1]
    assert np.all((values - log_ns[0]) % (20 * MS) == 0)
    clock_sent = np.array([t for t, _ in clock], dtype=np.int64)
    bag_from_clock_ms = (values - log_ns[0]) / 1e6
    expected_ms = (clock_sent - sent[0]) * rate / 1e6
    assert np.median(np.abs(bag_from_clock_ms - expected_ms)) <= 25.0 * rate


@pytest.mark.ros
@pytest.mark.slow
def test_live_play_of_a_truncated_bag_says_what_it_recovered(tmp_path, venv_bin):
    from conftest import make_ros_env
    src = bag.record_scenario("coning", tmp_path / "long", duration_s=8.0, compression="none")
    data = next(src.glob("*.mcap")).read_bytes()
    cut = tmp_path / "cut"
    cut.mkdir()
    (cut / "bag.mcap").write_bytes(data[:int(len(data) * 0.7)])     # no metadata.yaml: killed
    from gyro_sim_ros.bag.recover import RecoveredReader
    expected = RecoveredReader(cut / "bag.mcap").recovery.messages
    assert 0 < expected < sum(len(v) for v in _mcap_messages(src).values())
    env = make_ros_env()
    done = subprocess.run([str(c) for c in _play_cmd(venv_bin, cut, "--rate", "20")], env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"truncated:  recovered {expected} messages from the truncated file" in done.stdout
    assert f"played:     {expected} messages" in done.stdout
    strict = subprocess.run([str(c) for c in _play_cmd(venv_bin, cut, "--strict")], env=env,
                            capture_output=True, text=True, timeout=300)
    assert strict.returncode == 2 and "refused (--strict)" in strict.stderr
    assert "Traceback" not in strict.stderr
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "bag.mcap").write_bytes(data[:100])
    none = subprocess.run([str(c) for c in _play_cmd(venv_bin, empty)], env=env,
                          capture_output=True, text=True, timeout=300)
    assert none.returncode == 2 and "no complete chunk could be recovered" in none.stderr


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_looping_play_from_an_offset_until_interrupted(ros, coning_bag, signum):
    """--loop --start-offset live: passes of the bag from the offset, then exit 130 on a signal."""
    from geometry_msgs.msg import TwistStamped
    from rclpy.qos import QoSProfile
    stored = _mcap_messages(coning_bag)["/base_motion"]
    offset_ns = 1_500 * MS
    tail = [data for ns, data in stored if ns >= stored[0][0] + offset_ns]
    got = _raw_recorder(ros.probe, TwistStamped, "/base_motion", QoSProfile(depth=5000))
    play = ros.start("play", _play_cmd(ros.bin, coning_bag, "--loop", "--rate", "2",
                                        "--start-offset", "1.5", "--topics", "/base_motion",
                                        "--wait-for-subscribers"))
    with _spinning(ros.probe):
        assert _wait(lambda: len(got) >= 2 * len(tail) + 10, 120, [play]), (len(got), play.log())
        play.p.send_signal(signum)
        play.p.wait(timeout=30)
    received = [data for _, data in got]
    passes = len(received) // len(tail) + 1
    assert received == (tail * passes)[:len(received)]      # passes, each from the offset
    log = play.log()
    assert play.p.returncode == 130, log
    assert "Traceback" not in log and "interrupted" in log and "(interrupted)" in log


@contextmanager
def _spinning(probe):
    """Spin ``probe`` on a thread within the block (the test thread only polls its buffers)."""
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            probe.executor.spin_once(timeout_sec=0.05)
    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join(timeout=10)


def _wait(predicate, timeout_s, procs) -> bool:
    """Poll ``predicate`` (set by the spinning thread) until true; False on timeout."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if predicate():
            return True
        for p in procs:
            assert p.alive(), f"{p.name} exited with {p.p.returncode}:\n{p.log()[-3000:]}"
        time.sleep(0.05)
    return predicate()


def _replay_outputs(folder: Path) -> dict:
    """{topic: {stamp ns: bytes}} of an offline replay's outputs."""
    return {topic: {_stamp_ns(data): data for _, data in items}
            for topic, items in _mcap_messages(folder).items()
            if topic in ("/imu/data_raw", "/gyro/true_rate")}


#: Playback speed of the live-node test: the node's physics costs about a real-time second
#: per simulated second on this shared 2-core machine, so at rate 1 it cannot keep up and its
#: best-effort subscription drops inputs; with sim time the physics does not depend on the rate.
PLAY_RATE = 0.25


@pytest.mark.ros
@pytest.mark.slow
def test_live_node_fed_by_play_publishes_what_the_offline_replay_wrote(ros, tmp_path):
    """gyro_node (use_sim_time) fed by ``bag play --clock`` vs ``gyro-sim bag replay``, same seed.

    The node takes model time from the header stamps, so for the same input sequence the
    physics is the same step for step: every reading byte-identical. The node's
    subscription is best effort (sensor-data QoS, keep last 5), so under load it can miss
    inputs; the node's /diagnostics ``received`` count says how many it got. Then the
    readings up to the first missed input are still byte-identical, and after it the
    tolerance derived in docs/BAGS.md ("Play") holds.
    """
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import Vector3Stamped
    from node_harness import diag_values, node_cmd
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import Imu
    bag_dir = tmp_path / "scenario"
    run = subprocess.run([str(ros.bin / "gyro-sim"), "scenario", "record", "coning", "--out",
                          str(bag_dir), "--duration", "2"], env=ros.env, capture_output=True,
                         text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    expected = _offline_replay(ros, bag_dir, tmp_path / "offline")
    n_inputs = len(_mcap_messages(bag_dir)["/base_motion"])
    imu = _raw_recorder(ros.probe, Imu, "/imu/data_raw", QoSProfile(depth=10000))
    true_rate = _raw_recorder(ros.probe, Vector3Stamped, "/gyro/true_rate", QoSProfile(depth=10000))
    diagnostics = []
    ros.probe.node.create_subscription(DiagnosticArray, "/diagnostics", diagnostics.append, 50)
    node = ros.start("gyro_node", node_cmd(ros.bin, f"calibration_cache:={ros.cache}",
                                           "use_sim_time:=true", "seed:=0",
                                           "diagnostics_period_s:=0.25", "aux_rate_hz:=1000.0",
                                           # a stall under load is held, not skipped: a skip moves
                                           # model time (docs/BAGS.md "Play"), nothing to compare
                                           "max_step_s:=1.0"))
    assert ros.probe.wait_subscribers("/base_motion", timeout=120, procs=[node])
    assert ros.probe.wait_subscribers("/clock", timeout=60, procs=[node])
    assert ros.probe.wait_publishers("/gyro/true_rate", timeout=60, procs=[node])
    assert ros.probe.wait_publishers("/imu/data_raw", timeout=60, procs=[node])

    def received() -> int:
        values = [diag_values(m, "input")[1].get("received") for m in diagnostics[-1:]]
        return int(values[0]) if values and values[0] is not None else -1
    with _spinning(ros.probe):      # the probe's callbacks on a thread: it keeps up at 2 kHz
        play = ros.start("play", _play_cmd(ros.bin, bag_dir, "--clock", "--topics",
                                            "/base_motion", "--wait-for-subscribers",
                                            "--rate", str(PLAY_RATE)))
        assert _wait(lambda: not play.alive(), 180, [node]), play.log()
        assert play.p.returncode == 0, play.log()
        # the node has handled all it got once its diagnostics stop counting (or all came)
        counts = []
        _wait(lambda: counts.append(received()) or received() == n_inputs
              or (len(counts) > 40 and counts[-40] == counts[-1] > 0), 60, [node])
    got_inputs = received()
    live = {"/imu/data_raw": {_stamp_ns(d): d for _, d in imu},
            "/gyro/true_rate": {_stamp_ns(d): d for _, d in true_rate}}
    print(play.log())
    print(f"inputs: {n_inputs} played, {got_inputs} received by the node")
    if diagnostics:                     # shown on a failure: what the node counted, and its log
        print("node input diagnostics:", diag_values(diagnostics[-1], "input")[1])
    print("node log (end):", node.log()[-3000:])
    skipped = _leading_inputs_missed(live, expected, bag_dir)
    if skipped:
        # The node's first input was a later one (its reader matched the player late, or the
        # first callbacks were slow): its model starts there, so the reference is the offline
        # replay of the bag from that input on, same seed.
        print(f"the node's first input was input {len(skipped)}: replaying from it offline")
        cropped = _cropped_bag(bag_dir, tmp_path / "cropped", start_ns=max(skipped) + 1)
        expected = _offline_replay(ros, cropped, tmp_path / "offline_cropped")
    compare_live_with_offline(live, expected, missed_inputs=n_inputs - len(skipped) - got_inputs,
                              slew=max_rate_slew(bag_dir))


def _offline_replay(ros, bag_dir: Path, out: Path) -> dict:
    """``gyro-sim bag replay`` of ``bag_dir`` (seed 0) into ``out``: its outputs as :func:`_replay_outputs`."""
    run = subprocess.run([str(ros.bin / "gyro-sim"), "bag", "replay", str(bag_dir), "--out", str(out),
                          "--seed", "0"], env=ros.env, capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr
    return _replay_outputs(out)


def _leading_inputs_missed(live: dict, expected: dict, bag_dir: Path) -> list[int]:
    """Log times [ns] of the inputs before the node's first one (from the first true-rate stamps).

    The first true-rate reading follows the first input by the same interval live and offline.
    """
    inputs = [ns for ns, _ in _mcap_messages(bag_dir)["/base_motion"]]
    lead_ns = min(expected["/gyro/true_rate"]) - inputs[0]
    first_input_ns = min(live["/gyro/true_rate"]) - lead_ns
    assert first_input_ns in inputs, (first_input_ns, inputs[:3])
    return [ns for ns in inputs if ns < first_input_ns]


def _cropped_bag(bag_dir: Path, out: Path, start_ns: int) -> Path:
    """Copy ``bag_dir`` to ``out`` with only the messages logged at or after ``start_ns``."""
    from rosbags.rosbag2 import Reader

    from gyro_sim_ros.bag._rosbag2 import bag_writer, prepare_out_dir, typestore
    path = prepare_out_dir(out)
    with Reader(bag_dir) as reader, bag_writer(path, "mcap") as writer:
        copies = {c.id: writer.add_connection(c.topic, c.msgtype, typestore=typestore(),
                                              offered_qos_profiles=c.ext.offered_qos_profiles)
                  for c in reader.connections}
        for connection, log_ns, data in reader.messages():
            if log_ns >= start_ns:
                writer.write(copies[connection.id], log_ns, data)
    return path


def _values(topic: str, data: bytes) -> np.ndarray:
    """Return the numbers of an output message: rate [rad/s] (and, for the Imu, its covariance)."""
    from geometry_msgs.msg import Vector3Stamped
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import Imu
    if topic == "/imu/data_raw":
        m = deserialize_message(data, Imu)
        v = m.angular_velocity
        return np.array([v.x, v.y, v.z, *m.angular_velocity_covariance])
    v = deserialize_message(data, Vector3Stamped).vector
    return np.array([v.x, v.y, v.z])


def compare_live_with_offline(live: dict, expected: dict, missed_inputs: int,
                              slew: float) -> None:
    """Assert the live readings equal the offline ones stamp for stamp (docs/BAGS.md "Play")."""
    report = {}
    for topic in ("/imu/data_raw", "/gyro/true_rate"):
        stamps = sorted(expected[topic])
        got = live[topic]
        matched = [s for s in stamps if s in got]
        identical = [s for s in matched if got[s] == expected[topic][s]]
        first_diff = next((s for s in matched if got[s] != expected[topic][s]), None)
        diff = np.array([np.abs(_values(topic, got[s]) - _values(topic, expected[topic][s]))[:3]
                         for s in matched])
        report[topic] = (len(stamps), len(matched), len(identical), first_diff, diff)
        print(f"{topic}: offline {len(stamps)}, live {len(got)}, matching stamps {len(matched)}, "
              f"byte-identical {len(identical)}, first difference at "
              f"{'none' if first_diff is None else f'{(first_diff - stamps[0]) / 1e9:.3f} s'}, "
              + (f"max |diff| {diff.max():.3e} rad/s, rms {np.sqrt((diff ** 2).mean()):.3e} rad/s"
                 if diff.size else "nothing to compare"))
        assert got, f"no {topic} reading received live"
        assert len(matched) == len(got), (topic, len(matched), len(got))   # no stamp of its own
        assert len(matched) >= 0.98 * len(stamps), (topic, len(matched), len(stamps))
        assert all(got[s] == expected[topic][s] for s in matched
                   if first_diff is None or s < first_diff)
    if missed_inputs == 0:
        for _, matched, identical, _, _ in report.values():
            assert identical == matched                 # same inputs: the same bytes
        return
    # Missed inputs (docs/BAGS.md "Play"; test_a_missed_input_changes_the_replay_by_...):
    # the triad holds the last input over a gap, so the true rate it gets differs only at
    # the readings in a gap, by at most |d omega/dt| * lag; the emulated rate (the same noise
    # draws: they follow the readings, not the inputs) by at most that input error, the
    # sensor low-passing it (gain <= 1).
    _, _, _, _, true_diff = report["/gyro/true_rate"]
    true_rows = true_diff.max(axis=1)
    assert np.count_nonzero(true_rows) <= missed_inputs
    assert true_rows.max() <= held_input_bound(true_rows, slew), (true_rows.max(),
                                                                  longest_run(true_rows))
    _, _, _, _, imu_diff = report["/imu/data_raw"]
    assert imu_diff.max() <= true_rows.max(), (imu_diff.max(axis=0), true_rows.max())


#: Input period of the recorded scenarios (``scenario record`` at 1 kHz) [s].
INPUT_PERIOD_S = 1e-3


def longest_run(rows: np.ndarray) -> int:
    """Return the longest run of consecutive non-zero entries of ``rows`` (readings in one gap)."""
    best = run = 0
    for value in rows:
        run = run + 1 if value else 0
        best = max(best, run)
    return best


def max_rate_slew(bag_dir: Path) -> float:
    """Return max |d omega/dt| [rad/s^2] of a scenario bag: its truth topic, per component.

    Sampled at 1 kHz, which is within 1e-3 of the continuous maximum for these scenarios
    ((2 pi 5 Hz * 1 ms)^2 / 2 = 5e-4): :func:`held_input_bound` adds that margin.
    """
    from gyro_sim_ros.bag._rosbag2 import typestore
    store = typestore()
    values = [store.deserialize_cdr(data, "geometry_msgs/msg/Vector3Stamped").vector
              for _, data in _mcap_messages(bag_dir)[bag.TRUTH_TOPIC]]
    return float(max(max(abs(v.x), abs(v.y), abs(v.z)) for v in values))


def held_input_bound(true_rows: np.ndarray, slew: float) -> float:
    """Return the bound [rad/s] on the true-rate error of held inputs: |d omega/dt| * dt * run."""
    return slew * (1 + 1e-3) * INPUT_PERIOD_S * longest_run(true_rows)


@pytest.mark.slow
def test_a_missed_input_changes_the_replay_by_at_most_the_bound(tmp_path):
    """The live-node tolerance, checked offline: inputs removed from a bag, replays compared."""
    from rosbags.rosbag2 import Reader, Writer

    from gyro_sim_ros.bag._rosbag2 import typestore
    from gyro_sim_ros.bag.plot import replay_series
    full = bag.record_scenario("coning", tmp_path / "full", duration_s=2.0)
    outputs = {"full": replay_series(_replayed(full, tmp_path / "o_full"))}
    slew = max_rate_slew(full)
    cases = {"one": {500}, "three": {500, 501, 700},
             "two of three": {k for k in range(300, 2000) if k % 3}}   # a node far behind
    for name, drop in cases.items():
        cut = tmp_path / name.replace(" ", "_")
        with Reader(full) as reader, Writer(cut, version=9) as writer:
            conns = {}
            inputs = [(c, ns, d) for c, ns, d in reader.messages() if c.topic == "/base_motion"]
            for k, (c, ns, data) in enumerate(inputs):
                if c.id not in conns:
                    conns[c.id] = writer.add_connection(
                        c.topic, c.msgtype, typestore=typestore(),
                        offered_qos_profiles=c.ext.offered_qos_profiles)
                if k not in drop:
                    writer.write(conns[c.id], ns, data)
        series = replay_series(_replayed(cut, tmp_path / f"o_{cut.name}"))
        ref = outputs["full"]
        assert np.array_equal(series["imu_ns"], ref["imu_ns"])     # same readings, same stamps
        true_rows = np.abs(series["true"] - ref["true"]).max(axis=1)
        imu_diff = np.abs(series["imu"] - ref["imu"])
        assert np.count_nonzero(true_rows) == len(drop)             # only at the gap readings
        assert true_rows.max() <= held_input_bound(true_rows, slew)
        gain = imu_diff.max() / true_rows.max()
        assert 0 < gain <= 1.0                        # the sensor low-passes the input error
        if max(drop) < 1000:
            assert imu_diff[-100:].max() < 1e-9       # it dies out: the noise draws are the same
        print(f"{name}: true rate differs at {np.count_nonzero(true_rows)} readings by <= "
              f"{true_rows.max():.4f} rad/s (bound {held_input_bound(true_rows, slew):.4f}); "
              f"emulated rate by <= {imu_diff.max():.4f} rad/s (gain {gain:.2f})")


def _replayed(src: Path, out: Path) -> Path:
    bag.replay_bag(src, out, seed=0)
    return out
