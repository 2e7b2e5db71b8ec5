#!/usr/bin/env python3
"""Benchmark `smcgen robustness` on case A1: wall time of a Monte-Carlo campaign, local cores.

Target (issue 7): 1,000 samples of case A1 (4 s of closed loop each, T_s = 1 ms) in <= 60 s.

Measures, each in a fresh subprocess of the real command line:
  1. the whole command  `smcgen robustness examples/pneumatic_leg.yaml --samples N`
     (controller build included), and
  2. the campaign alone (--controller on the folder built by 1: no build).
The runner is what `--runner auto` picks: the generated C batch simulator (smcgen.sim.batch) when
it is available, else the reference integrator (smcgen.sim.simulate, slow). With the python runner
a full 1,000-sample campaign takes on the order of two hours on two cores, so unless --full the
benchmark runs --python-samples samples and extrapolates linearly (and says so).

Usage:  python benchmarks/bench_robustness.py [--samples 1000] [--json out.json] [--full]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import _bench
from _bench import REPO

ROBOT = REPO / "examples" / "pneumatic_leg.yaml"
TARGET_S = 60.0
TARGET_SAMPLES = 1000


def run(args: list[str], env: dict[str, str]) -> tuple[float, dict]:
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "smcgen.cli", *args], capture_output=True, text=True, env=env,
                          cwd=str(REPO))
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(f"smcgen {' '.join(args)} failed ({proc.returncode}): {proc.stderr.strip()}")
    return wall, json.loads(proc.stdout)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=TARGET_SAMPLES)
    ap.add_argument("--runner", choices=["auto", "batch", "vector", "python"], default="auto")
    ap.add_argument("--python-samples", type=int, default=8, help="samples actually run with the python runner")
    ap.add_argument("--full", action="store_true", help="run every sample even with the python runner")
    ap.add_argument("--json", type=Path, default=None, help="write the figures here too")
    opts = ap.parse_args()
    env = _bench.with_repo_path()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "rob"
        base = ["robustness", str(ROBOT), "--out", str(out), "--json", "--no-plots", "--runner", opts.runner]
        # A short probe tells which runner auto picks (and builds the controller once).
        _, probe = run([*base, "--samples", "2"], env)
        runner = probe["runner"]
        n = opts.samples if (runner != "python" or opts.full) else min(opts.samples, opts.python_samples)
        whole, rep = run([*base, "--samples", str(n)], env)
        campaign_only, rep2 = run([*base, "--samples", str(n), "--controller", str(out / "controller")], env)
    assert rep["success_rate"] == rep2["success_rate"]  # same seed, same results
    scale = opts.samples / n
    figures = {
        "machine": _bench.machine_info(),
        "runner": runner, "samples_run": n, "samples_target": opts.samples, "extrapolated": n != opts.samples,
        "wall_command_s": whole, "wall_campaign_s": campaign_only, "campaign_elapsed_s": rep2["elapsed_s"],
        "per_run_ms": 1e3 * rep2["elapsed_s"] / n,
        "projected_command_s": (whole - campaign_only) + campaign_only * scale if n != opts.samples else whole,
        "success_rate": rep["success_rate"],
    }
    print(f"smcgen robustness, case A1, {opts.samples} samples, {runner} runner, {os.cpu_count()} cores")
    print(f"  ran {n} samples: command {whole:.1f} s (build included), campaign alone {campaign_only:.1f} s "
          f"({figures['per_run_ms']:.1f} ms per 4 s run inside the campaign)")
    if n != opts.samples:
        print(f"  extrapolated to {opts.samples} samples: {figures['projected_command_s']:.0f} s")
    print(f"  success rate {100 * rep['success_rate']:.1f} %")
    print("  " + _bench.verdict(figures["projected_command_s"], TARGET_S, "s"))
    if opts.json:
        opts.json.write_text(json.dumps(figures, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
