"""The pinhole camera on a robot: projection and back-projection onto the floor (paper 6.4).

The planner needs the camera to choose where to stand (a viewpoint from which the goal fits in
the field of view and the target is large enough to be told from what lies behind it,
:mod:`visplan.sensing`), and the vision loop needs it to say where on the floor a match stands
(:mod:`visplan.recognition`). Both use this one model; the simulator's camera renders with it.

Frames and units: world frame (x east, y north, z up) [m]; a robot stands level on the floor at
planar pose ``(x, y, theta)``; the camera's optical centre is ``forward`` ahead of the robot's
axle centre and ``mount_height`` above the floor, its optical axis tilted down by ``pitch``
[rad]. The camera frame is OpenCV's: x right, y down, z along the optical axis. Image pixel
coordinates ``(u, v)`` are continuous with u to the right and v down, pixel ``(i, j)`` covering
``[i, i+1) x [j, j+1)``, so the principal point of a ``W x H`` image is ``(W/2, H/2)``; pixels
are square (focal length ``f = (W/2) / tan(hfov/2)`` in both directions).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from visplan.errors import SceneError

__all__ = ["CameraSpec"]

Pose = tuple[float, float, float]


@dataclass(frozen=True)
class CameraSpec:
    """A pinhole camera fixed on a robot.

    Attributes
    ----------
    width, height : int
        Image size [px].
    hfov : float
        Horizontal field of view [rad]; square pixels, principal point at the image centre.
    forward : float
        Distance of the optical centre ahead of the wheel axle, along the robot's heading [m].
    mount_height : float
        Height of the optical centre above the floor [m] (robot standing level).
    pitch : float
        Downward tilt of the optical axis [rad] (0 is level).
    near, far : float
        Clipping distances of the renderer [m].

    Examples
    --------
    >>> cam = CameraSpec(320, 240, math.radians(60.0), forward=0.1, mount_height=0.5)
    >>> round(cam.focal, 3)
    277.128
    >>> u, v = cam.project((4.1, 0.0, 0.0), (0.0, 0.0, 0.0))  # floor, 4 m ahead of the lens
    >>> round(u, 6), round(v, 4)
    (160.0, 154.641)
    >>> [round(c, 6) for c in cam.floor_point(u, v, (0.0, 0.0, 0.0))]
    [4.1, 0.0]
    """

    width: int = 320
    height: int = 240
    hfov: float = math.radians(60.0)
    forward: float = 0.12
    mount_height: float = 0.48
    pitch: float = 0.0
    near: float = 0.03
    far: float = 40.0

    def __post_init__(self) -> None:
        if self.width < 1 or self.height < 1:
            raise SceneError(f"CameraSpec: bad image size {self.width}x{self.height}")
        if not 0.0 < self.hfov < math.pi:
            raise SceneError(f"CameraSpec: hfov {self.hfov} must be in (0, pi) rad")
        if not 0.0 < self.near < self.far:
            raise SceneError("CameraSpec: need 0 < near < far")
        if not (math.isfinite(self.pitch) and abs(self.pitch) <= 0.5 * math.pi):
            raise SceneError(f"CameraSpec: pitch {self.pitch} must be in [-pi/2, pi/2] rad")

    @property
    def focal(self) -> float:
        """Focal length in pixels (fx = fy) [px]."""
        return 0.5 * self.width / math.tan(0.5 * self.hfov)

    @property
    def vfov(self) -> float:
        """Vertical field of view [rad]."""
        return 2.0 * math.atan(0.5 * self.height / self.focal)

    def with_size(self, width: int, height: int) -> CameraSpec:
        """The same camera (same horizontal field of view) at another resolution."""
        return CameraSpec(
            width,
            height,
            self.hfov,
            self.forward,
            self.mount_height,
            self.pitch,
            self.near,
            self.far,
        )

    # -- geometry ----------------------------------------------------------------------------

    def rotation(self, theta: float) -> np.ndarray:
        """The camera's axes in the world for a robot heading ``theta`` [rad]: a 3x3 matrix
        whose columns are the camera's x (right), y (down) and z (forward) axes."""
        c, s = math.cos(theta), math.sin(theta)
        cp, sp = math.cos(self.pitch), math.sin(self.pitch)
        fwd = np.array([c, s, 0.0])
        left = np.array([-s, c, 0.0])
        up = np.array([0.0, 0.0, 1.0])
        z_axis = cp * fwd - sp * up
        y_axis = -sp * fwd - cp * up
        return np.column_stack([-left, y_axis, z_axis])

    def eye(self, robot_pose: Sequence[float]) -> np.ndarray:
        """The optical centre [m] in the world for a level robot at ``(x, y, theta)``."""
        x, y, th = (float(v) for v in robot_pose)
        return np.array(
            [x + self.forward * math.cos(th), y + self.forward * math.sin(th), self.mount_height]
        )

    def to_camera(self, points: np.ndarray, robot_pose: Sequence[float]) -> np.ndarray:
        """World points ``(N, 3)`` [m] in the camera frame ``(N, 3)`` [m]."""
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        r = self.rotation(float(robot_pose[2]))
        return (pts - self.eye(robot_pose)) @ r

    def project_many(self, points: np.ndarray, robot_pose: Sequence[float]) -> np.ndarray:
        """Pixel coordinates ``(N, 2)`` of world points ``(N, 3)``; NaN behind the camera."""
        pc = self.to_camera(points, robot_pose)
        out = np.full((len(pc), 2), np.nan)
        ahead = pc[:, 2] > 1e-9
        f = self.focal
        out[ahead, 0] = 0.5 * self.width + f * pc[ahead, 0] / pc[ahead, 2]
        out[ahead, 1] = 0.5 * self.height + f * pc[ahead, 1] / pc[ahead, 2]
        return out

    def project(
        self, point_world: Sequence[float], robot_pose: Sequence[float]
    ) -> tuple[float, float]:
        """Pixel coordinates ``(u, v)`` of one world point ``(x, y, z)`` [m]; ``(nan, nan)``
        behind the camera."""
        u, v = self.project_many(np.asarray(point_world, dtype=float)[None, :], robot_pose)[0]
        return float(u), float(v)

    def ray(self, u: float, v: float, robot_pose: Sequence[float]) -> np.ndarray:
        """The world direction (not normalised) of the ray through pixel ``(u, v)``."""
        f = self.focal
        d = np.array([(u - 0.5 * self.width) / f, (v - 0.5 * self.height) / f, 1.0])
        return self.rotation(float(robot_pose[2])) @ d

    def point_at_height(
        self, u: float, v: float, robot_pose: Sequence[float], z: float = 0.0
    ) -> tuple[float, float] | None:
        """Where the ray through pixel ``(u, v)`` meets the horizontal plane at height ``z``
        [m], as world ``(x, y)`` [m]; None if it never does (parallel, or behind the camera)."""
        eye = self.eye(robot_pose)
        d = self.ray(u, v, robot_pose)
        if abs(d[2]) < 1e-12:
            return None
        t = (z - eye[2]) / d[2]
        if t <= 0:
            return None
        return float(eye[0] + t * d[0]), float(eye[1] + t * d[1])

    def floor_point(
        self, u: float, v: float, robot_pose: Sequence[float]
    ) -> tuple[float, float] | None:
        """Back-projection of pixel ``(u, v)`` onto the floor (z = 0): world ``(x, y)`` [m]."""
        return self.point_at_height(u, v, robot_pose, 0.0)
