#!/usr/bin/env python3
"""Generated M + C + G against Pinocchio's crba + computeCoriolisMatrix + computeGeneralizedGravity.

On every fixed-base arm and leg of example-robot-data with at most 12 joints that smcgen reads
(legged robots with their trunk fixed, as a tree), and on the 33-joint TIAGo Pro (issue 11).
Per robot, in one run: smcgen's model functions (emitted as `smcgen build` does, compiled with
`-std=c99 -O3 -march=native`, and again with `-ffp-contract=fast`) timed by
benchmarks/drivers/mcg_driver.c: M, C and G one after the other ("M+C+G", the sum of the three
calls in each round) and the fused `MCG` (one function, the three outputs); and Pinocchio 4.1
(benchmarks/cpp/pinocchio_timing.cpp, g++ -O3 -march=native) on the same URDF as Pinocchio parses
it. The two programs alternate (--repeat times) and each figure is the best round. Both ratios
are against Pinocchio's crba + computeCoriolisMatrix + computeGeneralizedGravity: "sum" with
smcgen's three separate calls, "fused" with its MCG. Targets: >= 5x on the arms and legs, >= 2x on
TIAGo Pro. The last column is each function's time as a multiple of what a scalar core needs for
its operations (benchmarks/drivers/calibrate.c, run before and after in the same run; see
bench_anchor.py).

Usage:  python benchmarks/bench_pinocchio.py [--robots ur5 panda ...] [--repeat 3] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

import smcgen  # noqa: E402
from bench_anchor import calibrate, limit_ns, robot_file, smcgen_source  # noqa: E402
from pinocchio_ref import erd_path, pinocchio_ns, pinocchio_program  # noqa: E402
from _bench import markdown_table, speedup_verdict  # noqa: E402

# What the driver calls: the three separately and the fused one (mcg_driver.c declares them).
MCG_FUNCTIONS = (("M", ("q",)), ("C", ("q", "qd")), ("G", ("q",)), ("MCG", ("q", "qd")))

# name -> (file under example-robot-data's robots/, kind, target ratio)
ROBOTS = {
    "ur3": ("ur_description/urdf/ur3_robot.urdf", "arm", 5.0),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "arm", 5.0),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", "arm", 5.0),
    "so100": ("so_arm_description/urdf/so100.urdf", "arm", 5.0),
    "kinova": ("kinova_description/robots/kinova.urdf", "arm", 5.0),
    "z1": ("z1_description/urdf/z1.urdf", "arm", 5.0),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "arm", 5.0),
    "panda": ("panda_description/urdf/panda.urdf", "arm", 5.0),
    "bolt": ("bolt_description/robots/bolt.urdf", "legs", 5.0),
    "solo": ("solo_description/robots/solo.urdf", "legs", 5.0),
    "solo12": ("solo_description/robots/solo12.urdf", "legs", 5.0),
    "a1": ("a1_description/urdf/a1.urdf", "legs", 5.0),
    "go1": ("go1_description/urdf/go1.urdf", "legs", 5.0),
    "go2": ("go2_description/urdf/go2.urdf", "legs", 5.0),
    "b1": ("b1_description/urdf/b1.urdf", "legs", 5.0),
    "laikago": ("laikago_description/urdf/laikago.urdf", "legs", 5.0),
    "anymal_b": ("anymal_b_simple_description/robots/anymal.urdf", "legs", 5.0),
    "tiago_pro": ("tiago_pro_description/robots/tiago_pro.urdf", "tree", 2.0),
}


def smcgen_program(robot, folder: Path, cc: str, cflags: list[str]) -> tuple[Path, dict]:
    (folder / "mcg_config.h").write_text(f"#define NJ {robot.n}\n")
    objects, ops = [], {}
    for prefix, extra in (("sm_", []), ("smf_", ["-ffp-contract=fast"])):
        text, ops = smcgen_source(robot, prefix, MCG_FUNCTIONS)
        src, obj = folder / f"{prefix}model.c", folder / f"{prefix}model.o"
        src.write_text(text)
        subprocess.run([cc, *cflags, *extra, "-c", str(src), "-o", str(obj)], check=True)
        objects.append(str(obj))
    exe = folder / "mcg_driver"
    subprocess.run([cc, *cflags, f"-I{folder}", str(REPO / "benchmarks" / "drivers" / "mcg_driver.c"), *objects, "-o",
                    str(exe), "-lm"], check=True)
    return exe, ops


def times(exe: Path, reps: int, rounds: int) -> dict[str, float]:
    out = subprocess.run([str(exe), str(reps), str(rounds)], check=True, capture_output=True, text=True).stdout
    return {label: float(best) for label, best, _ in (line.split("\t") for line in out.splitlines())}


def bench(name: str, work: Path, pin_exe: Path, cc: str, cflags: list[str], repeat: int, rounds: int) -> dict:
    rel, kind, target = ROBOTS[name]
    urdf = erd_path(rel)
    folder = work / name
    folder.mkdir()
    robot = smcgen.load(robot_file(name, urdf, folder))
    exe, ops = smcgen_program(robot, folder, cc, cflags)
    # Fewer calls per round for the big robot, so that a round stays short.
    reps = 2000 if robot.n <= 12 else 200
    sm: dict[str, float] = {}
    pin: dict[str, float] = {}
    for _ in range(repeat):  # alternate the two programs; keep the best of everything
        for k, v in times(exe, reps, rounds).items():
            sm[k] = min(v, sm.get(k, v))
        p = pinocchio_ns(pin_exe, urdf, folder, reps, rounds)
        if p is None:
            return {"robot": name, "skipped": "a joint type pin_model.hpp does not know"}
        for k, v in p.items():
            pin[k] = min(v, pin.get(k, v))
    return {"robot": name, "kind": kind, "n": robot.n, "target": target,
            "ops": {q: ops[q]["ops"] for q in ("M", "C", "G", "MCG")},
            "op_classes": {q: ops[q] for q in ("M", "C", "G", "MCG")}, "smcgen_ns": sm, "pinocchio_ns": pin,
            "ratio": pin["total_ns"] / sm["M+C+G"], "ratio_fma": pin["total_ns"] / sm["M+C+G+fma"],
            "ratio_fused": pin["total_ns"] / sm["MCG"], "ratio_fused_fma": pin["total_ns"] / sm["MCG+fma"]}


def report(results: list[dict]) -> str:
    head = ("| robot | kind | n | ops M | ops C | ops G | ops MCG | smcgen M | C | G | M+C+G ns (+fma) | "
            "fused MCG ns (+fma) | Pinocchio ns (crba, Coriolis, gravity) | ratio sum (+fma) | ratio fused (+fma) | "
            "target: sum, fused | M, C, G, MCG / limit |")

    def row(r: dict) -> str:
        s, p, t = r["smcgen_ns"], r["pinocchio_ns"], r["target"]
        return (f"| {r['robot']} | {r['kind']} | {r['n']} | {r['ops']['M']} | {r['ops']['C']} | {r['ops']['G']} | "
                f"{r['ops']['MCG']} | {s['M']:.0f} | {s['C']:.0f} | {s['G']:.0f} | {s['M+C+G']:.0f} "
                f"({s['M+C+G+fma']:.0f}) | {s['MCG']:.0f} ({s['MCG+fma']:.0f}) | {p['total_ns']:.0f} "
                f"({p['crba_ns']:.0f}, {p['coriolis_ns']:.0f}, {p['gravity_ns']:.0f}) | {r['ratio']:.1f}x "
                f"({r['ratio_fma']:.1f}x) | {r['ratio_fused']:.1f}x ({r['ratio_fused_fma']:.1f}x) | >= {t:.0f}x: "
                f"{speedup_verdict(r['ratio'], t)}, {speedup_verdict(r['ratio_fused'], t)} | "
                + ", ".join(f"{s[q] / r['limit_ns'][q]:.2f}" for q in ("M", "C", "G", "MCG")) + " |")

    return markdown_table(head, results, row)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", nargs="*", default=list(ROBOTS))
    ap.add_argument("--repeat", type=int, default=3, help="alternations of smcgen and Pinocchio per robot")
    ap.add_argument("--rounds", type=int, default=50)
    ap.add_argument("--cflags", default="-std=c99 -O3 -march=native")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    cc = os.environ.get("CC", "cc")
    load = os.getloadavg()
    pin_exe = pinocchio_program()
    results = []
    with tempfile.TemporaryDirectory(prefix="smcgen-vs-pin-") as tmp:
        cal_start = calibrate(Path(tmp), cc)
        for name in args.robots:
            results.append(bench(name, Path(tmp), pin_exe, cc, args.cflags.split(), args.repeat, args.rounds))
            print(json.dumps(results[-1]), flush=True)
        cal_end = calibrate(Path(tmp), cc)
    cal = {k: min(cal_start[k], cal_end[k]) for k in cal_start}  # the less disturbed of the two
    for r in results:
        if "skipped" not in r:
            r["limit_ns"] = {q: limit_ns(r["op_classes"][q], cal) for q in ("M", "C", "G", "MCG")}
    print("calibration, ns per operation (start, end): "
          + ", ".join(f"{k} {cal_start[k]:.3f} {cal_end[k]:.3f}" for k in cal))
    print(f"\nload average at start {load[0]:.2f} on {os.cpu_count()} cores, at the end {os.getloadavg()[0]:.2f}")
    print(report(results))
    if args.json:
        args.json.write_text(json.dumps({"results": results, "load": load, "cflags": args.cflags,
                                         "calibration": [cal_start, cal_end]}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
