"""The scenario's stage: who is in the world besides TOMMY, and when (paper 6.4-6.5).

The stage hand places the people (their walks and outfits), the decoys, and LILY: she appears
in her corridor at her start time and runs her script (:mod:`sim.lily`). Everything comes from
the scenario and the run's drawn conditions (:mod:`visplan.conditions`); none of it is TOMMY's
doing, so none of it is a behaviour of his.
"""

from __future__ import annotations

from collections.abc import Callable

from sim.behaviour import Periodic, Status
from sim.lily import LilyScript
from sim.people import Outfit, PersonPath, stop_in_door, through_door, walk
from sim.robots import LILY, Robot
from sim.tommy import TrackRecorder
from sim.world import World
from visplan.conditions import RunConditions
from visplan.scenario import PersonSettings, Scenario
from visplan.scene import Scene

__all__ = ["LilyArrives", "PeopleTracks", "person_path", "stage"]


def person_path(scene: Scene, person: PersonSettings, start_time: float) -> PersonPath:
    """The walk of one person of the scenario, starting at ``start_time`` [s]."""
    if person.kind == "through-door":
        return through_door(
            scene,
            person.door,
            inside=person.inside,
            outside=person.outside,
            pause=person.pause,
            speed=person.speed,
            start_delay=start_time,
        )
    if person.kind == "stop-in-door":
        return stop_in_door(
            scene,
            person.door,
            wait=person.wait,
            depth=person.depth,
            outside=person.outside,
            speed=person.speed,
            start_delay=start_time,
        )
    return walk(person.path, speed=person.speed, start_delay=start_time)


class LilyArrives(Periodic):
    """The stage hand (not a robot's behaviour): at ``at`` [s] LILY appears and sets off.

    Attributes
    ----------
    lily : Robot or None
        LILY once she is there.
    script : LilyScript or None
    track : TrackRecorder or None
        Her true track (for the report).
    """

    name = "director"

    def __init__(
        self,
        world: World,
        conditions: RunConditions,
        scenario: Scenario,
        on_arrival: Callable[[LilyArrives], None] | None = None,
    ) -> None:
        super().__init__(None)
        assert conditions.lily_start_time is not None
        self.world = world
        self.conditions = conditions
        self.scenario = scenario
        self.at = conditions.lily_start_time
        self.due = self.at - 1e-9
        self.on_arrival = on_arrival
        self.lily: Robot | None = None
        self.script: LilyScript | None = None
        self.track: TrackRecorder | None = None

    def on_tick(self, now: float) -> Status:
        if now < self.at - 1e-9:
            return Status.RUNNING
        c = self.conditions
        settings = self.scenario.lily
        assert c.lily_start is not None and c.lily_enter is not None and settings is not None
        lily = self.lily = self.world.add_robot(LILY, c.lily_start)
        lily.lock_ground_truth()
        self.track = TrackRecorder(lily, 0.05)
        self.world.spawn(self.track)
        self.script = LilyScript(
            lily,
            c.lily_enter,
            back_distance=settings.back,
            leave_distance=settings.leave,
            speed=c.lily_speed if c.lily_speed is not None else 0.25,
        )
        self.world.spawn(self.script)
        if self.on_arrival is not None:
            self.on_arrival(self)
        return Status.SUCCEEDED


class PeopleTracks(Periodic):
    """A recorder of every person's true position every ``period`` [s], for the report."""

    name = "people-tracks"

    def __init__(self, world: World, period: float = 0.1) -> None:
        super().__init__(None)
        self.world = world
        self.period = float(period)
        self.poses: dict[str, list[tuple[float, float, float, float]]] = {
            name: [] for name in world.people
        }
        self._next = 0.0

    def on_tick(self, now: float) -> Status:
        if now >= self._next - 1e-12:
            for name, person in self.world.people.items():
                self.poses[name].append((now, *person.true_pose()))
            self._next = now + self.period
            self.due = self._next - 1e-12
        return Status.RUNNING


def stage(
    world: World, scenario: Scenario, conditions: RunConditions
) -> tuple[LilyArrives | None, PeopleTracks]:
    """Put the people and the decoys in ``world`` and schedule LILY's arrival.

    Returns
    -------
    LilyArrives or None
        The stage hand that brings LILY (None when she never comes).
    PeopleTracks
        The recorder of the people's true tracks.
    """
    for person, drawn in zip(scenario.people, conditions.people, strict=True):
        world.add_person(
            person_path(scenario.scene, person, drawn.start_time),
            name=person.name,
            outfit=Outfit(drawn.shirt, drawn.trousers, drawn.height),
        )
    for decoy in scenario.decoys:
        world.add_decoy(decoy.kind, decoy.at, name=decoy.name)
        if decoy.name in world.robots:
            world.robots[decoy.name].lock_ground_truth()
    tracks = PeopleTracks(world)
    world.spawn(tracks)
    if scenario.lily is None:
        return None, tracks
    director = LilyArrives(world, conditions, scenario)
    world.spawn(director)
    return director, tracks
