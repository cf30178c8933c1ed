"""Hostile input to the geometry library: every knob has a range, too much work is refused.

Each case asserts the error type and that the message names the argument, the limit and how to
raise it; nothing here relies on the wall clock: work is counted (cells, sweeps) or refused
before it starts.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, Polygon, box

import visplan
from visplan import cells, geometry, visibility_graph
from visplan.cli import main
from visplan.errors import SceneError

ROBOT = Point(0, 0).buffer(0.2, quad_segs=4)
SQUARE = Polygon([[-0.15, -0.15], [0.15, -0.15], [0.15, 0.15], [-0.15, 0.15]])


@pytest.fixture(scope="module")
def lab() -> visplan.Scene:
    return visplan.load_scene("cornell_lab")


def test_shrink_refuses_a_bow_tie() -> None:
    bow_tie = Polygon([(0, 0), (2, 2), (2, 0), (0, 2)])
    assert not bow_tie.is_valid
    with pytest.raises(SceneError, match=r"region: not a valid polygon.*bow-tie"):
        visplan.shrink(bow_tie, 0.1)
    with pytest.raises(SceneError, match="region: not a valid polygon"):
        visplan.shrink(bow_tie, 0.0)
    assert visplan.shrink(box(0, 0, 2, 2), 0.1).area > 3.0


def test_partial_bounds_with_a_tiny_resolution_are_refused_before_any_sweep(
    lab: visplan.Scene, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = []
    real = visibility_graph.sweep_visibility_triangles
    monkeypatch.setattr(
        "visplan.stationary_partial.sweep_visibility_triangles",
        lambda *a, **k: calls.append(1) or real(*a, **k),
    )
    with pytest.raises(SceneError, match=r"resolution: 1e-06 m.*limit of 20,000.*MAX_CELLS"):
        visplan.partial_visibility_bounds(
            lab.environment, ROBOT, lab.region("doorway"), resolution=1e-6
        )
    assert calls == []


def test_region_command_refuses_a_tiny_resolution(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(
        [
            "region", "cornell_lab", "--target-polygon", "-0.2,-0.2 0.2,-0.2 0.2,0.2 -0.2,0.2",
            "--goal", "doorway", "--model", "partial", "--resolution", "1e-6",
        ]
    )  # fmt: skip
    err = capsys.readouterr().err
    # The command line refuses it by its documented range, before the function's work limit.
    assert code == 2
    assert "--resolution" in err and "[0.02, 10] m" in err and "Traceback" not in err


def test_edr_with_a_tiny_resolution_is_refused(
    lab: visplan.Scene, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SceneError, match=r"resolution: 1e-05 m.*goal.*MAX_CELLS"):
        visplan.edr_placements(
            lab.environment, SQUARE, lab.region("doorway"), lab.region("beside-door"),
            resolution=1e-5,
        )  # fmt: skip
    code = main(
        [
            "edr", "cornell_lab", "--goal", "doorway", "--failure", "beside-door",
            "--target-polygon", "-0.15,-0.15 0.15,-0.15 0.15,0.15 -0.15,0.15",
            "--resolution", "1e-5",
        ]
    )  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and "[0.02, 10] m" in err and "Traceback" not in err


def test_the_cell_limit_can_be_raised(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(cells, "MAX_CELLS", 100)
    with pytest.raises(SceneError, match="limit of 100;"):
        cells.grid(box(0, 0, 1, 1), 0.05)
    monkeypatch.setattr(cells, "MAX_CELLS", 1000)
    assert len(cells.grid(box(0, 0, 1, 1), 0.05).parts) == 400


def test_edr_with_goal_and_failure_sharing_an_edge_does_bounded_work(
    lab: visplan.Scene, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Cells along the shared edge find no notch; splitting them is capped, and each sweep is
    counted: the work stays that of a few hundred exact regions, never an open-ended split."""
    g = lab.region("doorway")
    x0, _, x1, y1 = g.bounds
    h = box(x0, y1, x1, y1 + 0.6)  # shares g's top edge
    calls = []
    real = visibility_graph.sweep_visibility_triangles
    monkeypatch.setattr(
        "visplan.edr_notches.sweep_visibility_triangles",
        lambda *a, **k: calls.append(1) or real(*a, **k),
    )
    d = visplan.edr_placements(lab.environment, SQUARE, g, h, resolution=0.1)
    assert 0 < len(calls) <= 400
    # A placement on the shared edge is in both regions: every edge of the target there is
    # overlap, nothing tells goal from failure. Both bounds say so; the confusable region not.
    assert d.recognizable.is_empty and d.uncertified_area > 0.0
    assert d.recognizable_outer.is_empty
    assert d.confusable.area > 1.0


def test_partial_bounds_never_ask_geos_for_one_big_intersection(
    lab: visplan.Scene, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``shapely.intersection_all`` over hundreds of cell regions ran out of memory (raw GEOS
    ``std::bad_alloc``); the bounds intersect pairwise-small differences instead."""

    def refuse(*args: object, **kwargs: object) -> None:
        raise MemoryError("intersection_all must not be used here")

    monkeypatch.setattr(shapely, "intersection_all", refuse)
    b = visplan.partial_visibility_bounds_details(
        lab.environment, ROBOT, lab.region("doorway"), resolution=0.2
    )
    assert b.inner.area > 1.0 and b.inner.difference(b.outer).area < 1e-9


def test_a_100k_vertex_polygon_is_validated_at_array_speed(monkeypatch: pytest.MonkeyPatch) -> None:
    ang = np.linspace(0.0, 2.0 * np.pi, 100_000, endpoint=False)
    ring = np.column_stack([np.cos(ang), np.sin(ang)])
    calls = []
    real = geometry._real
    monkeypatch.setattr(geometry, "_real", lambda *a: calls.append(1) or real(*a))
    poly = geometry.as_polygon(ring.tolist(), "target")
    assert len(poly.exterior.coords) == 100_001
    assert calls == []  # no per-coordinate Python check on the fast path
    # A bad coordinate far down the list is still named.
    bad = ring.tolist()
    bad[77_777] = [float("nan"), 0.0]
    with pytest.raises(SceneError, match=r"target: vertex 77777: coordinate nan is not finite"):
        geometry.as_polygon(bad, "target")
    bad[77_777] = [True, 0.0]
    with pytest.raises(SceneError, match=r"target: vertex 77777: expected a number, got bool"):
        geometry.as_polygon(bad, "target")


def test_too_many_vertices_are_refused_before_any_work(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(geometry, "MAX_VERTICES", 1000)
    ring = [[np.cos(a), np.sin(a)] for a in np.linspace(0, 6, 1002)]
    with pytest.raises(SceneError, match=r"obstacle: 1002 vertices.*limit of 1,000.*MAX_VERTICES"):
        geometry.as_polygon(ring, "obstacle")


def test_knob_ranges_are_scene_errors(lab: visplan.Scene) -> None:
    env, door = lab.environment, lab.region("doorway")
    for bad in (0.0, -1.0, float("nan"), float("inf"), "0.1"):
        with pytest.raises(SceneError, match="resolution"):
            visplan.partial_visibility_bounds(env, ROBOT, door, resolution=bad)  # type: ignore[arg-type]
        with pytest.raises(SceneError, match="resolution"):
            visplan.recognizable_placements(env, SQUARE, door, lab.region("beside-door"),
                                            resolution=bad)  # type: ignore[arg-type]  # fmt: skip
    for bad in (-0.1, float("nan"), 2.0):
        with pytest.raises(SceneError, match="angle_tolerance"):
            visplan.overlap_regions(SQUARE, door, lab.region("beside-door"), angle_tolerance=bad)
    for bad in (-1.0, float("inf"), "3"):
        with pytest.raises(SceneError, match="aim_uncertainty"):
            visplan.partial_visibility(env, door, aim_uncertainty=bad)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "call",
    [
        lambda: visplan.complete_visibility("lab", box(1, 1, 2, 2)),
        lambda: visplan.partial_visibility(None, box(1, 1, 2, 2)),
        lambda: visplan.partial_visibility_bounds(3, ROBOT, box(1, 1, 2, 2)),
        lambda: visplan.visibility_triangles([], box(1, 1, 2, 2)),
        lambda: visplan.edr_placements({}, SQUARE, (1, 1), (2, 2)),
        lambda: visplan.recognizable_placements("env", SQUARE, (1, 1), (2, 2)),
        lambda: visplan.confusable_placements(object(), SQUARE, (1, 1), (2, 2)),
    ],
)
def test_a_wrong_env_is_a_scene_error_everywhere(call) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(SceneError, match=r"env: expected a visplan\.Environment"):
        call()


def test_environment_is_immutable(lab: visplan.Scene) -> None:
    env = lab.environment
    with pytest.raises(AttributeError, match="immutable"):
        env.boundary = box(0, 0, 1, 1)  # type: ignore[misc]
    with pytest.raises(AttributeError, match="immutable"):
        del env.obstacles
