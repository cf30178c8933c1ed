"""docs/scenario-format.md is the reference generated from the scenario keys' declarations:
it must be current (regenerate it with ``python -m visplan.scenario > docs/scenario-format.md``)
and list every key a scenario file accepts."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from visplan.scenario import _SECTIONS, format_reference

DOC = Path(__file__).resolve().parents[1] / "docs" / "scenario-format.md"


def test_the_reference_is_current():
    assert DOC.read_text(encoding="utf-8") == format_reference() + "\n"


def test_every_declared_key_is_in_the_reference():
    text = DOC.read_text(encoding="utf-8")
    for _name, cls, _doc in _SECTIONS:
        for f in dataclasses.fields(cls):
            if "kind" in f.metadata:
                assert f"| `{f.name}`" in text or f"`{f.name}`" in text, (cls.__name__, f.name)
