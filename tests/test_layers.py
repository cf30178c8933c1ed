"""The layers of docs/architecture.md, read from the source with ``ast``: visplan never imports
the simulator at module level (only the commands that run it do, inside their functions), and
in sim only sim/bullet.py imports pybullet."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MAY_RUN_THE_SIMULATOR = {
    "visplan/commands/run.py",
    "visplan/commands/sweep.py",
    "visplan/commands/listing.py",
}


def _imports(path: Path) -> list[tuple[str, bool]]:
    """(module imported, at module level?) for every import in the file."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    top = {id(n) for n in tree.body}
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, id(node) in top) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append((node.module, id(node) in top))
    return out


@pytest.mark.parametrize(
    "path", sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "visplan").rglob("*.py"))
)
def test_visplan_does_not_import_the_simulator(path):
    for module, top_level in _imports(ROOT / path):
        root = module.split(".")[0]
        if root in ("sim", "pybullet"):
            assert path in MAY_RUN_THE_SIMULATOR and not top_level, (path, module)


def test_only_sim_bullet_imports_pybullet():
    for p in sorted((ROOT / "sim").rglob("*.py")):
        rel = p.relative_to(ROOT).as_posix()
        for module, _ in _imports(p):
            if module.split(".")[0] == "pybullet":
                assert rel == "sim/bullet.py", rel
