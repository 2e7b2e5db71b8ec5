#!/usr/bin/env python3
"""Worst-case step time beside the median (issue 23 item 3, docs/verification.md).

For the leg and the pneumatic UR5 (the checked-in folders generated/<robot>/; `--robots` for
others), drivers/worst_case.c times each of `--steps` (default 10^6) calls of <robot>_step one by
one on fresh pseudo-random inputs (mostly moderate, one in 16 saturating, one in 64 with a NaN),
with the time-stamp counter (x86) serialised by lfence, pinned to one core (`taskset -c CORE`,
default the last). Reported in ns: p50, p90, p99, p99.9, p99.99 and max of the step, and the same
of an empty timed region (the timer's cost, included in every step figure); the target is
p99.99 <= 2 x median. On a loaded machine the tail is the scheduler's, not the code's: the
script prints `uptime` with the numbers.

Usage:  python benchmarks/bench_worst_case.py [--steps 1000000] [--robots NAME ...] [--core N] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from _bench import REPO, compile_driver, machine_info

from smcgen import naming  # noqa: E402  (after _bench: this checkout's smcgen)
from smcgen.emit.context import CORE_CFLAGS  # noqa: E402

QUANTILES = ("p50", "p90", "p99", "p99.9", "p99.99", "max")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--robots", nargs="*", default=["pneumatic_leg", "ur5_pneumatic"])
    ap.add_argument("--core", type=int, default=(os.cpu_count() or 1) - 1)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_worst-"))
    load = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    pin = ["taskset", "-c", str(args.core)] if shutil.which("taskset") else []
    print(f"machine load: {load}; pinned: {' '.join(pin) or 'no (taskset missing)'}")
    print(f"{'robot':16s} {'what':6s} " + " ".join(f"{q:>9s}" for q in QUANTILES) + "  [ns]   p99.99/p50")
    rows = []
    for name in args.robots:
        folder = REPO / naming.GENERATED / name
        exe = compile_driver("worst_case.c", folder, name, tmp / f"wc_{name}", CORE_CFLAGS.split(),
                             sources=[folder / naming.files(name).source])
        out = subprocess.run([*pin, str(exe), str(args.steps)], capture_output=True, text=True, check=True).stdout
        lines = dict(line.split(" ", 1) for line in out.splitlines())
        per_ns = float(lines["ticks_per_ns"])
        for what in ("empty", "step"):
            ns = [int(v) / per_ns for v in lines[what].split()]
            row = {"robot": name, "what": what, **dict(zip(QUANTILES, ns)), "ratio_p9999_p50": ns[4] / ns[0]}
            rows.append(row)
            print(f"{name:16s} {what:6s} " + " ".join(f"{v:9.1f}" for v in ns) + f"  {ns[4] / ns[0]:8.2f}")
    if args.json:
        args.json.write_text(json.dumps({"machine": machine_info(), "load": load, "steps": args.steps,
                                         "rows": rows}, indent=2))


if __name__ == "__main__":
    main()
