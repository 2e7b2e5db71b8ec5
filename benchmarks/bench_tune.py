#!/usr/bin/env python3
"""Benchmark `smcgen tune` on the leg (case A1 at ±20 %, studies/tune/leg_a1_20.yaml).

Target (issue 14): tuning the leg with 200 samples per evaluation in <= 120 s on a 2-core machine.

Runs smcgen.tune.tune in this process under cProfile (the controller built beforehand, outside the
timing, as every later run reuses it): the search (until the target success rate is reached with
a 20 % margin on the error bound, or the --budget), then the validation campaign (1,000 fresh
samples, before and after). Reports the search time, the evaluations per second, the share of
the search's wall time inside the campaigns and inside smcgen.sim.simulate_batch (the compiled
batch simulator, C loop plus its argument set-up), and the validation's time, beside the machine's
load average (the machine is shared: the figures move with it).

Usage:  python benchmarks/bench_tune.py [--budget 300] [--samples 200] [--seed 0] [--json out.json]
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import sys
import tempfile
import time
from pathlib import Path

import _bench
from _bench import REPO

sys.path.insert(0, str(REPO))

ROBOT = REPO / "studies" / "tune" / "leg_a1_20.yaml"
TARGET_S = 120.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--budget", default="300", help="search budget (seconds or NNNe evaluations)")
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--validate", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path, default=None)
    opts = ap.parse_args()

    from smcgen.pipeline import build
    from smcgen.tune import Budget, tune

    with tempfile.TemporaryDirectory() as tmp:
        folder = build(ROBOT, out=Path(tmp) / "controller")
        load0 = os.getloadavg()
        prof = cProfile.Profile()
        start = time.perf_counter()
        prof.enable()
        out = tune(ROBOT, tmp, samples=opts.samples, budget=Budget.parse(opts.budget), seed=opts.seed,
                   validation_samples=opts.validate, controller=folder)
        prof.disable()
        total = time.perf_counter() - start
        load1 = os.getloadavg()
    stats = pstats.Stats(prof)
    batch_s = sum(v[3] for k, v in stats.stats.items() if k[2] == "simulate_batch")
    s = out.search
    rep = out.report
    validation_s = total - s.elapsed
    figures = {
        "machine": _bench.machine_info(), "load_average_before": load0, "load_average_after": load1,
        "samples": opts.samples, "search_s": s.elapsed, "evaluations": s.evaluations, "rejected": s.rejected,
        "evaluations_per_s": s.evaluations / s.elapsed, "stop": s.stop,
        "share_in_campaigns": s.sim_seconds / total, "share_in_simulate_batch": batch_s / total,
        "validation_s": validation_s, "total_s": total,
        "search_success": s.best.success_rate, "search_worst": s.best.worst,
        "validation_success_before": None if rep is None else rep.before.campaign.success_rate,
        "validation_success_after": None if rep is None else rep.after.campaign.success_rate,
        "gains": {k: v.tolist() for k, v in s.best_values.items()},
    }
    print(f"smcgen tune, {ROBOT.relative_to(REPO)}, {opts.samples} samples per evaluation, {os.cpu_count()} cores, "
          f"load {load0[0]:.1f} -> {load1[0]:.1f}")
    print(f"  search: {s.evaluations} evaluations ({s.rejected} rejected) in {s.elapsed:.1f} s = "
          f"{figures['evaluations_per_s']:.2f} evaluations/s; stopped: {s.stop}")
    print(f"  time in the campaigns {100 * figures['share_in_campaigns']:.0f} %, in simulate_batch "
          f"{100 * figures['share_in_simulate_batch']:.0f} % (of search + validation)")
    if rep is not None:
        print(f"  validation ({opts.validate} new samples) {validation_s:.1f} s: success "
              f"{100 * rep.before.campaign.success_rate:.1f} % -> {100 * rep.after.campaign.success_rate:.1f} %")
    print("  search " + _bench.verdict(s.elapsed, TARGET_S, "s"))
    if opts.json:
        opts.json.write_text(json.dumps(figures, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
