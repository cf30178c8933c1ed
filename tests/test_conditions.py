"""visplan.conditions and visplan.schema: what a seed draws, and the keys that declare it.

Oracles: the scenario's own ranges (every drawn value inside them), repeated draws (the same
seed gives the same values), independence (adding a person leaves LILY's draws alone), the
free-space test of the map, and hand-written mappings for the loader.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from shapely.geometry import Point

from visplan import SceneError
from visplan.conditions import door_normal, draw_conditions, nearest_door
from visplan.scenario import COLOURS, LilySettings, PersonSettings, load_scenario
from visplan.schema import Span, describe, load_section, number

LAB_WEST = load_scenario("lab_west")


def test_same_seed_same_conditions_and_seeds_differ():
    a = draw_conditions(LAB_WEST, 5)
    assert a == draw_conditions(LAB_WEST, 5)
    others = [draw_conditions(LAB_WEST, s) for s in range(6, 12)]
    assert len({o.lily_start_time for o in others}) == len(others)
    assert len({o.tommy_start for o in others}) == len(others)


@pytest.mark.parametrize("seed", range(20))
def test_drawn_values_lie_in_the_scenario_ranges(seed):
    sc = LAB_WEST
    c = draw_conditions(sc, seed)
    lily = sc.lily
    assert isinstance(lily.start_time, Span) and isinstance(lily.speed, Span)
    assert lily.start_time.lo <= c.lily_start_time <= lily.start_time.hi
    assert lily.speed.lo <= c.lily_speed <= lily.speed.hi
    x, y, th = sc.tommy_start
    tx, ty, tth = c.tommy_start
    assert math.dist((x, y), (tx, ty)) <= sc.tommy.start_spread + 1e-12
    assert abs(math.remainder(tth - th, 2 * math.pi)) <= sc.tommy.heading_spread + 1e-12
    assert sc.scene.environment.disc_is_free(tx, ty, 0.23)
    cam = sc.noise.camera
    assert cam.sigma.lo <= c.camera.sigma <= cam.sigma.hi
    assert cam.gain.lo <= c.camera.gain <= cam.gain.hi
    # LILY stops within stop_spread of the goal's centroid, along her heading.
    goal = sc.scene.region(sc.goal).centroid
    sx, sy, sth = c.lily_start
    along = (goal.x - sx) * math.cos(sth) + (goal.y - sy) * math.sin(sth)
    assert abs(c.lily_enter - along) <= lily.stop_spread + 1e-9
    side = abs(-(sx - 12.0) * math.sin(sth) + (sy - 6.0) * math.cos(sth))
    assert side <= lily.lateral_spread + 1e-9
    stop = c.lily_stop
    assert (
        math.dist(stop, (sx + c.lily_enter * math.cos(sth), sy + c.lily_enter * math.sin(sth)))
        < 1e-9
    )


def test_each_value_has_its_own_stream():
    sc = load_scenario("lab_people")
    a = draw_conditions(sc, 3)
    extra = PersonSettings("newcomer", "walk", start_time=Span(0.0, 50.0), path=((5.0, 5.0),))
    b = draw_conditions(dataclasses.replace(sc, people=(extra, *sc.people)), 3)
    assert (a.lily_start_time, a.lily_speed, a.tommy_start) == (
        b.lily_start_time,
        b.lily_speed,
        b.tommy_start,
    )
    assert a.people == b.people[1:]


def test_outfits():
    sc = load_scenario("lab_people")
    outfits = {p.name: (p.shirt, p.trousers) for p in draw_conditions(sc, 0).people}
    assert outfits["fan"] == (COLOURS["lily-red"], COLOURS["lily-yellow"])
    palette = set(COLOURS.values())
    drawn = [draw_conditions(sc, s).people[0] for s in range(40)]
    assert all(p.shirt in palette and p.trousers in palette for p in drawn)
    # LILY's colours are among what a random outfit can be.
    assert any(p.shirt in (COLOURS["lily-red"], COLOURS["lily-yellow"]) for p in drawn)


def test_default_lily_start_from_the_map():
    sc = load_scenario("office_side_room")
    c = draw_conditions(sc, 0)
    door = nearest_door(sc.scene, sc.goal)
    n = door_normal(sc.scene, door)
    mx, my = door.midpoint
    sx, sy, th = c.lily_start
    assert not sc.scene.environment.boundary.covers(Point(sx, sy))
    assert math.dist((sx, sy), (mx, my)) == pytest.approx(1.0, abs=0.06)
    assert (math.cos(th), math.sin(th)) == pytest.approx((-n[0], -n[1]))


def test_no_lily_no_lily_values():
    c = draw_conditions(load_scenario("lab_no_lily"), 0)
    assert c.lily_start is None and c.lily_start_time is None


# -- the schema -----------------------------------------------------------------------------


def test_number_is_the_one_numeric_validator():
    assert number(3, "k", low=0, high=5) == 3.0
    for bad, words in [
        (True, "expected a number, got bool"),
        ("1", "expected a number, got str"),
        (float("nan"), "finite"),
        (7, "is not in [0, 5]"),
    ]:
        with pytest.raises(SceneError, match=words.replace("[", r"\[").replace("]", r"\]")):
            number(bad, "k", low=0, high=5)
    with pytest.raises(SceneError, match=r"is not in \(0, 5\]"):
        number(0, "k", low=0, high=5, open_low=True)
    with pytest.raises(SceneError, match="expected an integer >= 0"):
        number(-1, "k", low=0, integer=True)


def test_load_section_reads_spans_refuses_unknown_keys_and_keeps_defaults():
    s = load_section(LilySettings, {"start_time": [1, 4], "speed": 0.3}, "lily")
    assert s.start_time == Span(1.0, 4.0) and s.speed == 0.3 and s.back == LilySettings().back
    for value, words in [
        ({"wait": 1}, "unknown key 'wait'"),
        ({"start_time": [5, 1]}, "low above high"),
        ({"start_time": [1, 2, 3]}, "a range is [low, high]"),
        ({"speed": [0.1, 0.9]}, "speed[1]: 0.9 is not in (0, 0.6]"),
        ([1, 2], "expected a mapping"),
    ]:
        with pytest.raises(SceneError) as info:
            load_section(LilySettings, value, "lily")
        assert words in str(info.value), (words, str(info.value))
        assert str(info.value).startswith("lily")


def test_span_draws_inside_and_fixed_spans_do_not_draw():
    rng = np.random.default_rng(0)
    s = Span(2.0, 3.0)
    xs = [s.draw(rng) for _ in range(200)]
    assert min(xs) >= 2.0 and max(xs) <= 3.0 and np.std(xs) > 0.2
    assert Span(1.5, 1.5).draw(None) == 1.5 and Span(1.5, 1.5).fixed


def test_describe_lists_every_key_with_its_unit_and_range():
    rows = {r["key"]: r for r in describe(LilySettings)}
    assert set(rows) == {f.name for f in dataclasses.fields(LilySettings)}
    assert rows["speed"]["unit"] == "m/s" and rows["speed"]["range"] == "(0, 0.6]"
    assert rows["start_time"]["type"] == "number or [low, high]"
