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

import functools
import math
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from shapely.geometry import Point
from shapely.prepared import prep

from sim.robots import TOMMY, Robot
from sim.sensors import OdometryNoise
from sim.tommy import collision_radius
from sim.world import World
from visplan.complete_visibility import complete_visibility
from visplan.errors import SceneError
from visplan.geometry import Region, wrap_angle
from visplan.scene import Scene, load_scene
from visplan.uncertainty import shrink

__all__ = ["ViewpointEnv", "viewpoint_region"]

Pose = tuple[float, float, float]

_RENDER_VIEWS = ("map", "camera")


@functools.lru_cache(maxsize=16)
def _scene(name: str) -> Scene:
    return load_scene(name)


@functools.lru_cache(maxsize=16)
def viewpoint_region(scene: str, goal: str, position_uncertainty: float) -> Region:
    """The shrunk complete visibility region of a scene's goal region [m] (paper 3.1 and 4).

    Parameters
    ----------
    scene
        A shipped scene name or a scene file path.
    goal
        The name of a region of the scene.
    position_uncertainty
        Placement error ``eps`` [m] by which the region is eroded.

    Returns
    -------
    Polygon or MultiPolygon
        ``shrink(complete_visibility(env, G), eps)``, world frame [m]. Cached.
    """
    s = _scene(scene)
    return shrink(complete_visibility(s.environment, s.region(goal)), position_uncertainty)


def _number(value: Any, what: str, *, low: float, low_open: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneError(f"ViewpointEnv: {what} must be a number, got {type(value).__name__}")
    v = float(value)
    bad = not math.isfinite(v) or (v <= low if low_open else v < low)
    if bad:
        sign = ">" if low_open else ">="
        raise SceneError(f"ViewpointEnv: {what} = {value!r} must be finite and {sign} {low:g}")
    return v


def _rebuild(kwargs: dict[str, Any]) -> ViewpointEnv:
    return ViewpointEnv(**kwargs)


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

    ``Box([-v_max, -w_max], [v_max, w_max], float32)``: forward speed ``v`` [m/s] and turn
    rate ``omega`` [rad/s] (counter-clockwise positive), held for ``control_period`` seconds of
    simulated time. ``v_max``, ``w_max`` are TOMMY's limits (0.6 m/s, 2.0 rad/s).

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

    Per step: ``progress_weight * (d_before - d_after)`` where ``d`` is the distance [m] from
    TOMMY's *true* position to the viewpoint region (0 inside), plus ``success_bonus`` on the
    step that succeeds, minus ``bump_penalty`` if the bumper was pressed during the step. The
    reward uses ground truth; the observation does not.

    ## Starting State

    ``start`` names a scene pose (``scene.poses``), or is an explicit ``(x, y, theta)``, or is
    None: then a free pose is drawn uniformly (seeded by :meth:`reset`'s ``seed``): TOMMY's
    collision disc clear of obstacles and walls by ``start_clearance``, and at least
    ``start_clearance`` outside the viewpoint region, heading uniform in [-pi, pi).

    ## Episode End

    Terminated on success (true position inside the viewpoint region and true heading within
    ``facing_tolerance`` of the direction to the goal centroid) or, with
    ``terminate_on_bump``, on the first bump. Truncated after ``max_steps`` steps.
    ``info`` holds ``success``, ``bumped``, ``distance`` [m], ``heading_error`` [rad],
    ``true_pose`` and ``time`` [s].

    ## Arguments

    ``gymnasium.make("visplan/LabViewpoint-v0", camera=True, render_mode="rgb_array")``;
    any argument below may be given to override the registered ones.

    - ``scene`` (str): shipped scene name or scene file path. ``goal`` (str): region name.
    - ``start`` (str | (x, y, theta) | None): see Starting State.
    - ``position_uncertainty`` [m], default 0.1: erosion of the complete visibility region.
    - ``facing_tolerance`` [rad], default 0.2 (about 11 degrees).
    - ``control_period`` [s], default 0.25: how long an action is held (a whole number of
      physics steps of 1/240 s).
    - ``max_steps`` (int), default 400. ``terminate_on_bump`` (bool), default True.
    - ``progress_weight`` default 1.0, ``success_bonus`` default 10.0, ``bump_penalty``
      default 1.0.
    - ``camera`` (bool), default False; ``image_size`` (width, height) [px], default (80, 60).
    - ``render_mode``: None or ``"rgb_array"``; ``render_view``: ``"map"`` (a top-down
      matplotlib map of the scene, the region, the goal and the true pose) or ``"camera"``
      (TOMMY's camera at ``image_size``).
    - ``start_clearance`` [m], default 0.1.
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
        max_steps: int = 400,
        terminate_on_bump: bool = True,
        progress_weight: float = 1.0,
        success_bonus: float = 10.0,
        bump_penalty: float = 1.0,
        camera: bool = False,
        image_size: tuple[int, int] = (80, 60),
        render_mode: str | None = None,
        render_view: str = "map",
        start_clearance: float = 0.1,
        odometry_slip: float = 0.0,
    ) -> None:
        self._kwargs: dict[str, Any] = {
            k: v for k, v in locals().items() if k not in ("self", "__class__")
        }
        self._world: World | None = None
        if not isinstance(scene, str):
            raise SceneError(f"ViewpointEnv: scene must be a scene name or path, got {scene!r}")
        self.scene = _scene(scene)
        if not isinstance(goal, str) or goal not in self.scene.regions:
            raise SceneError(
                f"ViewpointEnv: goal {goal!r} is not a region of scene {self.scene.name!r} "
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
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
            raise SceneError(f"ViewpointEnv: max_steps must be an int >= 1, got {max_steps!r}")
        self.max_steps = max_steps
        for flag, what in ((terminate_on_bump, "terminate_on_bump"), (camera, "camera")):
            if not isinstance(flag, bool):
                raise SceneError(f"ViewpointEnv: {what} must be True or False, got {flag!r}")
        self.terminate_on_bump = terminate_on_bump
        self.progress_weight = _number(progress_weight, "progress_weight", low=0.0, low_open=False)
        self.success_bonus = _number(success_bonus, "success_bonus", low=0.0, low_open=False)
        self.bump_penalty = _number(bump_penalty, "bump_penalty", low=0.0, low_open=False)
        self.start_clearance = _number(start_clearance, "start_clearance", low=0.0, low_open=False)
        slip = _number(odometry_slip, "odometry_slip", low=0.0, low_open=False)
        if (
            not isinstance(image_size, (tuple, list))
            or len(image_size) != 2
            or not all(isinstance(n, int) and not isinstance(n, bool) and n > 0 for n in image_size)
        ):
            raise SceneError(
                f"ViewpointEnv: image_size must be (width, height) > 0, got {image_size!r}"
            )
        self.image_size = (int(image_size[0]), int(image_size[1]))
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise SceneError(
                f"ViewpointEnv: render_mode {render_mode!r} is not supported (None or 'rgb_array')"
            )
        if render_view not in _RENDER_VIEWS:
            raise SceneError(f"ViewpointEnv: render_view {render_view!r} not in {_RENDER_VIEWS}")
        self.render_mode = render_mode
        self.render_view = render_view
        self.camera = camera

        self.region = viewpoint_region(scene, goal, self.position_uncertainty)
        if self.region.is_empty:
            raise SceneError(
                f"ViewpointEnv: no pose sees all of region {goal!r} of {self.scene.name!r} "
                f"with position_uncertainty {self.position_uncertainty} m"
            )
        self._region_prepared = prep(self.region)
        self._radius = collision_radius(TOMMY)
        self._start_spec = self._check_start(start)

        spec = TOMMY
        if camera or render_view == "camera":
            assert TOMMY.camera is not None
            spec = TOMMY.with_camera(TOMMY.camera.with_size(*self.image_size))
        self._spec = spec

        # The floor covers the room, the corridors beyond its doors and a 1 m margin.
        self._world = World(self.scene)
        x0, y0, x1, y1 = self._world.floor_bounds
        lo = np.array([x0, y0, -math.pi], dtype=np.float32)
        hi = np.array([x1, y1, math.pi], dtype=np.float32)
        reach = float(math.hypot(x1 - x0, y1 - y0))
        obs: dict[str, spaces.Space[Any]] = {
            "odometry": spaces.Box(lo, hi, dtype=np.float32),
            "goal": spaces.Box(-reach, reach, shape=(2,), dtype=np.float32),
        }
        if camera:
            w, h = self.image_size
            obs["image"] = spaces.Box(0, 255, shape=(h, w, 3), dtype=np.uint8)
        self._bounds = {k: (b.low, b.high) for k, b in obs.items() if isinstance(b, spaces.Box)}
        self.observation_space = spaces.Dict(obs)  # type: ignore[assignment]
        self._act_high = np.array([spec.max_speed, spec.max_turn_rate], dtype=np.float32)
        self.action_space = spaces.Box(-self._act_high, self._act_high, dtype=np.float32)

        self._steps_per_action = max(1, round(period / self._world.time_step))
        self.control_period = self._steps_per_action * self._world.time_step
        first = self._start_spec if self._start_spec is not None else self._free_pose()
        self._tommy: Robot = self._world.add_robot(spec, first, noise=OdometryNoise(slip=slip))
        self._steps = 0
        self._distance = 0.0
        self._needs_reset = True

    # -- configuration -------------------------------------------------------------------------

    def _check_start(self, start: Any) -> Pose | None:
        if start is None:
            return None
        if isinstance(start, str):
            if start not in self.scene.poses:
                raise SceneError(
                    f"ViewpointEnv: start {start!r} is not a pose of scene {self.scene.name!r} "
                    f"(poses: {sorted(self.scene.poses)})"
                )
            x, y, t = self.scene.pose(start)
            return (float(x), float(y), float(t))
        try:
            x, y, t = (float(v) for v in start)
        except (TypeError, ValueError):
            raise SceneError(
                f"ViewpointEnv: start must be a pose name, (x, y, theta) or None, got {start!r}"
            ) from None
        if not all(math.isfinite(v) for v in (x, y, t)):
            raise SceneError(f"ViewpointEnv: start {start!r} is not finite")
        if not self.scene.environment.disc_is_free(x, y, self._radius):
            raise SceneError(
                f"ViewpointEnv: start {(x, y, t)} puts TOMMY (radius {self._radius} m) in collision"
            )
        return (x, y, t)

    def _free_pose(self) -> Pose:
        """A uniformly drawn free pose outside the region (rejection sampling)."""
        env = self.scene.environment
        x0, y0, x1, y1 = env.bounds
        r = self._radius + self.start_clearance
        for _ in range(100_000):
            x, y = (float(v) for v in self.np_random.uniform((x0, y0), (x1, y1)))
            if env.disc_is_free(x, y, r) and self.region.distance(Point(x, y)) >= max(
                self.start_clearance, 1e-6
            ):
                return (x, y, float(self.np_random.uniform(-math.pi, math.pi)))
        raise SceneError(f"ViewpointEnv: no free start pose found in {self.scene.name!r}")

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild, (dict(self._kwargs),))

    # -- the task ------------------------------------------------------------------------------

    def _progress(self) -> tuple[float, float, bool]:
        """(distance to the region [m], heading error [rad], success) from the true pose."""
        x, y, t = self._tommy.true_pose()
        inside = self._region_prepared.contains(Point(x, y))
        dist = 0.0 if inside else float(self.region.distance(Point(x, y)))
        gx, gy = self.goal_centroid
        err = abs(wrap_angle(math.atan2(gy - y, gx - x) - t))
        return dist, float(err), inside and err <= self.facing_tolerance

    def _observation(self) -> dict[str, np.ndarray]:
        x, y, t = self._tommy.odometry.pose
        t = wrap_angle(t)
        gx, gy = self.goal_centroid
        dx, dy = gx - x, gy - y
        c, s = math.cos(t), math.sin(t)
        obs = {
            "odometry": np.array([x, y, t], dtype=np.float32),
            "goal": np.array([c * dx + s * dy, -s * dx + c * dy], dtype=np.float32),
        }
        for key in ("odometry", "goal"):
            low, high = self._bounds[key]
            obs[key] = np.clip(obs[key], low, high)
        if self.camera:
            obs["image"] = self._capture()
        return obs

    def _capture(self) -> np.ndarray:
        assert self._tommy.camera is not None
        return np.ascontiguousarray(self._tommy.camera.capture(), dtype=np.uint8)

    def _info(self, dist: float, err: float, success: bool, bumped: bool) -> dict[str, Any]:
        assert self._world is not None
        return {
            "success": success,
            "bumped": bumped,
            "distance": dist,
            "heading_error": err,
            "true_pose": self._tommy.true_pose(),
            "time": self._world.time,
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Rebuild the world (``resetSimulation``, never ``restoreState``) with TOMMY at a start.

        ``options`` may hold ``"start"``: a pose ``(x, y, theta)`` or pose name for this
        episode only.
        """
        super().reset(seed=seed)
        if self._world is None or self._world.closed:
            raise SceneError("ViewpointEnv: reset() after close()")
        start = self._start_spec
        if options and "start" in options:
            start = self._check_start(options["start"])
        elif options:
            raise SceneError(f"ViewpointEnv: unknown reset options {sorted(options)}")
        pose = start if start is not None else self._free_pose()
        self._tommy.start = pose
        self._world.reset(seed=int(self.np_random.integers(2**31)))
        self._steps = 0
        self._needs_reset = False
        dist, err, success = self._progress()
        self._distance = dist
        return self._observation(), self._info(dist, err, success, False)

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """Hold ``action`` ``(v [m/s], omega [rad/s])`` for ``control_period`` seconds."""
        if self._needs_reset:
            raise SceneError("ViewpointEnv: call reset() before step()")
        assert self._world is not None
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (2,) or not np.all(np.isfinite(a)):
            raise SceneError(f"ViewpointEnv: action must be finite (v, omega), got {action!r}")
        a = np.clip(a, -self._act_high, self._act_high)
        presses = self._tommy.bumper.presses
        self._tommy.command(float(a[0]), float(a[1]))
        bumped = False
        for _ in range(self._steps_per_action):
            self._world.step()
            bumped = bumped or self._tommy.bumper.pressed
        bumped = bumped or self._tommy.bumper.presses > presses
        self._steps += 1
        dist, err, success = self._progress()
        reward = self.progress_weight * (self._distance - dist)
        self._distance = dist
        if success:
            reward += self.success_bonus
        if bumped:
            reward -= self.bump_penalty
        terminated = success or (bumped and self.terminate_on_bump)
        truncated = not terminated and self._steps >= self.max_steps
        if terminated or truncated:
            self._tommy.stop()
        return (
            self._observation(),
            float(reward),
            terminated,
            truncated,
            self._info(dist, err, success, bumped),
        )

    # -- rendering and lifetime ----------------------------------------------------------------

    def render(self) -> np.ndarray | None:
        """``"rgb_array"``: the camera image or a top-down map, ``(h, w, 3)`` uint8."""
        if self.render_mode is None:
            return None
        if self.render_view == "camera":
            return self._capture()
        return self._render_map()

    def _render_map(self) -> np.ndarray:
        import matplotlib.pyplot as plt

        from visplan.drawing.scene import draw_polygon, draw_pose, draw_scene, frame, new_figure

        bounds = self.scene.environment.bounds
        fig, ax = new_figure(bounds, width_in=5.0)
        try:
            draw_scene(ax, self.scene, labels=False, poses=False)
            draw_polygon(ax, self.region, facecolor="#2ca02c", alpha=0.25, edgecolor="none")
            draw_polygon(ax, self.goal_region, facecolor="#d62728", alpha=0.6, edgecolor="none")
            draw_pose(ax, self._tommy.true_pose(), colour="#1f77b4")
            frame(ax, bounds)
            fig.canvas.draw()
            rgba = np.asarray(fig.canvas.buffer_rgba())  # type: ignore[attr-defined]
            return np.ascontiguousarray(rgba[:, :, :3], dtype=np.uint8)
        finally:
            plt.close(fig)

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
