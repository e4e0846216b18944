"""The example bags of ``bags/`` (``make bags``, ``bag/examples.py``): rerun bytes, the shipped files."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from rosbags.rosbag2 import Reader

from gyro_sim_ros import scenarios
from gyro_sim_ros.bag.examples import EXCERPT_S, MAX_TOTAL_BYTES, cross_axis_terms, write_example_bags

BAGS = Path(__file__).resolve().parents[1] / "bags"
TOPICS = {"/base_motion", "/scenario/angular_acceleration", "/imu/data_raw", "/gyro/true_rate",
          "/gyro/in_phase", "/gyro/quadrature"}


def test_cross_axis_terms_name_each_axis_once():
    assert cross_axis_terms(dataclasses.replace(scenarios.get_scenario("coning"), cross_axis=())) == "—"
    assert cross_axis_terms(scenarios.get_scenario("coning")) == "x: ω̇ g; y: ω̇ g; z: ω̇ g"
    terms = cross_axis_terms(scenarios.get_scenario("hard_braking"))
    assert terms == "y: ω̇ ω×V g; z: V̇ g"


@pytest.mark.slow
def test_make_bags_rerun_is_byte_identical(tmp_path):
    for run in ("a", "b"):
        write_example_bags(tmp_path / run, excerpt_s=0.2, names=["multirotor_hover"])
    files = sorted(p.relative_to(tmp_path / "a") for p in (tmp_path / "a").rglob("*") if p.is_file())
    assert [str(f) for f in files] == ["README.md", "multirotor_hover/metadata.yaml",
                                       "multirotor_hover/multirotor_hover.mcap"]
    for name in files:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
    readme = (tmp_path / "a" / "README.md").read_text()
    assert "| `multirotor_hover` | aerospace |" in readme and "0.2 s (excerpt of 10 s)" in readme


def _doctor_findings(mcap: Path) -> tuple[int, list]:
    exe = Path(sys.executable).with_name("pymcap-cli")
    done = subprocess.run([str(exe), "doctor", "--format", "jsonl", "--strict-message-order", str(mcap)],
                          capture_output=True, text=True, timeout=300)
    lines = [json.loads(x) for x in done.stdout.splitlines() if x.startswith("{")]
    return done.returncode, [x for x in lines if x.get("type") == "finding"
                             and x["severity"] in ("error", "warning")]


def test_shipped_bags_cover_every_scenario():
    # every scenario has its bag, the budget holds, and each bag's summary (read by rosbags
    # from the MCAP summary) has the six topics with metadata.yaml's counts
    names = scenarios.scenario_names()
    assert sorted(p.name for p in BAGS.iterdir() if p.is_dir()) == sorted(names)
    total = sum(f.stat().st_size for f in BAGS.rglob("*") if f.is_file() and f.parent != BAGS)
    assert total <= MAX_TOTAL_BYTES
    readme = (BAGS / "README.md").read_text()
    assert f"{len(names)} bags, {total / 1e6:.2f} MB in all." in readme
    for name in names:
        folder = BAGS / name
        scenario = scenarios.get_scenario(name)
        length_s = min(scenario.duration_s, EXCERPT_S)
        info = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        listed = {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}
        with Reader(folder) as reader:
            counts = {c.topic: c.msgcount for c in reader.connections}
            assert reader.duration <= length_s * 1e9 + 1
        assert set(counts) == TOPICS and counts == listed, name
        assert counts["/base_motion"] == round(length_s * 1000) + 1
        assert f"| `{name}` | {scenario.domain} |" in readme
        assert f"| {counts['/imu/data_raw']} |" in readme


@pytest.mark.slow
@pytest.mark.parametrize("name", ["coning", "multirotor_hover"])
def test_shipped_bag_reads_back_and_passes_doctor(name):
    # two of the bags in full (the others are written by the same code): every message read
    # back by rosbags, pymcap-cli doctor clean
    folder = BAGS / name
    with Reader(folder) as reader:
        expected = {c.topic: c.msgcount for c in reader.connections}
        counts: dict = {}
        for conn, _, _ in reader.messages():
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
    assert counts == expected
    code, bad = _doctor_findings(folder / f"{name}.mcap")
    assert code == 0 and not bad, (name, bad)
