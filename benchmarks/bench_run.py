"""Benchmark of whole scenario runs (``visplan run``; paper section 6) against their floor.

For each of the lab's two starts and three seeds, prints the run's wall time, simulated time,
real-time factor, frames grabbed and the vision loop's cost per frame; and beside it the
**floor**: the same world (the same scene, TOMMY, and LILY from the time she arrives in the
run, the same camera and its noise) stepped for the same simulated time with nothing but the
physics, and the same number of frames rendered (the watch's and the centring frame). Two
ratios: run / floor, with the report's ``timing.wall_s`` (from the start of the run to its
report, before its files are written), and the whole call / floor, with ``map.png``, the
frames and ``report.json`` written: what the run adds to the simulator itself (planning,
behaviours, the footprint search, recorders, the report and the map). Wall times on a shared
machine are noisy: each case runs a few times, run and floor one after the other, and the
fastest of each is kept.

A third figure checks the floor itself: in the floor the robots stand still, and Bullet may
spend less on bodies at rest. The **replayed floor** steps the same world with the run's own
wheel commands (recorded in a separate run of the same seed) issued at the same physics steps,
LILY placed at the step she arrived: it must end with TOMMY where the run's report says he
ended (checked), and its wall time is the simulator's own share of the run. A fourth, the
ratio of CPU times (the report's ``timing.cpu_s`` against the floor's), grows far less than
the wall times when other jobs share the cores.

Last, **cold processes**: the whole ``visplan run`` command in a fresh interpreter (imports,
LILY's calibration, the run, ``map.png`` and the other files) against a fresh process that
imports only the simulator and runs the floor. The in-process figures above import matplotlib
once for all repetitions; a user's ``visplan run`` pays for it every time.

Run: ``python benchmarks/bench_run.py [REPEAT]`` (three repetitions by default; a few minutes).
"""

from __future__ import annotations

import json
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sim.bullet import BulletClient
from sim.calibration import camera_spec, target_model
from sim.robots import LILY, TOMMY
from sim.world import World
from visplan.conditions import draw_conditions
from visplan.scenario import load_scenario

if TYPE_CHECKING:
    from sim.report import RunReport

# The simulator's floor imports only what stepping and rendering need: a cold floor process
# (``--floor``) must not pay for the planner, the vision or matplotlib.


def floor(name: str, seed: int, sim_s: float, frames: int) -> tuple[float, float]:
    """Wall and CPU time [s] of the bare simulator for the same simulated time and frames.

    The same world as the run's (scene, TOMMY with the camera and its noise, the light); LILY
    appears at the start time the seed drew for her, as in the run (never, if the run has no
    LILY); ``frames`` renders spread over the time. Nothing else: no plan, no behaviour, no
    vision, no recorder.
    """
    sc = load_scenario(name)
    c = draw_conditions(sc, seed)
    cam = camera_spec(sc)
    t0, c0 = time.perf_counter(), time.process_time()
    with World(sc.scene, seed=seed, lighting=c.lighting) as w:
        tommy = w.add_robot(TOMMY.with_camera(cam), c.tommy_start, camera_noise=c.camera)
        lily_at = c.lily_start_time if c.lily_start is not None else None
        steps = round(sim_s / w.time_step)
        every = max(1, steps // max(frames, 1))
        grabbed = 0
        for i in range(steps):
            if lily_at is not None and w.time >= lily_at - 1e-9:
                assert c.lily_start is not None
                w.add_robot(LILY, c.lily_start)
                lily_at = None
            w.step()
            if i % every == 0 and grabbed < frames:
                assert tommy.camera is not None
                tommy.camera.capture()
                grabbed += 1
    return time.perf_counter() - t0, time.process_time() - c0


Command = tuple[int, str, tuple[int, ...], tuple[float, ...], float]


def recorded_commands(name: str, seed: int) -> tuple[list[Command], dict[str, int]]:
    """The wheel commands of one run, as the simulator received them, and when each robot
    appeared: ``(physics step, body, joints, target rates [rad/s], torque limit [N m])`` and
    ``{body: physics step}`` (a run of its own, untimed; a seed replays the same run)."""
    world_of: list[World] = []
    commands: list[Command] = []
    appeared: dict[str, int] = {}
    from sim.runner import run_scenario

    add_robot, drive = World.add_robot, BulletClient.drive_joints

    def spy_add(self: World, spec: Any, pose: Any, **kw: Any) -> Any:
        world_of[:] = [self]
        appeared[kw.get("name") or spec.name] = self.steps
        return add_robot(self, spec, pose, **kw)

    def spy_drive(self: BulletClient, body: str, joints: Any, rates: Any, force: float) -> None:
        commands.append((world_of[0].steps, body, tuple(joints), tuple(rates), float(force)))
        drive(self, body, joints, rates, force)

    World.add_robot = spy_add  # type: ignore[method-assign]
    BulletClient.drive_joints = spy_drive  # type: ignore[method-assign]
    try:
        with tempfile.TemporaryDirectory() as tmp:
            run_scenario(load_scenario(name), tmp, seed=seed)
    finally:
        World.add_robot = add_robot  # type: ignore[method-assign]
        BulletClient.drive_joints = drive  # type: ignore[method-assign]
    return commands, appeared


def replayed_floor(
    name: str,
    seed: int,
    sim_s: float,
    frames: int,
    commands: list[Command],
    appeared: dict[str, int],
) -> tuple[float, tuple[float, float, float]]:
    """Wall time [s] of the bare simulator *moving the robots as the run did*, and TOMMY's
    true pose at the end (to check the replay against the run's report).

    :func:`floor` with the run's wheel commands replayed at their physics steps (and LILY
    placed at the step she appeared): the same contacts, the same motors, the same bodies
    awake, with no behaviour, plan or vision deciding them. Robots at rest cost Bullet less
    than robots driving, so this is the floor of the simulator's own work in this run.
    """
    sc = load_scenario(name)
    c = draw_conditions(sc, seed)
    cam = camera_spec(sc)
    by_step: dict[int, list[Command]] = {}
    for cmd in commands:
        by_step.setdefault(cmd[0], []).append(cmd)
    t0 = time.perf_counter()
    with World(sc.scene, seed=seed, lighting=c.lighting) as w:
        tommy = w.add_robot(TOMMY.with_camera(cam), c.tommy_start, camera_noise=c.camera)
        lily_at = appeared.get(LILY.name) if c.lily_start is not None else None
        steps = round(sim_s / w.time_step)
        every = max(1, steps // max(frames, 1))
        grabbed = 0
        for i in range(steps):
            if lily_at is not None and i >= lily_at:
                assert c.lily_start is not None
                w.add_robot(LILY, c.lily_start)
                lily_at = None
            for _, body, joints, rates, force in by_step.get(i, ()):
                w.bullet.drive_joints(body, joints, rates, force)
            w.step()
            if i % every == 0 and grabbed < frames:
                assert tommy.camera is not None
                tommy.camera.capture()
                grabbed += 1
        wall = time.perf_counter() - t0
        end = tommy.true_pose()
    return wall, end


def renders(report: RunReport) -> int:
    """Frames the run rendered: the watch's, and the one after centring on LILY."""
    return int(report.timing["frames"]) + ("frame-centred.png" in report.files["frames"])


#: The ``visplan`` command installed beside this interpreter (a venv's), else the one on PATH.
_BESIDE = Path(sys.executable).with_name("visplan")
_VISPLAN = str(_BESIDE) if _BESIDE.is_file() else "visplan"


def _children_cpu() -> float:
    """CPU time [s] (user and system) of this process's finished child processes."""
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def cold(name: str, seed: int, out: Path) -> tuple[float, float, float, float, dict[str, Any]]:
    """A whole ``visplan run`` in a fresh process, and its floor in a fresh process.

    Returns the wall and CPU times [s] of the run's process and of the floor's (start to
    exit; CPU: user and system) and the run's report: the
    run's process pays for importing the planner, the vision and matplotlib, calibrating
    LILY's model and writing its files; the floor's for importing the simulator and stepping
    it as :func:`floor` does (the same simulated time and renders as the run).
    """
    t0, c0 = time.perf_counter(), _children_cpu()
    done = subprocess.run(
        [_VISPLAN, "run", name, "--seed", str(seed), "-o", str(out), "--quiet", "--overwrite"],
        check=False,
        capture_output=True,
        text=True,
    )
    run_s, run_cpu = time.perf_counter() - t0, _children_cpu() - c0
    if not (out / "report.json").is_file():
        raise RuntimeError(f"visplan run {name} --seed {seed} wrote no report: {done.stderr}")
    report = json.loads((out / "report.json").read_text())
    frames = int(report["timing"]["frames"]) + ("frame-centred.png" in report["files"]["frames"])
    t0, c0 = time.perf_counter(), _children_cpu()
    subprocess.run(
        [
            sys.executable,
            __file__,
            "--floor",
            name,
            str(seed),
            repr(report["timing"]["sim_s"]),
            str(frames),
        ],
        check=True,
    )
    return run_s, time.perf_counter() - t0, run_cpu, _children_cpu() - c0, report


def main(repeat: int = 3) -> None:
    """Each case ``repeat`` times, the run and its floors one after the other; the fastest of
    each is kept (another job on the machine only ever slows a repetition down)."""
    from sim.runner import run_scenario

    target_model(camera_spec(load_scenario("lab_west")), 4.0)  # calibrated once, as a warm run
    ratios, wholes, replays, cpu_ratios, cpu_wholes = [], [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("lab_west", "lab_east"):
            for seed in (0, 1, 2):
                commands, appeared = recorded_commands(name, seed)
                walls, cpus, whole_s, bases, base_cpus, moving = [], [], [], [], [], []
                whole_cpus = []
                for _ in range(repeat):
                    t0, c0 = time.perf_counter(), time.process_time()
                    report = run_scenario(
                        load_scenario(name), Path(tmp) / f"{name}-{seed}", seed=seed
                    )
                    whole_s.append(time.perf_counter() - t0)  # with the map, frames, report
                    whole_cpus.append(time.process_time() - c0)
                    t = report.timing
                    walls.append(t["wall_s"])
                    cpus.append(t["cpu_s"])
                    base_wall, base_cpu = floor(name, seed, t["sim_s"], renders(report))
                    bases.append(base_wall)
                    base_cpus.append(base_cpu)
                    wall, end = replayed_floor(
                        name, seed, t["sim_s"], renders(report), commands, appeared
                    )
                    moving.append(wall)
                    final = report.truth["tommy_final"]
                    if max(abs(a - b) for a, b in zip(end, final, strict=True)) > 1e-3:
                        raise RuntimeError(f"{name} seed {seed}: the replay ends at {end}")
                wall, whole, base, replay = min(walls), min(whole_s), min(bases), min(moving)
                frames = int(t["frames"])
                ratio = wall / base
                ratios.append(ratio)
                wholes.append(whole / base)
                replays.append(wall / replay)
                cpu_ratios.append(min(cpus) / min(base_cpus))
                cpu_wholes.append(min(whole_cpus) / min(base_cpus))
                print(
                    f"{name:9s} seed {seed}  {report.outcome:9s} wall {wall:5.2f} s  "
                    f"sim {t['sim_s']:5.1f} s ({t['sim_s'] / wall:4.1f}x real time)  "
                    f"frames {frames:3d}  watch {1e3 * t['vision_s'] / max(frames, 1):5.1f} "
                    f"ms/frame  floor {base:5.2f} s  run/floor {ratio:4.2f}  with files "
                    f"{whole:5.2f} s, {whole / base:4.2f}x  replayed floor {replay:5.2f} s, "
                    f"run/it {wall / replay:4.2f}  CPU run/floor {cpu_ratios[-1]:4.2f}, with "
                    f"files {cpu_wholes[-1]:4.2f}",
                    flush=True,
                )
    print(
        f"\nrun / floor (fastest of {repeat} each): median {statistics.median(ratios):.2f}, "
        f"range {min(ratios):.2f}-{max(ratios):.2f}; with the files written (map.png, frames, "
        f"report.json): median {statistics.median(wholes):.2f}, range {min(wholes):.2f}-"
        f"{max(wholes):.2f}; against the floor with the run's motion replayed: median "
        f"{statistics.median(replays):.2f}, range {min(replays):.2f}-{max(replays):.2f}; "
        f"CPU time run / floor: median {statistics.median(cpu_ratios):.2f}, range "
        f"{min(cpu_ratios):.2f}-{max(cpu_ratios):.2f}, with the files: median "
        f"{statistics.median(cpu_wholes):.2f}, range {min(cpu_wholes):.2f}-"
        f"{max(cpu_wholes):.2f} (goal: at most 1.3)"
    )
    print("\ncold processes: `visplan run NAME --seed S` against a fresh floor process")
    colds, cold_cpus = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("lab_west", "lab_east"):
            for seed in (0, 1):
                runs, bases, run_cpus, base_cpus = [], [], [], []
                for _ in range(repeat):
                    run_s, base_s, run_cpu, base_cpu, report_of = cold(
                        name, seed, Path(tmp) / f"{name}-{seed}"
                    )
                    if not runs or run_s < min(runs):
                        rep = report_of  # the fastest run's own times
                    runs.append(run_s)
                    bases.append(base_s)
                    run_cpus.append(run_cpu)
                    base_cpus.append(base_cpu)
                run_s, base_s = min(runs), min(bases)
                colds.append(run_s / base_s)
                cold_cpus.append(min(run_cpus) / min(base_cpus))
                t = rep["timing"]
                print(
                    f"{name:9s} seed {seed}  visplan run {run_s:5.2f} s (of which the run "
                    f"{t['wall_s']:4.2f} s, calibration {t['calibration_s']:4.2f} s)  floor "
                    f"process {base_s:5.2f} s  ratio {run_s / base_s:4.2f}  CPU "
                    f"{min(run_cpus):5.2f} s / {min(base_cpus):5.2f} s, {cold_cpus[-1]:4.2f}",
                    flush=True,
                )
    print(
        f"cold visplan run / cold floor: median {statistics.median(colds):.2f}, range "
        f"{min(colds):.2f}-{max(colds):.2f}; CPU time: median "
        f"{statistics.median(cold_cpus):.2f}, range {min(cold_cpus):.2f}-{max(cold_cpus):.2f}"
    )


if __name__ == "__main__":
    if sys.argv[1:2] == ["--floor"]:
        floor(sys.argv[2], int(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5]))
    else:
        main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
