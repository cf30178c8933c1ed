"""Differential-drive robots from generated URDF: TOMMY (the watcher) and LILY (paper 6).

A robot is a round base on two driven wheels (``VELOCITY_CONTROL`` with a torque limit) and
two casters, front and back, that slide (zero friction); every link has mass. Its base frame
sits at the middle of the wheel axle, at axle height, x forward, y to the left: the robot's
planar pose ``(x, y, theta)`` is that frame's. It is commanded by a forward speed ``v`` [m/s]
and a turn rate ``omega`` [rad/s].

TOMMY carries the camera on a short mast; LILY has a thin mast with a wide red disc on top, a
"T" seen from any side, which the vision loop learns from Canny edges.

The :class:`Robot` object gives behaviours its sensors (``odometry``, ``bumper``, ``camera``)
and ``command``; :meth:`Robot.true_pose` is the simulator's ground truth, for tests and
reports only.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from sim.sensors import Bumper, Camera, CameraSpec, FloorPaint, Odometry, OdometryNoise
from visplan.conditions import CameraValues
from visplan.errors import SceneError

if TYPE_CHECKING:
    from sim.bullet import BulletClient

__all__ = ["LILY", "TOMMY", "GroundTruthError", "Part", "Robot", "RobotSpec", "urdf"]

RGBA = tuple[float, float, float, float]


@dataclass(frozen=True)
class Part:
    """A rigid part fixed on the robot's base link (collides, and counts for the bumper).

    Attributes
    ----------
    kind : str
        ``"box"`` (``size`` = full extents x, y, z) or ``"cylinder"`` (``size`` = radius,
        length; axis vertical).
    size : tuple of float
        [m].
    z : float
        Height of the part's centre above the floor [m].
    x : float
        Offset of the centre ahead of the axle [m].
    rgba : tuple of float
        Colour.
    """

    kind: str
    size: tuple[float, ...]
    z: float
    x: float = 0.0
    rgba: RGBA = (0.2, 0.2, 0.2, 1.0)


@dataclass(frozen=True)
class RobotSpec:
    """The geometry, masses and limits of a differential-drive robot.

    Attributes
    ----------
    name : str
        Name of the robot, also its body's name in the world.
    radius : float
        Radius of the round base [m]. Parts on top may overhang it (LILY's disc): see
        :attr:`footprint_radius` for the disc that covers the whole robot.
    base_height : float
        Height of the base cylinder [m].
    clearance : float
        Gap between the floor and the bottom of the base [m].
    wheel_radius, wheel_width, track : float
        Driven wheels: radius, width, separation of their centres [m].
    caster_radius : float
        Radius of the sliding front and back caster spheres [m].
    base_mass, wheel_mass, caster_mass : float
        [kg].
    wheel_torque : float
        Torque limit of each wheel motor [N m].
    max_speed : float
        Largest commanded forward speed [m/s].
    max_turn_rate : float
        Largest commanded turn rate [rad/s].
    colour : tuple of float
        RGBA of the base.
    parts : tuple of Part
        Mast, head, plate: what makes the silhouette.
    camera : CameraSpec or None
        The robot's camera, if it has one.
    """

    name: str
    radius: float
    base_height: float
    colour: RGBA
    parts: tuple[Part, ...] = ()
    camera: CameraSpec | None = None
    clearance: float = 0.03
    wheel_radius: float = 0.05
    wheel_width: float = 0.03
    track: float = 0.0
    caster_radius: float = 0.025
    base_mass: float = 8.0
    wheel_mass: float = 0.4
    caster_mass: float = 0.1
    wheel_torque: float = 1.5
    max_speed: float = 0.6
    max_turn_rate: float = 2.0

    def __post_init__(self) -> None:
        if self.track <= 0.0:
            object.__setattr__(self, "track", 2.0 * (self.radius - 0.02) - self.wheel_width)
        if not (0 < self.track < 2 * self.radius and 0 < self.wheel_radius < self.radius):
            raise SceneError(f"RobotSpec {self.name!r}: inconsistent wheel geometry")

    @property
    def height(self) -> float:
        """Overall height above the floor [m]."""
        top = self.clearance + self.base_height
        for part in self.parts:
            half = part.size[2] / 2 if part.kind == "box" else part.size[1] / 2
            top = max(top, part.z + half)
        return top

    @property
    def footprint_radius(self) -> float:
        """Radius of the smallest disc about the axle centre covering every part [m].

        LILY's top disc overhangs her base (0.21 m against 0.17 m): that is what makes her "T".
        """
        out = self.radius
        for part in self.parts:
            if part.kind == "cylinder":
                out = max(out, abs(part.x) + part.size[0])
            else:
                out = max(out, math.hypot(abs(part.x) + part.size[0] / 2, part.size[1] / 2))
        return out

    def with_camera(self, camera: CameraSpec | None) -> RobotSpec:
        """The same robot with another camera (or none)."""
        return replace(self, camera=camera)


#: The watcher: base radius 0.20 m, a blue body, a black camera head on a mast (0.54 m tall).
TOMMY = RobotSpec(
    name="tommy",
    radius=0.20,
    base_height=0.30,
    colour=(0.15, 0.30, 0.65, 1.0),
    parts=(
        Part("cylinder", (0.03, 0.12), z=0.39, rgba=(0.15, 0.15, 0.15, 1.0)),
        Part("box", (0.10, 0.18, 0.09), z=0.48, x=0.05, rgba=(0.08, 0.08, 0.08, 1.0)),
    ),
    camera=CameraSpec(forward=0.11, mount_height=0.48),
)

#: The target: base radius 0.17 m, a yellow body, a thin red mast with a wide red disc on top
#: (a "T" from every side, 0.56 m tall).
LILY = RobotSpec(
    name="lily",
    radius=0.17,
    base_height=0.25,
    colour=(0.95, 0.78, 0.10, 1.0),
    parts=(
        Part("box", (0.04, 0.04, 0.22), z=0.39, rgba=(0.80, 0.08, 0.08, 1.0)),
        Part("cylinder", (0.21, 0.06), z=0.53, rgba=(0.80, 0.08, 0.08, 1.0)),
    ),
    base_mass=6.0,
)


def _inertia_cylinder(m: float, r: float, h: float) -> tuple[float, float, float]:
    side = m * (3.0 * r * r + h * h) / 12.0
    return side, side, 0.5 * m * r * r


def _fmt(*values: float) -> str:
    return " ".join(f"{v:.6g}" for v in values)


def _geometry(kind: str, size: tuple[float, ...]) -> str:
    if kind == "box":
        return f'<box size="{_fmt(*size)}"/>'
    if kind == "cylinder":
        return f'<cylinder radius="{_fmt(size[0])}" length="{_fmt(size[1])}"/>'
    if kind == "sphere":
        return f'<sphere radius="{_fmt(size[0])}"/>'
    raise SceneError(f"unknown part kind {kind!r} (box, cylinder)")


def _material(name: str, rgba: RGBA) -> str:
    return f'<material name="{name}"><color rgba="{_fmt(*rgba)}"/></material>'


def _element(kind: str, size: tuple[float, ...], xyz: tuple[float, ...], rpy: str, mat: str) -> str:
    geom = _geometry(kind, size)
    origin = f'<origin xyz="{_fmt(*xyz)}" rpy="{rpy}"/>'
    return (
        f"<visual>{origin}<geometry>{geom}</geometry>{mat}</visual>"
        f"<collision>{origin}<geometry>{geom}</geometry></collision>"
    )


def _wheel(radius: float, width: float, mat: str) -> str:
    """A wheel: a cylinder to look at, a sphere to roll on (one smooth contact, cheap)."""
    origin = '<origin xyz="0 0 0" rpy="1.5707963267949 0 0"/>'
    return (
        f"<visual>{origin}<geometry>{_geometry('cylinder', (radius, width))}</geometry>"
        f'{mat}</visual><collision><origin xyz="0 0 0"/><geometry>'
        f"{_geometry('sphere', (radius,))}</geometry></collision>"
    )


def urdf(spec: RobotSpec) -> str:
    """The URDF text of a robot (base frame at the middle of the wheel axle).

    Links: ``base`` (the body and its parts: what the bumper senses), ``left_wheel``,
    ``right_wheel`` (continuous joints about the base's y axis; drawn as cylinders, colliding
    as spheres, which roll on a single smooth contact), ``front_caster`` and ``back_caster``
    (fixed, frictionless spheres; :meth:`sim.bullet.BulletClient.load_urdf_text` merges them
    into the base, which is frictionless too, so they slide).
    """
    r_w = spec.wheel_radius
    z_body = spec.clearance + spec.base_height / 2.0 - r_w
    ixx, iyy, izz = _inertia_cylinder(spec.base_mass, spec.radius, spec.base_height)
    base = [
        _element(
            "cylinder",
            (spec.radius, spec.base_height),
            (0.0, 0.0, z_body),
            "0 0 0",
            _material("body", spec.colour),
        )
    ]
    for i, part in enumerate(spec.parts):
        base.append(
            _element(
                part.kind,
                part.size,
                (part.x, 0.0, part.z - r_w),
                "0 0 0",
                _material(f"part{i}", part.rgba),
            )
        )
    links = [
        f'<link name="base"><inertial><origin xyz="0 0 {_fmt(z_body)}"/>'
        f'<mass value="{_fmt(spec.base_mass)}"/>'
        f'<inertia ixx="{_fmt(ixx)}" iyy="{_fmt(iyy)}" izz="{_fmt(izz)}" ixy="0" ixz="0" iyz="0"/>'
        f"</inertial>{''.join(base)}"
        # The casters are merged into the base on loading: the base must slide.
        '<contact><lateral_friction value="0.0"/><rolling_friction value="0.0"/>'
        '<spinning_friction value="0.0"/></contact></link>'
    ]
    joints = []
    wxx, wyy, wzz = _inertia_cylinder(spec.wheel_mass, r_w, spec.wheel_width)
    tyre = _material("tyre", (0.05, 0.05, 0.05, 1.0))
    for side, sign in (("left", 1.0), ("right", -1.0)):
        links.append(
            f'<link name="{side}_wheel"><inertial><mass value="{_fmt(spec.wheel_mass)}"/>'
            f'<inertia ixx="{_fmt(wxx)}" iyy="{_fmt(wyy)}" izz="{_fmt(wzz)}" ixy="0" ixz="0" '
            f'iyz="0"/></inertial>'
            + _wheel(r_w, spec.wheel_width, tyre)
            + '<contact><lateral_friction value="1.0"/><rolling_friction value="0.0"/>'
            '<spinning_friction value="0.0"/></contact></link>'
        )
        joints.append(
            f'<joint name="{side}_wheel_joint" type="continuous"><parent link="base"/>'
            f'<child link="{side}_wheel"/><origin xyz="0 {_fmt(sign * spec.track / 2)} 0"/>'
            f'<axis xyz="0 1 0"/><limit effort="{_fmt(spec.wheel_torque)}" velocity="100"/>'
            f'<dynamics damping="0" friction="0"/></joint>'
        )
    rc = spec.caster_radius
    cxx = 0.4 * spec.caster_mass * rc * rc
    reach = spec.radius - rc - 0.03
    for side, sign in (("front", 1.0), ("back", -1.0)):
        links.append(
            f'<link name="{side}_caster"><inertial><mass value="{_fmt(spec.caster_mass)}"/>'
            f'<inertia ixx="{_fmt(cxx)}" iyy="{_fmt(cxx)}" izz="{_fmt(cxx)}" ixy="0" ixz="0" '
            f'iyz="0"/></inertial>'
            + _element("sphere", (rc,), (0, 0, 0), "0 0 0", tyre)
            + '<contact><lateral_friction value="0.0"/><rolling_friction value="0.0"/>'
            '<spinning_friction value="0.0"/></contact></link>'
        )
        joints.append(
            f'<joint name="{side}_caster_joint" type="fixed"><parent link="base"/>'
            f'<child link="{side}_caster"/>'
            f'<origin xyz="{_fmt(sign * reach)} 0 {_fmt(rc - r_w)}"/></joint>'
        )
    return (
        f'<?xml version="1.0"?>\n<robot name="{spec.name}">\n'
        + "\n".join(links)
        + "\n"
        + "\n".join(joints)
        + "\n</robot>\n"
    )


class GroundTruthError(RuntimeError):
    """The simulator's ground truth was read where only sensors may be (a behaviour)."""


class Robot:
    """A differential-drive robot living in a :class:`sim.world.World`.

    Created by :meth:`sim.world.World.add_robot`. Behaviours use :meth:`command`,
    :attr:`odometry`, :attr:`bumper`, :attr:`camera` and :meth:`log`; tests and reports may
    read :meth:`true_pose`.

    Attributes
    ----------
    name : str
        Body name in the world.
    spec : RobotSpec
    start : tuple of float
        The pose it was placed at ``(x, y, theta)`` [m, m, rad].
    odometry : Odometry
    bumper : Bumper
    camera : Camera or None
    """

    def __init__(
        self,
        name: str,
        spec: RobotSpec,
        start: tuple[float, float, float],
        noise: OdometryNoise,
        log: Callable[..., None],
    ) -> None:
        self.name = name
        self.spec = spec
        self.start = start
        self.noise = noise
        self._log = log
        self._client: BulletClient | None = None
        self._wheels: list[int] = []
        self._target = (0.0, 0.0)
        self.odometry = Odometry(
            spec.wheel_radius, spec.track, start, noise, np.random.default_rng(0)
        )
        self.bumper = Bumper(exclude=("floor", name))
        self._bump_exclude = tuple(self.bumper.exclude)
        self.camera: Camera | None = None
        self._truth_locked = False
        self._truth_depth = 0

    # -- world side (called by World) --------------------------------------------------------

    def _build(
        self,
        client: BulletClient,
        rng: np.random.Generator,
        floor: FloorPaint | None = None,
        *,
        render: Callable[..., Any] | None = None,
        camera_noise: CameraValues | None = None,
        camera_rng: np.random.Generator | None = None,
    ) -> None:
        """Create the body at :attr:`start` in ``client`` and reset the sensors (``render``:
        the world's lit renderer; ``camera_noise`` and ``camera_rng``: the camera's
        imperfections and their random stream)."""
        self._client = client
        x, y, th = self.start
        client.load_urdf_text(self.name, urdf(self.spec), (x, y, self.spec.wheel_radius + 1e-4), th)
        joints = client.joints(self.name)
        self._wheels = [joints["left_wheel_joint"], joints["right_wheel_joint"]]
        self._target = (0.0, 0.0)
        client.drive_joints(self.name, self._wheels, (0.0, 0.0), self.spec.wheel_torque)
        self.odometry = Odometry(
            self.spec.wheel_radius, self.spec.track, self.start, self.noise, rng
        )
        left, right = client.joint_positions(self.name, self._wheels)
        self.odometry.reset(self.start, (left, right))
        self.bumper.reset()
        if self.spec.camera is not None:
            self.camera = Camera(
                self.spec.camera,
                lambda: client.pose(self.name),
                self.spec.wheel_radius,
                render if render is not None else client.render,
                floor,
                camera_noise,
                camera_rng,
            )

    def _sense_contacts(self, now: float) -> None:
        """Update the bumper from the base link's contacts of the last physics step."""
        assert self._client is not None
        other = self._client.touching(self.name, -1, self._bump_exclude, self.bumper.threshold)
        if self.bumper.update(other, now):
            self._log(self.name, "bumper", by=self.bumper.last_contact)

    def _sense_wheels(self) -> None:
        assert self._client is not None
        left, right = self._client.joint_positions(self.name, self._wheels)
        self.odometry.update(left, right)

    # -- behaviour side ----------------------------------------------------------------------

    def command(self, v: float, omega: float) -> None:
        """Drive at forward speed ``v`` [m/s] and turn rate ``omega`` [rad/s] (clipped)."""
        assert self._client is not None, "robot is not in a world"
        s = self.spec
        v = max(-s.max_speed, min(s.max_speed, float(v)))
        omega = max(-s.max_turn_rate, min(s.max_turn_rate, float(omega)))
        if (v, omega) == self._target:
            return
        self._target = (v, omega)
        half = 0.5 * s.track * omega
        rates = ((v - half) / s.wheel_radius, (v + half) / s.wheel_radius)
        self._client.drive_joints(self.name, self._wheels, rates, s.wheel_torque)

    def stop(self) -> None:
        """Command zero speed (the motors brake)."""
        self.command(0.0, 0.0)

    @property
    def commanded(self) -> tuple[float, float]:
        """The last command ``(v, omega)`` [m/s, rad/s]."""
        return self._target

    def log(self, kind: str, **data: object) -> None:
        """Record an event ``kind`` at the current simulated time in the world's timeline."""
        self._log(self.name, kind, **data)

    # -- ground truth (tests and reports only) -----------------------------------------------

    # -- ground truth (recorders and reports only) --------------------------------------------

    def lock_ground_truth(self, locked: bool = True) -> None:
        """With ``locked``, reading the ground truth raises :class:`GroundTruthError` except
        inside :meth:`ground_truth`: the scenario runner locks every robot, so a behaviour
        that peeks at where a robot really is fails loudly instead of passing its tests."""
        self._truth_locked = bool(locked)

    @contextlib.contextmanager
    def ground_truth(self) -> Iterator[None]:
        """Let the code inside read the ground truth (recorders, reports, tests)."""
        self._truth_depth += 1
        try:
            yield
        finally:
            self._truth_depth -= 1

    def _check_truth(self) -> None:
        if self._truth_locked and self._truth_depth == 0:
            raise GroundTruthError(
                f"{self.name}'s true pose was read outside a ground-truth recorder: behaviours "
                "perceive only through odometry, bumper, camera and map"
            )

    def true_pose(self) -> tuple[float, float, float]:
        """The simulator's true planar pose ``(x, y, theta)`` [m, m, rad]; NOT for behaviours."""
        assert self._client is not None
        self._check_truth()
        return self._client.pose2d(self.name)

    def true_pose3d(self) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
        """True base position [m] and quaternion; NOT for behaviours."""
        assert self._client is not None
        self._check_truth()
        return self._client.pose(self.name)

    def true_speed(self) -> float:
        """True horizontal speed of the base [m/s]; NOT for behaviours."""
        assert self._client is not None
        self._check_truth()
        (vx, vy, _), _ = self._client.velocity(self.name)
        return math.hypot(vx, vy)
