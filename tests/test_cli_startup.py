"""Start-up stays light: ``import visplan`` and ``visplan --help`` load no heavy library, and
every public name of the lazy package still resolves to the object its module defines."""

from __future__ import annotations

import importlib
import subprocess
import sys
import textwrap

import pytest

import visplan

HEAVY = ("numpy", "shapely", "matplotlib", "cv2", "yaml", "ompl", "pybullet", "gymnasium", "sim")

#: The names of the public API (docs/architecture.md), which code outside the repository calls.
DESIGN_API = (
    "Environment",
    "load_scene",
    "complete_visibility",
    "partial_visibility",
    "partial_visibility_bounds",
    "shrink",
    "recognizable_placements",
    "confusable_placements",
    "SceneError",
)


def _loaded_after(code: str) -> list[str]:
    probe = textwrap.dedent(code) + (
        f"\nimport sys\nprint(','.join(m for m in {HEAVY!r} if m in sys.modules))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=300, check=False
    )
    assert out.returncode == 0, out.stderr
    last = out.stdout.strip().splitlines()[-1] if out.stdout.strip() else ""
    return [m for m in last.split(",") if m]


def test_import_visplan_loads_nothing_heavy() -> None:
    assert _loaded_after("import visplan") == []


def test_every_help_text_loads_nothing_heavy() -> None:
    code = """
        import argparse, io, contextlib
        from visplan.cli import build_parser, COMMANDS
        parser = build_parser()
        parser.format_help()
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        for name in COMMANDS:
            sub.choices[name].format_help()
    """
    assert _loaded_after(code) == []


def test_version_loads_nothing_heavy() -> None:
    code = """
        import contextlib, io
        from visplan.cli import main
        with contextlib.redirect_stdout(io.StringIO()):
            try:
                main(["--version"])
            except SystemExit:
                pass
    """
    assert _loaded_after(code) == []


@pytest.mark.parametrize("name", visplan.__all__)
def test_every_public_name_is_its_modules_object(name: str) -> None:
    value = getattr(visplan, name)
    if name == "__version__":
        assert isinstance(value, str)
        return
    home = importlib.import_module(value.__module__)
    assert getattr(home, name) is value


def test_the_design_api_is_public_and_callable() -> None:
    for name in DESIGN_API:
        assert name in visplan.__all__ and callable(getattr(visplan, name))
    assert set(visplan.__all__) <= set(dir(visplan))


def test_unknown_names_raise_attribute_error() -> None:
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        visplan.nope  # noqa: B018


def test_a_function_named_like_its_module_stays_the_function() -> None:
    """Importing the submodule first (as other modules do) must not hide the function."""
    code = """
        from visplan.complete_visibility import ARC_TOLERANCE
        import visplan.partial_visibility
        import visplan
        assert callable(visplan.complete_visibility), visplan.complete_visibility
        assert callable(visplan.partial_visibility), visplan.partial_visibility
        print("ok")
    """
    out = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr
