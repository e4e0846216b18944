"""Device files: exact YAML round trip of SensorConfig and the sections, and validation errors."""
import dataclasses
import math
import os
import re

import pytest

from gyro_sim_ros.devices.datasheet import Datasheet
from gyro_sim_ros.devices.design import BeamDesign
from gyro_sim_ros.devices.file import (
    FORMAT,
    DeviceFile,
    DeviceFileError,
    device_file_text,
    parse_device_text,
    read_device_file,
    write_device_file,
)
from gyro_sim_ros.devices.presets import PRESET_NAMES, device_path, load_device, shipped_names
from gyro_sim_ros.errors import ParameterError
from gyro_sim_ros.sensor.chain import SensorChain
from gyro_sim_ros.sensor.config import (
    DeviceConfig,
    DriveConfig,
    ElectronicsConfig,
    MountingConfig,
    NoiseConfig,
    SensorConfig,
)


def _odd_config():
    """Every kind of field with values whose text form is not obvious."""
    beam = DeviceConfig().beam.replace(tip_mass_kg=0.1 + 0.2, i22_m4=5e-324 * 2**60)
    return SensorConfig(
        device=DeviceConfig(beam=beam, quality_factor_drive=1234.5678901234567, i33_over_i22=1.0 / 3.0,
                            n_modes=3, sense_spring_n_per_m=-0.0),
        drive=DriveConfig(mode="open_loop", open_loop_force_n=math.pi * 1e-11, nominal_frequency_rad_s=6.5e4),
        electronics=ElectronicsConfig(adc_bits=None, lpf_order=4, range_deg_s=1e-300 + 300.0),
        noise=NoiseConfig(thermomechanical=False, pickoff_noise_m_sqrt_hz=1e-16, bias_correlation_time_s=7.0e22),
        mounting=MountingConfig(misalignment_rad=((1e-3, -2e-4, 1.0 / 7.0), (0, 0, 0), (0, 0, 1e-12)),
                                lever_arm_m=((0.01, 0, 0), (0, 0.02, 0), (0, 0, -0.03))))


def _bits(config):
    """All float fields as their exact bits (repr of floats is exact), for a strict comparison."""
    return repr(dataclasses.astuple(config))


@pytest.mark.parametrize("config", [SensorConfig(), _odd_config(), SensorConfig.preset("table3_matched")])
def test_sensor_config_round_trips_exactly(config, tmp_path):
    device = DeviceFile(name="x", sensor=config)
    path = write_device_file(device, tmp_path / "x.yaml")
    back = read_device_file(path)
    assert back == device
    assert _bits(back.sensor) == _bits(config)
    assert type(back.sensor.device.n_modes) is int
    assert isinstance(back.sensor.mounting.misalignment_rad, tuple)
    assert back.sensor.calibration_key() == config.calibration_key()
    assert device_file_text(back) == path.read_text()


def test_sections_round_trip(tmp_path):
    device = DeviceFile(
        name="fitted", sensor=_odd_config(), description="a: colon, 'quotes' and\nnew line",
        datasheet=Datasheet(0.3, 2.0, 100.0, 500.0, g_sensitivity_deg_s_g=0.01, tolerance=0.05, source="part X"),
        design=BeamDesign(401e-6, 3.1e-6, 20e-6, 99.5, 2.5e-6, 333.3))
    assert read_device_file(write_device_file(device, tmp_path / "f.yml")) == device


def test_hand_written_file_takes_defaults_and_yaml12_floats(tmp_path):
    path = tmp_path / "hand.yaml"
    path.write_text(f"format: {FORMAT}\nname: hand\nsensor:\n  drive:\n    amplitude_setpoint_m: 3e-6\n"
                    "  noise:\n    bias_instability_deg_h: 1\n")
    device = read_device_file(path)
    assert device.sensor.drive.amplitude_setpoint_m == 3e-6
    assert device.sensor.noise.bias_instability_deg_h == 1.0
    assert device.sensor.device == DeviceConfig()
    assert device.datasheet is None and device.design is None


BAD = {
    "unknown key": ("sensor: {device: {quality_factor: 3}}", "sensor.device.quality_factor: unknown key"),
    "unknown top": ("sensor: {}\ncolour: red", "colour: unknown key"),
    "bool as number": ("sensor: {device: {quality_factor_drive: true}}",
                       "sensor.device.quality_factor_drive: expected a number, got bool"),
    "string as number": ("sensor: {device: {temperature_k: hot}}", "sensor.device.temperature_k: expected a number"),
    "float as int": ("sensor: {device: {n_modes: 2.0}}", "sensor.device.n_modes: expected an integer"),
    "int as bool": ("sensor: {noise: {thermomechanical: 1}}", "sensor.noise.thermomechanical: expected true or false"),
    "nan": ("sensor: {drive: {amplitude_setpoint_m: .nan}}", "sensor.drive.amplitude_setpoint_m: expected a finite"),
    "infinite": ("sensor: {drive: {amplitude_setpoint_m: -.inf}}", "expected a finite number"),
    "out of range": ("sensor: {device: {quality_factor_sense: -5}}",
                     "sensor.device: DeviceConfig.quality_factor_sense must be a finite number > 0"),
    "bad mode": ("sensor: {drive: {mode: turbo}}", "DriveConfig.mode must be 'closed_loop' or 'open_loop'"),
    "ragged matrix": ("sensor: {mounting: {lever_arm_m: [[0, 0, 0], [0, 0]]}}",
                      "sensor.mounting.lever_arm_m: expected a list of rows of equal length"),
    "wrong shape": ("sensor: {mounting: {lever_arm_m: [[0, 0], [0, 0]]}}", "must be 3x3 finite numbers"),
    "section not a mapping": ("sensor: {device: [1, 2]}", "sensor.device: expected a mapping"),
    "datasheet range": ("sensor: {}\ndatasheet: {arw_deg_sqrt_h: 0, bias_instability_deg_h: 1, bandwidth_hz: 1, "
                        "range_deg_s: 1}", "datasheet: Datasheet.arw_deg_sqrt_h must be > 0"),
    "duplicate key": ("sensor: {}\nsensor: {}", "duplicate key 'sensor'"),
    "bad yaml": ("sensor: {device: [", "not valid YAML (line"),
    "missing sensor": ("description: x", "sensor: missing (required)"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_invalid_files_name_file_key_and_reason(case, tmp_path):
    body, message = BAD[case]
    path = tmp_path / "bad.yaml"
    path.write_text(f"format: {FORMAT}\nname: bad\n{body}\n" if case != "missing sensor"
                    else f"format: {FORMAT}\nname: bad\n{body}\n")
    with pytest.raises(DeviceFileError) as info:
        read_device_file(path)
    assert str(info.value).startswith(str(path) + ": ")
    assert message in str(info.value)


def test_format_line_and_top_level(tmp_path):
    with pytest.raises(DeviceFileError, match="format: expected 'gyro_sim_ros.device/1', got None"):
        parse_device_text("name: a\nsensor: {}\n", "a.yaml")
    with pytest.raises(DeviceFileError, match="a.yaml: expected a mapping at the top level, got list"):
        parse_device_text("- 1\n- 2\n", "a.yaml")


def test_unreadable_files(tmp_path):
    with pytest.raises(DeviceFileError, match="cannot read"):
        read_device_file(tmp_path / "missing.yaml")
    with pytest.raises(DeviceFileError, match="cannot read"):
        read_device_file(tmp_path)                             # a folder
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(DeviceFileError, match="not UTF-8"):
        read_device_file(binary)
    big = tmp_path / "big.yaml"
    big.write_text("#" * 1_000_001)
    with pytest.raises(DeviceFileError, match="at most 1000000"):
        read_device_file(big)
    if os.geteuid() != 0:
        locked = tmp_path / "locked.yaml"
        locked.write_text("x")
        locked.chmod(0)
        with pytest.raises(DeviceFileError, match="cannot read"):
            read_device_file(locked)


def test_write_needs_yaml_suffix_and_folder(tmp_path):
    device = DeviceFile(name="x", sensor=SensorConfig())
    with pytest.raises(DeviceFileError, match="ends in .yaml"):
        write_device_file(device, tmp_path / "x.json")
    with pytest.raises(DeviceFileError, match="cannot write"):
        write_device_file(device, tmp_path / "no" / "x.yaml")


def test_shipped_presets_load_and_rewrite_identically():
    assert set(PRESET_NAMES) <= set(shipped_names())
    for name in PRESET_NAMES:
        path = device_path(name)
        device = load_device(name)
        assert device.name == name
        assert device_file_text(device) == path.read_text()
    assert load_device("paper_table3").sensor == SensorConfig.preset("table3")
    with pytest.raises(DeviceFileError, match="neither a device file nor a shipped device"):
        device_path("no_such_device")


def test_shipped_devices_found_without_ament_environment(monkeypatch):
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    assert load_device("tactical").name == "tactical"          # the source tree's config/devices


@pytest.mark.parametrize("old, new, reason", [
    ("output_rate_hz: 1000.0", "output_rate_hz: 1.0e9", "output_rate_hz 1e+09 Hz must not exceed"),
    ("\n      length_m: 0.0003843123587260038", "\n      length_m: 1.0e30", "lpf_bandwidth_hz"),
])
def test_electronics_that_do_not_fit_the_raw_sampling_are_refused(tmp_path, old, new, reason):
    # each field is valid alone; together they used to hang (ODR 1e9 Hz) or crash in scipy's
    # butter (a beam resonating far below the low-pass); raw rate = 8 x f_drive (~153 kHz here)
    text = device_path("consumer").read_text()
    assert text.count(old) == 1
    path = tmp_path / "bad.yaml"
    path.write_text(text.replace(old, new))
    expected = rf"{re.escape(str(path))}: sensor: .*{re.escape(reason)}.*raw sample rate"
    with pytest.raises(DeviceFileError, match=expected):
        read_device_file(path)


def test_chain_refuses_an_odr_above_the_raw_sample_rate():
    config = SensorConfig()
    raw_hz = config.raw_sample_rate_hz
    assert 8.0e4 < raw_hz < 9.0e4                     # 8 samples per period of ~10.4 kHz
    fast = config.replace(electronics=dataclasses.replace(config.electronics, output_rate_hz=2.0 * raw_hz))
    with pytest.raises(ParameterError, match="output_rate_hz"):
        SensorChain(fast, 1, None)
    SensorChain(config.replace(electronics=dataclasses.replace(config.electronics, output_rate_hz=raw_hz)), 1, None)
