"""A film of a run (``visplan run --video``): TOMMY's camera beside the map, as the run goes.

:class:`FilmRecorder` is a recorder (it reads the ground truth, for the picture only): every
``period`` of simulated time it grabs what TOMMY's camera sees and draws the map with both
robots, their tracks so far, the people, the goal, TOMMY's viewpoint, the vision loop's crop
and, once there is one, the match and where it put LILY. Each frame carries a caption with the
simulated time and the stage. :meth:`FilmRecorder.write` saves an animated GIF (imageio),
atomically.

The map's background (scene, regions, the plan) is drawn once with matplotlib; the moving
parts are drawn on a copy per frame with OpenCV through the axes' own data-to-pixel transform.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Any

import numpy as np

from sim.behaviour import Behaviour, Status
from sim.report import annotate
from sim.robots import Robot
from sim.world import World
from visplan.atomic import write_bytes
from visplan.placement import ViewingPlan
from visplan.scene import Scene

__all__ = ["FilmRecorder"]

_TOMMY = (8, 81, 156)
_LILY = (212, 160, 23)
_PERSON = (120, 120, 120)
_MATCH = (227, 26, 28)


class _MapCanvas:
    """The scene drawn once; world points to its pixels."""

    def __init__(self, scene: Scene, plan: ViewingPlan | None, height_px: int) -> None:
        # A plain Figure on an Agg canvas, as the map's (visplan.drawing.scene.new_figure): no
        # pyplot to import, no global backend to switch, nothing to close.
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        from visplan.drawing.plan import draw_plan
        from visplan.drawing.scene import draw_scene

        x0, y0, x1, y1 = scene.environment.bounds
        pad = 0.6
        x0, y0, x1, y1 = x0 - pad, y0 - pad, x1 + 2.2 * pad, y1 + pad
        aspect = (x1 - x0) / (y1 - y0)
        dpi = 100
        h_in = height_px / dpi
        fig = Figure(figsize=(max(1.0, aspect * h_in), h_in), dpi=dpi)
        ax = fig.add_axes((0, 0, 1, 1))
        if plan is not None:
            draw_plan(ax, scene, plan, labels=False)
        else:
            draw_scene(ax, scene, labels=False, poses=False, regions=True)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal", adjustable="datalim")
        ax.axis("off")
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        self.background = np.asarray(canvas.buffer_rgba())[:, :, :3].copy()
        self._transform = ax.transData
        self._height = self.background.shape[0]
        self.scale = float(abs(self.px((1.0, 0.0))[0] - self.px((0.0, 0.0))[0]))  # pixels per metre

    def px(self, p: tuple[float, float]) -> tuple[int, int]:
        x, y = self._transform.transform((p[0], p[1]))
        return round(float(x)), round(float(self._height - y))


class FilmRecorder(Behaviour):
    """Records a frame of the film every ``period`` [s] of simulated time.

    Parameters
    ----------
    world : World
    tommy : Robot
        TOMMY (with a camera).
    scene : Scene
    plan : ViewingPlan or None
    lily : callable
        Returns LILY's robot once she is there (None before).
    period : float
        Simulated time between frames [s].
    stage : callable
        Returns the name of the stage the run is in.
    overlay : callable
        Returns ``(crop box or None, match box or None, LILY's estimated floor point or None)``
        for the camera panel and the map.
    """

    name = "film"

    def __init__(
        self,
        world: World,
        tommy: Robot,
        scene: Scene,
        plan: ViewingPlan | None,
        *,
        lily: Any,
        stage: Any,
        overlay: Any,
        period: float = 0.5,
    ) -> None:
        super().__init__(None)
        assert tommy.camera is not None
        self.world = world
        self.tommy = tommy
        self.lily = lily
        self.stage = stage
        self.overlay = overlay
        self.period = float(period)
        cam = tommy.camera.spec
        self.map = _MapCanvas(scene, plan, cam.height)
        self.frames: list[Any] = []
        self.tracks: dict[str, list[tuple[int, int]]] = {"tommy": [], "lily": []}
        self._next = 0.0

    def on_tick(self, now: float) -> Status:
        if now < self._next - 1e-9:
            return Status.RUNNING
        self._next = now + self.period
        self.frames.append(self._frame(now))
        return Status.RUNNING

    def _frame(self, now: float) -> Any:
        import cv2
        from PIL import Image

        assert self.tommy.camera is not None
        camera = self.tommy.camera.capture()
        crop, box, estimate = self.overlay()
        cam = annotate(camera, crop, box)
        world_map = self.map.background.copy()
        s = self.map.scale
        for name, robot in (("tommy", self.tommy), ("lily", self.lily())):
            if robot is None:
                continue
            with robot.ground_truth():  # a recorder: the film shows where they really are
                x, y, th = robot.true_pose()
            colour = _TOMMY if name == "tommy" else _LILY
            track = self.tracks[name]
            track.append(self.map.px((x, y)))
            if len(track) > 1:
                cv2.polylines(world_map, [np.array(track, np.int32)], False, colour, 1)
            c = self.map.px((x, y))
            r = max(2, int(robot.spec.radius * s))
            cv2.circle(world_map, c, r, colour, -1)
            tip = self.map.px(
                (
                    x + 1.6 * robot.spec.radius * math.cos(th),
                    y + 1.6 * robot.spec.radius * math.sin(th),
                )
            )
            cv2.line(world_map, c, tip, (0, 0, 0), 1)
        for person in self.world.people.values():
            px, py, _ = person.true_pose()
            cv2.circle(world_map, self.map.px((px, py)), max(2, int(0.22 * s)), _PERSON, -1)
        if estimate is not None:
            ex, ey = self.map.px(estimate)
            cv2.drawMarker(world_map, (ex, ey), _MATCH, cv2.MARKER_TILTED_CROSS, 9, 2)
        panel = np.concatenate([cam, _fit_height(world_map, cam.shape[0])], axis=1)
        bar = np.full((22, panel.shape[1], 3), 255, np.uint8)
        text = f"t = {now:6.1f} s   {self.stage()}"
        cv2.putText(bar, text, (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
        frame = np.concatenate([bar, panel], axis=0)
        # Kept as a 128-colour image without dithering: a few hundred frames stay a few tens of
        # MB in memory, and flat areas stay flat (a GIF's compression works on runs).
        return Image.fromarray(frame).quantize(
            colors=128, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE
        )

    def write(self, path: str | Path) -> int:
        """Save the film as an animated GIF at ``path`` (atomically); the number of frames."""
        if not self.frames:
            return 0
        buf = io.BytesIO()
        first, *rest = self.frames
        first.save(
            buf,
            format="GIF",
            save_all=True,
            append_images=rest,
            duration=round(1000 * self.period / 2.0),  # twice real time
            loop=0,
            optimize=True,
        )
        write_bytes(path, buf.getvalue())
        return len(self.frames)


def _fit_height(img: np.ndarray, height: int) -> np.ndarray:
    import cv2

    if img.shape[0] == height:
        return img
    w = max(1, round(img.shape[1] * height / img.shape[0]))
    return cv2.resize(img, (w, height), interpolation=cv2.INTER_AREA)
