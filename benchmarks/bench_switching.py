#!/usr/bin/env python3
"""Benchmark the step of the switching laws of docs/equations.md §6 (issue 12), ratios in the same run.

Builds the leg with `sat` (examples/pneumatic_leg.yaml, the baseline), `implicit`
(examples/pneumatic_leg_implicit.yaml: full M-hat, coordinate descent + active-set step) and
`super_twisting` (examples/pneumatic_leg_super_twisting.yaml), and the pneumatic UR5
(examples/ur5_pneumatic.yaml) with `sat` and with `implicit` (full 6x6 M-hat). The C driver
drivers/step_timing.c runs `<robot>_step` over 1024 pseudo-random (y, ref) sets (the same for
every build; most of them put several joints off the surface, the implicit solve's full path),
`--steps` steps per rep, `--reps` reps interleaved across the builds (order rotated, so machine
noise hits them alike).
Ratios are medians of per-rep ratios against the same-run `sat` build of the same robot.

Targets: leg implicit <= 1.5x sat, leg super-twisting <= 1.2x sat, UR5 implicit <= 1.3 us.

Usage:  python benchmarks/bench_switching.py [--steps 200000] [--reps 11] [--cflags "-O2"] [--sweeps N] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path


from _bench import REPO, compile_driver, machine_info, ratios, robot_variant, run, summarize

import smcgen  # noqa: E402  (after _bench: this checkout's smcgen)
from smcgen import naming  # noqa: E402

EX = REPO / "examples"
TARGETS = {"leg implicit": ("ratio", 1.5), "leg super_twisting": ("ratio", 1.2), "UR5 implicit": ("us", 1.3)}
BASE = {"leg implicit": "leg sat", "leg super_twisting": "leg sat", "UR5 implicit": "UR5 sat"}


def build(robot_file: Path, tmp: Path, cflags: list[str]) -> tuple[Path, dict]:
    """Generate the C (no Python binding) and compile the driver; (binary, manifest)."""
    robot = smcgen.load(robot_file)
    folder = smcgen.build(robot_file, out=tmp / robot.name, python=False)
    manifest = json.loads((folder / naming.MANIFEST).read_text())
    return compile_driver("step_timing.c", folder, robot.name, folder / "bench", cflags), manifest


def implicit_variant(base: Path, tmp: Path, name: str, sweeps: int | None) -> Path:
    def edit(ctl: dict) -> None:
        ctl.pop("phi", None)
        ctl["switching"] = "implicit"
        if sweeps is not None:
            ctl["sweeps"] = sweeps

    return robot_variant(base, tmp, name, edit)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=200000)
    ap.add_argument("--reps", type=int, default=11)
    ap.add_argument("--cflags", default="-O2", help="flags for the core and the driver (default -O2, as the Makefile)")
    ap.add_argument("--sweeps", type=int, default=None, help="override the implicit law's sweeps (default: the file's)")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    cflags = args.cflags.split()
    tmp = Path(tempfile.mkdtemp(prefix="bench-switching-"))
    leg_implicit = EX / "pneumatic_leg_implicit.yaml"
    if args.sweeps is not None:
        leg_implicit = implicit_variant(EX / "pneumatic_leg.yaml", tmp, "leg_implicit", args.sweeps)
    cases = {
        "leg sat": EX / "pneumatic_leg.yaml",
        "leg implicit": leg_implicit,
        "leg super_twisting": EX / "pneumatic_leg_super_twisting.yaml",
        "UR5 sat": EX / "ur5_pneumatic.yaml",
        "UR5 implicit": implicit_variant(EX / "ur5_pneumatic.yaml", tmp, "ur5_implicit", args.sweeps),
    }
    builds = {label: build(path, tmp, cflags) for label, path in cases.items()}
    labels = list(builds)
    samples: dict[str, list[float]] = {label: [] for label in labels}
    for rep in range(args.reps):
        for label in labels[rep % len(labels):] + labels[: rep % len(labels)]:
            samples[label].append(float(run([builds[label][0], args.steps, 1]).stdout.split()[0]) / 1000.0)
    info = machine_info()
    print(f"{info['cpu_model']}, {info['cpus_usable']} usable cores, load {info['loadavg_start']}, {info['compiler']}")
    print(f"C step of the generated controller ({' '.join(cflags)}), {args.steps} steps x {args.reps} reps, us per step")
    print(f"{'case':22s} {'median':>8s} {'p25':>8s} {'p75':>8s} {'min':>8s} {'law ops':>8s} {'ratio':>7s}  target")
    results = {}
    for label in labels:
        st = summarize(samples[label])
        ops = builds[label][1]["functions"]["law"]["operations"]
        ratio = None
        if label in BASE:
            ratio = ratios(samples[label], samples[BASE[label]])["median"]
        verdict = ""
        if label in TARGETS:
            kind, limit = TARGETS[label]
            value = ratio if kind == "ratio" else st["median"]
            unit = "x sat" if kind == "ratio" else "us"
            verdict = (f"<= {limit} {unit}: MET ({limit / value:.2f}x headroom)" if value <= limit
                       else f"<= {limit} {unit}: MISSED ({value / limit:.2f}x over)")
        rtext = f"{ratio:7.2f}" if ratio is not None else f"{'-':>7s}"
        print(f"{label:22s} {st['median']:8.3f} {st['p25']:8.3f} {st['p75']:8.3f} {st['min']:8.3f} {ops:8d} {rtext}  {verdict}")
        results[label] = {"median_us": st["median"], "p25_us": st["p25"], "p75_us": st["p75"], "min_us": st["min"],
                          "samples_us": st["samples"], "law_operations": ops, "ratio": ratio}
    if args.json:
        args.json.write_text(json.dumps({"machine": info, "cflags": cflags, "results": results}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
