"""A run report's JSON-ready dict is what ``dataclasses.asdict`` followed by ``plain`` gives.

:meth:`sim.report.RunReport.to_dict` converts the report's fields in one pass; the oracle is
the two passes it replaces, ``plain(dataclasses.asdict(report))``, on reports holding numpy
scalars and arrays, tuples, named tuples, non-finite floats, enums, odd keys and dataclasses
nested in dicts and lists, random ones as well as a hand-made one.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from typing import Any, NamedTuple

import numpy as np
import pytest

from sim.report import RunReport, plain


class _Kind(str, enum.Enum):
    A = "a"


class _Pair(NamedTuple):
    x: float
    y: float


@dataclasses.dataclass
class _Inner:
    name: str
    values: tuple[float, ...]
    more: dict[str, Any]


def _leaf(rng: np.random.Generator) -> Any:
    choices = [
        lambda: float(rng.normal()),
        lambda: np.float32(rng.normal()),
        lambda: np.int64(rng.integers(-5, 5)),
        lambda: bool(rng.random() < 0.5),
        lambda: np.bool_(rng.random() < 0.5),
        lambda: math.nan,
        lambda: -math.inf,
        lambda: None,
        lambda: "text",
        lambda: _Kind.A,
        lambda: np.arange(3) * 0.5,
        lambda: _Pair(1.0, np.float64(2.0)),
        lambda: _Inner("in", (1.0, np.nan), {"k": np.int32(3)}),
        lambda: object.__new__(_Odd),
    ]
    return choices[int(rng.integers(len(choices)))]()


class _Odd:
    def __repr__(self) -> str:
        return "odd"


def _value(rng: np.random.Generator, depth: int) -> Any:
    if depth == 0 or rng.random() < 0.3:
        return _leaf(rng)
    n = int(rng.integers(0, 4))
    kind = rng.random()
    if kind < 0.4:
        keys = [1, "a", 2.5, ("t", 1), _Kind.A]
        return {keys[int(rng.integers(len(keys)))]: _value(rng, depth - 1) for _ in range(n)}
    if kind < 0.7:
        return [_value(rng, depth - 1) for _ in range(n)]
    if kind < 0.9:
        return tuple(_value(rng, depth - 1) for _ in range(n))
    return _Inner("nest", (0.5,), {"v": _value(rng, depth - 1)})


def _report(rng: np.random.Generator) -> RunReport:
    d = lambda: {"x": _value(rng, 4), "y": _value(rng, 3)}  # noqa: E731
    return RunReport(
        scenario="s",
        seed=int(rng.integers(10)),
        outcome="detected",
        reason="",
        expectation=d(),
        placement=d() if rng.random() < 0.5 else None,
        motion=d(),
        detection=d(),
        events=[d() for _ in range(3)],
        timing=d(),
        truth=d(),
        files=d(),
        conditions=d(),
        warnings=["w"],
    )


@pytest.mark.parametrize("seed", range(30))
def test_to_dict_is_plain_of_asdict(seed):
    report = _report(np.random.default_rng(seed))
    assert report.to_dict() == plain(dataclasses.asdict(report))


def test_a_hand_made_report():
    report = dataclasses.replace(
        _report(np.random.default_rng(0)),
        truth={"inner": [_Inner("p", (1.0, math.inf), {"n": np.float64(2.5)})]},
    )
    got = report.to_dict()
    assert got["truth"] == {"inner": [{"name": "p", "values": [1.0, None], "more": {"n": 2.5}}]}
    assert got == plain(dataclasses.asdict(report))
