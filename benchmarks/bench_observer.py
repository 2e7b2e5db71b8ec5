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

Usage:  python benchmarks/bench_observer.py [--steps 200000] [--reps 11] [--cflags "-O2"] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import yaml

from _bench import REPO, compile_driver, run, summarize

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


def variant(base: Path, tmp: Path, name: str, observer: dict) -> Path:
    data = yaml.safe_load(base.read_text())
    data["name"] = name
    data["controller"]["observer"].update(observer)
    out = tmp / f"{name}.yaml"
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=200000)
    ap.add_argument("--reps", type=int, default=11)
    ap.add_argument("--cflags", default="-O2", help="flags for the core and the driver (default -O2, as the Makefile)")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    cflags = args.cflags.split()
    tmp = Path(tempfile.mkdtemp(prefix="bench-observer-"))
    obs = REPO / "examples" / "pneumatic_leg_observer.yaml"
    cases = [
        ("leg, full state (law only, baseline)", REPO / "examples" / "pneumatic_leg.yaml", None),
        ("leg, observer, 10 Euler sub-steps", obs, TARGET_LEG_US),
        ("leg, observer, 1 RK4 sub-step", variant(obs, tmp, "leg_obs_rk4", {"method": "rk4", "substeps": 1}), None),
        # A2's bounds still hold with one Euler sub-step (docs/observer.md): the cheapest setting.
        ("leg, observer, 1 Euler sub-step", variant(obs, tmp, "leg_obs_euler1", {"substeps": 1}), None),
    ]
    if UR5.exists():
        cases.append(("UR5 pneumatic, observer, 1 RK4 sub-step", UR5, TARGET_UR5_US))
    builds = [(label, *build(path, tmp, cflags), target) for label, path, target in cases]
    samples: dict[str, list[float]] = {label: [] for label, *_ in builds}
    for rep in range(args.reps):  # interleaved, order rotated: machine noise hits every build alike
        order = builds[rep % len(builds):] + builds[: rep % len(builds)]
        for label, _name, exe, _manifest, _target in order:
            samples[label].append(float(run([exe, args.steps, 1]).stdout.split()[0]))
    print(f"observer + controller step of the generated C ({' '.join(cflags)}), {args.steps} steps x {args.reps} reps, us per step")
    print(f"{'case':42s} {'median':>8s} {'p25':>8s} {'p75':>8s} {'min':>8s}  ops/sub-step  target")
    results = {}
    for label, name, _exe, manifest, target in builds:
        st = summarize(samples[label])
        p25, p50, p75, low = st["p25"], st["median"], st["p75"], st["min"]
        ops = manifest.get("observer", {}) or {}
        sub_ops = ops.get("substep_function", {}).get("operations", "-")
        verdict = ""
        if target is not None:
            verdict = (f"<= {target} us: MET ({target / p50:.2f}x headroom)" if p50 <= target
                       else f"<= {target} us: MISSED ({p50 / target:.2f}x over)")
        print(f"{label:42s} {p50:8.3f} {p25:8.3f} {p75:8.3f} {low:8.3f}  {str(sub_ops):>12s}  {verdict}")
        results[label] = {"robot": name, "median_us": p50, "p25_us": p25, "p75_us": p75, "min_us": low,
                          "samples_us": st["samples"], "substep_operations": sub_ops, "law_operations":
                          manifest["functions"]["law"]["operations"], "target_us": target}
    if not UR5.exists():
        print(f"UR5 case skipped: {UR5.relative_to(REPO)} does not exist (needs the URDF/tree work of issue 3)")
    if args.json:
        args.json.write_text(json.dumps({"cflags": cflags, "results": results}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
