"""Benchmark of viewing-pose planning and disc motion checks (paper 6.2-6.3).

Prints, measured in this process on this machine:

* the disc validity test (:meth:`visplan.motion.DiscChecker.disc_free`, prepared GEOS
  ``dwithin``) against the baseline ``Environment.disc_is_free`` (unprepared distances), in us;
* the exact swept-disc segment test against the baseline of sampling the disc every 1 cm
  along the segment with the same prepared point test, in us, on random 1 to 5 m segments;
* OMPL in the office from the walled side room: the exact swept-disc motion validator (the
  default) against OMPL's discrete motion checking at :func:`visplan.motion.motion_check_step`,
  time, rounds and path length over a few seeds;
* :func:`visplan.plan_viewpoint` end to end (lab from both starts, office from the side room
  and the lobby, warehouse) against the baseline of computing the complete visibility region
  alone, median ms and the ratio (what choosing the pose and the motion adds).

Run: ``python benchmarks/bench_placement.py`` (under a minute).
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import numpy as np

import visplan
from visplan.motion import DiscChecker, motion_check_step, plan_motion


def _median_s(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bench_checks(scene: str) -> None:
    lab = visplan.load_scene(scene).environment
    print(f"{scene}: {lab.n_vertices} vertices")
    check = DiscChecker(lab, 0.2)
    rng = np.random.default_rng(0)
    x0, y0, x1, y1 = lab.bounds
    pts = rng.uniform([x0, y0], [x1, y1], size=(3000, 2))
    t0 = time.perf_counter()
    fast = [check.disc_free(x, y) for x, y in pts]
    t_fast = (time.perf_counter() - t0) / len(pts)
    t0 = time.perf_counter()
    slow = [lab.disc_is_free(x, y, 0.2) for x, y in pts]
    t_slow = (time.perf_counter() - t0) / len(pts)
    agree = np.mean(np.array(fast) == np.array(slow))
    print(
        f"  disc test      DiscChecker {t_fast * 1e6:7.1f} us   baseline Environment.disc_is_free "
        f"{t_slow * 1e6:7.1f} us   speed-up {t_slow / t_fast:5.1f}x   (agree on {agree:.1%})"
    )
    segs = []
    while len(segs) < 400:
        a = rng.uniform([x0, y0], [x1, y1])
        ang = rng.uniform(0, 2 * np.pi)
        b = a + rng.uniform(1.0, 5.0) * np.array([np.cos(ang), np.sin(ang)])
        if check.disc_free(*a):
            segs.append((tuple(a), tuple(b)))
    t0 = time.perf_counter()
    exact = [check.segment_free(a, b) for a, b in segs]
    t_exact = (time.perf_counter() - t0) / len(segs)

    def sampled(a: tuple[float, float], b: tuple[float, float]) -> bool:
        n = max(1, int(np.ceil(np.hypot(b[0] - a[0], b[1] - a[1]) / 0.01)))
        return all(
            check.disc_free(a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]))
            for f in np.linspace(0.0, 1.0, n + 1)
        )

    t0 = time.perf_counter()
    dense = [sampled(a, b) for a, b in segs]
    t_dense = (time.perf_counter() - t0) / len(segs)
    agree = np.mean(np.array(exact) == np.array(dense))
    print(
        f"  segment test   exact swept {t_exact * 1e6:7.1f} us   baseline 1 cm sampling "
        f"{t_dense * 1e6:9.1f} us   speed-up {t_dense / t_exact:5.0f}x   (agree on {agree:.1%})"
    )


def bench_ompl() -> None:
    office = visplan.load_scene("office")
    env = office.environment
    plan = visplan.plan_viewpoint(
        env,
        office.region("printer-bay"),
        office.pose("tommy-side-room"),
        robot_radius=0.25,
        position_uncertainty=0.1,
        use_ompl=False,
    )
    goals = [tuple(c) for c in plan.candidates]
    start = office.pose("tommy-side-room")
    print(
        f"OMPL office    side room -> printer bay, {len(goals)} goal points, discrete step "
        f"{motion_check_step(env, 0.25) * 100:.1f} cm"
    )
    results = {}
    for exact in (True, False):
        times, lengths, rounds = [], [], []
        for seed in range(5):
            t0 = time.perf_counter()
            m = plan_motion(env, start, goals, robot_radius=0.25, seed=seed, exact_motions=exact)
            times.append(time.perf_counter() - t0)
            lengths.append(m.length if m.found else float("nan"))
            rounds.append(m.attempts)
        results[exact] = statistics.median(times)
        name = "exact swept-disc validator" if exact else "baseline discrete checking"
        print(
            f"  {name:28s} median {statistics.median(times) * 1e3:7.1f} ms   "
            f"length {np.nanmedian(lengths):6.2f} m   rounds {sum(rounds)} for 5 seeds"
        )
    print(f"  speed-up of the exact validator {results[False] / results[True]:5.1f}x")


def bench_plans() -> None:
    cases = [
        ("cornell_lab", "doorway", "tommy-west"),
        ("cornell_lab", "doorway", "tommy-east"),
        ("office", "printer-bay", "tommy-side-room"),
        ("office", "printer-bay", "tommy-lobby"),
        ("warehouse", "loading-bay-2", "robot-north"),
        ("warehouse", "aisle-3", "robot-aisle"),
    ]
    print("plan_viewpoint (r = 0.2 m, eps = 0.1 m) against complete_visibility alone")
    for scene_name, goal, start in cases:
        scene = visplan.load_scene(scene_name)
        env, region, pose = scene.environment, scene.region(goal), scene.pose(start)
        t_vis = _median_s(lambda e=env, g=region: visplan.complete_visibility(e, g), 7)
        holder: list[visplan.ViewingPlan] = []

        def run(e=env, g=region, q=pose, out=holder) -> None:  # type: ignore[no-untyped-def]
            out.append(visplan.plan_viewpoint(e, g, q, robot_radius=0.2, position_uncertainty=0.1))

        t_plan = _median_s(run, 5)
        p = holder[-1]
        print(
            f"  {scene_name:12s} {start:16s} {p.planner or p.failure:9s} "
            f"{p.path_length:6.2f} m   plan {t_plan * 1e3:7.1f} ms   visibility alone "
            f"{t_vis * 1e3:6.1f} ms   ratio {t_plan / t_vis:6.1f}"
        )


def main() -> None:
    t0 = time.perf_counter()
    bench_checks("cornell_lab")
    bench_checks("warehouse")
    bench_ompl()
    bench_plans()
    print(f"total {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
