#!/usr/bin/env python3
"""How smcgen scales with the number of joints: expression size, build time, evaluation time.

For chains and trees of 2, 4, 6, 7, 9 and 12 joints (generated n-link arms and trees, and the
real URDFs of example-robot-data where one has that size) it reports, per robot:

- the operation count of every emitted function (as manifest.json has them) and C lines;
- derive time (model and law in CasADi), emit time (plan + C text), compile time (the core
  with cc -O2, once) and the full `smcgen build` (derive + emit + both compiles, in process);
- evaluation time of M, C, G and of the full controller step in compiled C (a generated
  driver, best of many short rounds over 64 random states: robust to a busy machine).

With --pinocchio it also times Pinocchio's crba + computeCoriolisMatrix +
computeGeneralizedGravity in compiled C++ (benchmarks/cpp/pinocchio_timing.cpp) on the same URDFs,
and gives the ratio to the generated M + C + G (the UR5 target is >= 4x). With --direct it
counts the operations of the direct Lagrange expansion (Jacobians + Christoffel, the
reference implementation in smcgen.model.rigid) for the robots up to 6 joints.

Usage:  python benchmarks/bench_scaling.py [--sizes 2 4 6] [--pinocchio] [--direct]
                                           [--markdown docs/scaling.md] [--plot docs/scaling.png]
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

import numpy as np
import yaml

from _bench import REPO, compile_driver, run, with_repo_path

import smcgen  # noqa: E402  (after _bench: this checkout's smcgen)
from smcgen import naming  # noqa: E402
from smcgen.emit.render import render  # noqa: E402
from smcgen.emit.write import write_files  # noqa: E402
from smcgen.pipeline import plan_of  # noqa: E402

sys.path.insert(0, str(REPO / "benchmarks"))
from pinocchio_ref import erd_path, pinocchio_ns, pinocchio_program  # noqa: E402

SIZES = (2, 4, 6, 7, 9, 12)
FUNCTIONS = ("M", "C", "G", "Mdot", "Cdot", "Gdot", "law")
PNEUMATIC = {"type": "pneumatic", "J": 4000, "B": 10, "E": 17, "current": {"min": -0.02, "max": 0.02}}
CONTROLLER = {"lambda1": 40, "lambda2": 400, "F": 10, "K": 5, "sample_time": 0.001, "measured": ["q", "qd", "qdd"]}
LIMITS = {"position": [-3.0, 3.0], "velocity": 5.0, "acceleration": 50.0}
# Real URDFs of example-robot-data by joint count (fixed base: the root link is the base).
REAL = {
    2: ("double_pendulum", "double_pendulum_description/urdf/double_pendulum.urdf"),
    6: ("ur5", None),  # the copy in examples/urdf
    7: ("z1", "z1_description/urdf/z1.urdf"),
    9: ("panda", "panda_description/urdf/panda.urdf"),
    12: ("solo12", "solo_description/robots/solo12.urdf"),
    33: ("tiago_pro", "tiago_pro_description/robots/tiago_pro.urdf"),  # with --sizes 33
}
AXES = ([0, 0, 1], [0, 1, 0], [0, 1, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1])


def _link(k: int, length: float) -> dict:
    """A slender link body along z (centre of mass mid-link), slightly asymmetric."""
    m = 2.0 / (1 + 0.2 * k)
    return {"mass": m, "com": [0.01, 0.0, length / 2],
            "inertia": {"ixx": m * length**2 / 12 + 1e-3, "iyy": m * length**2 / 12 + 2e-3, "izz": 1e-3 + 1e-4 * k}}


def _joint(name: str, k: int, parent: str | None, xyz: list[float]) -> dict:
    j = {"name": name, "type": "revolute", "axis": AXES[k % len(AXES)], "xyz": xyz, "body": _link(k, 0.3),
         "limits": LIMITS, "actuator": PNEUMATIC, "friction": {"viscous": 0.1}}
    if parent is not None:
        j["parent"] = parent
    return j


def arm(n: int) -> dict:
    """An n-link spatial arm: axes z, y, y, x, y, z, ... with 0.3 m links."""
    joints = [_joint(f"j{k}", k, None, [0.0, 0.0, 0.3 if k else 0.1]) for k in range(n)]
    return {"version": 1, "name": f"arm{n}", "joints": joints, "controller": CONTROLLER}


def tree(n: int) -> dict:
    """A waist joint carrying branches of nearly equal length (two, or three from 7 joints)."""
    if n == 2:
        joints = [_joint("a0", 0, "base", [0.0, 0.1, 0.1]), _joint("b0", 1, "base", [0.0, -0.1, 0.1])]
        return {"version": 1, "name": "tree2", "joints": joints, "controller": CONTROLLER}
    joints = [_joint("waist", 0, None, [0.0, 0.0, 0.1])]
    count = 2 if n < 7 else 3
    rest = n - 1
    lengths = [rest // count + (1 if b < rest % count else 0) for b in range(count)]
    for b, length in enumerate(lengths):
        angle = 2 * np.pi * b / count
        for k in range(length):
            xyz = [0.15 * np.cos(angle), 0.15 * np.sin(angle), 0.2] if k == 0 else [0.0, 0.0, 0.3]
            parent = "waist" if k == 0 else f"b{b}_{k - 1}"
            joints.append(_joint(f"b{b}_{k}", k + 1, parent, [float(x) for x in xyz]))
    return {"version": 1, "name": f"tree{n}", "joints": joints, "controller": CONTROLLER}


def real(n: int) -> tuple[dict, Path] | None:
    if n not in REAL:
        return None
    name, rel = REAL[n]
    urdf = REPO / "examples" / "urdf" / "ur5_robot.urdf" if rel is None else erd_path(rel)
    if not urdf.exists():
        return None
    data = {"version": 1, "name": name, "urdf": str(urdf), "default_actuator": PNEUMATIC, "default_limits": LIMITS,
            "controller": CONTROLLER}
    return data, urdf


# ---------------------------------------------------------------------------------------


def c_timing(folder: Path, name: str, cflags: list[str], reps: int, rounds: int) -> dict:
    """Best-of-rounds ns per call of M, C, G and the step (drivers/scaling.c), cc -O2 like the Makefile."""
    exe = compile_driver("scaling.c", folder, name, folder / "bench_driver", cflags)
    out = run([exe, reps, rounds]).stdout.split()
    return dict(zip(("M_ns", "C_ns", "G_ns", "step_ns"), map(float, out[:4])))


def measure(data: dict, kind: str, work: Path, cc: str, cflags: list[str], reps: int, rounds: int,
            build: bool) -> dict:
    """Everything for one robot description (native or URDF data)."""
    folder = work / data["name"]
    folder.mkdir(parents=True, exist_ok=True)
    robot_file = folder / "robot.yaml"
    robot_file.write_text(yaml.safe_dump(data, sort_keys=False))
    t0 = time.perf_counter()
    robot = smcgen.load(robot_file)
    _ = robot.functions
    _ = robot.control_law
    t1 = time.perf_counter()
    plan = plan_of(robot)
    files = render(plan)
    t2 = time.perf_counter()
    write_files(files, folder)
    t3 = time.perf_counter()
    sources = naming.files(robot.name).core_sources
    for k, src in enumerate(sources):  # one after the other: the CPU time of the compile
        subprocess.run([cc, "-std=c99", "-O2", "-c", str(folder / src), "-o", str(folder / f"core{k}.o")], check=True)
    t4 = time.perf_counter()
    ops = {f.quantity: f.c.operations for f in plan.model}
    ops["law"] = plan.law.operations
    res = {
        "robot": robot.name, "kind": kind, "n": robot.n, "ops": {k: ops[k] for k in FUNCTIONS},
        "c_lines": sum(files[src].count("\n") for src in sources),
        "derive_s": t1 - t0, "emit_s": t2 - t1, "compile_s": t4 - t3,
    }
    res.update(c_timing(folder, robot.name, cflags, reps, rounds))
    if build:  # the full `smcgen build`, both compiles included, into a fresh folder
        t5 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "smcgen.cli", "build", str(robot_file), "--out", str(work / f"{robot.name}_build")],
                       check=True, capture_output=True, cwd=REPO,
                       env={**with_repo_path(), "SMCGEN_CACHE_DIR": "off"})  # a cold build: nothing cached
        res["build_s"] = time.perf_counter() - t5
    return res


# --------------------------------------------------------------------------------------- references


def direct_ops(data: dict, work: Path) -> dict:
    """Operations of M, C, G by the direct Lagrange expansion (the reference in rigid.py)."""
    import casadi as ca

    from smcgen.model.kinematics import true_params
    from smcgen.model.rigid import coriolis, mass_matrix_and_potential

    path = work / f"{data['name']}_direct.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    robot = smcgen.load(path)
    q, qd = ca.SX.sym("q", robot.n), ca.SX.sym("qd", robot.n)
    m, v = mass_matrix_and_potential(robot.kinematics, true_params(robot.description), q)
    out = {}
    for name, expr, args in (("M", m, [q]), ("C", coriolis(m, q, qd), [q, qd]), ("G", ca.gradient(v, q), [q])):
        fn = ca.Function(name, args, [ca.densify(ca.vec(expr.T))], {"cse": True})
        out[name] = sum(1 for k in range(fn.n_instructions())
                        if fn.instruction_id(k) not in (ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST))
    return out


# --------------------------------------------------------------------------------------- report


def table(results: list[dict]) -> str:
    head = ["robot", "kind", "n", *[f"ops {f}" for f in FUNCTIONS], "C lines", "derive s", "emit s", "compile s",
            "build s", "M ns", "C ns", "G ns", "step ns"]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in results:
        cells = [r["robot"], r["kind"], str(r["n"]), *[str(r["ops"][f]) for f in FUNCTIONS], str(r["c_lines"]),
                 f"{r['derive_s']:.2f}", f"{r['emit_s']:.2f}", f"{r['compile_s']:.1f}",
                 f"{r['build_s']:.1f}" if "build_s" in r else "-",
                 f"{r['M_ns']:.0f}", f"{r['C_ns']:.0f}", f"{r['G_ns']:.0f}", f"{r['step_ns']:.0f}"]
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


def plot(results: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    for kind, marker in (("arm", "o"), ("tree", "s"), ("urdf", "^")):
        rs = sorted((r for r in results if r["kind"] == kind), key=lambda r: r["n"])
        if not rs:
            continue
        n = [r["n"] for r in rs]
        for f, style in (("M", "-"), ("C", "--"), ("Cdot", ":"), ("law", "-.")):
            # a zero count (constant M of tree2) cannot sit on a log axis
            axes[0].plot(n, [r["ops"][f] or np.nan for r in rs], style, marker=marker, label=f"{kind} {f}")
        axes[1].plot(n, [r["M_ns"] + r["C_ns"] + r["G_ns"] for r in rs], "-", marker=marker, label=f"{kind} M+C+G")
        axes[1].plot(n, [r["step_ns"] for r in rs], "--", marker=marker, label=f"{kind} step")
        axes[2].plot(n, [r.get("build_s", np.nan) for r in rs], "-", marker=marker, label=f"{kind} smcgen build")
    axes[0].set(yscale="log", xlabel="joints", ylabel="operations", title="emitted operations")
    axes[1].set(yscale="log", xlabel="joints", ylabel="ns per call", title="compiled C (cc -O2)")
    axes[2].set(xlabel="joints", ylabel="s", title="smcgen build (compilation included)")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=list(SIZES))
    ap.add_argument("--kinds", nargs="*", default=["arm", "tree", "urdf"])
    ap.add_argument("--pinocchio", action="store_true", help="also time Pinocchio (compiles a C++ program)")
    ap.add_argument("--direct", action="store_true", help="also count the direct Lagrange expansion (n <= 6)")
    ap.add_argument("--no-build", action="store_true", help="skip the full smcgen build timing")
    ap.add_argument("--reps", type=int, default=2000)
    ap.add_argument("--rounds", type=int, default=200)
    ap.add_argument("--cflags", default="-std=c99 -O2 -fno-math-errno")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--plot", type=Path)
    args = ap.parse_args(argv)
    cc = os.environ.get("CC", "cc")
    results, extra = [], {}
    with tempfile.TemporaryDirectory(prefix="smcgen-scaling-") as tmp:
        work = Path(tmp)
        pin_exe = pinocchio_program() if args.pinocchio else None
        for n in args.sizes:
            cases = []
            if "arm" in args.kinds:
                cases.append((arm(n), "arm", None))
            if "tree" in args.kinds:
                cases.append((tree(n), "tree", None))
            if "urdf" in args.kinds and real(n) is not None:
                data, urdf = real(n)
                cases.append((data, "urdf", urdf))
            for data, kind, urdf in cases:
                res = measure(data, kind, work, cc, args.cflags.split(), args.reps, args.rounds, not args.no_build)
                if args.direct and n <= 6:
                    res["direct_ops"] = direct_ops(data, work)
                if pin_exe is not None and urdf is not None:
                    pin_res = pinocchio_ns(pin_exe, urdf, work)
                    if pin_res is not None:
                        res["pinocchio"] = pin_res
                        res["pinocchio_ratio"] = pin_res["total_ns"] / (res["M_ns"] + res["C_ns"] + res["G_ns"])
                results.append(res)
                print(json.dumps(res), flush=True)
    print()
    print(table(results))
    for r in results:
        if "pinocchio" in r:
            p = r["pinocchio"]
            print(f"{r['robot']}: Pinocchio crba {p['crba_ns']:.0f} + Coriolis {p['coriolis_ns']:.0f} + gravity "
                  f"{p['gravity_ns']:.0f} = {p['total_ns']:.0f} ns; smcgen M + C + G "
                  f"{r['M_ns'] + r['C_ns'] + r['G_ns']:.0f} ns: {r['pinocchio_ratio']:.2f}x")
        if "direct_ops" in r:
            print(f"{r['robot']}: direct expansion ops {r['direct_ops']}, recursive "
                  f"{ {k: r['ops'][k] for k in ('M', 'C', 'G')} }")
    if args.json:
        args.json.write_text(json.dumps({"results": results, "load": os.getloadavg(), **extra}, indent=1))
    if args.plot:
        plot(results, args.plot)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
