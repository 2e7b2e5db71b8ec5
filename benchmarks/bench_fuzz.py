#!/usr/bin/env python3
"""Fuzz every shipped controller with its libFuzzer target (issue 23 item 4, docs/verification.md).

For each checked-in folder generated/<robot>/ (double builds; `--float` adds the float build of
each, made in a temp folder), <robot>_fuzz.c is compiled with clang -fsanitize=fuzzer,address,
undefined (smcgen/verify/fuzz.py, the command line of `make fuzz`) and run `--seconds` (default
60) from an empty corpus with a fixed seed. Reported per controller: executions, executions per
second, libFuzzer's coverage (cov: instrumented edges reached; ft: features) and the first failed
check or sanitizer report, if any (then the input is kept as crash-* in the --keep folder).

Usage:  python benchmarks/bench_fuzz.py [--seconds 60] [--robots NAME ...] [--float] [--json out.json] [--keep DIR]
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from _bench import REPO, machine_info

import smcgen  # noqa: E402  (after _bench: this checkout's smcgen)
from smcgen import naming  # noqa: E402
from smcgen.verify import fuzz  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=int, default=60)
    ap.add_argument("--robots", nargs="*", default=None, help="default: every folder of generated/")
    ap.add_argument("--float", action="store_true", help="also the float build of each")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--keep", type=Path, help="keep corpora and crash inputs here")
    args = ap.parse_args()
    names = args.robots or sorted(p.name for p in (REPO / naming.GENERATED).iterdir() if (p / naming.MANIFEST).exists())
    tmp = args.keep or Path(tempfile.mkdtemp(prefix="bench_fuzz-"))
    rows = []
    print(f"{'controller':40s} {'execs':>10s} {'exec/s':>8s} {'cov':>5s} {'ft':>6s}  crash")
    for name in names:
        builds = [("double", REPO / naming.GENERATED / name)]
        if args.float:
            out = tmp / "float" / name
            builds.append(("float", smcgen.build(REPO / "examples" / f"{name}.yaml", out=out, python=False,
                                                 precision="float")))
        for precision, folder in builds:
            work = tmp / precision / f"{name}-run"
            work.mkdir(parents=True, exist_ok=True)
            exe = fuzz.build(folder, name, work / "fuzz")
            r = fuzz.run(exe, args.seconds, work / "corpus", artifacts=work)
            row = {"robot": name, "precision": precision, "seconds": args.seconds, "executions": r.executions,
                   "per_second": r.per_second, "cov": r.edges, "ft": r.features, "crash": r.crash}
            rows.append(row)
            print(f"{name + ' ' + precision:40s} {r.executions:10d} {r.per_second:8d} {r.edges:5d} {r.features:6d}  "
                  f"{r.crash or '-'}", flush=True)
    if args.json:
        args.json.write_text(json.dumps({"machine": machine_info("clang"), "runs": rows}, indent=2))


if __name__ == "__main__":
    main()
