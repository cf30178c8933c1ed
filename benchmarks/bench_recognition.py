"""Recognition over a matrix of conditions: false matches, detections, misses and latency.

Runs the footprint rule with the sensing-aware planner (what ``visplan run`` ships) over every
condition of :func:`sim.trials.matrix` (four starts: both lab starts, the office's side room,
the seminar room; LILY arriving before TOMMY watches or while it does; nobody else, people in
any clothes, or copies of LILY; a clean, a moderately and a strongly noisy camera) with
``--seeds`` seeds each, and beside it, as the baseline, the paper's own rule (translation-only
match at the planned distance, the paper's viewpoint) over the same conditions with
``--paper-seeds`` seeds. Every run is judged by ground truth (:mod:`sim.trials`).

Prints a table per factor (start, arrival, distractors, noise) for both rules, the ratio of
their false-match rates, and writes ``docs/img/recognition.png`` and ``recognition.json`` (into
``--out``). Usage::

    python benchmarks/bench_recognition.py --seeds 5 --paper-seeds 1 --workers 2

The default (5 and 1 seeds: 360 + 72 runs) takes about an hour on two cores.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from sim.trials import Trial, matrix, run_trials, tabulate
from visplan.atomic import save_figure, write_text

FACTORS = ("start", "arrival", "distractors", "noise")
ROOT = Path(__file__).resolve().parents[1]


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.2f}"
    return str(v)


def print_table(title: str, trials: list[Trial]) -> None:
    print(f"\n{title}")
    cols = [
        "runs",
        "false_matches",
        "detections",
        "misses",
        "lily_not_in_position",
        "median_latency_s",
        "p95_latency_s",
    ]
    head = ["condition", "runs", "false", "detected", "missed", "not in pos.", "median s", "p95 s"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for factor in FACTORS:
        rows = tabulate(trials, by=factor)[:-1]
        for r in rows:
            print(f"| {factor}: {r['condition']} | " + " | ".join(_fmt(r[c]) for c in cols) + " |")
    r = tabulate(trials)[-1]
    print("| **all** | " + " | ".join(_fmt(r[c]) for c in cols) + " |")


def picture(ours: list[Trial], paper: list[Trial], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [3, 1.3]})
    ax = axes[0]
    groups = []
    for factor in FACTORS:
        for name, trials in (("footprint", ours), ("paper", paper)):
            for r in tabulate(trials, by=factor)[:-1]:
                groups.append((f"{r['condition']}\n{name}", r))
    x = range(len(groups))
    runs = [max(1, g[1]["runs"]) for g in groups]
    det = [g[1]["detections"] / n for g, n in zip(groups, runs, strict=True)]
    false = [g[1]["false_matches"] / n for g, n in zip(groups, runs, strict=True)]
    miss = [g[1]["misses"] / n for g, n in zip(groups, runs, strict=True)]
    ax.bar(x, det, color="#31a354", label="LILY detected in the goal")
    ax.bar(x, false, bottom=det, color="#e31a1c", label="false match")
    ax.bar(
        x,
        miss,
        bottom=[a + b for a, b in zip(det, false, strict=True)],
        color="#fdae6b",
        label="missed",
    )
    ax.set_xticks(list(x), [g[0] for g in groups], rotation=90, fontsize=6)
    ax.set_ylabel("fraction of runs")
    ax.set_title("Outcome by condition: footprint rule (ours) and the paper's rule", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    ax2 = axes[1]
    lat = [t.latency for t in ours if t.detected and t.latency is not None]
    ax2.hist(lat, bins=20, color="#3182bd")
    ax2.set_xlabel("latency after LILY is in position and watched [s]")
    ax2.set_ylabel("runs")
    ax2.set_title(f"footprint rule, {len(lat)} detections", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], allow_abbrev=False)
    ap.add_argument("--seeds", type=int, default=5, help="seeds per condition, our rule")
    ap.add_argument("--paper-seeds", type=int, default=1, help="seeds per condition, paper's")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="bench-recognition", help="folder for the reports")
    ap.add_argument("--picture", default=str(ROOT / "docs" / "img" / "recognition.png"))
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    conditions = matrix()
    t0 = time.perf_counter()
    ours = list(
        run_trials(
            [(c, s) for c in conditions for s in range(args.seeds)],
            workers=args.workers,
            folder=out,
        )
    )
    t1 = time.perf_counter()
    paper = list(
        run_trials(
            [(c, s) for c in conditions for s in range(args.paper_seeds)],
            workers=args.workers,
            folder=out,
            rule="paper",
        )
    )
    t2 = time.perf_counter()
    print_table(f"Footprint rule, sensing-aware viewpoints: {len(ours)} runs", ours)
    print_table(f"Baseline, the paper's rule from the paper's viewpoint: {len(paper)} runs", paper)
    a, b = tabulate(ours)[-1], tabulate(paper)[-1]
    rate_ours = a["false_matches"] / max(1, a["runs"])
    rate_paper = b["false_matches"] / max(1, b["runs"])
    print(
        f"\nfalse-match rate: ours {rate_ours:.3f} ({a['false_matches']}/{a['runs']}), paper's "
        f"{rate_paper:.3f} ({b['false_matches']}/{b['runs']})"
    )
    wall_ours = (t1 - t0) / max(1, len(ours))
    wall_paper = (t2 - t1) / max(1, len(paper))
    print(
        f"wall time per run: ours {wall_ours:.1f} s, paper's {wall_paper:.1f} s "
        f"(ratio {wall_ours / max(wall_paper, 1e-9):.2f}; {args.workers} workers, a shared "
        "machine: times are noisy)"
    )
    picture(ours, paper, Path(args.picture))
    doc = {
        "ours": [t.__dict__ | {"condition": t.condition.__dict__} for t in ours],
        "paper": [t.__dict__ | {"condition": t.condition.__dict__} for t in paper],
    }
    write_text(out / "recognition.json", json.dumps(doc, indent=1, default=str))
    print(f"picture -> {args.picture}; runs -> {out / 'recognition.json'}")


if __name__ == "__main__":
    main()
