"""``gyro-sim device show | list``, and device files in ``characterize`` and ``bag replay``."""
import pytest
from cli_harness import run

from gyro_sim_ros.devices.presets import PRESET_NAMES


def test_device_list_shows_every_shipped_device(capsys):
    code, out, err = run(["device", "list"], capsys)
    assert code == 0, err
    rows = {line.split()[0]: line for line in out.splitlines()[2:]}
    assert set(PRESET_NAMES) <= set(rows)
    assert "BMI088" in rows["consumer"] and "ADIS16495-1" in rows["tactical"]


def test_device_show_prints_design_model_and_figures(capsys):
    code, out, err = run(["device", "show", "tactical"], capsys)
    assert code == 0, err
    for text in ("physical design:", "package pressure", "Q drive: gas / thermoelastic / anchor",
                 "ARW (white noise, closed form)", "angle random walk [deg/sqrt(h)]", "ok"):
        assert text in out
    code, out, err = run(["device", "show", "paper_table3"], capsys)
    assert code == 0 and "physical design" not in out and "low-pass" in out


@pytest.mark.slow
def test_characterize_and_replay_take_a_device_file(tmp_path, capsys):
    code, out, err = run(["characterize", "--quick", "--device", "consumer", "--out", str(tmp_path / "c")], capsys)
    assert code == 0, err
    assert "gyro-sim characterize: device consumer" in out
    line = next(row for row in out.splitlines() if "ARW (Allan" in row)
    assert 0.5 < float(line.split()[-2]) < 1.3          # 4 s quick record of a 0.84 deg/sqrt(h) device
    rec = tmp_path / "rec"
    code, out, err = run(["scenario", "record", "yaw_at_speed", "--out", str(rec), "--rate", "500",
                          "--duration", "0.6"], capsys)
    assert code == 0, err
    code, out, err = run(["bag", "replay", str(rec), "--out", str(tmp_path / "rep"), "--device", "tactical"], capsys)
    assert code == 0, err
    assert "inputs:     301 read, 301 accepted" in out


def test_device_characterize_compares_with_the_file(capsys, monkeypatch):
    """The command's comparison and exit code (the measurement itself: test_devices_presets)."""
    import dataclasses

    from gyro_sim_ros.devices import measure
    from gyro_sim_ros.devices.presets import load_device
    stored = load_device("automotive").characterized
    monkeypatch.setattr(measure, "measure_figures", lambda config, **kwargs: stored)
    code, out, err = run(["device", "characterize", "automotive"], capsys)
    assert code == 0, err
    assert out.count(" ok") == 4 and "NOT MET" not in out
    low = dataclasses.replace(stored, bandwidth_hz=0.8 * stored.bandwidth_hz)
    monkeypatch.setattr(measure, "measure_figures", lambda config, **kwargs: low)
    code, out, err = run(["device", "characterize", "automotive"], capsys)
    assert code == 1 and "NOT MET" in out


def _imu_bytes(bag) -> list[bytes]:
    from rosbags.rosbag2 import Reader
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if c.topic == "/imu/data_raw"]
        return [data for _, _, data in reader.messages(connections=conns)]


@pytest.mark.slow
def test_bag_record_takes_a_device_file(tmp_path, capsys):
    """``bag record --device``: its outputs are the device's, those ``bag replay --device`` makes of its input.

    The replay picks the recorded base motion by itself (the bag's outputs are not input candidates).
    """
    rec = tmp_path / "rec"
    args = ["bag", "record", "yaw_at_speed", "--duration", "0.4", "--out", str(rec)]
    code, out, err = run(args + ["--device", "tactical"], capsys)
    assert code == 0, err
    # no --topic: the recorded /imu/data_raw is the emulator's output (the bag has /gyro/true_rate), not an input
    code, out, err = run(["bag", "replay", str(rec), "--out", str(tmp_path / "rep"), "--device", "tactical"], capsys)
    assert code == 0, err
    assert "/base_motion" in out
    recorded, replayed = _imu_bytes(rec), _imu_bytes(tmp_path / "rep")
    assert len(recorded) > 100 and recorded == replayed
    code, out, err = run(args[:-1] + [str(tmp_path / "table3")], capsys)
    assert code == 0, err
    assert _imu_bytes(tmp_path / "table3") != recorded
    code, out, err = run(args[:-1] + [str(tmp_path / "bad"), "--device", str(tmp_path / "nope.yaml")], capsys)
    assert code == 2 and "nope.yaml" in err
