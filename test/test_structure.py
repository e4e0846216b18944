"""The package's import structure: no import cycle, no underscored name imported across modules.

The graph is read from the source with ``ast`` (every ``import`` statement of a module:
top level, inside functions and under ``if TYPE_CHECKING``), restricted to modules of
``gyro_sim_ros``. Shared internals belong in an underscored module (``physics/_kernel_args.py``),
whose public names may be imported; an underscored *name* imported from another module is a leak.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = "gyro_sim_ros"
ROOT = Path(__file__).resolve().parents[1] / PACKAGE


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def package_modules() -> dict[str, ast.Module]:
    return {module_name(path): ast.parse(path.read_text(encoding="utf-8"), str(path))
            for path in sorted(ROOT.rglob("*.py"))}


def imports_of(name: str, tree: ast.Module, modules: set[str]) -> list[tuple[str, str | None]]:
    """List (imported module, imported name or None) for every import of the package in ``tree``."""
    package = name if name in modules and (ROOT / Path(*name.split(".")[1:]) / "__init__.py").exists() \
        else name.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(alias.name, None) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            for alias in node.names:
                submodule = f"{base}.{alias.name}"
                found.append((submodule, None) if submodule in modules else (base, alias.name))
    return [(module, item) for module, item in found if module == PACKAGE or module.startswith(PACKAGE + ".")]


def import_graph() -> tuple[dict[str, set[str]], set[tuple[str, str, str]]]:
    """Edges module -> imported modules, and (module, source, name) of underscored names imported."""
    trees = package_modules()
    modules = set(trees)
    graph: dict[str, set[str]] = {name: set() for name in modules}
    private = set()
    for name, tree in trees.items():
        for module, item in imports_of(name, tree, modules):
            if module != name:
                graph[name].add(module)
            if item is not None and item.startswith("_") and not item.startswith("__") and module != name:
                private.add((name, module, item))
    return graph, private


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan), each sorted."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in sorted(graph.get(node, ())):
            if nxt not in graph:
                continue
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def test_the_checker_sees_cycles_and_leaks():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(graph) == [["a", "b", "c"]]
    tree = ast.parse("from gyro_sim_ros.physics.operators import _x, y\nimport gyro_sim_ros.physics.engine\n"
                     "if True:\n    from . import motion\n")
    modules = {"gyro_sim_ros.physics.first_order", "gyro_sim_ros.physics.operators",
               "gyro_sim_ros.physics.engine", "gyro_sim_ros.physics.motion"}
    assert sorted(imports_of("gyro_sim_ros.physics.first_order", tree, modules)) == [
        ("gyro_sim_ros.physics.engine", None), ("gyro_sim_ros.physics.motion", None),
        ("gyro_sim_ros.physics.operators", "_x"), ("gyro_sim_ros.physics.operators", "y")]


def test_no_import_cycles():
    graph, _ = import_graph()
    assert "gyro_sim_ros.physics.engine" in graph and len(graph) > 30
    found = cycles(graph)
    assert not found, f"import cycles: {found}"


def test_no_underscored_names_imported_across_modules():
    _, private = import_graph()
    assert not private, f"underscored names imported from another module: {sorted(private)}"


def test_readme_layout_table_matches_the_tree():
    """Every package folder and top-level module is in the README's layout table, and every path there exists."""
    readme = (ROOT.parent / "README.md").read_text(encoding="utf-8")
    table = readme[readme.index("## Layout"):readme.index("## Requirements")]
    listed = set()
    for line in table.splitlines():
        if line.startswith("| `"):
            first_cell = line.split("|")[1]
            listed.update(part.strip("` /") for part in first_cell.split(",") if "`" in part)
    for path in listed:
        assert (ROOT.parent / path).exists(), f"README lists {path}, which does not exist"
    for child in ROOT.iterdir():
        if child.name.startswith(("_", ".")):
            continue
        if child.is_dir() and (child / "__init__.py").exists() or child.suffix == ".py":
            assert f"gyro_sim_ros/{child.name}" in listed, f"gyro_sim_ros/{child.name} missing from README's layout"
