#!/usr/bin/env python3
"""Benchmark the Panda workflow of issue 21 step by step, and the identification errors it gives.

The steps a new user runs on examples/panda_mixed.yaml (pneumatic joints 1-3, torque joints 4-7),
each a subprocess of this checkout's CLI (import included), timed once:

  check -> build (no object cache, as on a new machine) -> simulate (the file's scenario) -> robustness (--samples) -> excite (10 s) ->
  simulate the excitation on a "true" plant (TRUTH factors, q noise and an encoder as a rig has
  them; of its log only t, q, u kept, what a rig logs) -> identify (the default: with the output-error refinement; --known J, the file's J
  being 10 % off the true plant's) -> tune (--tune-budget, small campaigns) -> the C from an own
  CMake project (add_subdirectory of the generated folder, a main that runs the step at rest).

Then, per identified parameter of the pneumatic joints (J held; B, E fitted) and per rigid-body
base parameter: the truth (the plant's parameters), the identified value, the written interval
(value x (1 +- written uncertainty)) and whether the truth is inside. The baseline
`python -c "import smcgen"` is timed beside (what every command pays before working).

Usage:  python benchmarks/bench_panda_workflow.py [--out DIR] [--json out.json] [--samples 100]
        [--tune-budget 60] [--skip tune,robustness]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import numpy as np  # noqa: E402
from _bench import REPO, machine_info, run, smcgen_command, with_repo_path  # noqa: E402

ROBOT = REPO / "examples" / "panda_mixed.yaml"
# The true plant against the file: joints 1-3's J_true = J_file / 1.1 (the file's J, held by
# --known J, 10 % off; the truth within the file's uncertainty.J = 0.1 of it), B and E 15 % off,
# every link 5 % heavier.
TRUTH = {"J": 1 / 1.1, "B": 1.15, "E": 0.85, "mass": 1.05}
NOISE_Q = 1e-4  # rad, on top of the encoder
ENCODER = 2**18  # counts per revolution
STEPS = ("check", "build", "simulate", "robustness", "excite", "log", "identify", "tune", "cmake")

MAIN_C = r"""
#include <stdio.h>
#include "panda_mixed.h"
int main(void) {
    static panda_mixed_ctl_t c;
    panda_mixed_real_t y[PANDA_MIXED_NY] = {0}, ref[PANDA_MIXED_NREF] = {0}, u[PANDA_MIXED_N];
    int k, status = 0;
    panda_mixed_init(&c);
    for (k = 0; k < 1000; ++k) { status = panda_mixed_step(&c, y, ref, u); }
    printf("status %d u0 %.6g\n", status, (double)u[0]);
    return status;
}
"""

CMAKE = """cmake_minimum_required(VERSION 3.13)
project(own C)
add_subdirectory({gen} gen)
add_executable(own main.c)
target_link_libraries(own panda_mixed)
"""


def _timed(cmd: list, ok_codes: tuple[int, ...] = (0,), **env: str) -> float:
    start = time.perf_counter()
    proc = run(cmd, env={**with_repo_path(), **env}, check=False)
    took = time.perf_counter() - start
    if proc.returncode not in ok_codes:
        tail = "\n".join((proc.stderr.strip() or proc.stdout.strip()).splitlines()[-8:])
        raise RuntimeError(f"{' '.join(map(str, cmd))} -> {proc.returncode}\n{tail}")
    return took


def q_and_u(full: Path, out: Path) -> Path:
    """The columns a rig logs of simulate's trajectory: t, q[j] (measured: noise, encoder), u[j]."""
    header = full.read_text().split("\n", 1)[0].split(",")
    keep = [i for i, h in enumerate(header) if h == "t" or h.startswith(("q[", "u["))]
    np.savetxt(out, np.loadtxt(full, delimiter=",", skiprows=1, usecols=keep), delimiter=",",
               header=",".join(header[i] for i in keep), comments="", fmt="%.17g")
    return out


def truth_table(identified: Path, out: Path) -> list[dict]:
    """Per identified quantity: truth, identified, written interval, inside (see the module docstring);
    out: identify's --json report."""
    import smcgen
    from smcgen.identify.fit import free_columns
    from smcgen.identify.regressor import Regressor, base_of, prior_vector
    from smcgen.identify.run import random_stack

    report = json.loads(out.read_text())
    model = smcgen.load(ROBOT)
    robot = model.description
    written = smcgen.load(identified).description
    unc = written.uncertainty
    rows = []
    joints = [k.name for k in robot.joints]
    for e in report["parameters"]:
        joint, _, key = e["parameter"].partition(".")
        if joint not in joints or key not in ("J", "B", "E"):
            continue
        j = joints.index(joint)
        truth = getattr(robot.joints[j].actuator, key) * TRUTH.get(key, 1.0)
        u = np.atleast_1d(getattr(unc, key))
        u = float(u[j] if u.size > 1 else u[0])
        value = getattr(written.joints[j].actuator, key)
        rows.append({"name": e["parameter"], "truth": truth, "identified": e["identified"], "written": value,
                     "interval": [value * (1 - u), value * (1 + u)], "inside": abs(value - truth) <= u * abs(value),
                     "written_uncertainty": u, "identifiable": e["identifiable"]})
    # Rigid body: the base parameters of the true plant (every link's mass x TRUTH["mass"]).
    names = [j.name for j in robot.joints]
    reg = Regressor(model.kinematics, np.array(robot.gravity, dtype=float), names)
    pi0 = prior_vector(robot)
    heavier = [j.model_copy(update={"body": j.body.model_copy(update={"mass": j.body.mass * TRUTH["mass"]})})
               for j in robot.joints]  # the plant's mass factor: the mass alone, com and inertia about it kept
    pi_true = prior_vector(robot.model_copy(update={"joints": heavier}))
    free = free_columns(reg.names, len(names), {"rigid", "friction"})
    base = base_of(random_stack(reg, robot)[:, free])
    beta_true = base.of(pi_true[free])
    pi_written = prior_vector(smcgen.load(identified).description) if written.joints else pi0
    beta_written = base.of(pi_written[free])
    for i, e in enumerate(report["parameters"][: base.rank]):
        rows.append({"name": e["parameter"][:60], "truth": float(beta_true[i]), "identified": e["identified"],
                     "written": float(beta_written[i]), "sigma": e["sigma"],
                     "inside": abs(e["identified"] - beta_true[i]) <= 3 * e["sigma"], "identifiable": e["identifiable"]})
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="keep the workflow's files here")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--samples", type=int, default=100, help="robustness runs")
    ap.add_argument("--tune-budget", default="60", help="tune --budget")
    ap.add_argument("--skip", default="", help="comma-separated steps to skip")
    ap.add_argument("--identify-args", default="", help="extra identify options, space-separated")
    args = ap.parse_args(argv)
    skip = {s for s in args.skip.split(",") if s}
    tmp = tempfile.TemporaryDirectory()
    d = args.out or Path(tmp.name)
    d.mkdir(parents=True, exist_ok=True)
    cli = smcgen_command()
    gen = d / "gen"
    factors = ",".join(f"{k}={v:.12g}" for k, v in TRUTH.items())
    cmds = {
        "check": ([*cli, "check", ROBOT], (0, 1)),
        "build": ([*cli, "build", ROBOT, "--out", gen], (0,)),
        "simulate": ([*cli, "simulate", ROBOT, "--out", d / "sim", "--controller", gen, "--no-plots"], (0, 1)),
        "robustness": ([*cli, "robustness", ROBOT, "--samples", args.samples, "--controller", gen, "--out", d / "rob"],
                       (0, 1)),
        "excite": ([*cli, "excite", ROBOT, "--out", d / "exc.csv", "--duration", 10], (0,)),
        "log": ([*cli, "simulate", ROBOT, "--out", d / "log", "--controller", gen, "--reference", f"file:{d / 'exc.csv'}",
                 "--q0", f"file:{d / 'exc.csv'}", "--duration", 10, "--noise", f"q={NOISE_Q:g}",
                 "--rig", f"encoder.counts={ENCODER}", "--error", factors, "--no-plots"], (0, 1)),
        "identify": ([*cli, "identify", ROBOT, d / "qu.csv", "--known", "J", "--base-frequency", "0.2",
                      "--out", d / "identified.yaml", "--json", *args.identify_args.split()], (0,)),
        "tune": ([*cli, "tune", ROBOT, "--out", d / "tuned.yaml", "--samples", 16, "--budget", args.tune_budget,
                  "--validate", 200], (0, 1)),
    }
    times = {"baseline_import": _timed([sys.executable, "-c", "import smcgen"])}
    load = machine_info().get("loadavg_start", "n/a")
    for step in STEPS:
        if step in skip:
            continue
        if step == "cmake":
            own = d / "own"
            own.mkdir(exist_ok=True)
            (own / "main.c").write_text(MAIN_C)
            (own / "CMakeLists.txt").write_text(CMAKE.format(gen=gen.as_posix()))
            start = time.perf_counter()
            run(["cmake", "-S", own, "-B", own / "build", "-DCMAKE_BUILD_TYPE=Release"])
            run(["cmake", "--build", own / "build", "-j", "2"])
            proc = run([own / "build" / "own"], check=False)
            times[step] = time.perf_counter() - start
            print(f"cmake: {proc.stdout.strip()}", flush=True)
            continue
        cmd, ok = cmds[step]
        if step == "identify":
            q_and_u(d / "log" / "trajectory.csv", d / "qu.csv")
            proc_start = time.perf_counter()
            proc = run(cmd, env=with_repo_path(), check=False)
            times[step] = time.perf_counter() - proc_start
            if proc.returncode:
                raise RuntimeError(proc.stderr[-2000:])
            (d / "identify.json").write_text(proc.stdout)
            (d / "identify.err").write_text(proc.stderr)
        elif step == "build":  # as on a new machine: no compiled objects cached (smcgen/bind/objcache.py)
            times[step] = _timed(cmd, ok, SMCGEN_CACHE_DIR="off")
        else:
            times[step] = _timed(cmd, ok)
        print(f"{step:<12} {times[step]:8.1f} s", flush=True)
    out = {"machine": machine_info(), "load_start": load, "times": times, "truth_factors": TRUTH}
    if "identify" not in skip:
        out["table"] = truth_table(d / "identified.yaml", d / "identify.json")
        print(f"{'parameter':<40} {'truth':>12} {'identified':>12} {'written':>12}  interval / 3 sigma  inside")
        for r in out["table"]:
            span = (f"[{r['interval'][0]:.5g}, {r['interval'][1]:.5g}]" if "interval" in r
                    else f"+-{3 * r['sigma']:.3g}")
            print(f"{r['name']:<40} {r['truth']:>12.5g} {r['identified']:>12.5g} {r['written']:>12.5g}  {span}  "
                  f"{r['inside']} {'' if r['identifiable'] else '(not written)'}")
    print(f"load average at the start: {load}; baseline import {times['baseline_import']:.2f} s")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
