#!/usr/bin/env python3
"""Benchmark the observer + controller step of the generated C (issue 5).

Builds the position-only leg (examples/pneumatic_leg_observer.yaml: 10 explicit Euler
sub-steps per sample) and, as a same-run baseline, the full-state leg
(examples/pneumatic_leg.yaml, law only), plus an RK4 variant (1 sub-step). The C driver drivers/observer_step.c
runs `<robot>_step` in closed loop order on a sine measurement (the observer state evolves as in
service), `--steps` steps per rep, `--reps` reps interleaved across the builds; it reports the
median, p25-p75 and min per step, and the target (<= 0.5 us with 10 Euler sub-steps).

The UR5 case of the issue (pneumatic UR5, 1 RK4 sub-step, <= 3 us) needs the URDF/tree work: it
runs when examples/ur5_pneumatic_observer.yaml exists and is skipped (and said so) otherwise.

Every observer build is timed twice: with `observer.f4: sample` (the default: the model part
f4-hat once per sample) and, as the same-run baseline of issue 15, with `f4: substep` (f4-hat at
every sub-step and RK4 stage). With valgrind installed, each build is also counted under callgrind
(compiled with -fno-inline so that the parts stay functions): instructions per step in the law,
the observer's model part, its sub-steps, and the rest of the step (checks, clipping), libm
included in the part that calls it.

Usage:  python benchmarks/bench_observer.py [--steps 200000] [--reps 11] [--cflags "-O2"] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path


from _bench import REPO, callgrind, compile_driver, robot_variant, run, summarize

import smcgen  # noqa: E402  (after _bench: this checkout's smcgen)
from smcgen import naming  # noqa: E402

TARGET_LEG_US = 0.5
TARGET_UR5_US = 3.0
UR5 = REPO / "examples" / "ur5_pneumatic_observer.yaml"


def build(robot_file: Path, tmp: Path, cflags: list[str]) -> tuple[str, Path, dict]:
    """Generate the C (no Python binding), compile it with drivers/observer_step.c; (name, binary, manifest)."""
    robot = smcgen.load(robot_file)
    folder = smcgen.build(robot_file, out=tmp / robot.name, python=False)
    manifest = json.loads((folder / naming.MANIFEST).read_text())
    exe = compile_driver("observer_step.c", folder, robot.name, folder / "bench", cflags)
    return robot.name, exe, manifest


PARTS = {"law": "_law", "observer model": "_observer_model", "observer sub-steps": "_observer_substep"}


def callgrind_parts(name: str, exe: Path, cflags: list[str], steps: int = 2000) -> dict[str, float] | None:
    """Instructions per step (inclusive, libm included) of the step and of each part; None without valgrind."""
    folder = exe.parent
    counted = compile_driver("observer_step.c", folder, name, folder / "bench-noinline", [*cflags, "-fno-inline"])
    rows = callgrind(counted, [steps, 1], f"{name}_step", steps, inclusive=True)
    if rows is None:
        return None
    incl: dict[str, float] = {}
    for count, _, fn in rows:
        incl.setdefault(fn, count)
    step = incl.get(f"{name}_step")
    if step is None:
        return None
    parts = {label: incl.get(name + suffix, 0.0) for label, suffix in PARTS.items()}
    parts["rest of the step"] = step - sum(parts.values())
    return {"step": step, **parts}


def variant(base: Path, tmp: Path, name: str, observer: dict) -> Path:
    return robot_variant(base, tmp, name, lambda ctl: ctl["observer"].update(observer))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=200000)
    ap.add_argument("--reps", type=int, default=11)
    ap.add_argument("--cflags", default="-O2", help="flags for the core and the driver (default -O2, as the Makefile)")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--no-callgrind", action="store_true", help="skip the instruction counts per part")
    ap.add_argument("--pinocchio", action="store_true",
                    help="also time Pinocchio's computeRNEADerivatives on the UR5 (needs g++ and pin; cached build)")
    args = ap.parse_args()
    cflags = args.cflags.split()
    tmp = Path(tempfile.mkdtemp(prefix="bench-observer-"))
    obs = REPO / "examples" / "pneumatic_leg_observer.yaml"
    cases = [
        ("leg, full state (law only, baseline)", REPO / "examples" / "pneumatic_leg.yaml", None),
        ("leg, observer, 10 Euler sub-steps", obs, TARGET_LEG_US),
        ("  leg 10 Euler, f4 at every sub-step", variant(obs, tmp, "leg_obs_f4sub", {"f4": "substep"}), None),
        ("leg, observer, 1 RK4 sub-step", variant(obs, tmp, "leg_obs_rk4", {"method": "rk4", "substeps": 1}), None),
        ("  leg 1 RK4, f4 at every stage", variant(obs, tmp, "leg_obs_rk4_f4sub",
                                               {"method": "rk4", "substeps": 1, "f4": "substep"}), None),
        # A2's bounds still hold with one Euler sub-step (docs/observer.md): the cheapest setting.
        ("leg, observer, 1 Euler sub-step", variant(obs, tmp, "leg_obs_euler1", {"substeps": 1}), None),
    ]
    if UR5.exists():
        cases.append(("UR5 pneumatic, observer, 1 RK4 sub-step", UR5, TARGET_UR5_US))
        cases.append(("  UR5 1 RK4, f4 at every stage", variant(UR5, tmp, "ur5_obs_f4sub", {"f4": "substep"}), None))
    builds = [(label, *build(path, tmp, cflags), target) for label, path, target in cases]
    samples: dict[str, list[float]] = {label: [] for label, *_ in builds}
    for rep in range(args.reps):  # interleaved, order rotated: machine noise hits every build alike
        order = builds[rep % len(builds):] + builds[: rep % len(builds)]
        for label, _name, exe, _manifest, _target in order:
            samples[label].append(float(run([exe, args.steps, 1]).stdout.split()[0]))
    print(f"observer + controller step of the generated C ({' '.join(cflags)}), {args.steps} steps x {args.reps} reps, us per step")
    print(f"{'case':42s} {'median':>8s} {'p25':>8s} {'p75':>8s} {'min':>8s}  ops/sub-step  ops/model  target")
    results = {}
    for label, name, _exe, manifest, target in builds:
        st = summarize(samples[label])
        p25, p50, p75, low = st["p25"], st["median"], st["p75"], st["min"]
        ops = manifest.get("observer", {}) or {}
        sub_ops = ops.get("substep_function", {}).get("operations", "-")
        model_ops = ops.get("model_function", {}).get("operations", "-")
        verdict = ""
        if target is not None:
            verdict = (f"<= {target} us: MET ({target / p50:.2f}x headroom)" if p50 <= target
                       else f"<= {target} us: MISSED ({p50 / target:.2f}x over)")
        print(f"{label:42s} {p50:8.3f} {p25:8.3f} {p75:8.3f} {low:8.3f}  {str(sub_ops):>12s}  {str(model_ops):>9s}  {verdict}")
        results[label] = {"robot": name, "median_us": p50, "p25_us": p25, "p75_us": p75, "min_us": low,
                          "samples_us": st["samples"], "substep_operations": sub_ops, "model_operations": model_ops,
                          "law_operations": manifest["functions"]["law"]["operations"], "target_us": target}
    if args.pinocchio and UR5.exists():
        from pinocchio_ref import pinocchio_ns, pinocchio_program

        pin = pinocchio_ns(pinocchio_program(), REPO / "examples" / "urdf" / "ur5_robot.urdf", tmp)
        ur5 = results["UR5 pneumatic, observer, 1 RK4 sub-step"]
        ratio = ur5["median_us"] * 1e3 / pin["rnea_derivatives_ns"]
        verdict = "MET" if ratio <= 1.0 else f"MISSED ({ratio:.2f}x)"
        print(f"\nPinocchio computeRNEADerivatives on the UR5 (g++ -O3 -march=native, best of 200 rounds): "
              f"{pin['rnea_derivatives_ns']:.0f} ns; UR5 observer step (median) / it = {ratio:.2f}x "
              f"(min: {ur5['min_us'] * 1e3 / pin['rnea_derivatives_ns']:.2f}x); target <= 1x: {verdict}")
        results["pinocchio"] = {**pin, "ratio_median": ratio}
    if not args.no_callgrind:
        print("\ncallgrind, instructions per step (inclusive, libm included; compiled with -fno-inline):")
        print(f"{'case':42s} {'step':>8s} " + " ".join(f"{k:>18s}" for k in [*PARTS, "rest of the step"]))
        for label, name, exe, _manifest, _target in builds:
            parts = callgrind_parts(name, exe, cflags)
            results[label]["callgrind"] = parts
            if parts is None:
                print(f"{label:42s} (valgrind or callgrind_annotate missing)")
                continue
            print(f"{label:42s} {parts['step']:8.0f} " + " ".join(f"{parts[k]:18.0f}" for k in [*PARTS, "rest of the step"]))
    if not UR5.exists():
        print(f"UR5 case skipped: {UR5.relative_to(REPO)} does not exist (needs the URDF/tree work of issue 3)")
    if args.json:
        args.json.write_text(json.dumps({"cflags": cflags, "results": results}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
