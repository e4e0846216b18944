"""``gyro-sim --help`` stays light: building the parser imports no solver, plotting or cluster library.

The command groups import what a command needs in its handler (cli package docstring);
each check runs in a fresh interpreter, so modules other tests imported do not count.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import gyro_sim_ros

HEAVY = ("scipy", "matplotlib", "dask", "distributed", "numba", "rosbags", "mcap", "rclpy", "yaml")
"""Top-level packages none of which building or printing the parser may import."""

PROBE = """
import sys
from gyro_sim_ros.cli import main
try:
    main({argv!r})
except SystemExit:
    pass
print(sorted({{m.split(".")[0] for m in sys.modules}} & set({heavy!r})), file=sys.stderr)
"""


def heavy_imports(argv: list[str]) -> list[str]:
    """Run ``gyro-sim <argv>`` in a fresh interpreter; the :data:`HEAVY` packages it imported."""
    package_parent = Path(gyro_sim_ros.__file__).resolve().parents[1]     # the gyro_sim_ros under test
    done = subprocess.run([sys.executable, "-c", PROBE.format(argv=argv, heavy=HEAVY)], cwd=package_parent,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return ast.literal_eval(done.stderr.strip().splitlines()[-1])      # a printed list of names


@pytest.mark.parametrize("argv", [["--help"], ["bag", "replay", "--help"], ["budget", "--help"],
                                  ["population", "replay", "--help"], ["frequency", "--help"]],
                         ids=" ".join)
def test_help_imports_no_heavy_package(argv):
    assert heavy_imports(argv) == []


def test_the_probe_sees_a_heavy_import():
    # a command that runs the physics imports scipy: the probe is not blind
    assert "scipy" in heavy_imports(["frequency", "--omega1", "0"])
