#!/usr/bin/env python3
"""The controller step of the checked-in generated/ folders: a git revision's against this checkout's.

For each robot, `<robot>_step` of generated/<robot>/ as committed at REV (extracted with
`git archive`) and as it is in this checkout are compiled with the same flags into the C driver
drivers/step_timing.c (1024 pseudo-random input sets, the same for both) and timed in interleaved
reps (order rotated, so machine noise hits both alike). Reports the median ns per step of each and
the median of the per-rep ratios (after / before). For changes of the emitted C (e.g. the sincos
kernel, docs/generated-c.md) measured in one run.

With --callgrind N, also the instructions per step of each (callgrind, inclusive of everything the
step calls, libm's functions too, over N steps of the same input sets): a count that the machine's
load does not change.

Usage:  python benchmarks/bench_step_revisions.py --rev REV [--robots ur5_torque pneumatic_leg]
                                                  [--cflags "-std=c99 -O2 -ffp-contract=fast"] [--steps 200000] [--reps 11]
                                                  [--callgrind 2000]
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
from pathlib import Path

import _bench
from _bench import REPO, compile_driver, ratios, run, summarize

DEFAULT_ROBOTS = ("pneumatic_leg", "torque_leg", "hydraulic_arm", "ur5_torque", "ur5_pneumatic", "hyq_stand")
CORE_FLAGS = "-std=c99 -O2 -ffp-contract=fast"  # the generated Makefile's (smcgen/emit/context.py)


def extract(rev: str, robots: list[str], into: Path) -> Path:
    """generated/<robot>/ of each robot as committed at rev, under into/generated/."""
    into.mkdir(parents=True)
    archive = subprocess.run(["git", "-C", str(REPO), "archive", rev, *(f"generated/{r}" for r in robots)],
                             check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    return into / "generated"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rev", required=True, help="the git revision whose generated/ is the baseline")
    ap.add_argument("--robots", nargs="*", default=list(DEFAULT_ROBOTS))
    ap.add_argument("--cflags", default=CORE_FLAGS)
    ap.add_argument("--steps", type=int, default=200000)
    ap.add_argument("--reps", type=int, default=11)
    ap.add_argument("--callgrind", type=int, default=0, metavar="N",
                    help="also count instructions per step under callgrind over N steps (0: not)")
    args = ap.parse_args(argv)
    cflags = args.cflags.split()
    with tempfile.TemporaryDirectory(prefix="bench-step-rev-") as tmp:
        work = Path(tmp)
        before = extract(args.rev, args.robots, work / "before")
        exes = {}
        for robot in args.robots:
            for tag, root in (("before", before), ("after", REPO / "generated")):
                exes[robot, tag] = compile_driver("step_timing.c", root / robot, robot, work / f"{robot}_{tag}", cflags)
        times: dict[tuple[str, str], list[float]] = {k: [] for k in exes}
        keys = list(exes)
        for rep in range(args.reps):
            for key in keys[rep % len(keys):] + keys[:rep % len(keys)]:
                out = run([exes[key], args.steps, 1]).stdout
                times[key].append(float(out.split()[0]))
        counts = {key: instructions(exes[key], key[0], args.callgrind) for key in keys} if args.callgrind else {}
    print(f"machine: {_bench.machine_info()['cpu_model']}; flags: {' '.join(cflags)}; before: generated/ at {args.rev}; "
          f"after: this checkout's; median of {args.reps} interleaved reps of {args.steps} steps, ns per step")
    head = "| robot | before | after | after / before |" + (" Ir before | Ir after | after / before |" if counts else "")
    print(head)
    print("|---" * (head.count("|") - 1) + "|")
    for robot in args.robots:
        b, a = summarize(times[robot, "before"]), summarize(times[robot, "after"])
        r = ratios(times[robot, "after"], times[robot, "before"])
        row = f"| {robot} | {b['median']:.1f} | {a['median']:.1f} | {r['median']:.2f} |"
        if counts:
            ib, ia = counts[robot, "before"], counts[robot, "after"]
            row += f" {ib:,.1f} | {ia:,.1f} | {ia / ib:.3f} |"
        print(row)
    return 0


def instructions(exe: Path, robot: str, steps: int) -> float:
    """Instructions per call of <robot>_step (callgrind, inclusive) over `steps` steps of exe."""
    rows = _bench.callgrind(exe, [steps, 1], f"{robot}_step", steps, inclusive=True)
    if rows is None:
        raise SystemExit("--callgrind needs valgrind and callgrind_annotate")
    return next(n for n, _, fn in rows if fn == f"{robot}_step")


if __name__ == "__main__":
    raise SystemExit(main())
