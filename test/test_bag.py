"""Scenario bags (gyro_sim_ros.bag): recording, replay, bad input, CLI.

Recorded and replayed bags are read back with readers independent of the code
under test: the ``mcap`` package's reader with ``mcap_ros2``'s CDR decoder, the
``pymcap-cli doctor`` checker, ``rosbags``' Reader, and PyYAML for
``metadata.yaml``. Expected values come from ``gyro_sim_ros.scenarios`` (the
recorded truth), from scipy's rotations (odometry position) and from the
triad's own noise figures (replay tolerance). One calibration is made per
module and passed in. A golden test guards the bytes of seeded recordings and
replays against those of the code before the bag/cli split.
"""
import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from cli_harness import run as run_cli
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from scipy.spatial.transform import Rotation

from gyro_sim_ros import bag
from gyro_sim_ros.errors import InputError
from gyro_sim_ros.physics.backend import default_backend
from gyro_sim_ros.scenarios import get_scenario, sample_scenario
from gyro_sim_ros.sensor import GyroTriad, SensorConfig, calibrate
from gyro_sim_ros.sensor.bias import gauss_markov_sigma_rad_s
from gyro_sim_ros.sensor.config import deg_h_to_rad_s

START = 1_700_000_000 * 10**9
PERIOD_NS = 1_000_000                      # 1 kHz
TYPES = {"twist_stamped": "geometry_msgs/msg/TwistStamped", "imu": "sensor_msgs/msg/Imu",
         "odometry": "nav_msgs/msg/Odometry"}
VECTOR3STAMPED = "geometry_msgs/msg/Vector3Stamped"
OUTPUTS = ("/imu/data_raw", "/gyro/true_rate", "/gyro/in_phase", "/gyro/quadrature")


@pytest.fixture(scope="module")
def config():
    return SensorConfig.preset("table3")


@pytest.fixture(scope="module")
def calibration(config):
    return calibrate(config)


def _mcap_file(folder: Path) -> Path:
    files = sorted(Path(folder).glob("*.mcap"))
    assert len(files) == 1, files
    return files[0]


def _mcap_messages(folder: Path):
    """Read [(schema, channel, message, decoded)] in file order (independent reader + decoder)."""
    with open(_mcap_file(folder), "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        assert header.profile == "ros2"
        return list(reader.iter_decoded_messages(log_time_order=False))


def _by_topic(messages):
    out = {}
    for schema, channel, message, decoded in messages:
        out.setdefault(channel.topic, []).append((schema, channel, message, decoded))
    return out


def _stamp(decoded) -> int:
    return decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec


def _xyz(v):
    return (v.x, v.y, v.z)


def _metadata(folder: Path) -> dict:
    with open(Path(folder) / "metadata.yaml") as fh:
        return yaml.safe_load(fh)["rosbag2_bagfile_information"]


def _doctor(path: Path) -> dict:
    """pymcap-cli doctor's JSON summary (strict log-time order); exit code 0 required."""
    exe = Path(sys.executable).with_name("pymcap-cli")
    done = subprocess.run([str(exe), "doctor", "--format", "jsonl", "--strict-message-order",
                           str(path)], capture_output=True, text=True, timeout=120)
    lines = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    findings = [x for x in lines if x.get("type") == "finding"]
    assert done.returncode == 0, (done.stdout, done.stderr)
    assert not [x for x in findings if x["severity"] in ("error", "warning")], findings
    summary = [x for x in lines if x.get("type") == "summary"]
    assert len(summary) == 1 and summary[0]["errors"] == 0 and summary[0]["warnings"] == 0
    return summary[0]




# --------------------------------------------------------------------------- #
# Recording
# --------------------------------------------------------------------------- #
@pytest.mark.parametrize("message_type", list(TYPES))
def test_recorded_bag_reads_back_exactly(tmp_path, message_type):
    # rough_road: V and the attitude vary from the start, so the odometry position integral
    # (trapezoid of R(q) V) differs from cruder rules
    name, duration = ("rough_road", 0.6) if message_type == "odometry" else ("lane_change", 0.5)
    out = bag.record_scenario(name, tmp_path / "nested" / "rec", duration_s=duration,
                              message_type=message_type, frame_id="body")
    assert out == tmp_path / "nested" / "rec"
    states = sample_scenario(get_scenario(name), 1000.0, duration)
    n = len(states)
    assert n == round(duration * 1000) + 1

    topics = _by_topic(_mcap_messages(out))
    assert set(topics) == {"/base_motion", "/scenario/angular_acceleration"}
    motion, truth = topics["/base_motion"], topics["/scenario/angular_acceleration"]
    assert len(motion) == len(truth) == n
    position = np.zeros(3)
    for k, (state, (schema, channel, message, msg)) in enumerate(zip(states, motion, strict=True)):
        assert schema.name == TYPES[message_type] and schema.encoding == "ros2msg"
        assert channel.message_encoding == "cdr"
        ns = START + k * PERIOD_NS
        assert _stamp(msg) == ns == message.log_time
        if message_type == "twist_stamped":
            assert msg.header.frame_id == "body"
            assert _xyz(msg.twist.angular) == state.angular_velocity
            assert _xyz(msg.twist.linear) == state.linear_velocity
        elif message_type == "imu":
            assert msg.header.frame_id == "body"
            assert _xyz(msg.angular_velocity) == state.angular_velocity
            assert _xyz(msg.linear_acceleration) == state.specific_force
            o = msg.orientation
            assert (o.x, o.y, o.z, o.w) == state.orientation
            for cov in (msg.orientation_covariance, msg.angular_velocity_covariance,
                        msg.linear_acceleration_covariance):
                assert list(cov) == [0.0] * 9        # data present, covariance unknown
        else:
            assert msg.header.frame_id == "odom" and msg.child_frame_id == "body"
            assert _xyz(msg.twist.twist.angular) == state.angular_velocity
            assert _xyz(msg.twist.twist.linear) == state.linear_velocity
            o = msg.pose.pose.orientation
            assert (o.x, o.y, o.z, o.w) == state.orientation
            if k:   # trapezoid of the world velocity, rotated here with scipy
                prev = states[k - 1]
                vw = (Rotation.from_quat(state.orientation).apply(state.linear_velocity)
                      + Rotation.from_quat(prev.orientation).apply(prev.linear_velocity))
                position = position + 0.5e-3 * vw
            np.testing.assert_allclose(_xyz(msg.pose.pose.position), position,
                                       rtol=1e-12, atol=1e-12)
            assert list(msg.pose.covariance) == [0.0] * 36
    for k, (state, (schema, _, message, msg)) in enumerate(zip(states, truth, strict=True)):
        assert schema.name == VECTOR3STAMPED
        assert _stamp(msg) == START + k * PERIOD_NS == message.log_time
        assert _xyz(msg.vector) == state.angular_acceleration
    if message_type == "odometry":   # ~15 m/s for 0.6 s, with heave
        assert 8.0 < position[0] < 10.0 and position[2] != 0.0

    meta = _metadata(out)
    assert meta["version"] == 9
    assert meta["storage_identifier"] == "mcap"
    assert meta["message_count"] == 2 * n
    assert meta["starting_time"]["nanoseconds_since_epoch"] == START
    assert meta["duration"]["nanoseconds"] == (n - 1) * PERIOD_NS
    assert [(out / p).is_file() for p in meta["relative_file_paths"]] == [True]
    counts = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    assert {k: v["message_count"] for k, v in counts.items()} == {
        "/base_motion": n, "/scenario/angular_acceleration": n}
    topic = counts["/base_motion"]["topic_metadata"]
    assert topic["type"] == TYPES[message_type] and topic["serialization_format"] == "cdr"
    assert topic["type_description_hash"].startswith("RIHS01_")
    (qos,) = topic["offered_qos_profiles"]
    assert (qos["reliability"], qos["durability"], qos["history"]) == \
        ("reliable", "volatile", "keep_last")


@pytest.mark.slow
def test_recorded_mcap_passes_doctor(tmp_path):
    out = bag.record_scenario("coning", tmp_path / "coning", duration_s=0.3, message_type="imu")
    summary = _doctor(_mcap_file(out))
    assert summary["messages"] == 2 * 301


def test_record_refuses_existing_non_empty_folder_and_accepts_empty(tmp_path):
    full = tmp_path / "full"
    full.mkdir()
    (full / "keep.txt").write_text("mine")
    with pytest.raises(InputError, match="not empty"):
        bag.record_scenario("yaw_at_speed", full, duration_s=0.1)
    assert (full / "keep.txt").read_text() == "mine"
    empty = tmp_path / "empty"
    empty.mkdir()
    bag.record_scenario("yaw_at_speed", empty, duration_s=0.1)
    assert _metadata(empty)["message_count"] == 2 * 101


def test_record_rejects_bad_arguments(tmp_path):
    with pytest.raises(InputError, match="unknown scenario"):
        bag.record_scenario("no_such_scenario", tmp_path / "a")
    with pytest.raises(InputError, match="message_type"):
        bag.record_scenario("coning", tmp_path / "b", message_type="pose")
    with pytest.raises(InputError, match="rate_hz"):
        bag.record_scenario("coning", tmp_path / "c", rate_hz=float("nan"))
    with pytest.raises(InputError, match="frame_id"):
        bag.record_scenario("coning", tmp_path / "d", frame_id="/base")
    assert not any(tmp_path.iterdir())


# --------------------------------------------------------------------------- #
# Replay
# --------------------------------------------------------------------------- #
@pytest.mark.slow
def test_replay_yaw_at_speed(tmp_path, config, calibration):
    duration = 2.2                                       # steady 0.5 rad/s yaw from 1.5 s
    src = bag.record_scenario("yaw_at_speed", tmp_path / "in", duration_s=duration,
                              message_type="imu")
    n_in = round(duration * 1000) + 1
    s = bag.replay_bag(src, tmp_path / "out", calibration=calibration)
    assert (s.topic, s.msgtype) == ("/base_motion", "sensor_msgs/msg/Imu")
    assert (s.inputs, s.accepted, s.rejected) == (n_in, n_in, {})
    assert s.non_finite == 0 and s.resets == 0 and s.skips == 0
    # readings at the ODR over the input span; the drive locks within 0.2 s
    assert s.readings == n_in - 1
    assert 0 < s.unlocked < 0.2 * s.output_rate_hz
    assert s.outputs == s.readings - s.unlocked

    out = tmp_path / "out"
    messages = _mcap_messages(out)
    topics = _by_topic(messages)
    assert set(topics) == {"/base_motion", *OUTPUTS}
    # written in log-time order, every output logged at its header stamp
    log_times = [m.log_time for _, _, m, _ in messages]
    assert log_times == sorted(log_times)
    for name in OUTPUTS:
        for _, _, message, msg in topics[name]:
            assert message.log_time == _stamp(msg)
            assert msg.header.frame_id == "imu_link"
    imu = topics["/imu/data_raw"]
    true = topics["/gyro/true_rate"]
    assert len(imu) == s.outputs
    for name in OUTPUTS[1:]:
        assert len(topics[name]) == s.readings
    true_stamps = [_stamp(m) for *_, m in true]
    imu_stamps = [_stamp(m) for *_, m in imu]
    assert all((t - START) % PERIOD_NS == 0 for t in true_stamps)       # the ODR grid
    assert imu_stamps == true_stamps[s.unlocked:]     # every reading once locked, none before
    assert imu_stamps[0] == s.first_stamp_ns and imu_stamps[-1] == s.last_stamp_ns

    # values: finite; REP 145 fields; covariance = the triad's rate variance
    triad = GyroTriad(config, seed=0, calibration=calibration)
    variance = np.asarray(triad.rate_variance_rad2_s2, dtype=float)
    for *_, m in imu:
        assert list(m.orientation_covariance)[0] == -1.0
        assert list(m.linear_acceleration_covariance)[0] == -1.0
        np.testing.assert_array_equal(np.reshape(m.angular_velocity_covariance, (3, 3)),
                                      np.diag(variance))
    rate = np.array([_xyz(m.angular_velocity) for *_, m in imu])
    truth = np.array([_xyz(m.vector) for *_, m in true])
    for name in OUTPUTS[1:]:
        assert np.all(np.isfinite([_xyz(m.vector) for *_, m in topics[name]]))
    assert np.all(np.isfinite(rate))
    error = rate - truth[s.unlocked:]
    np.testing.assert_allclose(np.sqrt(np.mean(error**2, axis=0)), s.rms_error_rad_s,
                               rtol=1e-9)
    np.testing.assert_allclose(s.rate_std_rad_s, np.sqrt(variance), rtol=1e-12)

    # steady turn: mean error within 6 sigma of the mean. Sigma from the triad's figures:
    # white noise of density d averaged over T (d^2 / 2T), plus the bias terms that do not
    # average out in T: bias instability (its sigma is in rate_variance) and turn-on bias.
    t = (np.array(imu_stamps) - START) / 1e9
    steady = t >= 1.6
    assert np.all(truth[s.unlocked:][steady][:, 2] == 0.5)
    span = t[steady][-1] - t[steady][0]
    density = float(np.max(triad.rate_noise_density_rad_s_sqrt_hz))
    sigma = math.sqrt(density**2 / (2.0 * span) + gauss_markov_sigma_rad_s(config)**2
                      + deg_h_to_rad_s(config.noise.turn_on_bias_deg_h)**2)
    mean_error = error[steady].mean(axis=0)
    assert np.all(np.abs(mean_error) < 6.0 * sigma), (mean_error, sigma)
    assert 6.0 * sigma < 0.05 * 0.5                 # the check means something at 0.5 rad/s

    # the input copied through: same bytes, same log times
    src_topics = _by_topic(_mcap_messages(src))
    src_raw = [(m.log_time, m.data) for _, _, m, _ in src_topics["/base_motion"]]
    out_raw = [(m.log_time, m.data) for _, _, m, _ in topics["/base_motion"]]
    assert out_raw == src_raw

    # rosbags reads the output too, and its metadata counts what is in the file
    from rosbags.rosbag2 import Reader
    with Reader(out) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        types = {c.topic: c.msgtype for c in reader.connections}
        assert sum(1 for _ in reader.messages()) == len(messages)
    assert counts == {name: len(v) for name, v in topics.items()}
    assert types["/imu/data_raw"] == "sensor_msgs/msg/Imu"
    assert types["/gyro/true_rate"] == VECTOR3STAMPED
    assert _metadata(out)["storage_identifier"] == "mcap"
    _doctor(_mcap_file(out))


def _write_twist_bag(path: Path, storage: str, messages, topics=None):
    """Write a bag directly with rosbags: messages = [(topic, log_ns, rawdata)]."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    plugin = StoragePlugin.SQLITE3 if storage == "sqlite3" else StoragePlugin.MCAP
    topics = topics or {"/cmd_vel_stamped": "geometry_msgs/msg/TwistStamped"}
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        conns = {t: writer.add_connection(t, kind, typestore=store) for t, kind in topics.items()}
        for topic, ns, data in messages:
            writer.write(conns[topic], ns, data)
    return store


def _twist_stamped(store, ns, angular, linear=(1.0, 0.0, 0.0)):
    T = store.types
    msg = T["geometry_msgs/msg/TwistStamped"](
        header=T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](
            sec=ns // 10**9, nanosec=ns % 10**9), frame_id="base_link"),
        twist=T["geometry_msgs/msg/Twist"](linear=T["geometry_msgs/msg/Vector3"](*linear),
                                           angular=T["geometry_msgs/msg/Vector3"](*angular)))
    return bytes(store.serialize_cdr(msg, "geometry_msgs/msg/TwistStamped"))


@pytest.mark.slow
def test_replay_counts_bad_messages_and_writes_no_nan(tmp_path, calibration):
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    good = 400
    stream = []                    # (topic, log time, bytes); log times increase throughout
    for k in range(good):
        ns = START + k * PERIOD_NS
        stream.append(("/cmd_vel_stamped", ns, _twist_stamped(store, ns, (0.0, 0.0, 0.3))))
    bad = [
        (150, _twist_stamped(store, START + 150 * PERIOD_NS, (0.0, math.nan, 0.3))),
        (180, _twist_stamped(store, START + 180 * PERIOD_NS, (0.0, 0.0, 0.3),
                             (math.inf, 0.0, 0.0))),
        (200, _twist_stamped(store, START + 199 * PERIOD_NS, (0.0, 0.0, 0.3))),   # duplicate
        (250, _twist_stamped(store, START + 240 * PERIOD_NS, (0.0, 0.0, 0.3))),   # 10 ms back
        (300, _twist_stamped(store, START + 300 * PERIOD_NS, (0.0, 0.0, 0.3))[:40]),  # cut CDR
        (320, b"\x07\x07\x00\x00" + bytes(60)),                               # not CDR at all
    ]
    for k, data in bad:          # logged right after sample k-1 (half a period later)
        stream.append(("/cmd_vel_stamped", START + (k - 1) * PERIOD_NS + PERIOD_NS // 2, data))
    stream.sort(key=lambda x: x[1])
    src = tmp_path / "bad_in"
    _write_twist_bag(src, "sqlite3", stream)

    s = bag.replay_bag(src, tmp_path / "bad_out", calibration=calibration)
    assert s.inputs == good + len(bad)
    assert s.rejected == {"conversion_error": 2, "duplicate_stamp": 1, "non_finite": 2,
                          "out_of_order": 1}
    assert s.accepted == good
    assert s.resets == 0 and s.non_finite == 0 and s.outputs > 0

    from rosbags.rosbag2 import Reader
    out = tmp_path / "bad_out"
    assert _metadata(out)["storage_identifier"] == "sqlite3"       # same format as the input
    values, copied = {}, []
    with Reader(out) as reader:
        for conn, ns, data in reader.messages():
            if conn.topic == "/cmd_vel_stamped":
                copied.append((ns, bytes(data)))
                continue
            msg = store.deserialize_cdr(data, conn.msgtype)
            v = msg.angular_velocity if conn.topic == "/imu/data_raw" else msg.vector
            values.setdefault(conn.topic, []).append(_xyz(v))
            assert ns == _stamp(msg)
    assert copied == [(ns, data) for _, ns, data in stream]          # bad ones included
    assert set(values) == set(OUTPUTS)
    assert len(values["/imu/data_raw"]) == s.outputs
    for name, rows in values.items():
        assert np.all(np.isfinite(rows)), name
    # the true rate never saw the NaN / Inf samples
    assert np.all(np.array(values["/gyro/true_rate"])[:, 2] == 0.3)


@pytest.mark.slow
def test_replay_topic_selection_and_twist_log_time(tmp_path, calibration):
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    T = store.types
    twist = bytes(store.serialize_cdr(
        T["geometry_msgs/msg/Twist"](linear=T["geometry_msgs/msg/Vector3"](0.0, 0.0, 0.0),
                                     angular=T["geometry_msgs/msg/Vector3"](0.2, 0.0, 0.0)),
        "geometry_msgs/msg/Twist"))
    status = bytes(store.serialize_cdr(T["std_msgs/msg/String"](data="hi"), "std_msgs/msg/String"))
    stream = []
    latency = 2_500_000            # /stamped logged 2.5 ms (> 1 ODR period) after its stamp
    for k in range(300):
        ns = START + k * PERIOD_NS
        stream.append(("/cmd_vel", ns, twist))
        stream.append(("/stamped", ns + latency, _twist_stamped(store, ns, (0.0, 0.0, 0.1))))
        stream.append(("/status", ns, status))
    src = tmp_path / "two"
    _write_twist_bag(src, "mcap", stream, {"/cmd_vel": "geometry_msgs/msg/Twist",
                                           "/stamped": "geometry_msgs/msg/TwistStamped",
                                           "/status": "std_msgs/msg/String"})
    with pytest.raises(InputError, match="several input topics") as info:
        bag.replay_bag(src, tmp_path / "o1", calibration=calibration)
    assert "/cmd_vel" in str(info.value) and "/stamped" in str(info.value)
    with pytest.raises(InputError, match="not a supported input type"):
        bag.replay_bag(src, tmp_path / "o2", topic="/status", calibration=calibration)
    with pytest.raises(InputError, match="no topic '/nope'"):
        bag.replay_bag(src, tmp_path / "o3", topic="/nope", calibration=calibration)
    assert not any(tmp_path.glob("o*"))

    s = bag.replay_bag(src, tmp_path / "o4", topic="/cmd_vel", calibration=calibration)
    assert (s.msgtype, s.inputs, s.accepted) == ("geometry_msgs/msg/Twist", 300, 300)
    topics = _by_topic(_mcap_messages(tmp_path / "o4"))
    assert set(topics) == {"/cmd_vel", *OUTPUTS}                  # only the input copied
    true = [(_stamp(m), _xyz(m.vector)) for *_, m in topics["/gyro/true_rate"]]
    assert true[0][0] > START and true[-1][0] == START + 299 * PERIOD_NS   # from log times
    assert all(v == (0.2, 0.0, 0.0) for _, v in true)

    # outputs stamped before the input's log time still go out in log-time order
    s = bag.replay_bag(src, tmp_path / "o5", topic="/stamped", calibration=calibration)
    assert s.accepted == 300
    messages = _mcap_messages(tmp_path / "o5")
    log_times = [m.log_time for _, _, m, _ in messages]
    assert log_times == sorted(log_times)
    stamped = [(m.log_time, _stamp(d)) for _, c, m, d in messages if c.topic == "/stamped"]
    assert all(log == stamp + latency for log, stamp in stamped)
    # each reading is logged when the input that produced it was (a recording of the node)
    outputs = [(m.log_time, _stamp(d)) for _, c, m, d in messages if c.topic == "/gyro/true_rate"]
    assert outputs and all(log == stamp + latency for log, stamp in outputs)
    true = [_stamp(d) for _, c, _, d in messages if c.topic == "/gyro/true_rate"]
    assert true[-1] == START + 299 * PERIOD_NS                   # from the header stamps


@pytest.mark.slow
def test_replay_counts_a_skipped_pause(tmp_path, calibration):
    # 300 samples at 1 kHz, a 0.5 s pause (> max_step_s = 0.05 s), 300 more: one skip of the
    # pause less one input period, as gyro_node does (pipeline.py)
    from rosbags.typesys import Stores, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    pause_ns = 500 * PERIOD_NS
    stamps = [START + k * PERIOD_NS for k in range(300)]
    stamps += [stamps[-1] + pause_ns + k * PERIOD_NS for k in range(300)]
    _write_twist_bag(tmp_path / "in", "mcap", [
        ("/cmd_vel_stamped", ns, _twist_stamped(store, ns, (0.0, 0.0, 0.2))) for ns in stamps])
    s = bag.replay_bag(tmp_path / "in", tmp_path / "out", calibration=calibration)
    assert (s.accepted, s.resets, s.skips) == (600, 0, 1)
    assert s.skipped_s == pytest.approx((pause_ns - PERIOD_NS) / 1e9, abs=1e-9)
    assert "resets 0, skips 1 (0.499 s)" in "\n".join(s.lines())
    true = [_stamp(m) for *_, m in _by_topic(_mcap_messages(tmp_path / "out"))["/gyro/true_rate"]]
    assert true[-1] == stamps[-1]            # stamps stay on the input clock after the skip
    gaps = np.diff(true)
    assert np.count_nonzero(gaps != PERIOD_NS) == 1 and gaps.max() == pause_ns


# --------------------------------------------------------------------------- #
# Bad bags
# --------------------------------------------------------------------------- #
@pytest.fixture(scope="module")
def small_bag(tmp_path_factory):
    return bag.record_scenario("yaw_at_speed", tmp_path_factory.mktemp("small") / "bag",
                               duration_s=0.3)


def test_replay_bad_bags_raise_input_error(tmp_path, small_bag):
    def fails(path, *words):       # before the calibration: no calibration needed
        with pytest.raises(InputError) as info:
            bag.replay_bag(path, tmp_path / "out")
        text = str(info.value)
        assert str(path) in text
        for word in words:
            assert word in text, text
        assert not (tmp_path / "out").exists()

    fails(tmp_path / "missing", "no such file")
    (tmp_path / "plain").mkdir()
    fails(tmp_path / "plain", "no metadata.yaml")
    garbage = tmp_path / "garbage"
    garbage.mkdir()
    (garbage / "metadata.yaml").write_text("{{{ this: is [not yaml\n\t:")
    fails(garbage, "YAML")
    (garbage / "metadata.yaml").write_text("hello: world\n")
    fails(garbage, "rosbag2_bagfile_information")
    (garbage / "metadata.yaml").write_bytes(b"\xff\xfe\x00\x01binary")
    fails(garbage)

    truncated = tmp_path / "truncated"
    shutil.copytree(small_bag, truncated)
    mcap = _mcap_file(truncated)
    with open(mcap, "r+b") as fh:
        fh.truncate(os.path.getsize(mcap) // 2)
    with pytest.raises(InputError, match="truncated .*refused .--strict"):   # else recovered
        bag.replay_bag(truncated, tmp_path / "out", strict=True)
    no_data = tmp_path / "no_data"
    shutil.copytree(small_bag, no_data)
    _mcap_file(no_data).unlink()
    fails(no_data, "missing")


def test_replay_refuses_existing_non_empty_out(tmp_path, small_bag):
    out = tmp_path / "out"         # checked before the calibration: none needed
    out.mkdir()
    (out / "x").write_text("keep")
    with pytest.raises(InputError, match="not empty"):
        bag.replay_bag(small_bag, out)
    assert (out / "x").read_text() == "keep"
    with pytest.raises(InputError, match="not empty"):
        bag.replay_bag(small_bag, small_bag)


def _fail_writes_after(monkeypatch, count: int, exc: BaseException):
    """Make the ``count``-th message written raise ``exc`` (a full disk).

    Through rosbags' Writer.write (one message per call) or the MCAP storage's batched
    ``write_frames`` (the replay's path, bag/batched_writes.py: a failing batch is not written).
    """
    from rosbags.rosbag2 import Writer

    from gyro_sim_ros.bag.mcap_storage import McapStorage
    monkeypatch.undo()                      # a fresh count on the real write
    write, write_frames, calls = Writer.write, McapStorage.write_frames, [0]

    def failing(self, *args, **kwargs):
        calls[0] += 1
        if calls[0] >= count:
            raise exc
        return write(self, *args, **kwargs)

    def failing_many(self, frames):
        if calls[0] + len(frames) >= count:
            raise exc
        calls[0] += len(frames)
        return write_frames(self, frames)
    monkeypatch.setattr(Writer, "write", failing)
    monkeypatch.setattr(McapStorage, "write_frames", failing_many)


@pytest.mark.slow
@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_write_error_removes_the_half_written_bag(tmp_path, monkeypatch, small_bag,
                                                  calibration, storage):
    src = small_bag
    if storage == "sqlite3":      # the same messages in a sqlite3 bag: the output follows it
        from rosbags.rosbag2 import Reader
        with Reader(small_bag) as reader:
            stream = [(c.topic, ns, bytes(d)) for c, ns, d in reader.messages()]
        src = tmp_path / "sqlite_in"
        _write_twist_bag(src, "sqlite3", stream, {"/base_motion": TYPES["twist_stamped"],
                                                  "/scenario/angular_acceleration": VECTOR3STAMPED})
    _fail_writes_after(monkeypatch, 50, OSError(28, "No space left on device"))
    with pytest.raises(InputError, match="cannot write the bag .*No space left"):
        bag.record_scenario("coning", tmp_path / "rec", duration_s=0.2)
    _fail_writes_after(monkeypatch, 50, OSError(28, "No space left on device"))
    with pytest.raises(InputError, match="cannot write the bag .*No space left"):
        bag.replay_bag(src, tmp_path / "rep", calibration=calibration)
    _fail_writes_after(monkeypatch, 50, KeyboardInterrupt())
    with pytest.raises(KeyboardInterrupt):
        bag.replay_bag(src, tmp_path / "rep", calibration=calibration)
    assert not (tmp_path / "rec").exists() and not (tmp_path / "rep").exists()


def test_plot_rejects_bad_input(tmp_path, small_bag):
    with pytest.raises(InputError, match="must end in one of .png"):
        bag.plot_replay(small_bag, tmp_path / "p.jpeg2")
    with pytest.raises(InputError, match="not a replay output"):
        bag.plot_replay(small_bag, tmp_path / "p.png")
    with pytest.raises(InputError, match="no such file"):
        bag.plot_replay(tmp_path / "missing", tmp_path / "p.png")
    assert not any(tmp_path.glob("p.*"))


# --------------------------------------------------------------------------- #
# Golden bytes
# --------------------------------------------------------------------------- #
GOLDEN = json.loads((Path(__file__).parent / "data" / "bag_golden_digests.json").read_text())
GOLDEN_CASES = [  # (case, scenario, --duration, replay --seed or None); case = --message-type
    ("imu", "yaw_at_speed", "0.5", "7"),
    ("odometry", "rough_road", "0.4", "0"),
    ("twist_stamped", "lane_change", "0.4", None),
]


def _topic_digests(folder: Path) -> dict:
    """Topic -> [messages, sha256 of (log time, length, CDR bytes) in file order]."""
    digests = {}
    with open(_mcap_file(folder), "rb") as fh:
        for _, channel, message in make_reader(fh).iter_messages(log_time_order=False):
            entry = digests.setdefault(channel.topic, [0, hashlib.sha256()])
            entry[0] += 1
            entry[1].update(message.log_time.to_bytes(8, "little")
                            + len(message.data).to_bytes(4, "little") + message.data)
    return {topic: [n, h.hexdigest()] for topic, (n, h) in sorted(digests.items())}


@pytest.mark.slow
@pytest.mark.parametrize("case, scenario, duration, seed", GOLDEN_CASES,
                         ids=[c[0] for c in GOLDEN_CASES])
def test_seeded_record_and_replay_bytes_unchanged(tmp_path, capsys, calibration, case,
                                                  scenario, duration, seed):
    # A regression guard, not a check of the values (the tests above do that): the same seed
    # gives the same bytes as the code before the bag/cli split (test/data, "about").
    rec, rep = tmp_path / "rec", tmp_path / "rep"
    code, _, err = run_cli(["scenario", "record", scenario, "--out", str(rec),
                            "--message-type", case, "--duration", duration], capsys)
    assert code == 0, err
    assert _topic_digests(rec) == GOLDEN["record"][case]
    if seed is None:
        return
    code, out, err = run_cli(["bag", "replay", str(rec), "--out", str(rep), "--seed", seed],
                             capsys)
    assert code == 0, err
    assert out.splitlines()[2:] == GOLDEN["replay_summary"][case]
    assert _topic_digests(rep) == GOLDEN["replay"][default_backend()][case]


# --------------------------------------------------------------------------- #
# CLI
# --------------------------------------------------------------------------- #
def test_cli_scenario_list(capsys):
    code, out, err = run_cli(["scenario", "list"], capsys)
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0].split()[:3] == ["name", "domain", "duration"]
    names = [line.split()[0] for line in lines[1:]]
    assert "yaw_at_speed" in names and "coning" in names
    row = next(line for line in lines if line.startswith("yaw_at_speed"))
    assert "automotive" in row and " 10 s " in row


@pytest.mark.slow
def test_cli_record_replay_plot(tmp_path, capsys, calibration):
    rec = tmp_path / "rec"
    code, out, err = run_cli(["scenario", "record", "yaw_at_speed", "--out", str(rec),
                               "--rate", "500", "--duration", "0.4", "--message-type",
                               "odometry", "--frame-id", "chassis"], capsys)
    assert code == 0, err
    assert out.strip() == str(rec)
    meta = _metadata(rec)
    assert meta["message_count"] == 2 * 201
    assert meta["duration"]["nanoseconds"] == 200 * 2_000_000
    png = tmp_path / "plots" / "replay.png"
    code, out, err = run_cli(["bag", "replay", str(rec), "--out", str(tmp_path / "rep"),
                               "--plot", str(png)], capsys)
    assert code == 0, err
    assert "inputs:     201 read, 201 accepted" in out
    assert "rms error" in out and str(png) in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    assert _metadata(tmp_path / "rep")["message_count"] > 201


@pytest.mark.parametrize("argv, message", [
    (["scenario", "record", "no_such", "--out", "{tmp}/a"], "unknown scenario"),
    (["scenario", "record", "coning"], "--out"),
    (["scenario", "record", "coning", "--out", "{tmp}/b", "--rate", "-5"], "--rate"),
    (["scenario", "record", "coning", "--out", "{tmp}/c", "--message-type", "pose"], "pose"),
    (["scenario"], "scenario"),
    (["bag", "replay", "{tmp}/missing", "--out", "{tmp}/d"], "no such file"),
    (["bag", "replay", "{tmp}", "--out", "{tmp}/e", "--preset", "table9"], "--preset"),
    (["bag", "replay", "{tmp}", "--out", "{tmp}/f", "--seed", "-1"], "--seed"),
    (["bag", "replay", "{tmp}", "--out", "{tmp}/g", "--plot", "{tmp}/p.jpeg2"], ".png"),
    (["scenario", "record", "coning", "--out", "{tmp}/h", "--topic", "/base-motion"], "topic"),
    (["scenario", "record", "coning", "--out", "{tmp}/i", "--topic", "/1x"], "topic"),
    (["scenario", "record", "coning", "--out", "{tmp}/j", "--topic", "//a"], "topic"),
])
def test_cli_bad_input_exits_2(tmp_path, capsys, argv, message):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    code, out, err = run_cli(argv, capsys)
    assert code == 2
    assert message in err
    assert "Traceback" not in err


@pytest.mark.slow
def test_bag_module_does_not_import_rclpy(tmp_path):
    code = ("import sys\n"
            "from gyro_sim_ros import bag\n"
            "from gyro_sim_ros.bag.replay import node_default\n"
            "import gyro_sim_ros.cli\n"
            "gyro_sim_ros.cli.build_parser()\n"
            f"bag.record_scenario('coning', {str(tmp_path / 'b')!r}, duration_s=0.05)\n"
            "print(node_default('max_step_s'))\n"
            "assert 'rclpy' not in sys.modules, 'rclpy imported'\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, cwd=Path(__file__).resolve().parents[1])
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "0.05"
