"""Where the shipped config files are found (gyro_sim_ros/shared_files.py)."""

import os
from pathlib import Path

import pytest

from gyro_sim_ros import shared_files
from gyro_sim_ros.errors import InputError
from gyro_sim_ros.population.tolerances import tolerance_dir
from gyro_sim_ros.scenarios.catalogue import builtin_directory

SOURCE_CONFIG = Path(__file__).resolve().parents[1] / "config"


def _share(prefix: Path, kind: str) -> Path:
    folder = prefix / "share" / "gyro_sim_ros" / "config" / kind
    folder.mkdir(parents=True)
    (folder / "x.yaml").write_text("{}\n")
    return folder


def test_the_interpreter_prefix_comes_first_then_ament_prefixes_then_the_source_tree(tmp_path, monkeypatch):
    venv, ament = tmp_path / "venv", tmp_path / "ament"
    monkeypatch.setattr(shared_files.sys, "prefix", str(venv))
    monkeypatch.setenv("AMENT_PREFIX_PATH", os.pathsep.join([str(tmp_path / "empty"), str(ament)]))
    assert shared_files.config_directory("scenarios") == SOURCE_CONFIG / "scenarios"
    in_ament = _share(ament, "scenarios")
    assert builtin_directory() == in_ament
    in_venv = _share(venv, "scenarios")
    assert builtin_directory() == in_venv
    monkeypatch.delenv("AMENT_PREFIX_PATH")
    _share(venv, "tolerances")
    assert tolerance_dir() == venv / "share" / "gyro_sim_ros" / "config" / "tolerances"


def test_no_folder_with_files_is_an_input_error_naming_where_it_looked(tmp_path, monkeypatch):
    monkeypatch.setattr(shared_files.sys, "prefix", str(tmp_path))
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    with pytest.raises(InputError, match="not installed") as info:
        shared_files.config_directory("no_such_kind")
    assert str(tmp_path) in str(info.value)
