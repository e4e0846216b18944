"""Each grade preset's emulated characterisation meets the figures its file states.

Seeds differ from the fit's (seed 0), so these are independent records. Statistical bounds
(devices/measure.py): ARW and bias instability within 3 of their 1-sigma uncertainties of
the file's figures (Greenhall edf; for the bias instability the edf bound was checked over 40
seeds: spread 1.7 % against 1.9 % stated, mean 0.995); the noise-free sweep within 1 %.
"""
import math

import pytest

from gyro_sim_ros.devices.measure import measure_figures
from gyro_sim_ros.devices.plot import allan_plot
from gyro_sim_ros.devices.presets import load_device

GRADES = ("consumer", "automotive", "tactical")


@pytest.mark.slow
@pytest.mark.parametrize("name", GRADES)
def test_preset_meets_its_figures(name, tmp_path):
    device = load_device(name)
    sheet, fitted = device.datasheet, device.characterized
    curves = {}
    got = measure_figures(device.sensor, seed=11, record_s=12.0, curves=curves)
    # ARW: the physics record against the file's figure and against the closed-form prediction
    arw_sigma = got.arw_relative_sigma * got.arw_deg_sqrt_h
    assert abs(got.arw_deg_sqrt_h - sheet.arw_deg_sqrt_h) <= 3 * arw_sigma
    assert abs(got.arw_deg_sqrt_h - got.arw_predicted_deg_sqrt_h) <= 3 * arw_sigma
    assert got.arw_predicted_deg_sqrt_h == pytest.approx(sheet.arw_deg_sqrt_h, rel=sheet.tolerance / 4)
    # and against the fit's own characterisation (two independent estimates)
    both = math.hypot(arw_sigma, fitted.arw_relative_sigma * fitted.arw_deg_sqrt_h)
    assert abs(got.arw_deg_sqrt_h - fitted.arw_deg_sqrt_h) <= 3 * both
    # bias instability at the flat point of the long record
    bi_sigma = got.bias_instability_relative_sigma * got.bias_instability_deg_h
    assert abs(got.bias_instability_deg_h - sheet.bias_instability_deg_h) <= 3 * bi_sigma
    assert abs(got.bias_flat_slope) < 0.1
    assert sheet.within("bias_instability_deg_h", got.bias_instability_deg_h)
    # bandwidth (deterministic sweep) and range
    assert got.bandwidth_hz == pytest.approx(sheet.bandwidth_hz, rel=0.01)
    assert got.range_deg_s == sheet.range_deg_s and got.nonlinearity_pct_fs < 0.1
    png = allan_plot(device, got, curves, tmp_path / "allan.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


def test_shipped_devices_are_found_in_the_venv_without_ament(tmp_path, monkeypatch):
    # `.venv/bin/gyro-sim --device consumer` runs without AMENT_PREFIX_PATH: the share files
    # pip installed under sys.prefix must be found (they were not: "shipped: none found")
    from gyro_sim_ros.devices import presets
    folder = tmp_path / "share" / "gyro_sim_ros" / "config" / "devices"
    folder.mkdir(parents=True)
    (folder / "mine.yaml").write_text("format: x\n")
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    from gyro_sim_ros import shared_files
    monkeypatch.setattr(shared_files.sys, "prefix", str(tmp_path))
    assert presets.device_directory() == folder
    assert presets.shipped_names() == ["mine"]
    assert presets.device_path("mine") == folder / "mine.yaml"
