"""References that the docs and the source make to each other stay true.

* every ``test/test_*.py`` named in README.md, docs/*.md or a module of the package (docstrings,
  comments) is a file of test/: a renamed test file leaves no pointer to nothing behind;
* standard gravity is one constant, ``physics.motion.STANDARD_GRAVITY_M_S2``
  (the physics layer: sensor and input both use it): no other module
  writes the number 9.80665 as a literal (docstrings may quote it).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "gyro_sim_ros"
TEST_FILE = re.compile(r"\btest/test_\w+\.py\b")
STANDARD_GRAVITY = 9.80665


def referring_files() -> list[Path]:
    return [REPO / "README.md", *sorted((REPO / "docs").glob("*.md")), *sorted(PACKAGE.rglob("*.py"))]


def missing_test_files(paths: list[Path], root: Path = REPO) -> list[str]:
    """List ``file: test/test_x.py`` for every test file a file of ``paths`` names and test/ lacks."""
    return [f"{path.relative_to(root)}: {name}"
            for path in paths
            for name in sorted(set(TEST_FILE.findall(path.read_text(encoding="utf-8"))))
            if not (REPO / name).is_file()]


def gravity_literals(path: Path) -> list[int]:
    """Line numbers of the numeric literal 9.80665 in a module's code."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    return [node.lineno for node in ast.walk(tree)
            if isinstance(node, ast.Constant) and type(node.value) is float and node.value == STANDARD_GRAVITY]


def test_every_test_file_named_in_docs_and_source_exists():
    assert missing_test_files(referring_files()) == []


def test_the_reference_check_sees_a_wrong_name(tmp_path):
    doc = tmp_path / "NOTE.md"
    doc.write_text("checked by test/test_structure.py and test/test_scenarios_cross_axis.py\n")
    assert missing_test_files([doc], root=tmp_path) == ["NOTE.md: test/test_scenarios_cross_axis.py"]


def test_standard_gravity_is_one_constant():
    frames = PACKAGE / "physics" / "motion.py"
    found = {str(path.relative_to(REPO)): lines for path in sorted(PACKAGE.rglob("*.py"))
             if path != frames and (lines := gravity_literals(path))}
    assert found == {}
    assert gravity_literals(frames) != []


def test_the_gravity_check_sees_a_copy(tmp_path):
    module = tmp_path / "copy.py"
    module.write_text('"""Quotes g = 9.80665 in prose."""\nG = 9.80665\n')
    assert gravity_literals(module) == [2]
