"""``population replay``: a fleet of sampled devices over a bag (gyro_sim_ros/population/replay*.py).

Checks the figures against physics (with the nominal calibration, the scale-factor error of
a device follows its frequency split: SF ~ 1/split; with ``--calibration factory`` it is within
the device's calibration accuracy) and against ``bag replay`` of the same
device (its summary's RMS error, computed by other code from the output bag's path), the
CSV's independence from workers and chunking (a 2-worker LocalCluster), resume, and the CLI.
"""

import math
from pathlib import Path

import numpy as np
import pytest
from cli_harness import run as run_cli

from gyro_sim_ros import bag
from gyro_sim_ros.errors import InputError
from gyro_sim_ros.population.replay import CALIBRATIONS, device_noise_seed, replay_population
from gyro_sim_ros.population.replay_cli import CALIBRATION_CHOICES
from gyro_sim_ros.population.sampling import sample_device
from gyro_sim_ros.population.tables import read_rows
from gyro_sim_ros.population.tolerances import load_tolerances
from gyro_sim_ros.sensor import SensorConfig, calibrate
from gyro_sim_ros.sensor.fleet import nominal_calibration

pytestmark = pytest.mark.slow
SEED = 1
DURATION_S = 0.6                           # the drive loops lock at ~0.09 s


@pytest.fixture(scope="module")
def nominal():
    return SensorConfig.preset("table3")


@pytest.fixture(scope="module")
def tolerances(nominal):
    return load_tolerances("surface_micromachined", nominal)


@pytest.fixture(scope="module")
def calibration(nominal):
    return calibrate(nominal)


@pytest.fixture(scope="module")
def coning(tmp_path_factory):
    """Record a short IMU-message bag of the coning scenario (rates on every axis)."""
    return bag.record_scenario("coning", tmp_path_factory.mktemp("bag") / "coning", duration_s=DURATION_S,
                               message_type="imu")


def _replay(coning, tolerances, nominal, calibration, out, n=4, **options):
    return replay_population(coning, tolerances, nominal, n, SEED, out, calibration=calibration, **options)


def test_scale_factor_error_follows_each_devices_split(tmp_path, coning, tolerances, nominal, calibration):
    rows = _replay(coning, tolerances, nominal, calibration, tmp_path / "out", n=5)
    assert [r["index"] for r in rows] == list(range(5))
    nominal_split = nominal.device.frequency_split_hz
    for row in rows:
        assert row["readings"] == round(DURATION_S * nominal.electronics.output_rate_hz)
        assert 0.0 < row["lock_time_s"] < 0.3 and row["locked_readings"] > 0.5 * row["readings"]
        assert row["rejected_inputs"] == 0 and row["resets"] == 0
        for axis in "yz":           # coning: the oscillating rates (the operating range)
            # the nominal calibration's scale factor against the device's own, ~ 1/split (Coriolis
            # response of the sense mode well below its split: docs/SENSOR.md)
            expected = nominal_split / row["split_hz"] - 1.0
            assert abs((1 + row[f"sf_error_{axis}_ppm"] * 1e-6) / (1 + expected) - 1) < 0.1, (row, axis)
            assert row[f"rms_{axis}_rad_s"] >= abs(row[f"bias_{axis}_rad_s"])
            assert row[f"max_abs_{axis}_rad_s"] >= row[f"rms_{axis}_rad_s"]
    out = tmp_path / "out"
    for name in ("replay.csv", "replay_summary.csv", "replay_errors.png", "replay_sf_vs_split.png"):
        assert (out / name).stat().st_size > 0
    summary = {r["quantity"]: r for r in read_rows(out / "replay_summary.csv")}
    assert math.isclose(summary["rms_y_rad_s"]["mean"], np.mean([r["rms_y_rad_s"] for r in rows]), rel_tol=1e-12)


def test_a_devices_rms_error_is_bag_replays_of_the_same_device(tmp_path, coning, tolerances, nominal, calibration):
    rows = _replay(coning, tolerances, nominal, calibration, tmp_path / "out", n=2, bags=1)
    assert (tmp_path / "out" / "bags" / "device_0000000" / "metadata.yaml").exists()
    assert not (tmp_path / "out" / "bags" / "device_0000001").exists()
    config = sample_device(tolerances, nominal, SEED, 0)[0]
    summary = bag.replay_bag(coning, tmp_path / "alone", seed=device_noise_seed(SEED, 0), config=config,
                             calibration=nominal_calibration(calibration, config))
    assert summary.outputs == rows[0]["locked_readings"]
    for k, axis in enumerate("xyz"):
        assert math.isclose(rows[0][f"rms_{axis}_rad_s"], summary.rms_error_rad_s[k], rel_tol=1e-9)


@pytest.mark.parametrize("mode", ["nominal", "factory"])
def test_the_table_does_not_depend_on_workers_or_chunking(tmp_path, coning, tolerances, nominal, calibration, mode):
    _replay(coning, tolerances, nominal, calibration, tmp_path / "a", n=5, chunk_size=2, calibration_mode=mode)
    _replay(coning, tolerances, nominal, calibration, tmp_path / "b", n=5, chunk_size=3, workers=2,
            calibration_mode=mode)
    for name in ("replay.csv", "replay_summary.csv"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_a_replay_resumes_from_its_chunks_and_refuses_another_run(tmp_path, coning, tolerances, nominal,
                                                                     calibration):
    out = tmp_path / "out"
    _replay(coning, tolerances, nominal, calibration, out, n=4, chunk_size=2)
    first = (out / "replay.csv").read_bytes()
    chunks = sorted((out / "chunks").glob("replay_*.csv"))
    assert len(chunks) == 2
    kept_mtime = chunks[0].stat().st_mtime_ns
    chunks[1].unlink()                                   # as if interrupted before the second chunk
    _replay(coning, tolerances, nominal, calibration, out, n=4, chunk_size=2)
    assert chunks[0].stat().st_mtime_ns == kept_mtime    # not recomputed
    assert (out / "replay.csv").read_bytes() == first
    with pytest.raises(InputError, match="different population run"):
        replay_population(coning, tolerances, nominal, 4, SEED + 1, out, calibration=calibration)


# A rate triangle on x alone (0 -> 4 rad/s -> 0 at +-10 rad/s^2, 0.1 s rounded corners): the
# group-delay error -tau d omega/dt is +-10 tau at the same rates on the way up and down, so it
# cancels from the regression e = k omega + b, and no other axis moves (a device's misalignment
# would otherwise add its cross-axis terms to k).
TRIANGLE = """name: triangle
domain: aerospace
description: a rate triangle on x
duration_s: 1.3
angular_velocity:
  x: [{kind: ramp_integral, slope: 10.0, start_s: 0.25, width_s: 0.1},
      {kind: ramp_integral, slope: -20.0, start_s: 0.65, width_s: 0.1},
      {kind: ramp_integral, slope: 10.0, start_s: 1.05, width_s: 0.1}]
"""


def cubic_slope_error_per_nonlinearity(rates_rad_s):
    """|small-rate slope - BFSL slope| / SF per unit of the table's nonlinearity (fraction of FS).

    For an output SF (omega + c omega^3) read on the table u_i = omega_i / range, the BFSL
    slope is SF (1 + beta c range^2), beta = sum u^4 / sum u^2, and its largest residual
    max |u_i^3 - beta u_i| c range^2 of the full scale: the nonlinearity. At rates far below
    the range the output's slope is SF, so the calibrated slope is off by beta c range^2 =
    beta / max|u^3 - beta u| times the nonlinearity (2.81 for the 9-point table).
    """
    u = np.asarray(rates_rad_s) / np.max(np.abs(rates_rad_s))
    beta = np.sum(u ** 4) / np.sum(u ** 2)
    return beta / np.max(np.abs(u ** 3 - beta * u))


def test_factory_calibration_removes_the_split_scatter_of_the_scale_factor(tmp_path, tolerances, nominal,
                                                                         calibration):
    """Factory: each device's SF error within its calibration's accuracy; nominal: ~ split_nom / split - 1.

    Noise-free devices, so the regression measures the calibration and not the noise. The
    bound: the calibration's own accuracy at small rates (``cubic_slope_error_per_nonlinearity``
    x the device's rate-table nonlinearity) + 300 ppm of replay floor (measured: a device whose
    table is nearly linear reads |k| <= 170 ppm here; the rounded corners and the zero-rate stretches
    are not perfectly symmetric).
    """
    from gyro_sim_ros.population.characterize import factory_calibration
    from gyro_sim_ros.sensor.calibration import default_rates
    from gyro_sim_ros.sensor.config import NoiseConfig
    quiet = nominal.replace(noise=NoiseConfig.none())
    quiet_tolerances = load_tolerances("surface_micromachined", quiet)
    scenario = tmp_path / "triangle.yaml"
    scenario.write_text(TRIANGLE)
    triangle = bag.record_scenario(str(scenario), tmp_path / "bag", message_type="imu")
    factor = cubic_slope_error_per_nonlinearity(default_rates(quiet))
    assert factor == pytest.approx(2.81, abs=0.01)
    n = 6
    factory = replay_population(triangle, quiet_tolerances, quiet, n, SEED, tmp_path / "factory",
                                calibration=calibrate(quiet), calibration_mode="factory")
    nominal_rows = replay_population(triangle, quiet_tolerances, quiet, n, SEED, tmp_path / "nominal",
                                     calibration=calibrate(quiet))
    nominal_split = quiet.device.frequency_split_hz
    spread = []
    for own, shared in zip(factory, nominal_rows, strict=True):
        assert own["calibration"] == "factory" and shared["calibration"] == "nominal"
        config = sample_device(quiet_tolerances, quiet, SEED, own["index"])[0]
        accuracy_ppm = factor * factory_calibration(config).nonlinearity_pct_fs * 1e4 + 300.0
        assert abs(own["sf_error_x_ppm"]) <= accuracy_ppm, (own, accuracy_ppm)
        expected = nominal_split / shared["split_hz"] - 1.0
        assert abs((1 + shared["sf_error_x_ppm"] * 1e-6) / (1 + expected) - 1) < 0.1, shared
        spread.append(shared["sf_error_x_ppm"])
    assert max(spread) - min(spread) > 1e5                  # tens of % across the devices, factory ~1e-4
    for out, mode in ((tmp_path / "factory", "factory"), (tmp_path / "nominal", "nominal")):
        assert {r["calibration"] for r in read_rows(out / "replay.csv")} == {mode}
        assert {r["calibration"] for r in read_rows(out / "replay_summary.csv")} == {mode}


def test_a_device_the_rate_table_cannot_calibrate_keeps_the_nominal_calibration(monkeypatch, tolerances, nominal,
                                                                                calibration):
    from gyro_sim_ros.population import replay as module
    from gyro_sim_ros.sensor.calibration import CalibrationError

    def factory(config, backend=None):
        raise CalibrationError("drive did not lock")
    monkeypatch.setattr(module, "factory_calibration", factory)
    job = module.ReplayJob("bag", "/topic", tolerances, nominal, calibration, SEED, calibration_mode="factory")
    device = job.device(3)
    assert device.calibration_used == module.FACTORY_FAILED
    assert device.calibration == nominal_calibration(calibration, device.config)
    assert device.noise_seed == device_noise_seed(SEED, 3)


def test_cli_replay_and_its_errors(tmp_path, capsys, coning):
    out = tmp_path / "out"
    code, stdout, _ = run_cli(["population", "replay", str(coning), "--n", "2", "--seed", str(SEED), "--out",
                               str(out), "--workers", "0", "--no-progress", "--device", "paper_table3"], capsys)
    assert code == 0 and "2 devices" in stdout and "nominal calibration" in stdout and (out / "replay.csv").exists()
    code, stdout, _ = run_cli(["population", "replay", str(coning), "--n", "1", "--out", str(tmp_path / "f"),
                               "--workers", "0", "--no-progress", "--calibration", "factory"], capsys)
    assert code == 0 and "factory calibration" in stdout
    assert read_rows(tmp_path / "f" / "replay.csv")[0]["calibration"] == "factory"
    code, _, stderr = run_cli(["population", "replay", str(coning), "--n", "1", "--out", str(tmp_path / "g"),
                               "--workers", "0", "--calibration", "per-unit"], capsys)
    assert code == 2 and "--calibration" in stderr and "Traceback" not in stderr
    code, _, stderr = run_cli(["population", "replay", str(coning), "--n", "1", "--out", str(tmp_path / "f"),
                               "--workers", "0", "--no-progress"], capsys)     # f holds a factory run
    assert code == 2 and "different population run" in stderr
    with pytest.raises(InputError, match="calibration must be one of"):
        replay_population(coning, load_tolerances("surface_micromachined", SensorConfig()), SensorConfig(), 1,
                          SEED, tmp_path / "h", calibration_mode="per-unit")
    assert CALIBRATION_CHOICES == CALIBRATIONS
    code, _, stderr = run_cli(["population", "replay", str(tmp_path / "missing"), "--n", "2", "--out",
                               str(tmp_path / "x"), "--workers", "0"], capsys)
    assert code == 2 and "error" in stderr and "Traceback" not in stderr
    code, _, stderr = run_cli(["population", "replay", str(coning), "--n", "2", "--out", str(tmp_path / "y"),
                               "--workers", "0", "--topic", "/no_such_topic"], capsys)
    assert code == 2 and "/no_such_topic" in stderr
    code, _, stderr = run_cli(["population", "sample", "--n", "2", "--out", str(tmp_path / "z"), "--workers", "0",
                               "--device", "no_such_device"], capsys)
    assert code == 2 and "no_such_device" in stderr


def test_sample_takes_the_nominal_device_from_a_device_file(tmp_path, capsys):
    code, _, _ = run_cli(["population", "sample", "--n", "3", "--out", str(tmp_path / "a"), "--workers", "0",
                          "--no-progress", "--device", "consumer"], capsys)
    assert code == 0
    code, _, _ = run_cli(["population", "sample", "--n", "3", "--out", str(tmp_path / "b"), "--workers", "0",
                          "--no-progress"], capsys)
    assert code == 0
    consumer = read_rows(Path(tmp_path / "a" / "devices.csv"))
    table3 = read_rows(Path(tmp_path / "b" / "devices.csv"))
    assert consumer[0]["f_drive_hz"] != table3[0]["f_drive_hz"]


def test_a_truncated_bag_is_replayed_up_to_its_last_complete_chunk_and_said_so(tmp_path, capsys):
    """As ``bag replay``: a killed recorder's file (no metadata.yaml, cut mid-chunk) gives its complete chunks."""
    from mcap.reader import make_reader
    folder = bag.record_scenario("coning", tmp_path / "long", duration_s=8.0, compression="none")
    mcap_path = next(folder.glob("*.mcap"))
    with mcap_path.open("rb") as f:
        first = make_reader(f).get_summary().chunk_indexes[0]
    assert mcap_path.stat().st_size > first.chunk_start_offset + first.chunk_length + 1000   # several chunks
    cut = tmp_path / "cut"
    cut.mkdir()
    (cut / "cut.mcap").write_bytes(mcap_path.read_bytes()[:first.chunk_start_offset + first.chunk_length + 500])
    code, stdout, stderr = run_cli(["population", "replay", str(cut), "--n", "1", "--out", str(tmp_path / "out"),
                                    "--workers", "0", "--no-progress"], capsys)
    assert code == 0, stderr
    assert "truncated:" in stdout and "recovered" in stdout
    row = read_rows(tmp_path / "out" / "replay.csv")[0]
    assert 0 < int(row["inputs"]) < 8000
