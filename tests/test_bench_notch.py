"""The pinch benchmark's stand-in for the old pass-through rule still runs against today's
arc helpers, and is what the README's pinch picture says it is: the old rule (a line through a
vertex is clear when both halves are free) sees through the contact of two touching boxes, so
its region holds the pinch-aware region and more."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import visplan

BENCH = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_notch.py"


def _bench():
    spec = importlib.util.spec_from_file_location("bench_notch_under_test", BENCH)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def test_old_pinch_rule_sees_through_the_contact_and_is_undone() -> None:
    bench = _bench()
    env, target = bench._corner_boxes()
    after = visplan.partial_visibility(env, target)
    with bench._old_pinch_rule():
        # a fresh environment: the pass-through arcs are cached per environment
        env_b, _ = bench._corner_boxes()
        before = visplan.partial_visibility(env_b, target)
    again = visplan.partial_visibility(bench._corner_boxes()[0], target)
    # the old rule's region holds today's (up to rounding at shared edges) and more
    assert before.buffer(1e-9).covers(after)
    assert before.area > after.area + 1.0
    # the patch is undone on leaving
    assert abs(again.area - after.area) < 1e-12 and again.symmetric_difference(after).area < 1e-12
