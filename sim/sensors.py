"""The robots' sensors: wheel odometry, a bump sensor, and TOMMY's pinhole camera (paper 6.4).

Behaviours perceive the world through these alone (and the map); the simulator's ground truth
(:meth:`sim.robots.Robot.true_pose`) is for tests and reports.

- :class:`Odometry` integrates the wheel joint angles (dead reckoning, midpoint rule) with the
  wheel radii and the track the robot *believes* it has; :class:`OdometryNoise` makes those
  beliefs wrong (a systematic wheel-radius error) and adds zero-mean random slip to every wheel
  increment, so that the estimate drifts from the truth as a real robot's does.
- :class:`Bumper` latches contacts on the robot's base link (the body, its mast and head: not
  the wheels or casters), the floor excluded; it is updated after every physics step, so it
  fires on the first step of contact.
- :class:`Camera` renders with the tiny CPU renderer from explicit view and projection
  matrices built here from the pinhole intrinsics, and :meth:`Camera.project` maps a world
  point to pixel coordinates with the same pinhole model.

Frames: world (x east, y north, z up) [m]; image pixel coordinates ``(u, v)`` with u to the
right and v down, continuous, pixel ``(i, j)`` covering ``[i, i+1) x [j, j+1)`` (so the
principal point of a ``w x h`` image is ``(w/2, h/2)``). The camera frame is OpenCV's: x
right, y down, z along the optical axis.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from visplan.camera import CameraSpec
from visplan.conditions import CameraValues
from visplan.errors import SceneError

__all__ = ["Bumper", "Camera", "CameraSpec", "FloorPaint", "Odometry", "OdometryNoise"]


@dataclass(frozen=True)
class OdometryNoise:
    """How wheel odometry is wrong.

    Attributes
    ----------
    slip : float
        Standard deviation of the random, zero-mean fractional error of each wheel's travel in
        each odometry update (update period = the world's control period); 0 for none.
    wheel_radius_error : tuple of float
        Systematic fractional errors ``(left, right)`` of the wheel radii the robot believes it
        has (0.01: it believes its wheel is 1 % larger than it is).
    track_error : float
        Systematic fractional error of the believed wheel separation.
    """

    slip: float = 0.0
    wheel_radius_error: tuple[float, float] = (0.0, 0.0)
    track_error: float = 0.0

    def __post_init__(self) -> None:
        values = (self.slip, *self.wheel_radius_error, self.track_error)
        if not all(math.isfinite(v) for v in values) or self.slip < 0:
            raise SceneError(f"OdometryNoise: invalid values {self!r}")


class Odometry:
    """Dead reckoning from the wheel joint angles of a differential-drive robot.

    Parameters
    ----------
    wheel_radius : float
        True wheel radius [m].
    track : float
        True wheel separation [m].
    start : tuple of float
        The pose ``(x, y, theta)`` the robot is told it starts at [m, m, rad].
    noise : OdometryNoise
        Errors of the robot's beliefs and random slip.
    rng : numpy.random.Generator
        Source of the slip noise (seeded by the world).

    Attributes
    ----------
    pose : tuple of float
        Current estimate ``(x, y, theta)`` [m, m, rad]; theta is continuous (not wrapped), so
        that rotations can be measured by differences.
    distance : float
        Total path length travelled by the wheel-axle centre, as estimated [m].
    """

    def __init__(
        self,
        wheel_radius: float,
        track: float,
        start: tuple[float, float, float],
        noise: OdometryNoise,
        rng: np.random.Generator,
    ) -> None:
        self.noise = noise
        self._rng = rng
        self._r = (
            wheel_radius * (1.0 + noise.wheel_radius_error[0]),
            wheel_radius * (1.0 + noise.wheel_radius_error[1]),
        )
        self._track = track * (1.0 + noise.track_error)
        self.pose: tuple[float, float, float] = tuple(map(float, start))  # type: ignore[assignment]
        self.distance = 0.0
        self._last: tuple[float, float] | None = None

    def reset(self, pose: tuple[float, float, float], wheels: tuple[float, float]) -> None:
        """Restart the estimate at ``pose`` with the wheels at the given angles [rad]."""
        self.pose = (float(pose[0]), float(pose[1]), float(pose[2]))
        self.distance = 0.0
        self._last = (float(wheels[0]), float(wheels[1]))

    def update(self, left: float, right: float) -> None:
        """Integrate the change of the wheel angles ``left``, ``right`` [rad] since last time."""
        if self._last is None:
            self._last = (left, right)
            return
        dl = (left - self._last[0]) * self._r[0]
        dr = (right - self._last[1]) * self._r[1]
        self._last = (left, right)
        if self.noise.slip > 0.0:
            e = self._rng.normal(0.0, self.noise.slip, size=2)
            dl *= 1.0 + float(e[0])
            dr *= 1.0 + float(e[1])
        ds = 0.5 * (dl + dr)
        dth = (dr - dl) / self._track
        x, y, th = self.pose
        mid = th + 0.5 * dth
        self.pose = (x + ds * math.cos(mid), y + ds * math.sin(mid), th + dth)
        self.distance += abs(ds)


class Bumper:
    """A bump sensor on the robot's base link.

    Attributes
    ----------
    pressed : bool
        Whether the base touched something other than the floor in the last physics step.
    presses : int
        Number of rising edges so far (a behaviour waits for this to grow).
    first_time : float or None
        Simulated time of the first press [s].
    last_contact : str or None
        Name of the body touched in the last press.
    """

    def __init__(self, exclude: Sequence[str] = ("floor",), threshold: float = 1e-3) -> None:
        self.exclude = frozenset(exclude)
        self.threshold = float(threshold)
        self.pressed = False
        self.presses = 0
        self.first_time: float | None = None
        self.last_contact: str | None = None

    def reset(self) -> None:
        """Forget every press."""
        self.pressed = False
        self.presses = 0
        self.first_time = None
        self.last_contact = None

    def update(self, touching: str | None, now: float) -> bool:
        """Feed the body the base touches now (None: nothing but the floor); True on a press."""
        was = self.pressed
        self.pressed = touching is not None
        if self.pressed and not was:
            self.presses += 1
            self.last_contact = touching
            if self.first_time is None:
                self.first_time = now
            return True
        return False


@dataclass(frozen=True)
class FloorPaint:
    """A plain, uniformly lit floor that the camera paints in instead of rasterising it.

    The floor is a horizontal plane of one colour lit by a directional light without specular
    reflection, so every pixel that sees it has the same colour: :class:`Camera` renders the
    world without the floor (a third of the tiny renderer's time in the lab) and fills every
    background pixel whose ray meets the floor inside ``bounds`` with ``rgb``. The world
    measures ``rgb`` by rendering the floor once.

    Attributes
    ----------
    rgb : tuple of int
        Colour of the lit floor, 0-255.
    bounds : tuple of float
        ``(xmin, ymin, xmax, ymax)`` of the floor [m].
    z : float
        Height of the floor's top [m].
    """

    rgb: tuple[int, int, int]
    bounds: tuple[float, float, float, float]
    z: float = 0.0


def _quat_matrix(q: Sequence[float]) -> np.ndarray:
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


class Camera:
    """TOMMY's camera: renders images and projects points with the pinhole model.

    Parameters
    ----------
    spec : CameraSpec
        Intrinsics and mounting.
    base_pose
        A callable returning the robot base's true 3-D pose ``(position, quaternion)``: the
        camera is a physical device, its image comes from where it really is.
    axle_height : float
        Height of the robot's base frame (the wheel axle) above the floor [m].
    render
        ``render(width, height, view, projection, depth=False)``: the world's image
        ``(h, w, 3)`` uint8, and with ``depth=True`` also its depth buffer.
    floor : FloorPaint, optional
        The floor to paint in (the world does not draw it); None if the renderer draws it.
    noise : visplan.conditions.CameraValues, optional
        The sensor's imperfections (blur, exposure, flicker, brightness, sensor noise), applied
        to every frame in that order; None or clean: the renderer's image as it is.
    rng : numpy.random.Generator, optional
        The stream of the per-frame noise (the world's, from its seed).
    """

    def __init__(
        self,
        spec: CameraSpec,
        base_pose: Callable[[], tuple[Sequence[float], Sequence[float]]],
        axle_height: float,
        render: Callable[..., Any],
        floor: FloorPaint | None = None,
        noise: CameraValues | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.spec = spec
        self._base_pose = base_pose
        self._render = render
        self.floor = floor
        self.noise = None if noise is None or noise.clean else noise
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self._bank: np.ndarray | None = None
        w, h, f = spec.width, spec.height, spec.focal
        u = (np.arange(w) + 0.5 - 0.5 * w) / f
        v = (np.arange(h) + 0.5 - 0.5 * h) / f
        # Ray directions of the pixel centres in the camera frame (x right, y down, z ahead).
        self._rays = np.stack(
            [
                np.broadcast_to(u[None, :], (h, w)),
                np.broadcast_to(v[:, None], (h, w)),
                np.ones((h, w)),
            ],
            axis=-1,
        )
        self._offset = np.array([spec.forward, 0.0, spec.mount_height - axle_height])
        c, s = math.cos(spec.pitch), math.sin(spec.pitch)
        # Columns: the camera's x (right), y (down), z (forward) axes in the robot base frame.
        self._r_bc = np.column_stack([(0.0, -1.0, 0.0), (-s, 0.0, -c), (c, 0.0, -s)])
        self.frames = 0

    # -- geometry ----------------------------------------------------------------------------

    def pose(
        self, robot_pose: tuple[float, float, float] | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The camera's optical centre [m] and rotation (columns: x right, y down, z forward).

        Parameters
        ----------
        robot_pose : tuple of float, optional
            ``(x, y, theta)`` of the robot standing level (for instance its odometry estimate).
            By default, the robot's true 3-D pose (tests and rendering only).
        """
        if robot_pose is not None:  # the pinhole model of a level robot (visplan.camera)
            return self.spec.eye(robot_pose), self.spec.rotation(float(robot_pose[2]))
        pos, quat = self._base_pose()
        r_wb = _quat_matrix(quat)
        t_wb = np.asarray(pos, dtype=float)
        return t_wb + r_wb @ self._offset, r_wb @ self._r_bc

    def project(
        self,
        point_world: Sequence[float],
        robot_pose: tuple[float, float, float] | None = None,
    ) -> tuple[float, float]:
        """Pixel coordinates ``(u, v)`` of a world point by the pinhole model.

        Parameters
        ----------
        point_world : sequence of 3 float
            ``(x, y, z)`` in the world [m].
        robot_pose : tuple of float, optional
            See :meth:`pose`; the true pose by default.

        Returns
        -------
        tuple of float
            ``(u, v)`` [px]; ``(nan, nan)`` for a point behind the camera.
        """
        eye, r_wc = self.pose(robot_pose)
        pc = r_wc.T @ (np.asarray(point_world, dtype=float) - eye)
        if pc[2] <= 1e-9:
            return math.nan, math.nan
        f = self.spec.focal
        return (
            0.5 * self.spec.width + f * pc[0] / pc[2],
            0.5 * self.spec.height + f * pc[1] / pc[2],
        )

    def view_matrix(self) -> list[float]:
        """Column-major OpenGL view matrix of the camera's true pose."""
        eye, r_wc = self.pose()
        # OpenGL camera axes: x right, y up, z backwards.
        r_gl = np.column_stack([r_wc[:, 0], -r_wc[:, 1], -r_wc[:, 2]])
        view = np.eye(4)
        view[:3, :3] = r_gl.T
        view[:3, 3] = -r_gl.T @ eye
        return [float(v) for v in view.T.reshape(-1)]

    def projection_matrix(self) -> list[float]:
        """Column-major OpenGL projection matrix of the pinhole intrinsics."""
        s = self.spec
        f, n, w, h = s.focal, s.near, float(s.width), float(s.height)
        proj = np.zeros((4, 4))
        proj[0, 0] = 2.0 * f / w
        proj[1, 1] = 2.0 * f / h
        proj[2, 2] = -(s.far + n) / (s.far - n)
        proj[2, 3] = -2.0 * s.far * n / (s.far - n)
        proj[3, 2] = -1.0
        return [float(v) for v in proj.T.reshape(-1)]

    # -- images ------------------------------------------------------------------------------

    def capture(self) -> np.ndarray:
        """Render one frame: ``(height, width, 3)`` uint8 RGB, row 0 at the top."""
        self.frames += 1
        args = (self.spec.width, self.spec.height, self.view_matrix(), self.projection_matrix())
        if self.floor is None:
            return self._degrade(np.asarray(self._render(*args)))
        rgb, depth = self._render(*args, depth=True)
        self._paint_floor(rgb, depth)
        return self._degrade(np.asarray(rgb))

    def _degrade(self, rgb: np.ndarray) -> np.ndarray:
        """The frame as a real camera would give it (see ``noise``)."""
        n = self.noise
        if n is None:
            return rgb
        img: np.ndarray = rgb.astype(np.float32)
        if n.blur > 0:
            img = cv2.GaussianBlur(img, (0, 0), n.blur)
        gain = n.gain
        if n.flicker > 0:
            gain *= max(0.05, 1.0 + n.flicker * float(self._rng.standard_normal()))
        img = img * np.float32(gain) + np.float32(n.bias)
        if n.sigma > 0:
            img += self._noise(img.shape) * np.float32(n.sigma)
        return np.clip(np.rint(img), 0, 255).astype(np.uint8)

    def _noise(self, shape: tuple[int, ...]) -> np.ndarray:
        """A frame of unit Gaussian noise: one of a few frames drawn once, shifted by a random
        offset each time (drawing a fresh frame of normals costs more than rendering one)."""
        if self._bank is None or self._bank.shape[1:] != shape:
            self._bank = self._rng.standard_normal((4, *shape), dtype=np.float32)
        k = int(self._rng.integers(len(self._bank)))
        dy = int(self._rng.integers(shape[0]))
        dx = int(self._rng.integers(shape[1]))
        return np.roll(self._bank[k], (dy, dx), axis=(0, 1))

    def _paint_floor(self, rgb: np.ndarray, depth: np.ndarray) -> None:
        """Fill the background pixels whose rays meet the floor (see :class:`FloorPaint`)."""
        floor = self.floor
        assert floor is not None
        rows, cols = np.nonzero(depth >= depth.max() * (1.0 - 1e-7))
        if len(rows) == 0:
            return
        eye, r_wc = self.pose()
        rays = self._rays[rows, cols] @ r_wc.T  # world directions
        down = rays[:, 2] < -1e-12
        t = np.where(down, (floor.z - eye[2]) / np.where(down, rays[:, 2], -1.0), -1.0)
        x = eye[0] + t * rays[:, 0]
        y = eye[1] + t * rays[:, 1]
        x0, y0, x1, y1 = floor.bounds
        hit = down & (t > 0) & (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
        rgb[rows[hit], cols[hit]] = floor.rgb
