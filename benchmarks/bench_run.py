"""Benchmark of whole scenario runs (``visplan run``; paper section 6).

Prints, measured in this process on this machine:

* for every shipped scenario: the wall time of :func:`sim.runner.run_scenario`, the simulated
  time, the real-time factor (simulated / wall), the frames grabbed and the wall time of the
  vision loop per frame (render + crop + Canny + match);
* baseline 1, the bare simulator: the same lab world with TOMMY and LILY standing, stepped for
  the same simulated time with no behaviour and no camera; the run's overhead over it;
* baseline 2, the matcher over the whole frame instead of the crop (paper 6.4, step 2), on the
  detection frame of lab_east and lab_west: the speed-up the crop gives.

Goal (brief): a lab run well under a minute of wall time; 320 x 240 frames.

Run: ``python benchmarks/bench_run.py`` (about half a minute).
"""

from __future__ import annotations

import json
import statistics
import tempfile
import time
from pathlib import Path

import cv2

from sim.robots import LILY, TOMMY
from sim.runner import calibrate_model, camera_spec, run_scenario
from sim.world import World
from visplan import locate, scale_model
from visplan.scenario import available_scenarios, load_scenario


def _bare_rtf(scenario_name: str, sim_s: float) -> float:
    """Real-time factor of stepping the scenario's world with both robots and nothing else."""
    sc = load_scenario(scenario_name)
    with World(sc.scene, seed=0) as w:
        w.add_robot(TOMMY, sc.tommy_start)
        w.add_robot(LILY, (12.0, 6.0, 3.14159))
        n = int(sim_s / w.time_step)
        t = time.perf_counter()
        w.step(n)
        return n * w.time_step / (time.perf_counter() - t)


def _crop_speedup(name: str, out: Path) -> tuple[float, float, int, int]:
    doc = json.loads((out / "report.json").read_text())
    sc = load_scenario(name)
    frame = cv2.cvtColor(cv2.imread(str(out / "frame-detection-raw.png")), cv2.COLOR_BGR2RGB)
    model = scale_model(
        calibrate_model(camera_spec(sc), sc.vision.model_distance),
        doc["detection"]["model"]["distance"],
    )
    crop = doc["detection"]["crop"]  # the vision loop's own crop of that frame
    kw = {"fraction": sc.vision.fraction, "threshold": sc.vision.threshold}

    def best(fn):  # type: ignore[no-untyped-def]
        ts = []
        for _ in range(15):
            t = time.perf_counter()
            r = fn()
            ts.append(time.perf_counter() - t)
        return statistics.median(ts), r

    t_crop, d_crop = best(lambda: locate(frame, model, expected=crop, **kw))
    t_full, d_full = best(lambda: locate(frame, model, **kw))
    return t_crop, t_full, len(d_crop), len(d_full)


def main() -> None:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        calibrate_model(camera_spec(load_scenario("lab_west")), 4.0)  # warm the cache
        for name in available_scenarios():
            out = Path(tmp) / name
            report = run_scenario(load_scenario(name), out)
            t = report.timing
            frames = max(1, int(t["frames"]))
            rows.append((name, report.outcome, t["wall_s"], t["sim_s"], t["real_time_factor"]))
            print(
                f"{name:18s} {report.outcome:13s} wall {t['wall_s']:6.2f} s  "
                f"sim {t['sim_s']:6.1f} s  real-time factor {t['real_time_factor']:6.1f}  "
                f"frames {t['frames']:4d}  vision {1e3 * t['vision_s'] / frames:5.1f} ms/frame"
            )
        lab = [r for r in rows if r[0] in ("lab_west", "lab_east")]
        bare = _bare_rtf("lab_east", 20.0)
        print(f"\nbaseline 1: bare lab world stepped, real-time factor {bare:.1f}")
        for name, _, _wall, _sim, rtf in lab:
            print(f"  {name}: run {rtf:.1f}x real time, bare stepping {bare / rtf:.2f}x faster")
        print("\nbaseline 2: matcher over the whole 320x240 frame instead of the crop")
        for name in ("lab_east", "lab_west"):
            t_crop, t_full, n_crop, n_full = _crop_speedup(name, Path(tmp) / name)
            print(
                f"  {name}: crop {1e3 * t_crop:.2f} ms ({n_crop} detection), whole frame "
                f"{1e3 * t_full:.2f} ms ({n_full} detections), crop {t_full / t_crop:.1f}x faster"
            )
        worst = max(r[2] for r in rows)
        print(f"\nslowest run {worst:.1f} s of wall time (goal: a lab run well under 60 s)")


if __name__ == "__main__":
    main()
