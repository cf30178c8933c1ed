"""Benchmark: growth of the exact regions with the map's size, plotted to docs/img/growth.png.

For random maps of about 100 to 100,000 obstacle vertices (visplan.testing.scattered_scene:
convex obstacles scattered at constant density over a room that grows with their number, a
0.6 m square target at the centre), times on a freshly built environment each time (the
per-environment indices are part of the time, the environment's own construction is not):

* complete visibility of the target (paper 3.1);
* partial visibility of the target (3.2.1);
* EDR, discrete (5.1, exact): a 0.3 m square robot footprint with its reference point at the
  centre (goal) or 0.3 m north of it (failure).

Prints the median of three runs, wall and CPU time (one run from 30,000 vertices on, to keep
the benchmark within a few minutes), and the growth exponent between 1,000 and 10,000 and
between 10,000 and 100,000 vertices, then draws the CPU times on log-log axes with lines of
slope 1 for reference.

Run: ``python benchmarks/bench_growth.py [--out docs/img/growth.png]`` (a few minutes).
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from shapely.geometry import Polygon

import visplan
from visplan.atomic import save_figure
from visplan.testing import scattered_scene

SIZES = (100, 300, 1000, 3000, 10_000, 30_000, 100_000)
SQUARE = Polygon([[-0.15, -0.15], [0.15, -0.15], [0.15, 0.15], [-0.15, 0.15]])


def cold(boundary, obstacles, fn, repeat: int) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    """Median wall time and median CPU time of this process [s] of ``fn`` on fresh maps."""
    wall, cpu = [], []
    for _ in range(repeat):
        env = visplan.Environment(boundary, obstacles)
        _ = env.free_space
        t0, c0 = time.perf_counter(), time.process_time()
        fn(env)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return statistics.median(wall), statistics.median(cpu)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", default=str(Path(__file__).resolve().parents[1] / "docs/img/growth.png")
    )
    args = parser.parse_args()
    rows: dict[str, list[tuple[int, float]]] = {"complete": [], "partial": [], "EDR (discrete)": []}
    print("wall time [s] (CPU time of this process [s]); the plot shows CPU time, which the")
    print("other processes on a shared machine disturb less than the wall clock")
    print(f"{'vertices':>9} {'complete':>17} {'partial':>17} {'EDR':>17}")
    for n in SIZES:
        boundary, obstacles, target = scattered_scene(n, seed=n)
        c = target.centroid
        goal, failure = (c.x, c.y), (c.x, c.y + 0.3)
        n_v = visplan.Environment(boundary, obstacles).n_vertices
        rep = 3 if n < 30_000 else 1
        t_c = cold(boundary, obstacles, lambda e, k=target: visplan.complete_visibility(e, k), rep)
        t_p = cold(boundary, obstacles, lambda e, k=target: visplan.partial_visibility(e, k), rep)
        t_e = cold(
            boundary,
            obstacles,
            lambda e, gg=goal, hh=failure: visplan.edr_placements(e, SQUARE, gg, hh),
            rep,
        )
        for key, t in zip(rows, (t_c, t_p, t_e), strict=True):
            rows[key].append((n_v, t[1]))
        cells = " ".join(f"{w:8.3f} ({c:6.3f})" for w, c in (t_c, t_p, t_e))
        print(f"{n_v:9d} {cells}", flush=True)

    def exponent(series: list[tuple[int, float]], a: int, b: int) -> float:
        (na, ta), (nb, tb) = series[a], series[b]
        return math.log(tb / ta) / math.log(nb / na)

    i1k, i10k, i100k = SIZES.index(1000), SIZES.index(10_000), SIZES.index(100_000)
    for key, series in rows.items():
        print(
            f"growth exponent (CPU) {key}: 1k -> 10k {exponent(series, i1k, i10k):.2f}, "
            f"10k -> 100k {exponent(series, i10k, i100k):.2f}"
        )

    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=120)
    for key, marker in zip(rows, ("o", "s", "^"), strict=True):
        xs = [n for n, _ in rows[key]]
        ys = [t for _, t in rows[key]]
        ax.loglog(xs, ys, marker=marker, label=key)
    x0, x1 = rows["partial"][0][0], rows["partial"][-1][0]
    for key in rows:
        n0, t0 = rows[key][0]
        ax.loglog([x0, x1], [t0 * x0 / n0, t0 * x1 / n0], ":", color="0.6", lw=0.8)
    ax.set_xlabel("obstacle vertices")
    ax.set_ylabel("CPU time [s] (fresh environment)")
    ax.set_title("Exact regions: time against map size (dotted: slope 1)")
    ax.grid(True, which="both", lw=0.3)
    ax.legend()
    fig.tight_layout()
    out = Path(args.out)
    save_figure(fig, out)
    plt.close(fig)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
