"""benchmarks/bench_worst_case.py runs and reports consistently (a short run; the figures are
the benchmark's, docs/generated-c.md): the setup lines, the empty region beside the step, the
interrupted samples counted and the step's quantiles without them never above those with them;
with passes, every pass a repeat of the first and the minima's quantiles never above the first
pass's (each minimum is at most its first time, so every order statistic is too)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from robots import ROOT

QUANTILES = ("p50", "p90", "p99", "p99.9", "p99.99", "max")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the driver uses Linux scheduling calls")
@pytest.mark.parametrize("passes", [1, 3])
def test_short_run_reports_consistently(tmp_path: Path, passes: int) -> None:
    out = tmp_path / "wc.json"
    proc = subprocess.run([sys.executable, "benchmarks/bench_worst_case.py", "--steps", "20000", "--warmup", "1000",
                           "--robots", "pneumatic_leg", "--no-fifo", "--core", "0", "--passes", str(passes),
                           "--json", str(out)],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    body = json.loads(out.read_text())
    rows = {r["what"]: r for r in body["rows"]}
    assert set(rows) == {"empty", "step", "step_clean"} | ({"empty_min", "step_min"} if passes > 1 else set())
    for r in rows.values():
        values = [r[q] for q in QUANTILES]
        assert values == sorted(values) and values[0] > 0
    (run,) = body["runs"]
    assert run["sched"].startswith("SCHED_OTHER") and run["affinity"] == "0" and run["mlock"].split()[0] in ("yes", "no")
    assert 0 <= run["interrupted_empty"] <= 20000 and 0 <= run["interrupted_step"] <= 20000
    clean, step = rows["step_clean"], rows["step"]
    assert all(clean[q] <= step[q] for q in QUANTILES)
    if run["interrupted_step"] == 0:
        assert clean == {**step, "what": "step_clean"}
    else:  # what was set apart is above median + threshold, and the clean maximum is not
        assert step["max"] > step["p50"] + run["threshold_ns"] >= clean["max"] - 1e-6
    assert "interrupted" in proc.stdout and "isolation:" in proc.stdout
    if passes > 1:
        assert run["pass_mismatch"] == 0
        for first, least in (("step", "step_min"), ("empty", "empty_min")):
            assert all(rows[least][q] <= rows[first][q] + 1e-6 for q in QUANTILES)
        # 20,000 steps: the minima at or above their p99.99 are at least the top 2 (ties add more)
        assert sum(run["top_min"].values()) >= 2
