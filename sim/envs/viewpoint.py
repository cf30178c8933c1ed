"""``ViewpointEnv``: drive TOMMY to a pose that sees the whole goal region (paper 3.1, 6.2-6.3).

The sensing objective of the paper: the observer must stand where the goal region ``G`` is
*completely* visible (section 3.1, the complete visibility region, shrunk by the placement
uncertainty as in section 4) and face it. The environment wraps a :class:`sim.world.World`
with TOMMY in it; the region is computed once per (scene, goal, uncertainty) with
:func:`visplan.complete_visibility` and :func:`visplan.shrink` and cached.

Example
-------
>>> import gymnasium, numpy as np, sim.envs
>>> env = gymnasium.make("visplan/LabViewpoint-v0")
>>> obs, info = env.reset(seed=0)
>>> sorted(obs), [round(float(v), 2) for v in obs["odometry"]], info["success"]  # tommy-west
(['goal', 'odometry'], [1.8, 4.2, 0.0], False)
>>> obs, reward, terminated, truncated, info = env.step(np.array([0.3, 0.0], np.float32))
>>> bool(reward > 0), terminated, truncated  # moved towards the viewpoint region
(True, False, False)
>>> env.close()
"""

from __future__ import annotations

import inspect
import math
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from sim.envs.viewpoint_arguments import _describe, _number, _short, check_image_size
from sim.envs.viewpoint_map import render_map
from sim.envs.viewpoint_region import _path_distance, _region_distance, _scene, viewpoint_region
from sim.envs.viewpoint_start import check_start, free_start_pose
from sim.envs.viewpoint_task import measure, observation_space, odometry_goal, reward
from sim.robots import TOMMY, Robot
from sim.sensors import OdometryNoise
from sim.tommy import collision_radius
from sim.world import World
from visplan.errors import SceneError

__all__ = ["SHAPINGS", "ActionError", "ViewpointEnv", "env_config"]

_RENDER_VIEWS = ("map", "camera")


class ActionError(gymnasium.error.InvalidAction, ValueError):
    """An action that is not a point of the action space: not a finite real array of shape
    ``(2,)``. The message names the action space and what was given. It is gymnasium's
    ``InvalidAction`` and a ``ValueError``."""


#: The potentials the progress reward may use (``shaping``).
SHAPINGS = ("distance", "path")


def _rebuild(kwargs: dict[str, Any]) -> ViewpointEnv:
    return ViewpointEnv(**kwargs)


def env_config(env_id: str, **overrides: Any) -> dict[str, Any]:
    """Every argument a registered id builds :class:`ViewpointEnv` with.

    The class's defaults, then the id's registered keyword arguments, then ``overrides`` (as
    ``gymnasium.make(env_id, **overrides)`` would pass them). What a tool that needs the map and
    the task but not a simulator (the expert policy) reads.

    Raises
    ------
    gymnasium.error.Error
        ``env_id`` is not registered (gymnasium's own error).
    SceneError
        ``env_id`` is not a ViewpointEnv id.
    TypeError
        An override is not an argument of :class:`ViewpointEnv`.

    Examples
    --------
    >>> import sim.envs
    >>> c = env_config("visplan/OfficeViewpoint-v0")
    >>> c["scene"], c["goal"], c["position_uncertainty"]
    ('office', 'printer-bay', 0.1)
    """
    spec = gymnasium.spec(env_id)
    if spec.entry_point != f"{__name__}:ViewpointEnv":
        raise SceneError(f"env_config: {env_id!r} is not a ViewpointEnv id")
    params = inspect.signature(ViewpointEnv.__init__).parameters
    config = {k: v.default for k, v in params.items() if k != "self"}
    unknown = sorted(set(overrides) - set(config))
    if unknown:
        raise TypeError(f"env_config: ViewpointEnv has no argument(s) {unknown}")
    config.update(spec.kwargs)
    config.update(overrides)
    return config


class ViewpointEnv(gymnasium.Env[dict[str, np.ndarray], np.ndarray]):
    """TOMMY must reach a pose that sees the whole goal region and face it.

    ## Description

    The sensing objective of the paper (sections 3.1 and 6.2-6.3) as a control task. TOMMY, a
    differential-drive robot with a forward camera, starts somewhere in a scene
    (:func:`visplan.load_scene`) simulated by PyBullet (:class:`sim.world.World`). It must
    drive into the *viewpoint region*: the complete visibility region of the named goal region
    (every point of the goal seen along an unobstructed ray, Theorem 1) eroded by
    ``position_uncertainty`` (section 4, :func:`visplan.shrink`), and there turn to face the
    goal's centroid. Obstacles are real bodies: TOMMY bumps into them.

    ## Action Space

    ``Box([-0.6, -2.0], [0.6, 2.0], float32)``: forward speed ``v`` [m/s] and turn rate
    ``omega`` [rad/s] (counter-clockwise positive), TOMMY's limits, held for
    ``control_period`` seconds of simulated time. Values outside the box are clipped. An action
    that is not a finite real array of shape ``(2,)`` (a string, an object array, another
    shape, NaN) raises :class:`ActionError` naming the action space. For learning, rescale it
    to ``[-1, 1]`` with ``gymnasium.wrappers.RescaleAction`` (the training script does).

    ## Observation Space

    A ``Dict``:

    - ``"odometry"``: ``(x, y, theta)`` float32, TOMMY's dead-reckoned pose from its wheel
      encoders, world frame [m, m, rad], theta wrapped to [-pi, pi].
    - ``"goal"``: ``(dx, dy)`` float32, the goal region's centroid relative to the odometry
      pose, in the robot frame (x ahead, y to the left) [m].
    - ``"image"`` (only with ``camera=True``): ``(height, width, 3)`` uint8 RGB from TOMMY's
      camera, row 0 at the top.

    Values are clipped to the space's bounds (the floor: the room, the corridors beyond its
    doors and 1 m more all round).

    ## Rewards

    Per step, with ``d`` a distance [m] from TOMMY's *true* position to the viewpoint region
    (0 inside):

    - progress: ``progress_weight * (d_before - d_after)``, ``progress_weight`` = 1.0 per metre
      (a potential-based term: over an episode it sums to ``d_start - d_end``);
    - success: ``+ success_bonus`` = +10.0 on the step that succeeds;
    - bump: ``- bump_penalty`` = -1.0 on a step during which the bumper was pressed.

    ``d`` is the straight-line distance (``shaping="distance"``, the default), or with
    ``shaping="path"`` the length of the shortest collision-free path for TOMMY's disc grown by
    ``shaping_clearance`` (:class:`sim.envs.geodesic.PathDistance`), which does not lead into
    the furniture between TOMMY and the region; where no path exists it falls back to the
    straight-line distance.
    The reward uses ground truth; the observation does not. An episode that succeeds from a
    start ``d0`` metres away without a bump returns exactly ``d0 + 10``.

    ## Starting State

    ``start`` names a scene pose (``scene.poses``), or is an explicit ``(x, y, theta)``, or is
    None: then a free pose is drawn uniformly (seeded by :meth:`reset`'s ``seed``): TOMMY's
    collision disc clear of obstacles and walls by ``start_clearance``, at least
    ``start_clearance`` outside the viewpoint region (and, with ``start_distance = (lo, hi)``,
    between ``lo`` and ``hi`` metres from it), heading uniform in [-pi, pi). The odometry starts
    at the true start pose.

    ## Episode End

    - Terminated on success: the true position inside the viewpoint region and the true heading
      within ``facing_tolerance`` (0.2 rad) of the direction to the goal centroid;
    - terminated on the first bump when ``terminate_on_bump`` (default True);
    - truncated after ``max_episode_steps`` steps by gymnasium's ``TimeLimit``: 400 steps
      (100 s of simulated time) for the lab ids, 600 (150 s) for the office. Pass
      ``max_episode_steps=N`` to ``gymnasium.make`` to change it. The class built directly (no
      ``TimeLimit``) truncates after ``max_steps`` steps if that is given.

    ``info`` holds ``success``, ``bumped``, ``distance`` [m] (straight line), ``potential``
    [m] (the ``d`` of the reward), ``heading_error`` [rad], ``true_pose`` and ``time`` [s].

    ## Arguments

    ``gymnasium.make("visplan/LabViewpoint-v0", camera=True, render_mode="rgb_array")``;
    any argument below may be given to override the registered ones.

    - ``scene`` (str): shipped scene name or scene file path. ``goal`` (str): region name.
    - ``start`` (str | (x, y, theta) | None): see Starting State.
    - ``position_uncertainty`` [m], default 0.1: erosion of the complete visibility region.
    - ``facing_tolerance`` [rad], default 0.2 (about 11 degrees).
    - ``control_period`` [s], default 0.25: how long an action is held (a whole number of
      physics steps of 1/240 s).
    - ``max_steps`` (int or None), default None: an own step limit (see Episode End).
      ``terminate_on_bump`` (bool), default True.
    - ``progress_weight`` default 1.0, ``success_bonus`` default 10.0, ``bump_penalty``
      default 1.0 (all >= 0); ``shaping``: ``"distance"`` (default) or ``"path"``;
      ``shaping_clearance`` [m], default 0: how far the path of ``"path"`` keeps from obstacles
      beyond TOMMY's own radius.
    - ``camera`` (bool), default False; ``image_size`` (width, height) [px], default (80, 60),
      each side at most 2048 and at most 3,145,728 pixels (2048 x 1536) in all.
    - ``render_mode``: None or ``"rgb_array"``; ``render_view``: ``"map"`` (a top-down
      matplotlib map of the scene, the region, the goal and the true pose) or ``"camera"``
      (TOMMY's camera at ``image_size``).
    - ``start_clearance`` [m], default 0.1.
    - ``start_distance`` ((lo, hi) [m] or None), default None: the band of distances from the
      region of random starts (a curriculum moves it with :meth:`set_start_distance`).
    - ``odometry_slip``, default 0: standard deviation of the random fractional error of each
      wheel's travel per control tick (:class:`sim.sensors.OdometryNoise`), drawn from the
      world's seed, which :meth:`reset` derives from its own ``seed``.

    Pickling an environment pickles its arguments only: the copy is a fresh environment with
    the same configuration, to be reset (a PyBullet client cannot be pickled).

    ## Version History

    - v0: first version.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}  # noqa: RUF012 (gymnasium API)

    def __init__(
        self,
        scene: str = "cornell_lab",
        goal: str = "doorway",
        start: str | tuple[float, float, float] | None = "tommy-west",
        *,
        position_uncertainty: float = 0.1,
        facing_tolerance: float = 0.2,
        control_period: float = 0.25,
        max_steps: int | None = None,
        terminate_on_bump: bool = True,
        progress_weight: float = 1.0,
        success_bonus: float = 10.0,
        bump_penalty: float = 1.0,
        shaping: str = "distance",
        shaping_clearance: float = 0.0,
        camera: bool = False,
        image_size: tuple[int, int] = (80, 60),
        render_mode: str | None = None,
        render_view: str = "map",
        start_clearance: float = 0.1,
        start_distance: tuple[float, float] | None = None,
        odometry_slip: float = 0.0,
    ) -> None:
        self._kwargs: dict[str, Any] = {
            k: v for k, v in locals().items() if k not in ("self", "__class__")
        }
        self._world: World | None = None
        if not isinstance(scene, str):
            raise SceneError(
                f"ViewpointEnv: scene must be a scene name or path, got {_short(scene)}"
            )
        self.scene = _scene(scene)
        if not isinstance(goal, str) or goal not in self.scene.regions:
            raise SceneError(
                f"ViewpointEnv: goal {_short(goal)} is not a region of scene {self.scene.name!r} "
                f"(regions: {sorted(self.scene.regions)})"
            )
        self.goal_name = goal
        self.goal_region = self.scene.region(goal)
        c = self.goal_region.centroid
        self.goal_centroid = (float(c.x), float(c.y))
        self.position_uncertainty = _number(
            position_uncertainty, "position_uncertainty", low=0.0, low_open=False
        )
        self.facing_tolerance = _number(facing_tolerance, "facing_tolerance", low=0.0)
        if self.facing_tolerance > math.pi:
            raise SceneError(f"ViewpointEnv: facing_tolerance {facing_tolerance} rad > pi")
        period = _number(control_period, "control_period", low=0.0)
        if max_steps is not None and (
            isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1
        ):
            raise SceneError(
                f"ViewpointEnv: max_steps must be None or an int >= 1, got {_describe(max_steps)}"
            )
        self.max_steps = max_steps
        for flag, what in ((terminate_on_bump, "terminate_on_bump"), (camera, "camera")):
            if not isinstance(flag, bool):
                raise SceneError(f"ViewpointEnv: {what} must be True or False, got {_short(flag)}")
        self.terminate_on_bump = terminate_on_bump
        self.progress_weight = _number(progress_weight, "progress_weight", low=0.0, low_open=False)
        self.success_bonus = _number(success_bonus, "success_bonus", low=0.0, low_open=False)
        self.bump_penalty = _number(bump_penalty, "bump_penalty", low=0.0, low_open=False)
        if shaping not in SHAPINGS:
            raise SceneError(f"ViewpointEnv: shaping {_describe(shaping)} is not one of {SHAPINGS}")
        self.shaping = shaping
        clearance = _number(shaping_clearance, "shaping_clearance", low=0.0, low_open=False)
        self.start_clearance = _number(start_clearance, "start_clearance", low=0.0, low_open=False)
        slip = _number(odometry_slip, "odometry_slip", low=0.0, low_open=False)
        self.image_size = check_image_size(image_size)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise SceneError(
                f"ViewpointEnv: render_mode {_short(render_mode)} is not supported "
                "(None or 'rgb_array')"
            )
        if render_view not in _RENDER_VIEWS:
            raise SceneError(
                f"ViewpointEnv: render_view {_short(render_view)} not in {_RENDER_VIEWS}"
            )
        self.render_mode = render_mode
        self.render_view = render_view
        self.camera = camera

        self.region = viewpoint_region(scene, goal, self.position_uncertainty)
        if self.region.is_empty:
            raise SceneError(
                f"ViewpointEnv: no pose sees all of region {_short(goal)} of {self.scene.name!r} "
                f"with position_uncertainty {self.position_uncertainty} m"
            )
        self._radius = collision_radius(TOMMY)
        self._path = (
            _path_distance(scene, goal, self.position_uncertainty, self._radius + clearance)
            if shaping == "path"
            else None
        )
        self._start_spec = check_start(self.scene, start, self._radius)
        self.start_distance: tuple[float, float] | None = None
        self.set_start_distance(start_distance)

        spec = TOMMY
        if camera or render_view == "camera":
            assert TOMMY.camera is not None
            spec = TOMMY.with_camera(TOMMY.camera.with_size(*self.image_size))
        self._spec = spec

        # The floor covers the room, the corridors beyond its doors and a 1 m margin.
        self._world = World(self.scene)
        x0, y0, x1, y1 = self._world.floor_bounds
        # Inside test and distance to the region after every step, without shapely's overhead.
        self._region_distance = _region_distance(
            scene, goal, self.position_uncertainty, (x0, y0, x1, y1)
        )
        space, self._odometry_box, self._reach = observation_space(
            (x0, y0, x1, y1), self.image_size if camera else None
        )
        self.observation_space = space  # type: ignore[assignment]
        self._act_high = np.array([spec.max_speed, spec.max_turn_rate], dtype=np.float32)
        self.action_space = spaces.Box(-self._act_high, self._act_high, dtype=np.float32)

        self._steps_per_action = max(1, round(period / self._world.time_step))
        self.control_period = self._steps_per_action * self._world.time_step
        first = self._start_spec if self._start_spec is not None else self._free_start_pose()
        self._tommy: Robot = self._world.add_robot(spec, first, noise=OdometryNoise(slip=slip))
        self._steps = 0
        self._potential = 0.0
        self._needs_reset = True

    # -- configuration -------------------------------------------------------------------------

    @property
    def config(self) -> dict[str, Any]:
        """The arguments this environment was built with (a copy; see :func:`env_config`)."""
        return dict(self._kwargs)

    def set_start_distance(self, band: tuple[float, float] | None) -> None:
        """Draw later random starts between ``lo`` and ``hi`` metres from the region.

        For curricula on the start distance (with a vector environment:
        ``vec_env.env_method("set_start_distance", (0.0, 2.0))``). None: anywhere. Only random
        starts (``start=None``) are affected; the next :meth:`reset` uses the band.
        """
        if band is None:
            self.start_distance = None
            return
        if not isinstance(band, (tuple, list)) or len(band) != 2:
            raise SceneError(
                f"ViewpointEnv: start_distance must be None or (lo, hi) [m], got {_describe(band)}"
            )
        lo = _number(band[0], "start_distance lo", low=0.0, low_open=False)
        hi = _number(band[1], "start_distance hi", low=0.0)
        if hi < max(lo, self.start_clearance):
            raise SceneError(
                f"ViewpointEnv: start_distance ({lo:g}, {hi:g}) m is empty (hi must be >= lo and "
                f">= start_clearance {self.start_clearance:g} m)"
            )
        self.start_distance = (lo, hi)

    def _free_start_pose(self) -> tuple[float, float, float]:
        return free_start_pose(
            self.scene,
            self.region,
            self._radius,
            self.start_clearance,
            self.start_distance,
            self.np_random,
        )

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild, (dict(self._kwargs),))

    # -- the task ------------------------------------------------------------------------------

    def _measure(self, bumped: bool) -> dict[str, Any]:
        """The ``info`` of the true pose (:func:`sim.envs.viewpoint_task.measure`)."""
        assert self._world is not None
        return measure(
            self._tommy.true_pose(),
            bumped,
            self._world.time,
            self._region_distance,
            self._path,
            self.goal_centroid,
            self.facing_tolerance,
        )

    def _observation(self) -> dict[str, np.ndarray]:
        values = odometry_goal(
            self._tommy.odometry.pose, self.goal_centroid, self._odometry_box, self._reach
        )
        obs = {"odometry": values[:3], "goal": values[3:]}
        if self.camera:
            obs["image"] = self._capture()
        return obs

    def _capture(self) -> np.ndarray:
        assert self._tommy.camera is not None
        return np.ascontiguousarray(self._tommy.camera.capture(), dtype=np.uint8)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Rebuild the world (``resetSimulation``, never ``restoreState``) with TOMMY at a start.

        ``options`` may hold ``"start"``: a pose ``(x, y, theta)`` or pose name for this
        episode only.
        """
        super().reset(seed=seed)
        if self._world is None or self._world.closed:
            raise gymnasium.error.ClosedEnvironmentError("ViewpointEnv: reset() after close()")
        start = self._start_spec
        if options and "start" in options:
            start = check_start(self.scene, options["start"], self._radius)
        elif options:
            raise SceneError(
                f"ViewpointEnv: unknown reset options {_short(list(options))} (known: 'start')"
            )
        pose = start if start is not None else self._free_start_pose()
        self._tommy.start = pose
        self._world.reset(seed=int(self.np_random.integers(2**31)))
        self._steps = 0
        self._needs_reset = False
        info = self._measure(False)
        self._potential = info["potential"]
        return self._observation(), info

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """Hold ``action`` ``(v [m/s], omega [rad/s])`` for ``control_period`` seconds."""
        if self._world is None or self._world.closed:
            raise gymnasium.error.ClosedEnvironmentError("ViewpointEnv: step() after close()")
        if self._needs_reset:
            raise gymnasium.error.ResetNeeded("ViewpointEnv: call reset() before step()")
        assert self._world is not None
        v, w = self._action(action)
        bumper = self._tommy.bumper
        presses = bumper.presses
        self._tommy.command(v, w)
        self._world.step(self._steps_per_action)
        # A press that began during the action, or a touch that lasts to its end.
        bumped = bumper.presses > presses or bumper.pressed
        self._steps += 1
        info = self._measure(bumped)
        success = info["success"]
        r = reward(
            self._potential, info, self.progress_weight, self.success_bonus, self.bump_penalty
        )
        self._potential = info["potential"]
        terminated = success or (bumped and self.terminate_on_bump)
        truncated = not terminated and self.max_steps is not None and self._steps >= self.max_steps
        if terminated or truncated:
            self._tommy.stop()
        return self._observation(), float(r), terminated, truncated, info

    def _action(self, action: Any) -> tuple[float, float]:
        """``(v, omega)`` clipped to the action space; ActionError for anything but 2 reals."""
        a = action
        if not isinstance(a, np.ndarray):
            try:
                a = np.asarray(a)
            except (TypeError, ValueError):  # ragged nesting and the like
                a = None
        if a is None or a.shape != (2,) or a.dtype.kind not in "iuf":
            raise ActionError(
                f"ViewpointEnv: an action is (v [m/s], omega [rad/s]), an array of 2 real numbers "
                f"in {self.action_space}; got {_describe(action)}"
            )
        v, w = (float(c) for c in a.tolist())
        if not (math.isfinite(v) and math.isfinite(w)):
            raise ActionError(
                f"ViewpointEnv: action ({v}, {w}) is not finite; the action space is "
                f"{self.action_space}"
            )
        hv, hw = float(self._act_high[0]), float(self._act_high[1])
        return max(-hv, min(hv, v)), max(-hw, min(hw, w))

    # -- rendering and lifetime ----------------------------------------------------------------

    def render(self) -> np.ndarray | None:
        """``"rgb_array"``: the camera image or a top-down map, ``(h, w, 3)`` uint8."""
        if self.render_mode is None:
            return None
        if self.render_view == "camera":
            return self._capture()
        return render_map(self.scene, self.region, self.goal_region, self._tommy.true_pose())

    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        if self._world is not None:
            self._world.close()
        self._needs_reset = True

    @property
    def world(self) -> World:
        """The simulated world (for tests and tools; agents should use the observation)."""
        assert self._world is not None
        return self._world
