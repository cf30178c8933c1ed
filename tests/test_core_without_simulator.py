"""The core never needs the simulator: every visplan module imports with pybullet unimportable."""

from __future__ import annotations

import subprocess
import sys
import textwrap


def test_visplan_imports_without_pybullet() -> None:
    code = textwrap.dedent(
        """
        import importlib, pkgutil, sys
        sys.modules["pybullet"] = None        # any `import pybullet` now raises ImportError
        sys.modules["pybullet_data"] = None
        import visplan
        names = [m.name for m in pkgutil.walk_packages(visplan.__path__, "visplan.")]
        for name in names:
            importlib.import_module(name)
        assert "sim" not in sys.modules, "visplan imported the simulator package"
        env = visplan.load_scene("cornell_lab").environment
        assert env.free_space.area > 0
        print(len(names))
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=False
    )
    assert out.returncode == 0, out.stderr
    assert int(out.stdout.strip().splitlines()[-1]) >= 5


def test_cli_help_without_pybullet() -> None:
    code = (
        "import sys; sys.modules['pybullet'] = None; from visplan.cli import build_parser; "
        "build_parser().format_help()"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=False
    )
    assert out.returncode == 0, out.stderr
