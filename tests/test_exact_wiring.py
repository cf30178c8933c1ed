"""The exact regions reached through the public API and ``visplan region``.

``partial_visibility(..., exact=True)`` and ``aim_rule="cone"`` hand over to the exact modules
(tested against their own oracles in test_swept_exact.py and test_aim_cone.py); here the
hand-over is checked against bounds computed another way: the certified inner bound must lie
inside the exact region and the exact region inside the outer bound, and the aim-robust region
inside the unfiltered partial region.
"""

from __future__ import annotations

import json
import math

import pytest
from shapely.geometry import shape

import visplan
from visplan.cli import main

BODY = [(-0.15, -0.15), (0.15, -0.15), (0.15, 0.15), (-0.15, 0.15)]
BODY_ARG = "-0.15,-0.15 0.15,-0.15 0.15,0.15 -0.15,0.15"


@pytest.fixture(scope="module")
def lab():
    return visplan.load_scene("cornell_lab")


def test_exact_lies_between_the_bounds(lab):
    env, goal = lab.environment, lab.region("doorway")
    exact = visplan.partial_visibility(env, BODY, goal, exact=True)
    bounds = visplan.partial_visibility_bounds_details(env, BODY, goal, resolution=0.05)
    tol = 1e-4 * env.scale
    # Conservative: the exact polygon is inside the outer bound ...
    assert exact.difference(bounds.outer).area < 1e-9
    # ... and misses only a band of width ~2 tol along conic arcs of the certified inner bound.
    assert bounds.inner.difference(exact).area < 2 * tol * exact.length
    assert exact.area > 0.5 * bounds.inner.area > 0


def test_cone_rule_is_inside_the_unfiltered_region(lab):
    env, target = lab.environment, lab.region("doorway")
    eps = math.radians(5.0)
    cone = visplan.partial_visibility(env, target, aim_uncertainty=eps, aim_rule="cone")
    unfiltered = visplan.partial_visibility(env, target)
    assert 0 < cone.area < unfiltered.area
    assert cone.difference(unfiltered).area < 1e-9
    # Widening the cone can only lose placements (up to the band, within 2 tolerances of a
    # curved boundary, that each polygon leaves out of its exact region).
    wider = visplan.partial_visibility(env, target, aim_uncertainty=2 * eps, aim_rule="cone")
    tol = 1e-4 * env.scale
    assert wider.difference(cone.buffer(2 * tol)).area < 1e-9 and wider.area < cone.area


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"exact": True}, "give the goal"),
        ({"aim_rule": "fuzzy"}, "not recognized"),
        ({"exact": "yes", "goal": "doorway"}, "expected true or false"),
        ({"aim_rule": "cone", "aim_uncertainty": 0.1, "goal": "doorway"}, "stationary"),
    ],
)
def test_api_refuses_meaningless_combinations(lab, kwargs, message):
    kwargs = dict(kwargs)
    if kwargs.get("goal") == "doorway":
        kwargs["goal"] = lab.region("doorway")
        target = BODY
    else:
        target = lab.region("doorway")
    with pytest.raises(visplan.SceneError, match=message):
        visplan.partial_visibility(lab.environment, target, **kwargs)


def test_cli_exact_json(tmp_path, lab, capsys):
    out = tmp_path / "exact.json"
    argv = ["region", "cornell_lab", "--model", "partial", "--target-polygon", BODY_ARG]
    assert main([*argv, "--goal", "doorway", "--exact", "-o", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["exact"] is True and doc["conic_arcs"] >= 1
    region = shape(
        next(f for f in doc["features"] if f["properties"]["name"] == "region")["geometry"]
    )
    outer = visplan.partial_visibility_bounds_details(
        lab.environment, BODY, lab.region("doorway"), resolution=0.05
    ).outer
    assert region.difference(outer).area < 1e-9
    assert "conic boundary arcs" in capsys.readouterr().out


def test_cli_cone_picture(tmp_path, capsys):
    out = tmp_path / "cone.png"
    argv = ["region", "cornell_lab", "--model", "partial", "--target", "doorway"]
    assert main([*argv, "--aim-uncertainty", "5", "--aim-rule", "cone", "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "the paper's filter keeps" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--target", "doorway", "--exact"], "--exact: the exact swept region"),
        (["--target", "doorway", "--aim-rule", "cone"], "give --aim-uncertainty"),
        (["--target", "doorway", "--tolerance", "0.01"], "--tolerance: applies"),
        (
            ["--target-polygon", BODY_ARG, "--goal", "doorway", "--exact", "--rotating"],
            "--rotating",
        ),
        (["--target", "doorway", "--tolerance", "0"], "--tolerance"),
        (["--target", "doorway", "--aim-uncertainty", "120", "--aim-rule", "cone"], "below 90 deg"),
    ],
)
def test_cli_errors(extra, message, capsys):
    assert main(["region", "cornell_lab", "--model", "partial", *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_cli_exact_needs_the_partial_model(capsys):
    assert main(["region", "cornell_lab", "--target", "doorway", "--exact"]) == 2
    assert "applies to --model partial only" in capsys.readouterr().err
