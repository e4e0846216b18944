"""Error budget: envelopes (built-in and files), the command's errors, and one budget run through the chain."""

from __future__ import annotations

import json
import math

import pytest

from gyro_sim_ros.cli import main
from gyro_sim_ros.errors import InputError
from gyro_sim_ros.paper.budget import error_budget, write_budget
from gyro_sim_ros.paper.envelopes import ENVELOPES, load_envelope


def test_envelope_file_json_and_yaml(tmp_path):
    path = tmp_path / "rig.json"
    path.write_text(json.dumps({"rate_rad_s": 2.0, "axial_speed_m_s": 30}))
    env = load_envelope(str(path))
    assert env.rate_rad_s == 2.0 and env.axial_speed_m_s == 30.0
    assert env.transverse_speed_m_s == ENVELOPES["automotive"].transverse_speed_m_s
    yml = tmp_path / "rig.yaml"
    yml.write_text("rate_rad_s: 0.5\nlever_arm_m: 0.02\n")
    assert load_envelope(str(yml)).lever_arm_m == 0.02


@pytest.mark.parametrize("content, message", [('{"rate": 1}', "unknown keys"), ('{"rate_rad_s": -1}', "must be"),
                                              ("[1, 2]", "mapping"), ("{not json", "cannot parse")])
def test_bad_envelope_files_are_input_errors(tmp_path, content, message):
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(InputError, match=message):
        load_envelope(str(path))


def test_budget_command_rejects_a_missing_envelope(tmp_path, capsys):
    code = main(["budget", "--envelope", str(tmp_path / "nope.json"), "--out", str(tmp_path)])
    assert code == 2
    assert "not automotive or aerospace" in capsys.readouterr().err


def test_paper_commands_are_registered(capsys):
    for command in ("paper", "budget", "figures"):
        with pytest.raises(SystemExit) as done:
            main([command, "--help"])
        assert done.value.code == 0
    assert "--envelope" in capsys.readouterr().out


@pytest.mark.slow
def test_budget_run_through_the_chain(tmp_path):
    """Aerospace envelope, default device.

    The w1' error is the small-signal lag (-w1' tau_g) within 2 %, the demodulator rejects the V x w
    deflection by > 1e4 against a raw u2 reading, the noise row agrees with the published sigma
    within 20 % (a 1 s record of ~500 independent samples).

    """
    lines = {line.source: line for line in error_budget("table3", ENVELOPES["aerospace"])}
    lag = lines["angular acceleration w1'"]
    assert lag.error_rad_s == pytest.approx(lag.formula_rad_s, rel=0.02)
    v1w3 = lines["V1 x w3"]
    assert abs(v1w3.error_rad_s) < 1e-4 * v1w3.raw_reading_rad_s
    noise = lines["white noise (per sample, ODR)"]
    assert noise.error_rad_s == pytest.approx(noise.formula_rad_s, rel=0.2)
    written = write_budget(list(lines.values()), "table3", ENVELOPES["aerospace"], tmp_path)
    assert written["png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "deg/s" in written["text"] and not any(math.isnan(line.error_rad_s) for line in lines.values())


def test_the_paper_output_holds_both_devices_budgets_and_the_doc_shows_them():
    """``gyro-sim paper`` budgets the default sensor and the paper's open-loop device in each envelope.

    The committed output (docs/paper) has their files and PAPER_REPRODUCTION.md embeds every one.
    """
    from pathlib import Path

    from gyro_sim_ros.paper.report import BUDGET_PRESETS
    assert set(BUDGET_PRESETS) == {"table3", "paper_open_loop"}
    docs = Path(__file__).resolve().parents[1] / "docs"
    text = (docs / "PAPER_REPRODUCTION.md").read_text()
    for preset in BUDGET_PRESETS:
        for envelope in ENVELOPES:
            stem = f"budget_{preset}_{envelope}"
            for suffix in (".csv", ".md", ".png"):
                assert (docs / "paper" / (stem + suffix)).is_file(), stem + suffix
            assert f"paper/{stem}.png" in text
            assert (docs / "paper" / f"{stem}.md").read_text().strip().splitlines()[-1] in text
