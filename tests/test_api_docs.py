"""The API pages (docs/build_api.py, pdoc) build from the docstrings without a warning."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_api_pages_build_without_warnings(tmp_path: Path) -> None:
    spec = importlib.util.spec_from_file_location("build_api", ROOT / "docs" / "build_api.py")
    assert spec is not None and spec.loader is not None
    build_api = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(build_api)
    assert build_api.build(tmp_path) == []
    # Every public module has a page, and the pages carry the docstrings.
    for module in ("visplan/scene", "visplan/complete_visibility", "visplan/cli", "sim/runner"):
        assert (tmp_path / f"{module}.html").is_file(), module
    page = (tmp_path / "visplan" / "scene.html").read_text()
    assert "MAX_FILE_BYTES" in page and "load_scene" in page
    assert (tmp_path / "index.html").is_file()
