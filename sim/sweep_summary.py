"""A sweep's summary: one row per run, appended as runs finish, and the files made from them.

The driver holds no run's report: each finished run becomes a row (:func:`summary_row`) that is
appended to ``summary.jsonl`` at once (:class:`Journal`: one JSON object a line, flushed, so a
sweep that dies keeps every row written) and counted (:class:`Tally`). When the sweep ends, or
is stopped, :func:`write_summary` reads the journal back, in the sweep's order (scenarios as
given, then seeds as given), into ``summary.json``, ``summary.csv`` and ``summary.png``, each
written atomically. The driver's memory therefore does not grow with the number of runs but by
a few bytes a run for the final ordering and latencies (paper 6.5 reports latencies typical
over repeated runs: their distribution is the picture).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import IO, Any

from visplan.atomic import save_figure, write_text
from visplan.scenario import OUTCOMES

__all__ = [
    "ALL_OUTCOMES",
    "SUMMARY_FIELDS",
    "Journal",
    "Tally",
    "format_table",
    "prepare_drawing",
    "read_rows",
    "summary_row",
    "write_summary",
]

#: A run's outcomes: the runner's (:data:`visplan.scenario.OUTCOMES`) and ``interrupted`` for a
#: run that a signal cut off.
ALL_OUTCOMES = (*OUTCOMES, "interrupted")

#: The columns of ``summary.csv`` (and the keys of each row of ``summary.json``).
SUMMARY_FIELDS = (
    "scenario",
    "seed",
    "outcome",
    "expected_met",
    "latency",
    "false_matches",
    "planner",
    "path_length",
    "wall_s",
    "sim_s",
    "reason",
    "attempts",
    "retried",
    "kept",
)


def summary_row(
    report: dict[str, Any], *, retries: Sequence[str] = (), kept: bool = False
) -> dict[str, Any]:
    """The summary row of a run's report.

    ``reason`` is the run's reason, else (the run finished but did not meet its scenario's
    expectation) the failed expectations joined by ``"; "``. ``attempts`` counts the run's
    attempts (an attempt is lost when its worker or node dies), ``retried`` says why earlier
    ones were lost, ``kept`` is true for a run kept from an earlier sweep by ``--resume``.
    """
    detection = report.get("detection") or {}
    motion = report.get("motion") or {}
    timing = report.get("timing") or {}
    expectation = report.get("expectation") or {}
    met = bool(expectation.get("met"))
    reason = report.get("reason") or ""
    if not reason and not met:
        reason = "; ".join(str(f) for f in expectation.get("failures") or [])
    return {
        "scenario": report["scenario"],
        "seed": report["seed"],
        "outcome": report["outcome"],
        "expected_met": met,
        "latency": detection.get("latency"),
        "false_matches": detection.get("false_matches"),
        "planner": motion.get("planner"),
        "path_length": motion.get("length"),
        "wall_s": timing.get("wall_s"),
        "sim_s": timing.get("sim_s"),
        "reason": reason,
        "attempts": len(retries) + 1,
        "retried": "; ".join(retries),
        "kept": kept,
    }


class Journal:
    """``summary.jsonl``, opened fresh (truncated), one row appended and flushed per run."""

    def __init__(self, path: Path) -> None:
        from visplan.atomic import OutputError

        self.path = path
        try:
            self._fh: IO[str] | None = path.open("w", encoding="utf-8")
        except OSError as exc:
            raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None

    def append(self, row: dict[str, Any]) -> None:
        """Add ``row`` (flushed to the file before returning)."""
        assert self._fh is not None
        self._fh.write(json.dumps(row) + "\n")
        self._fh.flush()

    def close(self) -> None:
        """Flush to disk and close."""
        if self._fh is not None:
            try:
                self._fh.flush()
                os.fsync(self._fh.fileno())
            finally:
                self._fh.close()
                self._fh = None


class Tally:
    """Outcome counts per scenario as rows arrive (no row kept)."""

    def __init__(self) -> None:
        self.counts: dict[str, dict[str, int]] = {}
        self.runs = 0
        self.met = 0
        self.retried = 0
        self.kept = 0

    def add(self, row: dict[str, Any]) -> None:
        """Count ``row``."""
        c = self.counts.setdefault(row["scenario"], {**{o: 0 for o in ALL_OUTCOMES}, "met": 0})
        c[row["outcome"]] = c.get(row["outcome"], 0) + 1
        c["met"] += int(bool(row["expected_met"]))
        self.runs += 1
        self.met += int(bool(row["expected_met"]))
        self.retried += int(row["attempts"] > 1)
        self.kept += int(bool(row["kept"]))

    def outcomes(self) -> dict[str, int]:
        """Outcome counts over every scenario (for the progress line)."""
        total: dict[str, int] = {}
        for c in self.counts.values():
            for o in ALL_OUTCOMES:
                if c.get(o):
                    total[o] = total.get(o, 0) + c[o]
        return total


def read_rows(
    journal: Path, names: Sequence[str], seeds: Sequence[int]
) -> Iterable[dict[str, Any]]:
    """The journal's rows in sweep order (``names`` then ``seeds`` as given); reads the file
    twice (offsets first, then one row at a time) so the rows are never all in memory."""
    rank_name = {n: i for i, n in enumerate(names)}
    rank_seed = {s: i for i, s in enumerate(seeds)}
    offsets: list[tuple[int, int, int]] = []
    with journal.open("rb") as fh:
        while True:
            at = fh.tell()
            line = fh.readline()
            if not line:
                break
            try:
                row = json.loads(line)
            except ValueError:
                continue  # a line cut short by a crash mid-write
            key = (
                rank_name.get(row.get("scenario"), len(names)),
                rank_seed.get(row.get("seed"), 0),
            )
            offsets.append((*key, at))
    offsets.sort()
    with journal.open("rb") as fh:
        for *_key, at in offsets:
            fh.seek(at)
            yield json.loads(fh.readline())


def write_summary(
    out: Path, journal: Path, header: dict[str, Any], names: Sequence[str], seeds: Sequence[int]
) -> dict[str, str]:
    """``summary.json`` (``header`` plus counts and the rows), ``summary.csv`` and
    ``summary.png`` from the journal; returns their paths.

    Raises
    ------
    OutputError
        A file cannot be written (those written before it stay).
    """
    csv_buf = io.StringIO()
    writer = csv.DictWriter(csv_buf, fieldnames=SUMMARY_FIELDS, lineterminator="\n")
    writer.writeheader()
    rows_json: list[str] = []
    tally = Tally()
    latencies: dict[str, list[float]] = {}
    for row in read_rows(journal, names, seeds):
        tally.add(row)
        writer.writerow({k: "" if row.get(k) is None else row.get(k) for k in SUMMARY_FIELDS})
        rows_json.append(json.dumps(row))
        lat = row.get("latency")
        if isinstance(lat, (int, float)) and math.isfinite(lat):
            latencies.setdefault(row["scenario"], []).append(float(lat))
    doc = {
        **header,
        "runs_done": tally.runs,
        "all_met": tally.met == tally.runs == header.get("runs_planned", tally.runs),
        "counts": tally.counts,
        "median_latency": {n: _median(sorted(v)) for n, v in latencies.items()},
    }
    # The rows one a line, joined as text: no second copy of them all as Python objects.
    head = json.dumps(doc, indent=2)
    assert head.endswith("\n}")
    text = head[:-2] + ',\n  "runs": [\n    ' + ",\n    ".join(rows_json) + "\n  ]\n}\n"
    paths = {
        "summary_json": out / "summary.json",
        "summary_csv": out / "summary.csv",
        "summary_png": out / "summary.png",
    }
    write_text(paths["summary_json"], text)
    write_text(paths["summary_csv"], csv_buf.getvalue())
    _draw(tally.counts, latencies, paths["summary_png"])
    return {k: str(v) for k, v in paths.items()}


def prepare_drawing() -> None:
    """Import what :func:`write_summary` draws with (matplotlib: 0.4 s), ahead of time: a sweep
    calls this once its last runs are handed out, while a worker would otherwise idle, so that
    after the last run only the drawing itself remains."""
    import importlib

    for name in ("matplotlib.backends.backend_agg", "matplotlib.figure", "matplotlib.ticker"):
        importlib.import_module(name)


def _draw(counts: dict[str, dict[str, int]], latencies: dict[str, list[float]], path: Path) -> None:
    """Outcome counts per scenario (stacked bars) and the detection latencies [s]."""
    # A plain Figure on an Agg canvas, not pyplot: the caller's backend is left as it was and
    # nothing stays registered in pyplot's figure manager (the figure goes with its reference).
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    names = list(counts)
    colours = {
        "detected": "#2a9d8f",
        "not_detected": "#e9c46a",
        "unreachable": "#f4a261",
        "error": "#e76f51",
        "interrupted": "#8d99ae",
    }
    fig = Figure(figsize=(10, 4))
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(1, 2)
    bottom = [0] * len(names)
    for outcome in ALL_OUTCOMES:
        heights = [counts[n].get(outcome, 0) for n in names]
        if outcome == "interrupted" and not any(heights):
            continue
        ax1.bar(names, heights, bottom=bottom, label=outcome, color=colours.get(outcome))
        bottom = [b + h for b, h in zip(bottom, heights, strict=True)]
    ax1.set_ylabel("runs")
    ax1.set_ylim(0, 1.3 * max([*bottom, 1]))  # room for the legend
    ax1.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax2.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax1.set_title("outcomes per scenario")
    ax1.legend(fontsize=8, loc="upper center", ncol=3)  # above the bars (ylim 1.3x)
    ax1.tick_params(axis="x", labelrotation=20)
    shown = {n: latencies[n] for n in names if latencies.get(n)}
    if shown:
        ax2.hist(list(shown.values()), bins=12, label=list(shown), stacked=True)
        ax2.legend(fontsize=8)
    else:
        ax2.text(0.5, 0.5, "no detections", ha="center", va="center", transform=ax2.transAxes)
    ax2.set_xlabel("detection latency [s] (the reports' detection.latency)")
    ax2.set_ylabel("runs")
    ax2.set_title("latency distribution")
    fig.tight_layout()
    save_figure(fig, path, dpi=100)


def format_table(counts: dict[str, dict[str, int]], medians: dict[str, float]) -> str:
    """A plain-text table of outcomes per scenario (what ``visplan sweep`` prints)."""
    shown = [o for o in ALL_OUTCOMES if o != "interrupted"]
    if any(c.get("interrupted") for c in counts.values()):
        shown.append("interrupted")
    width = max([len("scenario")] + [len(n) for n in counts])
    head = f"{'scenario':<{width}}  runs  " + "  ".join(f"{o:>12}" for o in shown)
    head += "   met  median latency [s]"
    lines = [head]
    for name, c in counts.items():
        med = medians.get(name)
        text = f"{med:.2f}" if med is not None else "-"
        runs = sum(c.get(o, 0) for o in ALL_OUTCOMES)
        lines.append(
            f"{name:<{width}}  {runs:>4}  "
            + "  ".join(f"{c.get(o, 0):>12}" for o in shown)
            + f"  {c['met']:>4}  {text:>18}"
        )
    return "\n".join(lines)


def _median(values: Sequence[float]) -> float:
    n = len(values)
    mid = n // 2
    return float(values[mid]) if n % 2 else 0.5 * (values[mid - 1] + values[mid])
