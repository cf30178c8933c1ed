"""Benchmark of whole scenario runs (``visplan run``; paper section 6) against their floor.

For each of the lab's two starts and three seeds, prints the run's wall time, simulated time,
real-time factor, frames grabbed and the vision loop's cost per frame; and beside it the
**floor**: the same world (the same scene, TOMMY and LILY, the same camera and its noise)
stepped for the same simulated time with nothing but the physics, and the same number of
frames rendered. Two ratios: run / floor, with the report's ``timing.wall_s`` (from the start
of the run to its report, before its files are drawn), and the whole call / floor, with
``map.png``, the frames and ``report.json`` written: what the run adds to the simulator itself
(planning, behaviours, the footprint search, recorders, the report and the map). Wall times on a
shared machine are noisy: the ratios, measured in the same process one after the other, are the
figures to read.

Run: ``python benchmarks/bench_run.py`` (a few minutes).
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

from sim.calibration import camera_spec, target_model
from sim.robots import LILY, TOMMY
from sim.runner import run_scenario
from sim.world import World
from visplan.conditions import draw_conditions
from visplan.scenario import load_scenario


def floor(name: str, seed: int, sim_s: float, frames: int) -> float:
    """Wall time [s] of the bare simulator for the same simulated time and frames."""
    sc = load_scenario(name)
    c = draw_conditions(sc, seed)
    cam = camera_spec(sc)
    t0 = time.perf_counter()
    with World(sc.scene, seed=seed, lighting=c.lighting) as w:
        tommy = w.add_robot(TOMMY.with_camera(cam), c.tommy_start, camera_noise=c.camera)
        w.add_robot(LILY, c.lily_start or (12.0, 6.0, 3.14159))
        steps = round(sim_s / w.time_step)
        every = max(1, steps // max(frames, 1))
        grabbed = 0
        for i in range(steps):
            w.step()
            if i % every == 0 and grabbed < frames:
                assert tommy.camera is not None
                tommy.camera.capture()
                grabbed += 1
    return time.perf_counter() - t0


def main() -> None:
    target_model(camera_spec(load_scenario("lab_west")), 4.0)  # calibrated once, as a warm run
    ratios, wholes = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("lab_west", "lab_east"):
            for seed in (0, 1, 2):
                t0 = time.perf_counter()
                report = run_scenario(load_scenario(name), Path(tmp) / f"{name}-{seed}", seed=seed)
                whole = time.perf_counter() - t0  # with the map, the frames and the report
                t = report.timing
                frames = int(t["frames"])
                base = floor(name, seed, t["sim_s"], frames)
                ratio = t["wall_s"] / base
                ratios.append(ratio)
                wholes.append(whole / base)
                print(
                    f"{name:9s} seed {seed}  {report.outcome:12s} wall {t['wall_s']:6.2f} s  "
                    f"sim {t['sim_s']:6.1f} s  ({t['real_time_factor']:5.1f}x real time)  "
                    f"frames {frames:4d}  watch {1e3 * t['vision_s'] / max(frames, 1):5.1f} "
                    f"ms/frame  floor {base:6.2f} s  run/floor {ratio:4.2f}  with files "
                    f"{whole:5.2f} s, {whole / base:4.2f}x"
                )
    print(
        f"\nrun / floor: median {statistics.median(ratios):.2f}, range "
        f"{min(ratios):.2f}-{max(ratios):.2f}; with the files written (map.png, frames, "
        f"report.json): median {statistics.median(wholes):.2f}, range {min(wholes):.2f}-"
        f"{max(wholes):.2f} (goal: at most 1.3)"
    )


if __name__ == "__main__":
    main()
