#!/usr/bin/env python3
"""Benchmark batch simulation and the float build.

  1. Batch       1,000 closed-loop runs of case study A1 (4 s each, T_s = 1 ms, plant masses and
                 actuator J, B, E perturbed +-20 % per run) with smcgen.sim.simulate_batch, on
                 all cores (threads running the C without the GIL) and on one; target <= 30 s.
                 The reference integrator (smcgen.sim.simulate, DOP853) is timed on one run for scale.
  2. Step time   `<robot>_step` of the double and the float build in compiled C (cc -O2,
                 drivers/step_timing.c timing 10^6 steps per repetition over 1024 precomputed random inputs),
                 interleaved so machine noise hits both alike.

Usage:  python benchmarks/bench_batch.py [--runs 1000] [--reps 3] [--json results.json] [--quick]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import _bench
from _bench import REPO, SEED, compile_driver, run, summarize

ROBOT = REPO / "examples" / "pneumatic_leg.yaml"
TARGET_BATCH_S = 30.0  # 1,000 runs of A1, 2 cores


def cpu_seconds() -> float:
    """User + system CPU time of this process (all threads): a load-independent cost."""
    import resource

    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def bench_batch(folder: Path, runs: int, reps: int) -> dict:
    from smcgen.sim import Sine, metrics, simulate_batch
    from smcgen.sim.batch import DEFAULT_SUBSTEPS

    ref = Sine(0.2, np.pi)
    rng = np.random.default_rng(SEED)
    scale = {k: rng.uniform(0.8, 1.2, (runs, 2)) for k in ("mass", "J", "B", "E")}
    out: dict = {"runs": runs, "duration_s": 4.0, "substeps": DEFAULT_SUBSTEPS}
    for threads in (os.cpu_count() or 1, 1):
        times, walls, cpus = [], [], []
        for _ in range(reps):
            start, cpu0 = time.perf_counter(), cpu_seconds()
            res = simulate_batch(folder, ref, 4.0, runs=runs, plant_scale=scale, threads=threads)
            walls.append(time.perf_counter() - start)
            cpus.append(cpu_seconds() - cpu0)
            times.append(res.elapsed)
            assert res.ok.all()
        key = f"threads_{threads}"
        out[key] = {"c_loop_s": summarize(times), "call_s": summarize(walls), "cpu_s": summarize(cpus)}
        out[key]["samples_per_s"] = runs * (len(res.t) - 1) / out[key]["c_loop_s"]["median"]
        worst = metrics(res, after=1.0).max_error.max(axis=0)
        out["worst_max_error_pct"] = [float(100 * w / 0.2) for w in worst]
    return out


def bench_reference_integrator(folder: Path) -> float:
    import smcgen
    from smcgen.sim import Sine, simulate

    robot = smcgen.load(ROBOT)
    ctl = smcgen.load_controller(folder)
    start = time.perf_counter()
    simulate(robot, ctl, Sine(0.2, np.pi), 4.0)
    return time.perf_counter() - start


def bench_step(folders: dict[str, Path], work: Path, reps: int, steps: int) -> dict:
    """ns per step of each build (drivers/step_timing.c), the builds interleaved rep by rep."""
    exes = {prec: compile_driver("step_timing.c", folder, "pneumatic_leg", work / f"timing_{prec}", ["-std=c99", "-O2"])
            for prec, folder in folders.items()}
    samples: dict[str, list[float]] = {p: [] for p in exes}
    for _ in range(reps):  # interleaved
        for prec, exe in exes.items():
            samples[prec].append(float(run([exe, steps, 1]).stdout.split()[0]))
    return {f"{p}_ns": summarize(v) for p, v in samples.items()}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--quick", action="store_true", help="100 runs, 1 rep, shorter step timing")
    args = ap.parse_args()
    if args.quick:
        args.runs, args.reps = 100, 1
    import smcgen

    results: dict = {"machine": _bench.machine_info(), "robot": ROBOT.name}
    with tempfile.TemporaryDirectory(prefix="bench-batch-") as tmp:
        work = Path(tmp)
        folders = {p: smcgen.build(ROBOT, out=work / p / "pneumatic_leg", precision=p) for p in ("double", "float")}
        results["step"] = bench_step(folders, work, reps=9 if not args.quick else 3,
                                     steps=1_000_000 if not args.quick else 200_000)
        results["batch_double"] = bench_batch(folders["double"], args.runs, args.reps)
        results["batch_float"] = bench_batch(folders["float"], args.runs, 1)
        results["reference_integrator_one_run_s"] = bench_reference_integrator(folders["double"])

    st, bd, bf = results["step"], results["batch_double"], results["batch_float"]
    cores = results["machine"]["cpu_count"] or 1
    print(f"machine: {results['machine']['cpu_model']}, {cores} cores, load {results['machine']['loadavg_start'][0]:.2f} "
          "(a load above the core count means other processes share the cores: wall times grow, CPU times not)")
    print(f"C step ({ROBOT.stem}): double {st['double_ns']['median']:.1f} ns, float {st['float_ns']['median']:.1f} ns "
          f"(median of {st['double_ns']['n']}; min {st['double_ns']['min']:.1f} / {st['float_ns']['min']:.1f} ns)")
    for label, b in (("double", bd), ("float", bf)):
        for threads in sorted({cores, 1}, reverse=True):
            r = b[f"threads_{threads}"]
            print(f"batch {label}: {b['runs']} runs x 4 s of A1, {threads} thread(s): "
                  f"{r['c_loop_s']['median']:.2f} s (min {r['c_loop_s']['min']:.2f}, max {r['c_loop_s']['max']:.2f}; "
                  f"{r['samples_per_s'] / 1e6:.2f} M samples/s; CPU time {r['cpu_s']['median']:.2f} s)")
    scaled = bd[f"threads_{cores}"]["c_loop_s"]["median"] * 1000 / bd["runs"]
    verdict = "met" if scaled <= TARGET_BATCH_S else "MISSED"
    print(f"target: 1,000 runs <= {TARGET_BATCH_S:.0f} s -> {scaled:.2f} s ({verdict})")
    one = results["reference_integrator_one_run_s"]
    print(f"reference integrator (DOP853), one run: {one:.2f} s -> batch is "
          f"{one * bd['runs'] / bd[f'threads_{cores}']['c_loop_s']['median']:.0f}x faster per run")
    print(f"worst max|e| over [1, 4] s across the perturbed runs: "
          f"[{bd['worst_max_error_pct'][0]:.3f}, {bd['worst_max_error_pct'][1]:.3f}] % of the amplitude")
    if args.json:
        args.json.write_text(json.dumps(results, indent=2) + "\n")
    return 0 if scaled <= TARGET_BATCH_S else 1


if __name__ == "__main__":
    sys.exit(main())
