"""Every package folder of the source tree is listed for the wheel (a plain `pip install .`)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    tomllib = pytest.importorskip("tomli")


def test_every_package_is_shipped() -> None:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(config["packages"])
    on_disk = {
        ".".join(init.parent.relative_to(ROOT).parts)
        for top in ("visplan", "sim")
        for init in (ROOT / top).rglob("__init__.py")
        if "__pycache__" not in init.parts
    }
    assert on_disk <= listed, f"packages missing from pyproject.toml: {sorted(on_disk - listed)}"
    # The data packages map to the top-level folders and carry their YAML files.
    assert config["package-dir"] == {"visplan._scenes": "scenes", "visplan._scenarios": "scenarios"}
    for folder in ("scenes", "scenarios"):
        assert list((ROOT / folder).glob("*.yaml"))
