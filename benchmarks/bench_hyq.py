#!/usr/bin/env python3
"""Benchmark HyQ on a stand (issue 11): controller step, observer step, build time; TIAGo Pro's build.

1. Step. The generated C of examples/hyq_stand.yaml (full state) and hyq_stand_observer.yaml
   (only q measured, one Euler observer sub-step), and as the same-run baseline the pneumatic
   leg's full-state step, each compiled with drivers/observer_step.c (`<robot>_step` in
   closed-loop order on a sine measurement, `--steps` per rep), reps interleaved with the order
   rotated. Targets: hyq_stand <= 3 us, hyq_stand_observer <= 10 us per step.
2. Build. Wall time of `smcgen build examples/hyq_stand.yaml --out <fresh>` (generation, checks,
   compilation, Python extension) as a subprocess, `--build-reps` times, against
   `python -c "import smcgen"` in the same run. Target <= 60 s.
3. With --tiago: `smcgen build --no-python` of the 33-joint TIAGo Pro of example-robot-data (a
   tree; default torque actuators), once. Target <= 120 s.

Usage:  python benchmarks/bench_hyq.py [--steps 100000] [--reps 11] [--build-reps 3] [--tiago] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import tempfile
import time
import warnings
from pathlib import Path

import yaml

import _bench
from _bench import REPO, machine_info, run, summarize, verdict
from bench_observer import build

TARGET_STEP_US = 3.0
TARGET_OBSERVER_US = 10.0
TARGET_BUILD_S = 60.0
TARGET_TIAGO_S = 120.0
EXAMPLES = REPO / "examples"


def tiago_file(tmp: Path) -> Path | None:
    """A robot file around example-robot-data's TIAGo Pro URDF (torque actuators), or None if absent."""
    share = Path(sys.prefix) / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "site-packages"
    urdf = share / "cmeel.prefix/share/example-robot-data/robots/tiago_pro_description/robots/tiago_pro.urdf"
    if not urdf.exists():
        return None
    data = {"version": 1, "name": "tiago_pro", "urdf": str(urdf), "default_limits": {"acceleration": 20},
            "controller": {"lambda": 20, "F": 10, "K": 1, "phi": 0.5, "sample_time": 0.001, "measured": ["q", "qd"]}}
    path = tmp / "tiago_pro.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def timed(cmd: list[str]) -> tuple[float, float]:
    """(wall, CPU) seconds of a subprocess and its children: the CPU time does not grow with other
    work on the machine (the shared machine's load can triple the wall time)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    run(cmd, env=_bench.with_repo_path())
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> int:
    # HyQ's near-massless feet warn on every load (docs/hyq.md): not what is measured here.
    warnings.filterwarnings("ignore", message=".*violate the triangle inequality.*")
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=100000)
    ap.add_argument("--reps", type=int, default=11)
    ap.add_argument("--build-reps", type=int, default=3)
    ap.add_argument("--cflags", default="-O2", help="flags for the core and the driver (default -O2, as the Makefile)")
    ap.add_argument("--tiago", action="store_true", help="also time TIAGo Pro's smcgen build --no-python")
    ap.add_argument("--parts", default="steps,build,tiago", help="comma list of steps, build, tiago (tiago needs --tiago)")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    parts = set(args.parts.split(","))
    cflags = args.cflags.split()
    tmp = Path(tempfile.mkdtemp(prefix="bench-hyq-"))
    out: dict = {"machine": machine_info(), "load_average": os.getloadavg(), "cflags": cflags}

    if "steps" in parts:
        steps(args, tmp, cflags, out)
    if "build" in parts:
        build_time(args, tmp, out)
    if args.tiago and "tiago" in parts:
        tiago(tmp, out)
    print(f"load average during the run: {out['load_average']}")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2) + "\n")
    return 0


def steps(args: argparse.Namespace, tmp: Path, cflags: list[str], out: dict) -> None:
    """1. The steps, reps interleaved with the order rotated."""
    cases = [("pneumatic leg, full state (baseline)", EXAMPLES / "pneumatic_leg.yaml", None),
             ("hyq_stand, full state", EXAMPLES / "hyq_stand.yaml", TARGET_STEP_US),
             ("hyq_stand_observer, only q (1 Euler sub-step)", EXAMPLES / "hyq_stand_observer.yaml", TARGET_OBSERVER_US)]
    builds = [(label, *build(path, tmp, cflags), target) for label, path, target in cases]
    samples: dict[str, list[float]] = {label: [] for label, *_ in builds}
    for rep in range(args.reps):
        order = builds[rep % len(builds):] + builds[: rep % len(builds)]
        for label, _name, exe, _manifest, _target in order:
            samples[label].append(float(run([exe, args.steps, 1]).stdout.split()[0]))
    base = samples[builds[0][0]]
    print(f"controller step of the generated C ({' '.join(cflags)}), {args.steps} steps x {args.reps} reps, us per step")
    out["steps"] = {}
    for label, name, _exe, manifest, target in builds:
        st = summarize(samples[label])
        ratio = summarize([a / b for a, b in zip(samples[label], base)])["median"]
        line = f"  {label:48s} median {st['median']:7.3f}  p25 {st['p25']:7.3f}  p75 {st['p75']:7.3f}  min {st['min']:7.3f}"
        line += f"  ({ratio:.1f}x the leg)"
        if target is not None:
            line += "  " + verdict(st["median"], target, "us")
        print(line)
        out["steps"][label] = {"robot": name, **st, "ratio_to_leg": ratio, "target_us": target,
                               "law_operations": manifest["functions"]["law"]["operations"]}


def build_time(args: argparse.Namespace, tmp: Path, out: dict) -> None:
    """2. smcgen build hyq_stand, against importing smcgen."""
    py = [sys.executable, "-c", "import smcgen"]
    build_s, cpu_s, import_s = [], [], []
    for rep in range(args.build_reps):
        import_s.append(timed(py)[0])
        wall, cpu = timed([sys.executable, "-m", "smcgen.cli", "build", str(EXAMPLES / "hyq_stand.yaml"),
                           "--out", str(tmp / f"build{rep}")])
        build_s.append(wall)
        cpu_s.append(cpu)
    st = summarize(build_s)
    print(f"smcgen build hyq_stand: median {st['median']:.1f} s wall (min {st['min']:.1f}, max {st['max']:.1f}; "
          f"CPU {summarize(cpu_s)['median']:.1f} s; import smcgen {summarize(import_s)['median']:.2f} s)  "
          + verdict(st["median"], TARGET_BUILD_S, "s"))
    out["build_hyq_stand_s"] = {**st, "cpu_s": cpu_s}


def tiago(tmp: Path, out: dict) -> None:
    """3. TIAGo Pro, --no-python, once."""
    path = tiago_file(tmp)
    if path is None:
        print("TIAGo Pro skipped: example-robot-data's tiago_pro.urdf is not installed")
        return
    wall, cpu = timed([sys.executable, "-m", "smcgen.cli", "build", str(path), "--out", str(tmp / "tiago"),
                       "--no-python"])
    size = (tmp / "tiago" / "tiago_pro.c").stat().st_size
    print(f"smcgen build --no-python tiago_pro: {wall:.0f} s wall, {cpu:.0f} s CPU, tiago_pro.c {size / 1e6:.1f} MB  "
          + verdict(wall, TARGET_TIAGO_S, "s"))
    out["build_tiago_pro_no_python"] = {"wall_s": wall, "cpu_s": cpu, "c_bytes": size}


if __name__ == "__main__":
    raise SystemExit(main())
