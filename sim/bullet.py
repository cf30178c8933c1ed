"""The one module of :mod:`sim` that imports pybullet: a client wrapper with bodies by name.

Everything else in ``sim/`` speaks in poses, images and scene objects and goes through
:class:`BulletClient`; the bodies it builds and the contacts it reports are described by the
plain data of :mod:`sim.bodies`. Each instance owns its own physics server, connected with
``p.DIRECT`` (no GUI, the tiny CPU renderer), and passes ``physicsClientId`` on every call, so
that many clients live side by side in one process; :meth:`BulletClient.close` disconnects it (a
client that is never disconnected leaks about 30 MB, as measured on the development machines).

Frames and units: world frame (x east, y north, z up), metres, radians, kilograms, seconds.
Orientations of bodies on the floor are given by a yaw angle about +z; 3-D orientations are
quaternions ``(x, y, z, w)``, as pybullet returns them.

Measured pitfalls handled here:

- ``connect`` prints a line to C-level stdout: it is silenced by redirecting file descriptor 1;
  ``import pybullet`` prints its build time to stderr: silenced the same way.
- Deterministic overlapping pairs are switched on, so that a rebuilt world steps bit for bit
  like the first one.
- Every render argument is passed explicitly (the tiny renderer's ``shadow`` flag is sticky).
- After ``loadURDF`` every revolute joint has a braking motor; :meth:`BulletClient.drive_joints`
  always sets ``VELOCITY_CONTROL`` with an explicit force limit.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import os
import sys
import tempfile
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np

from sim.bodies import RGBA, Contact, Quat, Shape, Vec3, prism_mesh, yaw_quat


def _import_pybullet() -> Any:
    """``import pybullet`` without its "pybullet build time" banner (written by its C code to
    the process's stderr, on every first import), which would end up in every log."""
    with contextlib.suppress(Exception):
        sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        import pybullet

        return pybullet
    finally:
        with contextlib.suppress(Exception):
            ctypes.CDLL(None).fflush(None)
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


p = _import_pybullet()

__all__ = ["BulletClient", "BulletError"]


class BulletError(RuntimeError):
    """A PyBullet call failed (the message names the body and the operation)."""


def _flush_c_stdio() -> None:
    with contextlib.suppress(Exception):
        ctypes.CDLL(None).fflush(None)


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Silence C-level stdout (pybullet prints on connect) without touching Python's streams."""
    fd = 1  # C's stdout, whatever Python's sys.stdout is now
    with contextlib.suppress(Exception):
        sys.stdout.flush()
    saved = os.dup(fd)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
        yield
    finally:
        _flush_c_stdio()  # C stdout is block-buffered when not a terminal
        os.dup2(saved, fd)
        os.close(saved)
        os.close(devnull)


class BulletClient:
    """A PyBullet physics server of its own, with bodies addressed by name.

    Parameters
    ----------
    time_step : float
        Physics time step [s].
    gravity : float
        Gravitational acceleration [m/s^2], along -z.
    solver_iterations : int
        Constraint solver iterations per step (10 keeps wheel tracking within millimetres and
        steps about 1.2 times faster than 20; see benchmarks/bench_sim.py).

    Notes
    -----
    Use as a context manager or call :meth:`close`; both are idempotent.
    """

    def __init__(
        self, *, time_step: float = 1.0 / 240.0, gravity: float = 9.81, solver_iterations: int = 10
    ) -> None:
        with _quiet_stdout():
            cid = p.connect(p.DIRECT)
        if cid < 0:
            raise BulletError("cannot connect to a PyBullet DIRECT server")
        self.client: int = cid
        self.time_step = float(time_step)
        self.gravity = float(gravity)
        self.solver_iterations = int(solver_iterations)
        self.bodies: dict[str, int] = {}
        self._names: dict[int, str] = {}
        self._configure()

    # -- lifecycle ---------------------------------------------------------------------------

    def _configure(self) -> None:
        c = self.client
        p.setGravity(0.0, 0.0, -self.gravity, physicsClientId=c)
        p.setPhysicsEngineParameter(
            fixedTimeStep=self.time_step,
            numSolverIterations=self.solver_iterations,
            numSubSteps=0,
            deterministicOverlappingPairs=1,
            enableConeFriction=0,  # pyramid friction: about 10 % faster, ample for wheels
            physicsClientId=c,
        )

    @property
    def connected(self) -> bool:
        """Whether the server is still connected."""
        return self.client >= 0

    def _cid(self) -> int:
        if self.client < 0:
            raise BulletError("the PyBullet client is closed")
        return self.client

    def reset(self) -> None:
        """Remove every body (``resetSimulation``) and restore gravity and the time step."""
        p.resetSimulation(physicsClientId=self._cid())
        self.bodies.clear()
        self._names.clear()
        self._configure()

    def close(self) -> None:
        """Disconnect the server (idempotent)."""
        if self.client >= 0:
            with contextlib.suppress(p.error):
                p.disconnect(physicsClientId=self.client)
            self.client = -1
            self.bodies.clear()
            self._names.clear()

    def __enter__(self) -> BulletClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` time steps."""
        c = self._cid()
        for _ in range(n):
            p.stepSimulation(physicsClientId=c)

    # -- bodies ------------------------------------------------------------------------------

    def _register(self, name: str, body: int) -> int:
        if body < 0:
            raise BulletError(f"body {name!r}: PyBullet could not create it")
        self.bodies[name] = body
        self._names[body] = name
        return body

    def body(self, name: str) -> int:
        """The unique id of the body called ``name``."""
        try:
            return self.bodies[name]
        except KeyError:
            raise BulletError(f"no body called {name!r}") from None

    def name_of(self, body: int) -> str:
        """The name of a body id (``"?<id>"`` for a body not created through this wrapper)."""
        return self._names.get(body, f"?{body}")

    def _shape(self, s: Shape) -> tuple[int, int]:
        c = self._cid()
        rgba = list(s.rgba)
        if s.kind == "box":
            he = list(s.size)
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=he, physicsClientId=c)
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=he, rgbaColor=rgba, physicsClientId=c)
        elif s.kind == "cylinder":
            r, h = s.size
            col = p.createCollisionShape(p.GEOM_CYLINDER, radius=r, height=h, physicsClientId=c)
            vis = p.createVisualShape(
                p.GEOM_CYLINDER, radius=r, length=h, rgbaColor=rgba, physicsClientId=c
            )
        elif s.kind == "sphere":
            (r,) = s.size
            col = p.createCollisionShape(p.GEOM_SPHERE, radius=r, physicsClientId=c)
            vis = p.createVisualShape(p.GEOM_SPHERE, radius=r, rgbaColor=rgba, physicsClientId=c)
        elif s.kind == "prism":
            z0, z1 = s.size
            verts, idx, norms = prism_mesh(s.footprint, z0, z1)
            hull = [[x, y, z] for x, y in s.footprint for z in (z0, z1)]
            col = p.createCollisionShape(p.GEOM_MESH, vertices=hull, physicsClientId=c)
            vis = p.createVisualShape(
                p.GEOM_MESH,
                vertices=verts,
                indices=idx,
                normals=norms,
                rgbaColor=rgba,
                physicsClientId=c,
            )
        else:
            raise BulletError(f"unknown shape kind {s.kind!r} (box, cylinder, sphere, prism)")
        if col < 0 or vis < 0:
            raise BulletError(f"cannot create a {s.kind} shape of size {s.size}")
        return col, vis

    def add_compound(
        self,
        name: str,
        shapes: Sequence[Shape],
        position: Vec3 = (0.0, 0.0, 0.0),
        yaw: float = 0.0,
        mass: float = 0.0,
        lateral_friction: float | None = None,
    ) -> int:
        """Create a rigid body from one or more shapes (the first is the base).

        Parameters
        ----------
        name : str
            Unique name of the body.
        shapes : sequence of Shape
            Parts in the body frame; parts after the first are fixed links.
        position : tuple of float
            Body origin in the world [m].
        yaw : float
            Rotation about +z [rad].
        mass : float
            Mass of the base [kg]; 0 makes the body static (fixed links weigh nothing then).
        lateral_friction : float, optional
            Coulomb friction coefficient of every part.

        Returns
        -------
        int
            The body id.
        """
        if name in self.bodies:
            raise BulletError(f"a body called {name!r} exists already")
        if not shapes:
            raise BulletError(f"body {name!r}: no shapes")
        c = self._cid()
        made = [self._shape(s) for s in shapes]
        rest = list(zip(shapes[1:], made[1:], strict=True))
        link_mass = 0.0 if mass == 0.0 else 1e-3
        o0 = np.asarray(shapes[0].offset, dtype=float)
        cy, sy = math.cos(yaw), math.sin(yaw)
        o0_world = np.array([cy * o0[0] - sy * o0[1], sy * o0[0] + cy * o0[1], o0[2]])
        body = p.createMultiBody(
            baseMass=mass,
            baseCollisionShapeIndex=made[0][0],
            baseVisualShapeIndex=made[0][1],
            basePosition=list(np.asarray(position, dtype=float) + o0_world),
            baseOrientation=list(yaw_quat(yaw)),
            linkMasses=[link_mass] * len(rest),
            linkCollisionShapeIndices=[m[0] for _, m in rest],
            linkVisualShapeIndices=[m[1] for _, m in rest],
            linkPositions=[list(np.asarray(s.offset) - o0) for s, _ in rest],
            linkOrientations=[[0, 0, 0, 1]] * len(rest),
            linkInertialFramePositions=[[0, 0, 0]] * len(rest),
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * len(rest),
            linkParentIndices=[0] * len(rest),
            linkJointTypes=[p.JOINT_FIXED] * len(rest),
            linkJointAxis=[[0, 0, 1]] * len(rest),
            physicsClientId=c,
        )
        self._register(name, body)
        if lateral_friction is not None:
            for link in range(-1, len(rest)):
                p.changeDynamics(body, link, lateralFriction=lateral_friction, physicsClientId=c)
        return body

    def add_static_prism(
        self,
        name: str,
        footprint: Sequence[tuple[float, float]],
        z0: float,
        z1: float,
        rgba: RGBA,
        *,
        lateral_friction: float = 0.5,
    ) -> int:
        """A static body: a convex footprint [m] extruded from z0 to z1 (a convex mesh).

        Drawn without its bottom face (it stands on the floor). Prefer boxes where the piece is
        a rectangle: PyBullet keeps some memory of every mesh after its client is gone.
        """
        if name in self.bodies:
            raise BulletError(f"a body called {name!r} exists already")
        c = self._cid()
        hull = [[float(x), float(y), z] for x, y in footprint for z in (z0, z1)]
        col = p.createCollisionShape(p.GEOM_MESH, vertices=hull, physicsClientId=c)
        verts, idx, norms = prism_mesh(footprint, z0, z1, bottom=False)
        vis = p.createVisualShape(
            p.GEOM_MESH,
            vertices=verts,
            indices=idx,
            normals=norms,
            rgbaColor=list(rgba),
            physicsClientId=c,
        )
        if col < 0 or vis < 0:
            raise BulletError(f"body {name!r}: cannot create its shapes")
        body = p.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=col,
            baseVisualShapeIndex=vis,
            basePosition=[0, 0, 0],
            physicsClientId=c,
        )
        self._register(name, body)
        p.changeDynamics(body, -1, lateralFriction=lateral_friction, physicsClientId=c)
        return body

    def load_urdf_text(
        self,
        name: str,
        urdf: str,
        position: Vec3,
        yaw: float = 0.0,
        *,
        merge_fixed_links: bool = True,
    ) -> int:
        """Create a body from URDF text (written to a temporary file, loaded and deleted).

        Inertias are taken from the file (``URDF_USE_INERTIA_FROM_FILE``). With
        ``merge_fixed_links`` (the default), links on fixed joints are merged into their parent
        (fewer bodies for the multibody solver: about 1.4 times faster stepping).
        """
        if name in self.bodies:
            raise BulletError(f"a body called {name!r} exists already")
        c = self._cid()
        fd, path = tempfile.mkstemp(suffix=".urdf", prefix="visplan-")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(urdf)
            flags = p.URDF_USE_INERTIA_FROM_FILE
            if merge_fixed_links:
                flags |= p.URDF_MERGE_FIXED_LINKS
            try:
                with _quiet_stdout():  # merging prints a line per link
                    body = p.loadURDF(
                        path,
                        basePosition=list(position),
                        baseOrientation=list(yaw_quat(yaw)),
                        flags=flags,
                        physicsClientId=c,
                    )
            except p.error as exc:
                raise BulletError(f"body {name!r}: PyBullet rejected the URDF ({exc})") from None
        finally:
            with contextlib.suppress(OSError):
                os.unlink(path)
        return self._register(name, body)

    def remove(self, name: str) -> None:
        """Remove a body."""
        body = self.body(name)
        p.removeBody(body, physicsClientId=self._cid())
        del self.bodies[name]
        del self._names[body]

    def set_friction(
        self,
        name: str,
        link: int,
        *,
        lateral: float,
        rolling: float = 0.0,
        spinning: float = 0.0,
    ) -> None:
        """Set the friction coefficients of one link (-1 is the base)."""
        p.changeDynamics(
            self.body(name),
            link,
            lateralFriction=lateral,
            rollingFriction=rolling,
            spinningFriction=spinning,
            physicsClientId=self._cid(),
        )

    # -- state -------------------------------------------------------------------------------

    def pose(self, name: str) -> tuple[Vec3, Quat]:
        """Position [m] and orientation (quaternion x, y, z, w) of a body's base frame."""
        pos, quat = p.getBasePositionAndOrientation(self.body(name), physicsClientId=self._cid())
        return tuple(pos), tuple(quat)

    def pose2d(self, name: str) -> tuple[float, float, float]:
        """``(x, y, yaw)`` of a body's base frame [m, m, rad]."""
        (x, y, _), (qx, qy, qz, qw) = self.pose(name)
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        return x, y, yaw

    def velocity(self, name: str) -> tuple[Vec3, Vec3]:
        """Linear [m/s] and angular [rad/s] velocity of a body's base, world frame."""
        lin, ang = p.getBaseVelocity(self.body(name), physicsClientId=self._cid())
        return tuple(lin), tuple(ang)

    def reset_pose(self, name: str, position: Sequence[float], yaw: float) -> None:
        """Teleport a body (and zero its velocity): for kinematic bodies and set-up only."""
        c = self._cid()
        body = self.body(name)
        p.resetBasePositionAndOrientation(
            body, list(position), list(yaw_quat(yaw)), physicsClientId=c
        )
        p.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=c)

    def set_velocity(
        self, name: str, linear: Sequence[float], angular: Sequence[float] = (0.0, 0.0, 0.0)
    ) -> None:
        """Set a body's base velocity [m/s, rad/s] (world frame): to push something."""
        p.resetBaseVelocity(
            self.body(name), list(linear), list(angular), physicsClientId=self._cid()
        )

    def joints(self, name: str) -> dict[str, int]:
        """Joint name -> joint index of a body."""
        c = self._cid()
        body = self.body(name)
        out: dict[str, int] = {}
        for j in range(p.getNumJoints(body, physicsClientId=c)):
            info = p.getJointInfo(body, j, physicsClientId=c)
            out[info[1].decode()] = j
        return out

    def links(self, name: str) -> dict[str, int]:
        """Link name -> link index of a body (the base is not listed; it is -1)."""
        c = self._cid()
        body = self.body(name)
        out: dict[str, int] = {}
        for j in range(p.getNumJoints(body, physicsClientId=c)):
            info = p.getJointInfo(body, j, physicsClientId=c)
            out[info[12].decode()] = j
        return out

    def joint_positions(self, name: str, joints: Sequence[int]) -> list[float]:
        """Joint angles [rad] of the given joints."""
        states = p.getJointStates(self.body(name), list(joints), physicsClientId=self._cid())
        return [s[0] for s in states]

    def drive_joints(
        self, name: str, joints: Sequence[int], velocities: Sequence[float], max_force: float
    ) -> None:
        """Velocity-control joints to target rates [rad/s] with a force (torque) limit [N m]."""
        p.setJointMotorControlArray(
            self.body(name),
            list(joints),
            p.VELOCITY_CONTROL,
            targetVelocities=list(velocities),
            forces=[max_force] * len(joints),
            physicsClientId=self._cid(),
        )

    def mass(self, name: str, link: int = -1) -> float:
        """Mass of one link [kg]."""
        return float(p.getDynamicsInfo(self.body(name), link, physicsClientId=self._cid())[0])

    def num_links(self, name: str) -> int:
        """Number of links besides the base."""
        return int(p.getNumJoints(self.body(name), physicsClientId=self._cid()))

    # -- contacts ----------------------------------------------------------------------------

    def contacts(self, name: str, link: int | None = None) -> list[Contact]:
        """Contact points of a body from the last step (optionally of one of its links)."""
        c = self._cid()
        body = self.body(name)
        if link is None:
            pts = p.getContactPoints(bodyA=body, physicsClientId=c)
        else:
            pts = p.getContactPoints(bodyA=body, linkIndexA=link, physicsClientId=c)
        return [Contact(self.name_of(q[2]), q[3], q[4], float(q[8]), tuple(q[5])) for q in pts]

    def touching(
        self, name: str, link: int = -1, exclude: Sequence[str] = (), threshold: float = 1e-3
    ) -> str | None:
        """The first body that one link of ``name`` touches in the last step, or None.

        A contact counts when its distance is at most ``threshold`` [m]; bodies named in
        ``exclude`` (the floor, say) are ignored. The fast path of a bump sensor.
        """
        c = self._cid()
        skip = {self.bodies[n] for n in exclude if n in self.bodies}
        for q in p.getContactPoints(bodyA=self.body(name), linkIndexA=link, physicsClientId=c):
            if q[8] <= threshold and q[2] not in skip:
                return self.name_of(q[2])
        return None

    def closest_distance(
        self, a: str, b: str, max_distance: float = 1.0, link_a: int = -1
    ) -> float:
        """Smallest signed distance between two bodies [m] (``inf`` beyond ``max_distance``)."""
        pts = p.getClosestPoints(
            self.body(a),
            self.body(b),
            max_distance,
            linkIndexA=link_a,
            physicsClientId=self._cid(),
        )
        return min((float(q[8]) for q in pts), default=math.inf)

    # -- rendering ---------------------------------------------------------------------------

    def render(
        self,
        width: int,
        height: int,
        view: Sequence[float],
        projection: Sequence[float],
        *,
        light_direction: Vec3 = (0.4, -0.3, 1.0),
        light_colour: Vec3 = (1.0, 1.0, 1.0),
        light_distance: float = 10.0,
        ambient: float = 0.6,
        diffuse: float = 0.4,
        specular: float = 0.0,
        depth: bool = False,
    ) -> Any:
        """An RGB image from the tiny CPU renderer (and its depth buffer if ``depth``).

        Parameters
        ----------
        width, height : int
            Image size [px].
        view, projection : sequence of 16 float
            Column-major OpenGL view and projection matrices.
        light_direction, light_colour, light_distance, ambient, diffuse, specular
            Lighting, always passed explicitly; shadows are always off.

        depth : bool
            Also return the depth buffer.

        Returns
        -------
        numpy.ndarray or (numpy.ndarray, numpy.ndarray)
            ``(height, width, 3)`` uint8, row 0 at the top of the image; with ``depth``, also
            the ``(height, width)`` float32 OpenGL depth buffer (the empty background is the
            largest value, just below 1).
        """
        out: Any = p.getCameraImage(
            int(width),
            int(height),
            viewMatrix=list(view),
            projectionMatrix=list(projection),
            lightDirection=list(light_direction),
            lightColor=list(light_colour),
            lightDistance=float(light_distance),
            shadow=0,
            lightAmbientCoeff=float(ambient),
            lightDiffuseCoeff=float(diffuse),
            lightSpecularCoeff=float(specular),
            renderer=p.ER_TINY_RENDERER,
            flags=p.ER_NO_SEGMENTATION_MASK,
            physicsClientId=self._cid(),
        )
        rgba = np.asarray(out[2], dtype=np.uint8).reshape(int(height), int(width), 4)
        rgb = np.ascontiguousarray(rgba[:, :, :3])
        if depth:
            return rgb, np.asarray(out[3], dtype=np.float32).reshape(int(height), int(width))
        return rgb

    def set_colour(self, name: str, rgba: RGBA, link: int = -1) -> None:
        """Change the colour of a body's visual shape (alpha 0: not drawn at all)."""
        p.changeVisualShape(
            self.body(name), link, rgbaColor=list(rgba), physicsClientId=self._cid()
        )
