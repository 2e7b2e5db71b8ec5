#!/usr/bin/env python3
"""Benchmark identification (issue 13): smcgen identify and smcgen excite, wall time of the command.

1. `smcgen identify` on the pneumatic leg, 20 s log at 1 kHz of q (noise 1e-4 rad) and u, --known J
   (the joint fit of the rigid body and the actuators, case (a)): target <= 10 s.
2. `smcgen identify` on the UR5 with torque actuators, 30 s log at 1 kHz (q, qd, qdd, u): target <= 60 s.
3. `smcgen excite` on the UR5 (5 harmonics): target <= 30 s.
4. `smcgen identify` on the mixed Panda (examples/panda_mixed.yaml: pneumatic joints 1-3, torque
   4-7), a 10 s `q, u` log of `smcgen simulate` on a true plant off the file (J x 1/1.1, B x 1.15,
   E x 0.85, masses x 1.05), q noise 1e-4 rad and a 2^18 encoder, `--known J` (the file's
   uncertainty.J = 10 % propagated): target <= 60 s (issue 21). The direct-torque joints give
   their torque, so no output-error refinement runs.

`--before TREE` times every identify command also with another checkout's smcgen (e.g. `git
archive main | tar -x -C TREE`), interleaved rep by rep with this one's on the same logs, and
reports the per-rep ratio before / after.

Each is a subprocess (import included), `--reps` times, interleaved with the baseline
`python -c "import smcgen.identify.run"` (what any command pays before working), whose median is
reported beside. The leg's log comes from the batch simulator (generated controller and plant,
the file's own plant), the UR5's from smcgen's inverse dynamics along a Fourier motion.

The leg's identify includes the output-error refinement (the default when only q and u are logged).

Usage:  python benchmarks/bench_identify.py [--reps 3] [--only identify_leg,excite_ur5,identify_panda]
        [--before TREE] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import numpy as np  # noqa: E402
from _bench import REPO, machine_info, ratios, run, smcgen_command, summarize, verdict, with_repo_path  # noqa: E402

sys.path.insert(0, str(REPO / "tests"))
from identify_support import fourier, write_log  # noqa: E402

TARGETS = {"identify_leg": 10.0, "identify_ur5": 60.0, "excite_ur5": 30.0, "identify_panda": 60.0}
PANDA = REPO / "examples" / "panda_mixed.yaml"


def _leg_log(folder: Path) -> Path:
    import smcgen
    from smcgen.identify.excite import optimise, table
    from smcgen.sim import simulate_batch

    robot = smcgen.load(REPO / "examples" / "pneumatic_leg.yaml")
    ctl = smcgen.load_controller(smcgen.build(REPO / "examples" / "pneumatic_leg.yaml", out=folder / "leg"))
    _, rows = table(optimise(robot, 5, 0.2, 0), 20.0, 1e-3, list(robot.joint_names))
    res = simulate_batch(ctl, rows[:, 1:], 20.0, q0=rows[0, 1:3], record=("q", "u"))
    q = res.q[0] + np.random.default_rng(1).normal(0.0, 1e-4, res.q[0].shape)
    return write_log(folder / "leg.csv", rows[:, 0], list(robot.joint_names), q=q, u=res.u[0])


def _ur5_log(folder: Path) -> Path:
    import smcgen

    robot = smcgen.load(REPO / "examples" / "ur5_torque.yaml")
    t = np.arange(0.0, 30.0, 1e-3)
    q, qd, qdd = fourier(t, 6, seed=3, base=0.2, harmonics=5, amplitude=1.0)
    tau = np.asarray(robot.functions["tau"].map(len(t))(q.T, qd.T, qdd.T)).T
    return write_log(folder / "ur5.csv", t, list(robot.joint_names), q=q, qd=qd, qdd=qdd, u=tau)


def _panda_log(folder: Path) -> Path:
    """The Panda's 10 s q, u log (module docstring), through the CLI as a user makes it."""
    cli = smcgen_command()
    exc = folder / "panda_exc.csv"
    run([*cli, "excite", PANDA, "--out", exc, "--duration", 10], env=with_repo_path())
    run([*cli, "simulate", PANDA, "--out", folder / "panda", "--reference", f"file:{exc}", "--q0", f"file:{exc}",
         "--duration", 10, "--noise", "q=1e-4", "--rig", f"encoder.counts={2**18}",
         "--error", f"J={1 / 1.1:.12g},B=1.15,E=0.85,mass=1.05", "--no-plots"], env=with_repo_path(), check=False)
    full = folder / "panda" / "trajectory.csv"
    header = full.read_text().split("\n", 1)[0].split(",")
    keep = [i for i, h in enumerate(header) if h == "t" or h.startswith(("q[", "u["))]
    data = np.loadtxt(full, delimiter=",", skiprows=1, usecols=keep)
    out = folder / "panda_qu.csv"
    np.savetxt(out, data, delimiter=",", header=",".join(header[i] for i in keep), comments="", fmt="%.17g")
    return out


def _time(cmd: list, tree: Path | None = None) -> float:
    env = with_repo_path()
    if tree is not None:  # the other checkout's smcgen first on the path (and as -m's working folder)
        env["PYTHONPATH"] = str(tree) + os.pathsep + env["PYTHONPATH"]
    start = time.perf_counter()
    run(cmd, env=env, cwd=tree or REPO)
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--only", default=",".join(TARGETS), help="comma-separated measurements to run")
    ap.add_argument("--before", type=Path, default=None, help="another checkout: time its identify commands too")
    args = ap.parse_args(argv)
    only = [s for s in args.only.split(",") if s]
    unknown = sorted(set(only) - set(TARGETS))
    if unknown:
        ap.error(f"--only {unknown[0]}: not one of {', '.join(TARGETS)}")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        leg = _leg_log(folder) if "identify_leg" in only else None
        ur5 = _ur5_log(folder) if "identify_ur5" in only else None
        panda = _panda_log(folder) if "identify_panda" in only else None
        cli = smcgen_command()
        cmds = {
            "identify_leg": [*cli, "identify", REPO / "examples" / "pneumatic_leg.yaml", leg, "--known", "J",
                             "--base-frequency", "0.2", "--json"],
            "identify_ur5": [*cli, "identify", REPO / "examples" / "ur5_torque.yaml", ur5, "--base-frequency", "0.2", "--json"],
            "excite_ur5": [*cli, "excite", REPO / "examples" / "ur5_torque.yaml", "--out", folder / "exc.csv"],
            "identify_panda": [*cli, "identify", PANDA, panda, "--known", "J", "--base-frequency", "0.2", "--json"],
        }
        cmds = {k: v for k, v in cmds.items() if k in only}
        baseline_cmd = [sys.executable, "-c", "import smcgen.identify.run"]
        before = [k for k in cmds if k.startswith("identify")] if args.before is not None else []
        samples: dict[str, list[float]] = {k: [] for k in [*cmds, *(f"{k}_before" for k in before), "baseline_import"]}
        for _ in range(args.reps):
            for name, cmd in cmds.items():
                samples["baseline_import"].append(_time(baseline_cmd))
                samples[name].append(_time(cmd))
                if name in before:
                    samples[f"{name}_before"].append(_time(cmd, args.before))
    out = {"machine": machine_info(), "results": {k: summarize(v) for k, v in samples.items()}}
    out["ratios_before_over_after"] = {k: ratios(samples[f"{k}_before"], samples[k]) for k in before}
    print(f"{'measurement':<16} {'median s':>9} {'min s':>8} {'max s':>8}  verdict")
    for name, s in out["results"].items():
        note = (verdict(s["median"], TARGETS[name], "s") if name in TARGETS else
                f"the same with {args.before}" if name.endswith("_before") else "baseline: import smcgen.identify.run")
        print(f"{name:<16} {s['median']:>9.2f} {s['min']:>8.2f} {s['max']:>8.2f}  {note}")
    for name, r in out["ratios_before_over_after"].items():
        print(f"{name}: before / after per rep, median {r['median']:.2f} (min {r['min']:.2f}, max {r['max']:.2f})")
    print(f"load average at the start: {out['machine'].get('loadavg_start', 'n/a')}")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
