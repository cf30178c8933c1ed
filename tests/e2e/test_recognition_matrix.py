"""The recognition claim over a matrix of conditions (CI's share of bench_recognition.py).

Both lab starts, the office's side room and the seminar room; LILY arriving before TOMMY
watches and while it does; nobody else, people in any clothes (one in LILY's own), or copies
of LILY in the corridor and beside the goal; a moderately noisy camera; two seeds each: 48
runs. Judged by ground truth (sim.trials): no false match, and LILY seen every time she came
to rest in the goal while TOMMY watched. The paper's own rule is shown failing on the hard case
in tests/e2e/test_scenarios.py.
"""

from __future__ import annotations

import pytest

from sim.trials import matrix, run_trials, tabulate

pytestmark = pytest.mark.slow


def test_no_false_match_and_no_missed_lily_over_48_runs(tmp_path):
    conditions = matrix(noises=("moderate",))
    jobs = [(c, s) for c in conditions for s in (0, 1)]
    assert len(jobs) >= 40
    trials = list(run_trials(jobs, workers=2, folder=tmp_path))
    rows = tabulate(trials)
    total = rows[-1]
    bad = [(t.condition.label, t.seed, t.outcome, t.reason) for t in trials if t.false_match]
    assert total["false_matches"] == 0, bad
    missed = [(t.condition.label, t.seed, t.reason) for t in trials if t.missed]
    assert total["misses"] == 0, missed
    # LILY came to rest in the goal, or was seen there, in every run: nothing was lost on the
    # way (a drive that failed, a viewpoint not found).
    lost = [(t.condition.label, t.seed, t.outcome, t.reason) for t in trials if not t.in_position]
    assert not lost, lost
    assert total["detections"] == len(jobs)
    assert total["median_latency_s"] is not None and total["median_latency_s"] <= 1.0
