"""``population replay`` in blocks (population/replay_input.py) against the per-input reference.

The block path records the bag's input path once (decoders, the node's pipeline, the
estimator) and steps each chunk's fleet through it with ``GyroFleet.update_block``; the
reference drives the fleet from the pipeline input by input. The tables must be the same
bytes, on a bag that has everything the pipeline handles (rejections, a skip, a reset).
"""

import math

import numpy as np
import pytest

from gyro_sim_ros.bag.record import motion_template
from gyro_sim_ros.errors import InputError
from gyro_sim_ros.physics.motion import BaseMotion
from gyro_sim_ros.population import replay_input as replay_input_module
from gyro_sim_ros.population.replay import ReplayJob, replay_population, replay_rows
from gyro_sim_ros.population.replay_input import InputRecorder, record_inputs, replay_input
from gyro_sim_ros.population.tolerances import load_tolerances
from gyro_sim_ros.sensor import SensorConfig, calibrate

TOPIC = "/cmd_vel_stamped"
START_NS = 5_000_000_000
PERIOD_NS = 1_000_000


@pytest.fixture(scope="module")
def nominal():
    return SensorConfig.preset("table3")


@pytest.fixture(scope="module")
def calibration(nominal):
    return calibrate(nominal)


def _write_bag(path, stamps_ns, rates, extra=()):
    """Write a TwistStamped bag: message k stamped ``stamps_ns[k]``, logged at START + k ms; ``extra`` raw messages."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore
    stamps_ns = np.asarray(stamps_ns, dtype=np.int64)
    values = np.hstack([np.tile([0.5, 0.0, 0.0], (len(stamps_ns), 1)), rates])
    cdr = motion_template("twist_stamped", "base_link").encode_many(stamps_ns // 10**9, stamps_ns % 10**9, values)
    log = [(START_NS + k * PERIOD_NS, data) for k, data in enumerate(cdr)]
    log += [(START_NS + k * PERIOD_NS + PERIOD_NS // 2, data) for k, data in extra]
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection(TOPIC, "geometry_msgs/msg/TwistStamped",
                                     typestore=get_typestore(Stores.ROS2_JAZZY))
        for ns, data in sorted(log, key=lambda m: m[0]):
            writer.write(conn, ns, data)
    return path


@pytest.fixture(scope="module")
def eventful(tmp_path_factory):
    """0.3 s at 1 kHz, a 0.2 s pause (a skip), 0.2 s, a 2 s jump back (a reset), 0.25 s; two bad messages."""
    stamps = START_NS + PERIOD_NS * np.arange(300)
    stamps = np.concatenate([stamps, stamps[-1] + 200 * PERIOD_NS + PERIOD_NS * np.arange(200)])
    stamps = np.concatenate([stamps, stamps[-1] - 2_000_000_000 + PERIOD_NS * np.arange(250)])
    t = np.arange(len(stamps)) * 1e-3
    rates = np.column_stack([0.2 * np.sin(2 * np.pi * 3 * t), 0.1 * np.cos(2 * np.pi * 5 * t), 0.05 + 0 * t])
    nan_rate = motion_template("twist_stamped", "base_link").encode_many(
        np.array([stamps[100] // 10**9]), np.array([stamps[100] % 10**9 + 1]), np.array([[0.5, 0, 0, math.nan, 0, 0]]))
    return _write_bag(tmp_path_factory.mktemp("bag") / "eventful", stamps, rates,
                      extra=[(100, nan_rate[0]), (400, b"\x07\x07\x00\x00" + bytes(60))])


@pytest.mark.slow
def test_the_blocks_give_the_per_input_table_byte_for_byte(tmp_path, eventful, nominal, calibration):
    tolerances = load_tolerances("surface_micromachined", nominal)
    inputs = record_inputs(str(eventful), TOPIC, nominal.electronics.output_rate_hz)
    assert len(inputs.segments) == 2 and inputs.resets == 1 and inputs.rejected_inputs == 2
    assert inputs.inputs == 752
    tables = {}
    for name, block_inputs, chunk in (("per_input", 0, 3), ("blocks", 64, 2), ("one_block", 10_000, 5)):
        replay_population(eventful, tolerances, nominal, 5, 1, tmp_path / name, topic=TOPIC, chunk_size=chunk,
                          calibration=calibration, block_inputs=block_inputs)
        tables[name] = (tmp_path / name / "replay.csv").read_bytes()
    assert tables["blocks"] == tables["per_input"] == tables["one_block"]
    rows = replay_rows(ReplayJob(str(eventful), TOPIC, tolerances, nominal, calibration, 1), range(1))
    assert rows[0]["resets"] == 1 and rows[0]["inputs"] == 752 and rows[0]["locked_readings"] > 0


def test_the_recorder_refuses_what_the_fleet_refuses(monkeypatch):
    monkeypatch.setattr(replay_input_module, "STACKED_MOTIONS", 2)      # stacked, then one left over
    recorder = InputRecorder(1.0)
    motion = BaseMotion(angular_velocity=np.array([0.1, 0.0, 0.0]))
    assert recorder.update_rows(1.0, motion) == ([], [], [])
    assert recorder.update_rows(1.001, motion) == ([], [], [])
    with pytest.raises(InputError, match="before the fleet time"):
        recorder.update_rows(1.0, motion)
    with pytest.raises(InputError, match="before the fleet time"):
        recorder.update_rows(math.nan, motion)
    with pytest.raises(InputError, match="BaseMotion"):
        recorder.update_rows(1.002, None)
    recorder.update_rows(1.002, BaseMotion(angular_velocity=np.array([0.0, 0.2, 0.0])))
    segment = recorder.segment()
    assert segment.start_s == 1.0 and segment.stamps_s.tolist() == [1.0, 1.001, 1.002]
    blocks = list(segment.blocks(2))
    assert [b[0].tolist() for b in blocks] == [[1.0, 1.001], [1.002]]
    assert blocks[0][1].angular_velocity.tolist() == [[0.1, 0.0, 0.0]] * 2
    assert blocks[1][1].angular_velocity.tolist() == [[0.0, 0.2, 0.0]]


def test_the_input_is_recorded_once_per_process_and_bag(tmp_path, monkeypatch, nominal):
    calls = []

    def counted(bag, topic, rate):
        calls.append(bag)
        return record_inputs(bag, topic, rate)
    monkeypatch.setattr(replay_input_module, "record_inputs", counted)       # (tmp_path: bags not seen before)
    rates = np.tile([0.0, 0.0, 0.1], (50, 1))
    first = _write_bag(tmp_path / "a", START_NS + PERIOD_NS * np.arange(50), rates)
    rate = nominal.electronics.output_rate_hz
    assert replay_input(str(first), TOPIC, rate) is replay_input(str(tmp_path / "." / "a"), TOPIC, rate)
    assert len(calls) == 1
    second = _write_bag(tmp_path / "b", START_NS + PERIOD_NS * np.arange(60), np.tile([0.0, 0.0, 0.1], (60, 1)))
    assert replay_input(str(second), TOPIC, rate).inputs == 60 and len(calls) == 2



def test_a_bag_rewritten_at_the_same_path_is_read_again(tmp_path, nominal):
    """The cache key follows the files (size, mtime), and the run identity their content."""
    import shutil

    from gyro_sim_ros.population.replay_input import bag_identity
    rate = nominal.electronics.output_rate_hz
    path = tmp_path / "bag"
    _write_bag(path, START_NS + PERIOD_NS * np.arange(50), np.tile([0.0, 0.0, 0.1], (50, 1)))
    first_identity = bag_identity(path)
    first = replay_input(str(path), TOPIC, rate)
    shutil.rmtree(path)
    _write_bag(path, START_NS + PERIOD_NS * np.arange(50), np.tile([0.0, 0.0, -0.3], (50, 1)))
    again = replay_input(str(path), TOPIC, rate)
    assert again is not first
    assert again.segments[0].motions.angular_velocity[0, 2] == -0.3
    assert bag_identity(path) != first_identity
    mcap = next(path.glob("*.mcap"))
    whole = bag_identity(path)
    mcap.write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])      # truncated in place
    assert bag_identity(path) != whole

def test_a_negative_block_size_is_refused(tmp_path, eventful, nominal, calibration):
    tolerances = load_tolerances("surface_micromachined", nominal)
    with pytest.raises(InputError, match="block_inputs"):
        replay_population(eventful, tolerances, nominal, 1, 1, tmp_path / "out", topic=TOPIC,
                          calibration=calibration, block_inputs=-1)


def test_the_statistics_do_not_depend_on_how_the_readings_arrive():
    from gyro_sim_ros.population.replay_stats import GROUP_READINGS, ErrorStatistics
    from gyro_sim_ros.sensor.fleet import RATE_FIELD, READY_FLAG, TRUE_RATE_FIELD
    rng = np.random.default_rng(3)
    devices, readings = 3, 2 * GROUP_READINGS + 357
    stamps = 1.0 + 1e-3 * np.arange(1, readings + 1)
    floats = rng.normal(size=(devices, readings, 6, 3))
    flags = np.ones((devices, readings, 3, 3), dtype=bool)
    flags[:, :, 1:] = False
    flags[1, :400, READY_FLAG, 2] = False                 # device 1 locks at reading 400
    one_by_one, in_blocks = ErrorStatistics(devices, 1.0), ErrorStatistics(devices, 1.0)
    for k in range(readings):
        one_by_one.add(stamps[k:k + 1], floats[:, k:k + 1], flags[:, k:k + 1])
    cuts = [0, *sorted(rng.choice(np.arange(1, readings), 40, replace=False).tolist()), readings]
    for lo, hi in zip(cuts[:-1], cuts[1:], strict=True):
        in_blocks.add(stamps[lo:hi], floats[:, lo:hi], flags[:, lo:hi])
    rows = one_by_one.rows()
    assert repr(rows) == repr(in_blocks.rows())
    assert rows[1]["locked_readings"] == readings - 400
    assert rows[1]["lock_time_s"] == pytest.approx(stamps[400] - 1.0, abs=1e-12)
    for d, row in enumerate(rows):
        used = slice(400, None) if d == 1 else slice(None)
        e = floats[d, used, RATE_FIELD] - floats[d, used, TRUE_RATE_FIELD]
        t = floats[d, used, TRUE_RATE_FIELD]
        for k, axis in enumerate("xyz"):
            assert row[f"bias_{axis}_rad_s"] == pytest.approx(e[:, k].mean(), rel=1e-12, abs=1e-15)
            assert row[f"rms_{axis}_rad_s"] == pytest.approx(np.sqrt(np.mean(e[:, k] ** 2)), rel=1e-12)
            slope = np.cov(t[:, k], e[:, k], bias=True)[0, 1] / np.var(t[:, k])
            assert row[f"sf_error_{axis}_ppm"] == pytest.approx(slope * 1e6, rel=1e-9)
