#!/usr/bin/env python3
"""The full controller step against Pinocchio's computeRNEADerivatives, in one process (issue 15).

On every fixed-base arm and leg of example-robot-data with at most 12 joints that smcgen reads
(bench_pinocchio.ROBOTS without TIAGo Pro; legs with the trunk fixed), each joint driven by a
pneumatic actuator, the relative-degree-3 law whose τ̇ needs what computeRNEADerivatives gives
(the closest thing Pinocchio has). Per robot: a robot file around the URDF (robot_file below),
`smcgen build` (C only), and `<robot>_step` linked into shared objects (drivers/step_pool.c)
compiled with `-std=c99 -O3 -march=native` and with the build's default flags
(smcgen.emit.context.CORE_CFLAGS). One C++ program (cpp/step_rnead_timing.cpp, g++ -O3
-march=native, cached) loads them and times them beside computeRNEADerivatives in interleaved
rounds (order rotated), all over the same pool of 64 states: the step's measured (q, qd, qdd) are
Pinocchio's (q, v, a), joint by joint. Reported: best and median round, the median of per-round
ratios, target >= 2x.

Sizing, as examples/ur5_pneumatic.yaml does it: J = B * effort / i_max (the URDF's effort limit is
the actuator's largest steady torque), B = 10 1/s, i in +-0.02 A, E = J / 250 (ur5_pneumatic's
300 / 75000 and 60 / 14000: the velocity feedback needs the same share of the current range on
every joint). The step's code does not depend on these values (they are run-time parameters);
`--sizing-check ROBOT` also times that robot with ur5_pneumatic's default_actuator on every joint
(J = 75000, E = 300) in the same run.

Usage:  python benchmarks/bench_step_rnead.py [--robots ur5 panda ...] [--reps 200] [--rounds 1000] [--json FILE]
"""

from __future__ import annotations

import argparse
import ctypes
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np
import yaml

from _bench import SEED, callgrind, compile_driver, machine_info, markdown_table, run, speedup_verdict, summarize

import smcgen  # noqa: E402  (after _bench: this checkout's smcgen)
from bench_pinocchio import ROBOTS  # noqa: E402
from pinocchio_ref import erd_path, step_rnead_program, write_model  # noqa: E402
from smcgen import naming  # noqa: E402
from smcgen.emit.context import CORE_CFLAGS  # noqa: E402

TARGET = 2.0  # the step at least this much faster than computeRNEADerivatives
POOL = 64
B, I_MAX, J_UNIFORM, E_UNIFORM = 10.0, 0.02, 75000.0, 300.0  # examples/ur5_pneumatic.yaml
FLAGS = {"O3": "-std=c99 -O3 -march=native", "build": CORE_CFLAGS}
SIZE_LIMIT = 12


def robot_file(name: str, urdf: Path, folder: Path, sizing: str) -> Path:
    """A pneumatic robot file around a URDF; sizing "effort" (J from the URDF's effort) or "uniform"."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf))
    joints = {}
    for j in range(1, model.njoints):
        effort = float(model.effortLimit[model.joints[j].idx_v])
        J = B * effort / I_MAX if sizing == "effort" and effort > 0 else J_UNIFORM
        joints[model.names[j]] = {"actuator": {"type": "pneumatic", "J": J, "B": B, "E": J * E_UNIFORM / J_UNIFORM,
                                               "current": {"min": -I_MAX, "max": I_MAX}}}
    data = {"version": 1, "name": name, "urdf": str(urdf), "joints": joints,
            "default_limits": {"acceleration": 20},
            "controller": {"lambda1": 40, "lambda2": 400, "F": 20, "K": 5, "phi": 1.0, "switching": "sat",
                           "sample_time": 0.001, "measured": ["q", "qd", "qdd"]}}
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def pool(robot, rng: np.random.Generator, qd_scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """POOL states: y = (q, qd, qdd) (POOL, 3n) within the joints' limits and ref = (q_d .. qddd_d)
    (POOL, 4n) near them (a tracking error of a few mrad: the loop in service).

    qd is uniform in +-qd_scale/2 of the velocity limit. The step's cost depends on it (Pinocchio's
    does not): libm's tanh of the friction term qd/eps is cheap only for |qd/eps| > 22, so
    qd_scale 0.1 (a robot near rest) is the step's dearest case."""
    n, joints = robot.n, robot.description.joints
    lo = np.array([max(j.limits.position[0], -math.pi) if j.limits.position else -math.pi for j in joints])
    hi = np.array([min(j.limits.position[1], math.pi) if j.limits.position else math.pi for j in joints])
    # Capped: some URDFs (Solo, Bolt) give 1000 rad/s as "no limit".
    vel = np.array([min(j.limits.velocity or 4.0, 4.0) for j in joints])
    acc = np.array([min(j.limits.acceleration or 20.0, 20.0) for j in joints])
    q = rng.uniform(lo, hi, (POOL, n))
    qd = qd_scale * rng.uniform(-0.5 * vel, 0.5 * vel, (POOL, n))
    qdd = rng.uniform(-0.5 * acc, 0.5 * acc, (POOL, n))
    ref = np.hstack([q + rng.uniform(-0.01, 0.01, (POOL, n)), qd + rng.uniform(-0.05, 0.05, (POOL, n)),
                     qdd + rng.uniform(-0.5, 0.5, (POOL, n)), rng.uniform(-10.0, 10.0, (POOL, n))])
    return np.hstack([q, qd, qdd]), ref


def write_pools(robot, y: np.ndarray, ref: np.ndarray, spec: Path, pin_names: list[str], folder: Path) -> Path:
    """step_pool.h for the step objects and the same states in Pinocchio's joint order (pool.txt; Pinocchio's
    model `spec` from write_model, its joints `pin_names`)."""
    n = robot.n
    rows = lambda a: ",\n".join("{" + ", ".join(f"{x:.17g}" for x in row) + "}" for row in a)  # noqa: E731
    (folder / "step_pool.h").write_text(
        f"#define POOL {POOL}\nstatic const SMC(real_t) pool_y[POOL][SMC_M(NY)] = {{\n{rows(y)}}};\n"
        f"static const SMC(real_t) pool_ref[POOL][SMC_M(NREF)] = {{\n{rows(ref)}}};\n")
    lines = [line.split() for line in spec.read_text().splitlines()]
    codes = [words[1] for words in lines]
    index = {name: k for k, name in enumerate(robot.joint_names)}
    order = [index[name] for name in pin_names]
    out = []
    for k in range(POOL):
        q, qd, qdd = y[k, :n], y[k, n:2 * n], y[k, 2 * n:]
        qp = []
        for code, j in zip(codes, order):  # continuous joints: Pinocchio's q is (cos, sin)
            qp += [math.cos(q[j]), math.sin(q[j])] if code.startswith("C") else [q[j]]
        out.append(" ".join(f"{x:.17g}" for x in [*qp, *qd[order], *qdd[order]]))
    path = folder / "pool.txt"
    path.write_text(f"{POOL} {len(qp)} {n}\n" + "\n".join(out) + "\n")
    return path


def check_pool(robot, urdf: Path, y: np.ndarray, pool_txt: Path) -> float:
    """Pinocchio's rnea at the pool's (q, v, a) against smcgen's tau - Fv at (q, qd, qdd): the two
    sides get the same states (joint order, continuous joints' (cos, sin)). The largest relative error."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    n, worst = robot.n, 0.0
    index = [robot.joint_names.index(name) for name in model.names[1:]]
    for k, line in enumerate(pool_txt.read_text().splitlines()[1:]):
        x = np.array(line.split(), dtype=float)
        q, v, a = x[:model.nq], x[model.nq:model.nq + n], x[model.nq + n:]
        mine = np.asarray(robot.functions["tau"](y[k, :n], y[k, n:2 * n], y[k, 2 * n:])).ravel()
        mine -= np.asarray(robot.functions["Fv"](y[k, n:2 * n])).ravel()
        theirs = pin.rnea(model, data, q, v, a)
        worst = max(worst, float(np.max(np.abs(mine[index] - theirs)) / (1.0 + np.max(np.abs(theirs)))))
    if worst > 1e-9:
        raise SystemExit(f"{robot.name}: Pinocchio's rnea and smcgen's tau differ by {worst:.2g} on the pool")
    return worst


def step_object(folder: Path, robot_name: str, label: str) -> Path:
    """The step of the generated folder in a shared object (drivers/step_pool.c), flags FLAGS[label];
    checked: no error bit on any pool state (every timed step runs the law)."""
    cflags = [*FLAGS[label].split(), "-fPIC", "-shared", "-fvisibility=hidden", f"-I{folder.parent}"]
    so = compile_driver("step_pool.c", folder, robot_name, folder.parent / f"step_{label}.so", cflags)
    lib = ctypes.CDLL(str(so))
    saturated = ctypes.c_int(0)
    status = lib.bench_check(ctypes.byref(saturated))
    if status & ~1:
        raise SystemExit(f"{robot_name}: status {status} on the pool: a timed step would not run the law")
    return so


def callgrind_split(folder: Path, robot_name: str, steps: int = 6400) -> dict[str, float] | None:
    """Instructions per step by part (exclusive counts, -O3 -march=native -fno-inline so the parts stay
    functions): the law, the checks (finiteness sums, params_check), the rest of the step (clipping,
    hold, status), libm's sincos and its other calls (tanh, expm1). None without valgrind."""
    exe = compile_driver("step_pool.c", folder, robot_name, folder.parent / "step_callgrind",
                         [*FLAGS["O3"].split(), "-fno-inline", "-DSTEP_POOL_MAIN", f"-I{folder.parent}"])
    rows = callgrind(exe, [steps], f"{robot_name}_step", steps)
    if rows is None:
        return None
    parts = {"law": 0.0, "checks": 0.0, "rest of the step": 0.0, "libm sincos": 0.0, "libm other": 0.0}
    for count, where, fn in rows:
        if fn == f"{robot_name}_law":
            parts["law"] += count
        elif fn.endswith("_finite") or fn == f"{robot_name}_params_check":
            parts["checks"] += count
        elif fn == f"{robot_name}_step":
            parts["rest of the step"] += count
        elif "sincos" in fn or fn in ("sin", "cos") or fn.startswith(("__sin", "__cos")):
            parts["libm sincos"] += count
        elif "/math/" in where or "ieee754" in where or "libm" in where:
            parts["libm other"] += count
    parts["total"] = sum(parts.values())
    return parts


def bench(name: str, work: Path, exe: Path, reps: int, rounds: int, sizing_check: bool, qd_scale: float,
          callgrind: bool) -> dict:
    rel, kind, _ = ROBOTS[name]
    urdf = erd_path(rel)
    folder = work / name
    folder.mkdir()
    spec = folder / "model.pin.txt"
    pin_names = write_model(urdf, spec) or []
    path = robot_file(name, urdf, folder, "effort")
    robot = smcgen.load(path)
    if robot.n > SIZE_LIMIT:
        return {"robot": name, "skipped": f"more than {SIZE_LIMIT} joints"}
    if sorted(pin_names) != sorted(robot.joint_names):
        return {"robot": name, "skipped": "Pinocchio's joints are not smcgen's one by one"}
    gen = smcgen.build(path, out=folder / "gen", python=False)
    manifest = json.loads((gen / naming.MANIFEST).read_text())
    y, ref = pool(robot, np.random.default_rng(SEED), qd_scale)
    pool_txt = write_pools(robot, y, ref, spec, pin_names, folder)
    tau_error = check_pool(robot, urdf, y, pool_txt)
    objects = {label: step_object(gen, name, label) for label in FLAGS}
    if sizing_check:  # the same robot sized uniformly: only the parameter values differ
        other = folder / "uniform"
        other.mkdir()
        upath = robot_file(name, urdf, other, "uniform")
        (other / "step_pool.h").write_text((folder / "step_pool.h").read_text())
        objects["O3 uniform J"] = step_object(smcgen.build(upath, out=other / "gen", python=False), name, "O3")
    out = run([exe, spec, pool_txt, reps, rounds, *objects.values()]).stdout.splitlines()
    t = {line.split("\t")[0]: [float(x) for x in line.split("\t")[1:]] for line in out}
    pin_t = t["rnead"]
    res = {"robot": name, "kind": kind, "n": robot.n, "law_ops": manifest["functions"]["law"]["operations"],
           "rnead_ns": summarize(pin_t), "step_ns": {}, "ratio": {}, "ratio_best": {}}
    for label, so in objects.items():
        res["step_ns"][label] = summarize(t[str(so)])
        res["ratio"][label] = summarize([p / s for p, s in zip(pin_t, t[str(so)])])["median"]
        res["ratio_best"][label] = min(pin_t) / min(t[str(so)])
    sat = ctypes.c_int(0)
    ctypes.CDLL(str(objects["O3"])).bench_check(ctypes.byref(sat))
    res["saturated_share"] = sat.value / POOL
    res["tau_vs_rnea"] = tau_error
    if callgrind or res["ratio"]["O3"] < TARGET:  # a miss is always explained
        res["callgrind"] = callgrind_split(gen, name)
    return res


def report(results: list[dict]) -> str:
    head = ("| robot | kind | n | law ops | step ns -O3 native (best / median) | step ns build flags | "
            "computeRNEADerivatives ns | ratio (median of rounds; best/best) | ratio, build flags | target >= 2x |")

    def row(r: dict) -> str:
        s, b, p = r["step_ns"]["O3"], r["step_ns"]["build"], r["rnead_ns"]
        return (f"| {r['robot']} | {r['kind']} | {r['n']} | {r['law_ops']} | {s['min']:.0f} / {s['median']:.0f} | "
                f"{b['min']:.0f} / {b['median']:.0f} | {p['min']:.0f} / {p['median']:.0f} | {r['ratio']['O3']:.2f}x; "
                f"{r['ratio_best']['O3']:.2f}x | {r['ratio']['build']:.2f}x | {speedup_verdict(r['ratio']['O3'], TARGET)} |")

    rows = [markdown_table(head, results, row)]
    for r in results:
        if "O3 uniform J" in r.get("step_ns", {}):
            u, s = r["step_ns"]["O3 uniform J"], r["step_ns"]["O3"]
            rows.append(f"\nsizing check, {r['robot']}: J from the URDF effort {s['min']:.1f} / {s['median']:.1f} ns, "
                        f"uniform J = {J_UNIFORM:g} {u['min']:.1f} / {u['median']:.1f} ns (best / median)")
    split = [r for r in results if r.get("callgrind")]
    if split:
        parts = list(split[0]["callgrind"])
        rows.append("\ncallgrind, instructions per step (-fno-inline):\n" + markdown_table(
            "| robot | " + " | ".join(parts) + " |", split,
            lambda r: f"| {r['robot']} | " + " | ".join(f"{r['callgrind'][k]:.0f}" for k in parts) + " |"))
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    names = [k for k, (_, kind, _) in ROBOTS.items() if kind in ("arm", "legs")]
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", nargs="*", default=names)
    # Short rounds (a 12-joint computeRNEADerivatives round ~1.4 ms), well under the scheduler's 4 ms
    # time slice: on a shared machine a preemption then spoils few rounds, and not the median.
    ap.add_argument("--reps", type=int, default=200, help="calls per round")
    ap.add_argument("--rounds", type=int, default=1000)
    ap.add_argument("--sizing-check", default="ur5", help="robot also timed with the uniform sizing ('' for none)")
    ap.add_argument("--qd-scale", type=float, default=1.0, help="factor on the pool's velocities (0.1: near rest)")
    ap.add_argument("--callgrind", action="store_true", help="instruction split of every robot's step (always for a miss)")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    info = machine_info()
    exe = step_rnead_program()
    results = []
    with tempfile.TemporaryDirectory(prefix="smcgen-step-rnead-") as tmp:
        for name in args.robots:
            results.append(bench(name, Path(tmp), exe, args.reps, args.rounds, name == args.sizing_check,
                                 args.qd_scale, args.callgrind))
            print(json.dumps({k: v for k, v in results[-1].items() if k not in ("rnead_ns", "step_ns")}), flush=True)
    load_end = list(os.getloadavg())
    print(f"\n{info['cpu_model']}, {info['cpus_usable']} usable cores, {info['compiler']}; load average at start "
          f"{info['loadavg_start'][0]:.2f}, at the end {load_end[0]:.2f}; {args.rounds} rounds of {args.reps} calls, "
          f"pool of {POOL} states, qd scale {args.qd_scale:g}; flags: O3 = {FLAGS['O3']}, build = {FLAGS['build']}")
    print(report(results))
    if args.json:
        args.json.write_text(json.dumps({"machine": info, "loadavg_end": load_end, "flags": FLAGS,
                                         "reps": args.reps, "rounds": args.rounds, "qd_scale": args.qd_scale,
                                         "results": results}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
