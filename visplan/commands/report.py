"""``visplan report DIR``: print a finished run's summary again, from its ``report.json``.

``DIR`` is a run's output folder (``visplan run ... -o DIR``; ``report.json`` inside it) or the
report file itself. Its fields: docs/architecture.md (``sim.runner.RunReport``). A sweep's
folder (``summary.json``) prints one line per run instead. Nothing is recomputed and the
simulator is not loaded. Exit code 0 when the run met its scenario's expectation (every run,
for a sweep), 1 when not, 2 for a folder without a report or a file that is not one.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

__all__ = ["MAX_REPORT_BYTES", "SHOWN_EVENTS", "format_report", "register", "run"]

#: Timeline entries worth a line on the terminal (the report has them all).
SHOWN_EVENTS = frozenset(
    {
        "planned",
        "arrived",
        "drive-bumped",
        "drive-replanned",
        "watching",
        "match",
        "not-detected",
        "centring",
        "approach-straight",
        "approach-path",
        "approach-bumped",
        "unexpected-bump",
        "approach-failed",
        "guarded-move",
        "guarded-move-ended",
        "entering",
        "in-doorway",
        "bumped",
        "left",
        "failed",
    }
)

#: The largest ``report.json`` or ``summary.json`` read [bytes] (a long run's tracks are a few MB).
MAX_REPORT_BYTES = 64 * 1024 * 1024


def register(sub: Any) -> None:
    """Add the ``report`` subcommand to the subparsers ``sub``."""
    p = sub.add_parser(
        "report",
        help="print a finished run's summary again from its report.json",
        description=(
            "Print the summary of a finished 'visplan run' again (timeline, placement, "
            "detection, timing, outcome) from DIR/report.json, or one line per run of a sweep "
            "from DIR/summary.json. Angles are printed in degrees (the file holds radians)."
        ),
    )
    p.add_argument("folder", metavar="DIR", help="a run's output folder, or its report.json")
    p.add_argument("--all-events", action="store_true", help="print every timeline entry")
    p.set_defaults(func=run)


def _read(path: Path, source: str) -> Any:
    from visplan.errors import SceneError

    try:
        size = path.stat().st_size
        if not path.is_file():
            raise SceneError(f"{source}: not a regular file")
        if size > MAX_REPORT_BYTES:
            raise SceneError(
                f"{source}: {size} bytes, more than the limit of {MAX_REPORT_BYTES} bytes"
            )
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"{source}: cannot read the file ({exc})") from None
    except (json.JSONDecodeError, RecursionError) as exc:
        raise SceneError(f"{source}: not valid JSON ({str(exc)[:80]})") from None


def _dict(doc: Any, key: str) -> dict[str, Any]:
    value = doc.get(key) if isinstance(doc, dict) else None
    return value if isinstance(value, dict) else {}


def _items(doc: Any, key: str) -> list[Any]:
    value = doc.get(key) if isinstance(doc, dict) else None
    return value if isinstance(value, list) else []


def _num(value: Any, fmt: str, scale: float = 1.0) -> str:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return "-"
    if fmt.endswith("d"):
        return format(int(value), fmt) if float(value).is_integer() else "-"
    return format(value * scale, fmt)


def _event_line(e: Any) -> str:
    from visplan.text import brief

    if not isinstance(e, dict):
        return f"  {brief(e)}"
    extra = {k: v for k, v in e.items() if k not in ("t", "robot", "kind")}
    tail = " ".join(
        f"{k}={brief(v, 40) if not isinstance(v, str) else v[:60]}" for k, v in extra.items()
    )
    robot = str(e.get("robot", ""))[:10]
    kind = str(e.get("kind", ""))[:30]
    return f"  {_num(e.get('t'), '8.2f')} s  {robot:<6} {kind:<19} {tail}".rstrip()


def format_report(doc: dict[str, Any], *, all_events: bool = False) -> list[str]:
    """The lines ``visplan run`` prints for a run, rebuilt from its report (a dict).

    Angles come out in degrees; a missing or malformed field prints as ``-``.

    Examples
    --------
    >>> doc = {"scenario": "lab-west", "seed": 3, "outcome": "unreachable",
    ...        "reason": "start-enclosed", "expectation": {"met": False, "failures": ["outcome"]}}
    >>> format_report(doc)[-1]
    'outcome    unreachable (start-enclosed): NOT as expected: outcome'
    """
    lines = [f"{str(doc.get('scenario', '?'))[:80]} (seed {_num(doc.get('seed'), 'd')})"]
    for e in _items(doc, "events"):
        if all_events or (isinstance(e, dict) and e.get("kind") in SHOWN_EVENTS):
            lines.append(_event_line(e))
    p = doc.get("placement")
    motion = _dict(doc, "motion")
    if isinstance(p, dict):
        lines.append(
            f"placement  ({_num(p.get('x'), '.2f')}, {_num(p.get('y'), '.2f')}, "
            f"{_num(p.get('theta'), '.1f', 180.0 / math.pi)} deg), "
            f"{_num(p.get('distance_to_goal'), '.2f')} m from the goal; motion "
            f"{str(motion.get('planner', '-'))[:20]}, {_num(motion.get('length'), '.2f')} m"
        )
        for c in _items(p, "constraints"):
            if not isinstance(c, dict) or c.get("removed_m2") is None:
                continue
            lines.append(
                f"  {str(c.get('name', '?'))[:40]}: removed {_num(c.get('removed_m2'), '.2f')} "
                f"m^2, {_num(c.get('area_m2'), '.2f')} m^2 left"
            )
    d = _dict(doc, "detection")
    if isinstance(d.get("time"), (int, float)):
        lat = d.get("latency")
        lat_text = (
            ""
            if not isinstance(lat, (int, float))
            else f", {_num(lat, '.2f')} s after LILY was in position and watched"
        )
        lines.append(
            f"detection  at {_num(d.get('time'), '.2f')} s{lat_text}, false matches "
            f"{_num(d.get('false_matches'), 'd')}"
        )
        acc = _dict(d, "accepted")
        pos = acc.get("position")
        if isinstance(pos, list) and len(pos) == 2:
            lines.append(
                f"  LILY at ({_num(pos[0], '.2f')}, {_num(pos[1], '.2f')}) on the floor, "
                f"{_num(acc.get('depth_m'), '.2f')} m ahead; every fitting floor point within "
                f"{_num(acc.get('extent_m'), '.2f')} m of it lies in the goal; "
                f"confirmed over {len(_items(acc, 'confirmed_by'))} frames"
            )
    for w in _items(doc, "warnings"):
        lines.append(f"warning    {str(w)[:200]}")
    t = _dict(doc, "timing")
    if t:
        rtf = t.get("real_time_factor")
        lines.append(
            f"timing     {_num(t.get('sim_s'), '.1f')} s simulated in "
            f"{_num(t.get('wall_s'), '.1f')} s"
            + (f" ({_num(rtf, '.0f')}x real time)" if isinstance(rtf, (int, float)) else "")
        )
    exp = _dict(doc, "expectation")
    failures = _items(exp, "failures")
    verdict = (
        "as expected"
        if exp.get("met") is True
        else "NOT as expected: " + "; ".join(str(f)[:200] for f in failures)
    )
    reason = str(doc.get("reason") or "")[:200]
    why = f" ({reason})" if reason else ""
    lines.append(f"outcome    {str(doc.get('outcome', '?'))[:20]}{why}: {verdict}")
    return lines


def _sweep_lines(doc: dict[str, Any]) -> tuple[list[str], bool]:
    runs = [r for r in _items(doc, "runs") if isinstance(r, dict)]
    lines = []
    for r in runs:
        met = "met" if r.get("expected_met") is True else "NOT met"
        reason = str(r.get("reason") or "")[:120]
        lines.append(
            f"{str(r.get('scenario', '?'))[:40]:<20} seed {_num(r.get('seed'), 'd'):>4}  "
            f"{str(r.get('outcome', '?'))[:20]:<12} {met}" + (f" ({reason})" if reason else "")
        )
    n_met = sum(1 for r in runs if r.get("expected_met") is True)
    lines.append(f"{n_met}/{len(runs)} runs as expected")
    return lines, bool(runs) and n_met == len(runs)


def run(args: argparse.Namespace) -> int:
    """Print the report found in ``args.folder``; 0 when its expectation was met."""
    from visplan.errors import SceneError
    from visplan.text import printable

    given = Path(args.folder)
    shown = printable(str(given))
    if given.is_dir():
        report, summary = given / "report.json", given / "summary.json"
        if report.is_file():
            path = report
        elif summary.is_file():
            path = summary
        else:
            raise SceneError(
                f"{shown}: no report.json (a run's folder) or summary.json (a sweep's) in it"
            )
    elif given.is_file():
        path = given
    else:
        raise SceneError(f"{shown}: no such folder or file")
    source = printable(str(path))
    doc = _read(path, source)
    if not isinstance(doc, dict):
        raise SceneError(f"{source}: not a run report (expected a JSON object)")
    if "runs" in doc and "outcome" not in doc:
        lines, met = _sweep_lines(doc)
    elif "outcome" in doc:
        lines = format_report(doc, all_events=args.all_events)
        exp = doc.get("expectation")
        met = isinstance(exp, dict) and exp.get("met") is True
        lines[0] += f" <- {path.parent}"
    else:
        raise SceneError(f"{source}: not a run report (no 'outcome') nor a sweep summary")
    for line in lines:
        print(printable(line))
    return 0 if met else 1
