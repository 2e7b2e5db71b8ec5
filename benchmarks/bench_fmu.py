#!/usr/bin/env python3
"""Benchmark the FMU export (issue 22) on case study A1 (examples/pneumatic_leg.yaml).

  1. FMU step    the controller FMU's binary, dlopen'ed by the C driver drivers/fmu_step.c and
                 called through its FMI 3 functions (fmi3SetFloat64 of y and ref, fmi3DoStep over
                 one T_s, fmi3GetFloat64 of u) beside the bare `<robot>_step` compiled from the
                 FMU's own sources with the FMU's flags, interleaved rounds in one process, 1024
                 pseudo-random input sets; target: FMU / bare <= 2 (median of per-round ratios).
  2. Export      `smcgen fmu examples/pneumatic_leg.yaml --out <fresh dir>` as a subprocess
                 (Python start, model, emit, both compilations, packing), wall and CPU time (the
                 CPU time does not depend on the load), beside `python -c "import smcgen.cli"`;
                 target <= 10 s.

Usage:  python benchmarks/bench_fmu.py [--reps 200000] [--rounds 15] [--exports 3] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np

import _bench
from _bench import DRIVERS, REPO, run, summarize

ROBOT = REPO / "examples" / "pneumatic_leg.yaml"
TARGET_RATIO = 2.0
TARGET_EXPORT_S = 10.0


def first_vr(root: ET.Element, block: str) -> int:
    """The value reference of `block[1]` in a modelDescription.xml."""
    return next(int(v.get("valueReference")) for v in root.find("ModelVariables") if v.get("name") == f"{block}[1]")


def bench_step(fmu: Path, tmp: Path, reps: int, rounds: int) -> dict:
    from smcgen.fmu.context import FMU_CFLAGS

    folder = tmp / "unzipped"
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(folder)
    root = ET.parse(folder / "modelDescription.xml").getroot()
    robot = fmu.stem[: -len("_controller")]
    library = next((folder / "binaries").rglob("*.so"))
    ts = root.find("DefaultExperiment").get("stepSize")
    core = tmp / "core.o"
    run([_bench.compiler(), *FMU_CFLAGS, "-c", folder / "sources" / f"{robot}.c", "-o", core])
    exe = tmp / "fmu_step"
    defines = [f"-DVR_{b.upper()}={first_vr(root, b)}" for b in ("y", "ref", "u")] + [f"-DSAMPLE_TIME={ts}"]
    run([_bench.compiler(), "-std=c99", "-O2", f"-I{folder / 'sources'}", f"-I{DRIVERS}", *_bench.robot_macros(robot),
         *defines, DRIVERS / "fmu_step.c", core, "-ldl", "-lm", "-o", exe])
    out = run([exe, library, root.get("instantiationToken"), reps, rounds]).stdout.split()
    bare, wrapped = [float(x) for x in out[0::2]], [float(x) for x in out[1::2]]
    return {"reps": reps, "rounds": rounds, "bare_ns": summarize(bare), "fmu_ns": summarize(wrapped),
            "ratio": _bench.ratios(wrapped, bare)}


def children_cpu() -> float:
    """User + system CPU seconds of the finished child processes (and theirs: the compilers)."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def bench_export(tmp: Path, exports: int) -> dict:
    """Wall and CPU time of `smcgen fmu` on the leg; the CPU time does not depend on the load."""
    env = _bench.with_repo_path()
    walls, cpus, imports, import_cpus = [], [], [], []
    for k in range(exports):
        start, cpu = time.perf_counter(), children_cpu()
        run([sys.executable, "-c", "import smcgen.cli"], env=env)
        imports.append(time.perf_counter() - start)
        import_cpus.append(children_cpu() - cpu)
        start, cpu = time.perf_counter(), children_cpu()
        run([*_bench.smcgen_command(), "fmu", ROBOT, "--out", tmp / f"export-{k}"], env=env, cwd=REPO)
        walls.append(time.perf_counter() - start)
        cpus.append(children_cpu() - cpu)
    return {"export_s": summarize(walls), "export_cpu_s": summarize(cpus), "import_s": summarize(imports),
            "import_cpu_s": summarize(import_cpus)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reps", type=int, default=200000, help="calls per round and function")
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--exports", type=int, default=3, help="timed exports")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    info = _bench.machine_info()
    with tempfile.TemporaryDirectory() as name:
        tmp = Path(name)
        export = bench_export(tmp, args.exports)
        step = bench_step(tmp / "export-0" / "pneumatic_leg_controller.fmu", tmp, args.reps, args.rounds)
    info["loadavg_end"] = list(os.getloadavg())
    r, e = step["ratio"]["median"], export["export_s"]["median"]
    print(f"machine: {info['cpu_model']}, {info['cpu_count']} cores, load {info['loadavg_start']} -> "
          f"{info['loadavg_end']}")
    print(f"bare step     median {step['bare_ns']['median']:.1f} ns (min {step['bare_ns']['min']:.1f})")
    print(f"FMU step      median {step['fmu_ns']['median']:.1f} ns (min {step['fmu_ns']['min']:.1f}): "
          "set y, ref + fmi3DoStep + get u")
    print(f"ratio         median {r:.3f} (IQR {step['ratio']['p25']:.3f}-{step['ratio']['p75']:.3f}); "
          + _bench.verdict(r, TARGET_RATIO, "x"))
    print(f"export        median {e:.2f} s wall, {export['export_cpu_s']['median']:.2f} s CPU (import smcgen.cli "
          f"{export['import_s']['median']:.2f} s wall, {export['import_cpu_s']['median']:.2f} s CPU); "
          + _bench.verdict(e, TARGET_EXPORT_S, "s"))
    if args.json:
        args.json.write_text(json.dumps({"machine": info, "step": step, "export": export}, indent=2) + "\n")


if __name__ == "__main__":
    np.random.seed(_bench.SEED)
    main()
