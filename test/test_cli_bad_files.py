"""Bad files, folders and numbers on the ``gyro-sim`` command line: exit 2 and a one-line message, no traceback.

Each case is one a review found raising (a file where an output folder goes, a YAML syntax error
printed over seven lines, a file that is not UTF-8); the commands fail before any computation.
"""

from __future__ import annotations

import pytest
from cli_harness import run

from gyro_sim_ros.cli import demo


def bad_files(folder):
    (folder / "file.txt").write_text("x\n")
    (folder / "bad.yaml").write_text("a: [unclosed\n")
    (folder / "binary.yaml").write_bytes(b"\xff\xfe\x00 not text")
    return folder


#: (argv with {d} for the folder of bad files, what the message says)
ARGUMENT_ERRORS = [
    ("budget --out {d}/file.txt", "argument --out: '{d}/file.txt' is not a folder"),
    ("budget --out {d}/file.txt/sub", "argument --out: '{d}/file.txt/sub' is not a folder ('{d}/file.txt' is a file)"),
    ("paper --out {d}/file.txt", "argument --out: '{d}/file.txt' is not a folder"),
    ("figures --out {d}/file.txt", "argument --out: '{d}/file.txt' is not a folder"),
    ("characterize --quick --out {d}/file.txt", "argument --out: '{d}/file.txt' is not a folder"),
    ("population sample --n 2 --out {d}/file.txt", "argument --out: '{d}/file.txt' is not a folder"),
    ("population characterize --n 2 --out {d}/file.txt", "argument --out: '{d}/file.txt' is not a folder"),
    # bad numbers: a negative seed (was a ValueError from numpy), a mode count asking for TiB
    ("characterize --quick --seed -1", "argument --seed: must be an integer in [0, 2**31): '-1'"),
    ("modes --modes 100000", "argument --modes: must be an integer in [1, 50]: '100000'"),
    ("simulate --modes 51", "argument --modes: must be an integer in [1, 50]: '51'"),
]

#: Errors of the handler: exactly one line on stderr.
HANDLER_ERRORS = [
    ("budget --envelope {d}/bad.yaml --out {d}/o",
     "--envelope {d}/bad.yaml: cannot parse: line 2, column 1: expected ',' or ']'"),
    ("budget --envelope {d}/binary.yaml --out {d}/o", "--envelope {d}/binary.yaml: cannot read: 'utf-8' codec"),
    ("population sample --n 2 --tolerances {d}/bad.yaml --out {d}/o",
     "tolerance file {d}/bad.yaml is not valid YAML: line 2, column 1: expected ',' or ']'"),
    ("population sample --n 2 --tolerances {d}/binary.yaml --out {d}/o",
     "cannot read tolerance file {d}/binary.yaml: 'utf-8' codec"),
]


@pytest.mark.parametrize("argv, message", ARGUMENT_ERRORS, ids=[a for a, _ in ARGUMENT_ERRORS])
def test_a_file_where_an_output_folder_goes_is_a_usage_error(tmp_path, capsys, argv, message):
    folder = bad_files(tmp_path)
    code, out, err = run(argv.format(d=folder).split(), capsys)
    assert code == 2 and out == "" and "Traceback" not in err
    assert err.strip().splitlines()[-1].endswith("error: " + message.format(d=folder))


@pytest.mark.parametrize("argv, message", HANDLER_ERRORS, ids=[a for a, _ in HANDLER_ERRORS])
def test_unparsable_input_files_give_one_line(tmp_path, capsys, argv, message):
    folder = bad_files(tmp_path)
    code, out, err = run(argv.format(d=folder).split(), capsys)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("gyro-sim: error: " + message.format(d=folder)), err


def test_an_output_the_handler_cannot_write_exits_two(tmp_path, capsys, monkeypatch):
    def cannot_write(args):
        raise PermissionError(13, "Permission denied", str(tmp_path / "out.csv"))
    monkeypatch.setattr(demo, "cmd_demo", cannot_write)        # register() reads it when main builds the parser
    code, out, err = run(["demo"], capsys)
    assert code == 2 and out == ""
    assert err == f"gyro-sim: error: {tmp_path / 'out.csv'}: Permission denied\n"


def test_an_output_folder_that_cannot_be_checked_is_a_usage_error(tmp_path, capsys, monkeypatch):
    from pathlib import Path
    real_exists = Path.exists

    def no_search_permission(path, *args, **kwargs):
        if "locked" in str(path):
            raise PermissionError(13, "Permission denied", str(path))
        return real_exists(path, *args, **kwargs)
    monkeypatch.setattr(Path, "exists", no_search_permission)
    code, out, err = run(["budget", "--out", str(tmp_path / "locked" / "out")], capsys)
    assert code == 2 and out == "" and "Traceback" not in err
    assert err.strip().splitlines()[-1].endswith("Permission denied"), err
