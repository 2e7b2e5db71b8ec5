#!/usr/bin/env python3
"""The strongest anchor: smcgen's M, C, G, nle, tau against Pinocchio's own code generation.

Pinocchio's CppADCodeGen path (CodeGenCRBA, CodeGenRNEA and small CodeGenBase subclasses for
computeGeneralizedGravity, computeCoriolisMatrix and nonLinearEffects: benchmarks/cpp/
cppadcg_generate.cpp) writes plain C for the same URDF. Both sides' C is compiled with the same
flags (default `-std=c99 -O3 -march=native`, and again with `-ffp-contract=fast` added: gcc
contracts a*b + c into FMAs only when asked in ISO C mode) into one driver
(benchmarks/drivers/anchor_driver.c) that times every function interleaved, round by round, and checks
that smcgen's values equal CppADCodeGen's. The calibration loop (benchmarks/drivers/calibrate.c), run
before and after in the same run, gives the ns a scalar core needs per operation, so each
function's time is also reported as a multiple of what its operation count needs.

The generator program takes about two minutes to compile (cached in ~/.cache/smcgen-bench by
content hash; never in CI). Needs g++, cc, pin, example-robot-data, cmeel-cppad and
cmeel-cppadcodegen (`pip install -e '.[bench]'`).

Usage:  python benchmarks/bench_anchor.py [--robots ur5 panda] [--reps 2000] [--rounds 100]
                                          [--cflags "-std=c99 -O3 -march=native"] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import casadi as ca
import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

import smcgen  # noqa: E402
from smcgen.emit.cexpr import DOUBLE, emit_function  # noqa: E402
from smcgen.emit.render import sincos_kernel  # noqa: E402
from pinocchio_ref import cppadcg_program, erd_path, write_model  # noqa: E402

FUNCTIONS = (("M", ("q",)), ("C", ("q", "qd")), ("G", ("q",)), ("nle", ("q", "qd")), ("tau", ("q", "qd", "qdd")))
URDFS = {"ur5": lambda: REPO / "examples" / "urdf" / "ur5_robot.urdf",
         "panda": lambda: erd_path("panda_description/urdf/panda.urdf")}
TARGET = 1.5  # each function at least this much faster than CppADCodeGen's
C_DIR = REPO / "benchmarks" / "drivers"
# Operation classes of the calibration loop, by CasADi operation.
_DIV = {ca.OP_DIV}
_TRIG = {ca.OP_SIN, ca.OP_COS}
_CALLS = {ca.OP_TAN, ca.OP_TANH, ca.OP_EXP, ca.OP_LOG, ca.OP_SQRT, ca.OP_POW, ca.OP_ATAN2}


def robot_file(name: str, urdf: Path, work: Path) -> Path:
    """A torque-driven robot file around a URDF, friction off (Pinocchio's functions have none)."""
    data = {"version": 1, "name": name, "urdf": str(urdf),
            "default_actuator": {"type": "torque", "torque": {"min": -100, "max": 100}},
            "default_limits": {"velocity": 5.0, "acceleration": 50.0},
            "controller": {"lambda": 10, "F": 1, "K": 1, "sample_time": 0.001, "measured": ["q", "qd"]}}
    path = work / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    names = smcgen.load(path).joint_names
    data["joints"] = {j: {"friction": {"viscous": 0.0, "coulomb": 0.0}} for j in names}
    path.write_text(yaml.safe_dump(data))
    return path


def op_classes(fn: ca.Function) -> dict[str, int]:
    """Operations of an SX function by class: add/mul-like, divisions, sincos and other libm calls.

    sin and cos of one argument count as one sincos call, as gcc emits them.
    """
    out = {"addmul": 0, "div": 0, "sincos": 0, "call": 0}
    trig_args = set()
    for k in range(fn.n_instructions()):
        op = fn.instruction_id(k)
        if op in (ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST):
            continue
        if op in _TRIG:
            trig_args.add(fn.instruction_input(k)[0])
        else:
            out["div" if op in _DIV else "call" if op in _CALLS else "addmul"] += 1
    out["sincos"] = len(trig_args)
    return out


def smcgen_source(robot, prefix: str, functions: tuple[tuple[str, tuple[str, ...]], ...] = FUNCTIONS
                  ) -> tuple[str, dict[str, dict[str, int]]]:
    """smcgen's model functions (default the five above) as `smcgen build` emits them (row-major outputs,
    several for MCG; the sincos kernel of their file before them), named prefix + quantity."""
    texts, ops = ["#include <math.h>\n", sincos_kernel(prefix + "sincos4")], {}
    for quantity, args in functions:
        fn = robot.functions[quantity]
        syms = [fn.sx_in(i) for i in range(fn.n_in())]
        flat = ca.Function(quantity, syms, [ca.densify(ca.vec(e.T)) for e in fn.call(syms)])
        outs = [fn.name_out(j) for j in range(fn.n_out())]
        c = emit_function(flat, prefix + quantity, list(args), outs, DOUBLE, static=False, real="double",
                          trig=prefix + "sincos4")
        texts.append(c.text)
        ops[quantity] = {"ops": c.operations, **op_classes(flat)}
    return "\n".join(texts), ops


def run(cmd: list[str], **kw) -> str:
    return subprocess.run(cmd, check=True, capture_output=True, text=True, **kw).stdout


def calibrate(work: Path, cc: str) -> dict[str, float]:
    exe = work / "calibrate"
    if not exe.exists():
        run([cc, "-O2", "-march=native", "-fno-tree-vectorize", "-ffp-contract=off", str(C_DIR / "calibrate.c"),
             "-o", str(exe), "-lm"])
    return {k: float(v) for k, v in (line.split("\t") for line in run([str(exe), "15"]).splitlines())}


def bench_robot(name: str, work: Path, gen: Path, cc: str, cflags: list[str], reps: int, rounds: int) -> dict:
    folder = work / name
    folder.mkdir()
    robot = smcgen.load(robot_file(name, URDFS[name](), folder))
    spec = folder / "model.pin.txt"
    pin_names = write_model(URDFS[name](), spec)
    if pin_names is None or len(pin_names) != robot.n:
        raise SystemExit(f"{name}: Pinocchio's model does not map one joint to one velocity")
    pin_v = [pin_names.index(j) for j in robot.joint_names]
    (folder / "anchor_config.h").write_text(
        f"#define NJ {robot.n}\n#define NQ {robot.n}\nstatic const int PIN_V[NJ] = {{{', '.join(map(str, pin_v))}}};\n")
    run([str(gen), str(spec), str(folder / "cg")])
    objects = []
    for prefix, extra in (("sm_", []), ("smf_", ["-ffp-contract=fast"])):
        text, ops = smcgen_source(robot, prefix)
        src = folder / f"{prefix}model.c"
        src.write_text(text)
        objects.append((src, extra, []))
    for prefix, extra in (("cg_", []), ("cgf_", ["-ffp-contract=fast"])):
        for quantity, _ in FUNCTIONS:
            rename = [f"-D{quantity}_forward_zero={prefix}{quantity}_forward_zero"]
            objects.append((folder / "cg" / quantity / f"{quantity}_forward_zero.c", extra, rename))
    built = []
    for k, (src, extra, defs) in enumerate(objects):
        obj = folder / f"o{k}.o"
        run([cc, *cflags, *extra, *defs, "-c", str(src), "-o", str(obj)])
        built.append(str(obj))
    exe = folder / "anchor_driver"
    run([cc, *cflags, f"-I{folder}", str(C_DIR / "anchor_driver.c"), *built, "-o", str(exe), "-lm"])
    lines = run([str(exe), str(reps), str(rounds)]).splitlines()
    times = {}
    for line in lines[:-2]:
        label, best, median = line.split("\t")
        times[label] = {"best_ns": float(best), "median_ns": float(median)}
    check, fma = ({q: float(v) for (q, _), v in zip(FUNCTIONS, line.split("\t")[1:])} for line in lines[-2:])
    return {"robot": name, "n": robot.n, "ops": ops, "times": times, "check": check, "fma_change": fma}


def limit_ns(ops: dict[str, int], cal: dict[str, float]) -> float:
    """What a scalar core needs for these operations, all independent (the throughput bound).

    Other libm calls (tanh: friction, absent here) are costed like a sincos call.
    """
    return ops["addmul"] * cal["addmul"] + ops["div"] * cal["div"] + (ops["sincos"] + ops["call"]) * cal["sincos"]


def report(results: list[dict], cal: dict[str, float], cflags: list[str]) -> str:
    out = [f"flags: {' '.join(cflags)} (both sides); +fma: also -ffp-contract=fast",
           "calibration, ns per operation: " + ", ".join(f"{k} {v:.3f}" for k, v in cal.items()), ""]
    for r in results:
        t = r["times"]
        out.append(f"## {r['robot']} ({r['n']} joints), best of rounds, ns per call")
        out.append("smcgen against CppADCodeGen (largest relative difference): "
                   + ", ".join(f"{k} {v:.1e}" for k, v in r["check"].items()))
        out.append("smcgen+fma against smcgen: " + ", ".join(f"{k} {v:.1e}" for k, v in r["fma_change"].items()))
        out.append("| function | ops | smcgen | CppADCodeGen | ratio | smcgen+fma | CppADCodeGen+fma | ratio | "
                   "limit ns | smcgen / limit | verdict |")
        out.append("|---|---|---|---|---|---|---|---|---|---|---|")
        for q, _ in FUNCTIONS:
            sm, cg = t[f"smcgen {q}"]["best_ns"], t[f"cppadcg {q}"]["best_ns"]
            smf, cgf = t[f"smcgen+fma {q}"]["best_ns"], t[f"cppadcg+fma {q}"]["best_ns"]
            lim = limit_ns(r["ops"][q], cal)
            ok = cg / sm >= TARGET and cgf / smf >= TARGET
            out.append(f"| {q} | {r['ops'][q]['ops']} | {sm:.1f} | {cg:.1f} | {cg / sm:.2f}x | {smf:.1f} | {cgf:.1f} | "
                       f"{cgf / smf:.2f}x | {lim:.1f} | {sm / lim:.2f} | {'MET' if ok else 'MISSED'} (>= {TARGET}x) |")
        rnea = t["cppadcg tau"]["best_ns"] / t["smcgen nle"]["best_ns"]
        out.append(f"nle against CppADCodeGen's RNEA (tau): {rnea:.2f}x; M + C + G: smcgen "
                   f"{sum(t[f'smcgen {q}']['best_ns'] for q in 'MCG'):.0f} ns, CppADCodeGen "
                   f"{sum(t[f'cppadcg {q}']['best_ns'] for q in 'MCG'):.0f} ns")
        out.append("")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", nargs="*", default=list(URDFS))
    ap.add_argument("--reps", type=int, default=2000)
    ap.add_argument("--rounds", type=int, default=100)
    ap.add_argument("--cflags", default="-std=c99 -O3 -march=native")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    cc, cflags = os.environ.get("CC", "cc"), args.cflags.split()
    load = os.getloadavg()
    gen = cppadcg_program()
    with tempfile.TemporaryDirectory(prefix="smcgen-anchor-") as tmp:
        work = Path(tmp)
        cal0 = calibrate(work, cc)
        results = [bench_robot(name, work, gen, cc, cflags, args.reps, args.rounds) for name in args.robots]
        cal1 = calibrate(work, cc)
    cal = {k: min(cal0[k], cal1[k]) for k in cal0}
    print(f"load average at start {load[0]:.2f} on {os.cpu_count()} cores; calibration drift "
          + ", ".join(f"{k} {cal1[k] / cal0[k]:.2f}" for k in cal0))
    print(report(results, cal, cflags))
    if args.json:
        args.json.write_text(json.dumps({"results": results, "calibration": [cal0, cal1], "load": load,
                                         "cflags": cflags}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
