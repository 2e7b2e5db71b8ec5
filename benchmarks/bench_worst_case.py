#!/usr/bin/env python3
"""Worst-case step time beside the median (issue 23 item 3, docs/generated-c.md).

For the leg and the pneumatic UR5 (the checked-in folders generated/<robot>/; `--robots` for
others), drivers/worst_case.c times each of `--steps` (default 10^6) calls of <robot>_step one by
one on fresh pseudo-random inputs (mostly moderate, one in 16 saturating, one in 64 with a NaN),
with the time-stamp counter (x86) serialised by lfence. An empty timed region is timed before
every step, in the same run, so the timer's cost and the machine's interruptions are measured
beside the step and under the same conditions.

The driver does what a process can do without root isolation, and says which parts the system
refused: mlockall, pinning to `--core` (default the last), SCHED_FIFO, and `--warmup` untimed
steps. A sample that exceeds its own median by more than `--factor` (default 20) times the empty
region's p99.99 is counted as interrupted (the core was taken away): the counts are printed, and
the step's quantiles both with and without those samples (p99.99 "clean"). Also printed: the
involuntary context switches during the timed loop and `uptime`. Target: p99.99 <= 2 x median.
On a shared machine the raw tail is the scheduler's; docs/generated-c.md says how to run it on an
isolated core.

`--passes P` (default 5) repeats the whole run P times (init, warm-up, the same inputs) and also
reports the quantiles of each step's minimum over the passes (`step_min`). Step k of every pass
has the same input, state and history, so every cost that comes from the code and its data is in
each pass, while an interruption hits one pass of a step and rarely all P: the minima's tail is
the code's own worst case over the 10^6 inputs, the first pass (`step`, `step_clean`) is the
single-sample measurement. The script checks that every pass gave the first pass's commands
(`pass_mismatch` 0) and says which kind of input (moderate, saturating, NaN) the minima at or
above their p99.99 were. Takes well under 60 s with the defaults (two compiles, 2 x 5 x 1.1
million steps).

Usage:  python benchmarks/bench_worst_case.py [--steps 1000000] [--warmup 100000] [--factor 20] [--passes 5]
                                              [--robots NAME ...] [--core N] [--steer] [--json out.json]

`--steer` (root) moves device interrupts, other threads and unbound workqueues off the core for the
run and puts them back afterwards (_steer.py): a run-time approximation of an isolated core.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import tempfile
import time
from contextlib import nullcontext
from pathlib import Path

from _bench import REPO, compile_driver, machine_info
from _steer import Steer

from smcgen import naming  # noqa: E402  (after _bench: this checkout's smcgen)
from smcgen.emit.context import CORE_CFLAGS  # noqa: E402

QUANTILES = ("p50", "p90", "p99", "p99.9", "p99.99", "max")
SETUP = ("mlock", "affinity", "sched")


def parse(out: str) -> dict[str, list[str]]:
    """The driver's `key values...` lines."""
    return {line.split(" ", 1)[0]: line.split(" ", 1)[1].split() for line in out.splitlines() if " " in line}


def row(robot: str, what: str, ticks: list[str], per_ns: float) -> dict[str, float | str]:
    ns = [int(v) / per_ns for v in ticks]
    return {"robot": robot, "what": what, **dict(zip(QUANTILES, ns)), "ratio_p9999_p50": ns[4] / ns[0]}


def _read(path: str) -> str | None:
    try:
        return Path(path).read_text().strip()
    except OSError:
        return None


def isolation(core: int) -> str:
    """What the kernel was told about the cores (isolcpus, nohz_full) and RT throttling."""
    isolated = _read("/sys/devices/system/cpu/isolated")
    nohz = _read("/sys/devices/system/cpu/nohz_full")
    runtime, period = _read("/proc/sys/kernel/sched_rt_runtime_us"), _read("/proc/sys/kernel/sched_rt_period_us")
    throttle = ("unknown" if runtime is None else "off" if runtime in ("-1", period)
                else f"on ({runtime} of {period} us)")
    return (f"isolated cores {isolated or 'none'}, nohz_full {nohz or 'none'} (core {core} is "
            f"{'' if isolated and str(core) in isolated.replace('-', ',').split(',') else 'not '}listed); "
            f"RT throttling {throttle}")


def measure(name: str, exe: Path, args: argparse.Namespace, rows: list, runs: list) -> None:
    """One robot's timed run: its quantile rows and its setup line, printed and appended."""
    out = subprocess.run([str(exe), str(args.steps), str(args.core), str(args.warmup), str(args.factor),
                          "0" if args.no_fifo else "1", str(args.passes)],
                         capture_output=True, text=True, check=True).stdout
    got = parse(out)
    per_ns = float(got["ticks_per_ns"][0])
    for what in ("empty", "step", "step_clean", "empty_min", "step_min"):
        if what in got:
            r = row(name, what, got[what], per_ns)
            rows.append(r)
            print(f"{name:16s} {what:11s} " + " ".join(f"{r[q]:10.1f}" for q in QUANTILES)
                  + f"  {r['ratio_p9999_p50']:9.2f}")
    run = {"robot": name, **{k: " ".join(got.get(k, ["?"])) for k in SETUP},
           "threshold_ns": int(got["threshold"][0]) / per_ns,
           "interrupted_step": int(got["interrupted_step"][0]), "interrupted_empty": int(got["interrupted_empty"][0]),
           "nivcsw": int(got["nivcsw"][0]), "ticks_per_ns": per_ns, "passes": args.passes}
    if args.passes > 1:
        run["pass_mismatch"] = int(got["pass_mismatch"][0])
        run["top_min"] = dict(zip(("moderate", "saturating", "nan"), (int(v) for v in got["top_min"])))
    runs.append(run)
    print(f"{'':16s} setup: mlock {run['mlock']}; affinity {run['affinity']}; sched {run['sched']}; "
          f"{args.warmup} warm-up steps")
    print(f"{'':16s} interrupted (> median + {run['threshold_ns']:.0f} ns, {args.factor:g} x the empty p99.99): "
          f"{run['interrupted_step']} steps and {run['interrupted_empty']} empty regions of {args.steps}; "
          f"{run['nivcsw']} involuntary context switches")
    if args.passes > 1:
        top = run["top_min"]
        print(f"{'':16s} passes: step_min is each step's minimum over {args.passes} passes; {run['pass_mismatch']} "
              f"passes gave other commands than the first; minima at or above their p99.99: {top['moderate']} "
              f"moderate, {top['saturating']} saturating, {top['nan']} NaN steps")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--warmup", type=int, default=100_000, help="untimed steps before the timed ones")
    ap.add_argument("--factor", type=float, default=20.0,
                    help="interrupted: above its median by more than this x the empty region's p99.99")
    ap.add_argument("--passes", type=int, default=5,
                    help="repeats of the whole run; step_min is each step's minimum over them (1: one pass)")
    ap.add_argument("--no-fifo", action="store_true", help="stay SCHED_OTHER (the default asks for SCHED_FIFO)")
    ap.add_argument("--robots", nargs="*", default=["pneumatic_leg", "ur5_pneumatic"])
    ap.add_argument("--core", type=int, default=(os.cpu_count() or 1) - 1)
    ap.add_argument("--steer", action="store_true",
                    help="move interrupts, other threads and unbound workqueues off the core for the run (root)")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    start = time.perf_counter()
    tmp = Path(tempfile.mkdtemp(prefix="bench_worst-"))
    load = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    print(f"machine load: {load}")
    print(f"isolation: {isolation(args.core)}")
    print(f"{'robot':16s} {'what':11s} " + " ".join(f"{q:>10s}" for q in QUANTILES) + "  [ns]  p99.99/p50")
    rows, runs = [], []
    steer = Steer(args.core) if args.steer else None
    exes = {}
    for name in args.robots:
        folder = REPO / naming.GENERATED / name
        exes[name] = compile_driver("worst_case.c", folder, name, tmp / f"wc_{name}", CORE_CFLAGS.split(),
                                    sources=[folder / naming.files(name).source])
    with steer if steer is not None else nullcontext():
        for name in args.robots:
            measure(name, exes[name], args, rows, runs)
    if steer is not None:
        print(steer.summary)
    print(f"total {time.perf_counter() - start:.1f} s")
    if args.json:
        args.json.write_text(json.dumps({"machine": machine_info(), "load": load, "isolation": isolation(args.core),
                                         "steps": args.steps, "steer": steer.summary if steer else None,
                                         "warmup": args.warmup, "factor": args.factor, "rows": rows, "runs": runs},
                                        indent=2))


if __name__ == "__main__":
    main()
