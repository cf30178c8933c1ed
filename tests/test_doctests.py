"""Run the docstring examples of every module of the installed visplan and sim packages.

Collected through this test rather than ``--doctest-modules`` so that the examples run against
the package as installed (a plain ``pip install .`` as well as an editable one).
"""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import sim
import visplan


def _modules() -> list[str]:
    names = []
    for package in (visplan, sim):
        names.append(package.__name__)
        names += [m.name for m in pkgutil.walk_packages(package.__path__, package.__name__ + ".")]
    return sorted(set(names))


@pytest.mark.parametrize("name", _modules())
def test_docstring_examples(name: str, tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.chdir(tmp_path)  # examples may write files; the shipped scenes resolve anyway
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"


def test_examples_exist() -> None:
    attempted = 0
    for name in _modules():
        finder = doctest.DocTestFinder()
        attempted += sum(len(t.examples) for t in finder.find(importlib.import_module(name)))
    assert attempted >= 10
