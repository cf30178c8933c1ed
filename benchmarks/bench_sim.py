"""Speed of the PyBullet lab (sim): physics real-time factor and camera frame rates.

Run: ``python benchmarks/bench_sim.py``. Prints, for the lab of scenes/cornell_lab.yaml:

- the real-time factor of the physics with TOMMY and LILY both driving (bare
  ``stepSimulation``), against the same two robots in an empty room of the same size
  (baseline); and of the whole world loop (sensors, odometry, behaviours: TOMMY following a
  path while LILY runs her script). Goal: physics >= 50x real time.
- frames per second of TOMMY's camera at 160x120 and 320x240 in the lab, against 640x480 in
  the lab, 320x240 with the tiny renderer drawing the floor itself (instead of the camera
  painting it in, the default) and 320x240 in the empty room (baselines). Goal: 320x240 >= 40
  frames/s.

Each figure is the best of three repetitions, in wall-clock time and in this process's CPU
time: on a shared machine the wall-clock figures fall with the load of other processes (the
load average is printed); the CPU-time figures show what the code costs.
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sim.follow_path import FollowPath
from sim.lily import lily_script
from sim.robots import LILY, TOMMY
from sim.sensors import Camera, CameraSpec
from sim.world import World
from visplan import load_scene, scene_from_dict

LAB = load_scene("cornell_lab")
EMPTY = scene_from_dict({"name": "empty", "boundary": [[0, 0], [11, 0], [11, 8], [0, 8]]})
REPEATS = 3


def _two_robots(scene, paint_floor: bool = True) -> tuple[World, object, object]:  # type: ignore[no-untyped-def]
    w = World(scene, seed=0, paint_floor=paint_floor)
    tommy = w.add_robot(TOMMY, (3.5, 6.2, 0.0))
    lily = w.add_robot(LILY, (6.0, 6.9, math.pi))
    return w, tommy, lily


def _circling(scene) -> World:  # type: ignore[no-untyped-def]
    """Both robots driving circles of 0.5 m radius on open floor (no contact but the floor)."""
    w = World(scene, seed=0)
    w.add_robot(TOMMY, (5.0, 6.2, 0.0)).command(0.3, 0.6)
    w.add_robot(LILY, (7.5, 5.0, math.pi / 2)).command(0.25, 0.5)
    return w


def _best(samples: list[tuple[float, float]]) -> tuple[float, float]:
    """Best wall-clock and best CPU-time figure of the repetitions."""
    return max(w for w, _ in samples), max(c for _, c in samples)


def physics_rtf(scene, steps: int = 4800) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    """Simulated seconds per second (wall, CPU), bare physics, both robots driving."""
    samples = []
    for _ in range(REPEATS):
        w = _circling(scene)
        t0, c0 = time.perf_counter(), time.process_time()
        w.bullet.step(steps)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        # Open floor: nothing but the floor touches them (checked after the timing).
        assert all(w.bullet.touching(n, -1, ("floor",)) is None for n in w.robots)
        sim = steps * w.time_step
        samples.append((sim / wall, sim / max(cpu, 1e-9)))
        w.close()
    return _best(samples)


def world_loop_rtf() -> tuple[float, float]:
    """Real-time factor (wall, CPU) of the full loop: sensors, odometry, two behaviours."""
    samples = []
    for _ in range(REPEATS):
        w = World(LAB, seed=0)
        tommy = w.add_robot(TOMMY, (3.5, 6.2, 0.0))
        lily = w.add_robot(LILY, (12.0, 6.0, math.pi))
        w.spawn(lily_script(LAB, lily))
        follow = FollowPath(tommy, [(6.0, 6.2), (7.5, 6.2), (7.5, 4.0)])
        t0, c0 = time.perf_counter(), time.process_time()
        result = w.run(follow, timeout_s=40)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        assert result.ok, result
        samples.append((result.duration / wall, result.duration / max(cpu, 1e-9)))
        w.close()
    return _best(samples)


def camera_fps(  # type: ignore[no-untyped-def]
    scene, width: int, height: int, frames: int = 40, paint_floor: bool = True
) -> tuple[float, float]:
    """Frames per second (wall, CPU) of TOMMY's camera looking east along the lab."""
    samples = []
    frames = max(8, int(frames * 320 * 240 / (width * height)))
    for _ in range(REPEATS):
        w, _, _ = _two_robots(scene, paint_floor)
        cam = Camera(
            CameraSpec(width, height),
            lambda w=w: w.bullet.pose("tommy"),
            TOMMY.wheel_radius,
            w.bullet.render,
            w.floor_paint,
        )
        cam.capture()
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(frames):
            cam.capture()
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        samples.append((frames / wall, frames / max(cpu, 1e-9)))
        w.close()
    return _best(samples)


def _row(label: str, value: tuple[float, float], unit: str, note: str = "") -> None:
    print(f"  {label:<32}{value[0]:8.1f} {unit:<12}({value[1]:6.1f} per CPU second)  {note}")


def main() -> int:
    t_start = time.perf_counter()
    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    lab = physics_rtf(LAB)
    empty = physics_rtf(EMPTY)
    loop = world_loop_rtf()
    print("physics, TOMMY and LILY driving, 240 Hz steps (best of 3; x real time)")
    _row("lab, bare stepSimulation", lab, "x", "goal >= 50")
    _row("empty room (baseline)", empty, "x", f"lab/empty = {lab[1] / empty[1]:.2f} (CPU)")
    _row("lab, full world loop", loop, "x", f"loop/bare = {loop[1] / lab[1]:.2f} (CPU)")
    fps = {size: camera_fps(LAB, *size) for size in ((160, 120), (320, 240), (640, 480))}
    empty_fps = camera_fps(EMPTY, 320, 240)
    drawn_fps = camera_fps(LAB, 320, 240, paint_floor=False)
    base = fps[(640, 480)]
    print("TOMMY's camera, tiny renderer, in the lab (best of 3; frames/s)")
    _row("160x120", fps[(160, 120)], "frames/s", f"x{fps[(160, 120)][1] / base[1]:.1f} vs 640x480")
    _row(
        "320x240",
        fps[(320, 240)],
        "frames/s",
        f"x{fps[(320, 240)][1] / base[1]:.1f} vs 640x480; goal >= 40",
    )
    _row("640x480 (baseline)", base, "frames/s")
    _row(
        "320x240, floor drawn (baseline)",
        drawn_fps,
        "frames/s",
        f"painted/drawn = {fps[(320, 240)][1] / drawn_fps[1]:.2f}",
    )
    _row(
        "320x240, empty room (baseline)",
        empty_fps,
        "frames/s",
        f"lab/empty = {fps[(320, 240)][1] / empty_fps[1]:.2f}",
    )
    wall_ok = lab[0] >= 50 and fps[(320, 240)][0] >= 40
    cpu_ok = lab[1] >= 50 and fps[(320, 240)][1] >= 40
    print(
        f"goals (wall clock): {'met' if wall_ok else 'NOT met'}; "
        f"per CPU second: {'met' if cpu_ok else 'NOT met'}; "
        f"load average after: {os.getloadavg()[0]:.2f}; "
        f"took {time.perf_counter() - t_start:.0f} s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
