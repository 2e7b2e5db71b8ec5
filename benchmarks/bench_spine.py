#!/usr/bin/env python3
"""Benchmark the smcgen spine: generated C step, Python binding, and `smcgen build`.

Each measurement is repeated and reported as median and spread, beside a baseline
measured in the same run (interleaved with it, so machine noise hits both alike):

  1. C step       `<robot>_step` in compiled C (cc -O2, the driver drivers/spine.c timing
                  10^6 steps/rep over precomputed random inputs), against CasADi's own
                  generated C of the same law (`casadi.CodeGenerator` on
                  `r.control_law.function`, same flags, arg/res/iw/w convention).
                  Also the bare smcgen law (no input checks, no clipping), like for like
                  with CasADi's `law()`, and optionally callgrind instruction counts.
  2. Python step  `ctl.step(y, ref)` of the generated binding, against a ctypes call of
                  the same compiled step and against CasADi's Python Function call.
  3. Build        wall time of `smcgen build <robot> --out <fresh dir>` as a subprocess
                  (generation + checks + compilation), against `python -c "import smcgen"`.

Usage:  python benchmarks/bench_spine.py [--json results.json] [--quick] [--keep]
See benchmarks/README.md for how to read the output.
"""

from __future__ import annotations

import argparse
import ctypes
import gc
import json
import operator
import os
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import _bench
from _bench import REPO, SEED, compile_driver, machine_info, ratios, run, summarize
from smcgen import naming

DEFAULT_ROBOT = REPO / "examples" / "pneumatic_leg.yaml"

TARGET_C_US = 0.1  # per controller step, compiled C
TARGET_PY_US = 1.0  # per controller step, through the Python binding
TARGET_BUILD_S = 10.0  # `smcgen build` wall time, compilation included

NSETS = 1024  # distinct (y, ref) input sets, cycled (power of two; ~115 kB, stays in L2)


# ---------------------------------------------------------------------------------------
# 3. Build wall time (run first: it also produces the folder the other parts use)


def bench_build(robot_file: Path, tmp: Path, reps: int) -> tuple[dict, Path]:
    build_cmd = _bench.smcgen_command() + ["build", str(robot_file), "--out"]
    env = _bench.with_repo_path()
    baselines = {
        "import_smcgen": [sys.executable, "-c", "import smcgen"],
        "python_startup": [sys.executable, "-c", "pass"],
    }
    times: dict[str, list[float]] = {"build": [], **{k: [] for k in baselines}}
    last = None
    for i in range(reps):
        out = tmp / f"build{i}"
        t0 = time.perf_counter()
        run(build_cmd + [str(out)], env=env)
        times["build"].append(time.perf_counter() - t0)
        last = out
        for name, cmd in baselines.items():
            t0 = time.perf_counter()
            run(cmd, env=env)
            times[name].append(time.perf_counter() - t0)
    result = {k: summarize(v) for k, v in times.items()}
    result["command"] = " ".join(build_cmd + ["<fresh dir>"])
    result["ratio_build_vs_import"] = result["build"]["median"] / result["import_smcgen"]["median"]
    result["target_s"] = TARGET_BUILD_S
    result["target_met"] = result["build"]["median"] <= TARGET_BUILD_S
    return result, last


# ---------------------------------------------------------------------------------------
# Inputs shared by the C and Python parts


def make_inputs(manifest: dict) -> tuple[np.ndarray, np.ndarray]:
    """NSETS (y, ref) sets in the manifest's signal layout: a random reference and a
    measurement near it: tracking errors of a few mrad, so about a fifth of the commands
    saturate (both branches of the clipping get exercised, as in service).

    Signals are named like q[hip], qd[hip], qdd[hip] (y) and q_d[hip] ... qddd_d[hip] (ref);
    the derivative order (number of d's after the q) sets the scale.
    """
    rng = np.random.default_rng(SEED)
    ref_scale = {0: 1.0, 1: 3.0, 2: 30.0, 3: 300.0}
    err_scale = {0: 0.005, 1: 0.05, 2: 1.0, 3: 10.0}

    def order(name: str) -> int:
        base = name.split("[")[0].removesuffix("_d")
        return base.count("d")

    ref_names = [s["name"] for s in manifest["signals"]["ref"]]
    y_names = [s["name"] for s in manifest["signals"]["y"]]
    ref = rng.uniform(-1, 1, (NSETS, len(ref_names))) * [ref_scale[order(n)] for n in ref_names]
    ref_index = {n.replace("_d[", "["): i for i, n in enumerate(ref_names)}
    y = rng.uniform(-1, 1, (NSETS, len(y_names))) * [err_scale[order(n)] for n in y_names]
    for j, n in enumerate(y_names):
        if n in ref_index:
            y[:, j] += ref[:, ref_index[n]]
    return np.ascontiguousarray(y), np.ascontiguousarray(ref)


# ---------------------------------------------------------------------------------------
# 1. C step: generated driver


def prepare_c(folder: Path, manifest: dict, law, params: dict, cdir: Path, cc: str, cflags: list[str],
              y: np.ndarray, ref: np.ndarray) -> dict:
    """Write and compile the driver, CasADi's code and the law-only copy; also the ctypes .so."""
    import casadi

    robot = manifest["robot"]
    cdir.mkdir(parents=True, exist_ok=True)
    files = naming.files(robot)
    csrc = (folder / files.source).read_text()
    header = (folder / files.header).read_text()
    real = re.search(rf"typedef\s+(\w+)\s+{robot}_real_t\s*;", header)
    if real and real.group(1) != "double":
        raise RuntimeError(f"{robot}_real_t is {real.group(1)}: this benchmark drives the C with double arrays")

    # CasADi's own generated code of the law.
    cg = casadi.CodeGenerator("law_casadi.c", {"with_header": True})
    cg.add(law)
    cg.generate(str(cdir) + os.sep)

    # Parameter inputs in the CasADi function's argument order.
    names = law.name_in()
    values, offsets = [], [0, 0]
    for name in names[2:]:
        offsets.append(len(values))
        values.extend(np.asarray(params[name], dtype=float).ravel().tolist())
    cas_params = ",".join(repr(float(v)) for v in values) or "0.0"

    # The bare law: the exact call the step makes, behind a function of its own (spine_law_only.c).
    call = re.search(rf"\b{robot}_law\(y, ref,[^;]*\bu_raw, s\)(?=;)", csrc)
    public = sorted(set(re.findall(rf"\b({robot}_\w+)\s*\(", header)))
    flags = [*cflags, f"-I{folder}", f"-I{cdir}", *_bench.robot_macros(robot)]
    law_only = [f"-DSMC_SOURCE=\"{files.source}\"", f"-DHAVE_LAW_ONLY={int(call is not None)}",
                *([f"-DLAW_CALL={call.group(0)}"] if call else []), *(f"-D{n}=bench_copy_{n}" for n in public)]
    driver = [f"-DNSETS={NSETS}", f"-DNARG={len(names)}", f"-DCAS_FN={law.name()}", f"-DCAS_PARAMS={cas_params}",
              f"-DCAS_OFFSETS={','.join(map(str, offsets))}", f"-DHAVE_LAW_ONLY={int(call is not None)}"]
    objs = []
    for src, extra in ((folder / files.source, []), (cdir / "law_casadi.c", []),
                       (_bench.DRIVERS / "spine_law_only.c", law_only), (_bench.DRIVERS / "spine.c", driver)):
        obj = cdir / (src.stem + ".o")
        run([cc, *flags, *extra, "-c", str(src), "-o", str(obj)])
        objs.append(str(obj))
    exe = cdir / "driver"
    run([cc, *cflags, *objs, "-o", str(exe), "-lm"])

    # ctypes library: the same step, compiled with the flags smcgen uses for its extension.
    so = compile_driver("ctl_size.c", folder, robot, cdir / f"lib{robot}_step.so",
                        ["-O2", "-fno-math-errno", "-fPIC", "-shared"])

    inputs = cdir / "inputs.bin"
    np.hstack([y, ref]).astype(np.float64).tofile(inputs)
    return {"driver": exe, "inputs": inputs, "so": so, "have_law_only": call is not None}


def bench_c(prep: dict, steps: int, reps: int) -> dict:
    out = run([str(prep["driver"]), str(prep["inputs"]), "all", str(steps), str(reps)]).stdout
    times: dict[str, list[float]] = {}
    check = None
    for line in out.splitlines():
        parts = line.split()
        if parts[0] == "TIME":
            times.setdefault(parts[1], []).append(float(parts[3]) / steps * 1e6)  # us per step
        elif parts[0] == "CHECK":
            check = {"max_rel_diff_vs_casadi": float(parts[1]), "max_rel_diff_law_only": float(parts[2]),
                     "saturated_sets": int(parts[3]), "input_sets": int(parts[4])}
    result = {"unit": "us/step", "steps_per_rep": steps, "input_sets": NSETS,
              "step": summarize(times["step"]), "casadi": summarize(times["casadi"]), "check": check}
    result["ratio_step_vs_casadi"] = ratios(times["step"], times["casadi"])
    if "law" in times:
        result["law_only"] = summarize(times["law"])
        result["ratio_law_only_vs_casadi"] = ratios(times["law"], times["casadi"])
    result["target_us"] = TARGET_C_US
    result["target_met"] = result["step"]["median"] <= TARGET_C_US
    return result


def bench_callgrind(prep: dict, calls: int) -> dict | None:
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        return None
    symbols = {"step": prep["step_symbol"], "casadi": prep["casadi_symbol"]}
    if prep["have_law_only"]:
        symbols["law"] = "bench_law_only"
    result: dict = {"calls": calls, "unit": "instructions/call (Ir, inclusive of libm)"}
    for mode, sym in symbols.items():
        outfile = prep["driver"].parent / f"callgrind.{mode}.out"
        proc = run([valgrind, "--tool=callgrind", f"--callgrind-out-file={outfile}", "--collect-atstart=no",
                    f"--toggle-collect={sym}", str(prep["driver"]), str(prep["inputs"]), mode, str(calls), "1"],
                   check=False)
        match = re.search(r"^(?:summary|totals):\s+(\d+)", outfile.read_text() if outfile.exists() else "", re.M)
        if proc.returncode != 0 or not match:
            return {"error": f"callgrind failed for {mode}: {proc.stderr.strip()[-300:]}"}
        result[mode] = int(match.group(1)) / calls
    result["ratio_step_vs_casadi"] = result["step"] / result["casadi"]
    if "law" in result:
        result["ratio_law_only_vs_casadi"] = result["law"] / result["casadi"]
    return result


# ---------------------------------------------------------------------------------------
# 2. Python step


def loop_binding(step, pairs, loops):
    for _ in range(loops):
        for y, ref in pairs:
            step(y, ref)


def loop_ctypes(cstep, cptr, uptr, pairs, loops):
    for _ in range(loops):
        for y, ref in pairs:
            cstep(cptr, y, ref, uptr)


def loop_casadi(f, params, pairs, loops):
    for _ in range(loops):
        for y, ref in pairs:
            f(y, ref, *params)


def loop_empty(fn, pairs, loops):
    for _ in range(loops):
        for y, ref in pairs:
            fn(y, ref)


def bench_python(folder: Path, manifest: dict, law, params: dict, prep: dict, y: np.ndarray, ref: np.ndarray,
                 reps: int, rep_seconds: float) -> dict:
    import casadi

    import smcgen

    robot = manifest["robot"]
    npairs = 256
    pairs = [(y[k].copy(), ref[k].copy()) for k in range(npairs)]

    ctl = smcgen.load_controller(folder)

    lib = ctypes.CDLL(str(prep["so"]))
    lib.bench_ctl_size.restype = ctypes.c_size_t
    cbuf = ctypes.create_string_buffer(lib.bench_ctl_size())
    getattr(lib, f"{robot}_init").argtypes = [ctypes.c_void_p]
    getattr(lib, f"{robot}_init")(ctypes.addressof(cbuf))
    cstep = getattr(lib, f"{robot}_step")
    cstep.argtypes = [ctypes.c_void_p] * 4
    cstep.restype = ctypes.c_int
    u_out = np.zeros(manifest["n"])
    cpairs = [(a.ctypes.data, b.ctypes.data) for a, b in pairs]  # arrays stay alive in `pairs`

    law_params = [np.asarray(params[name], dtype=float) for name in law.name_in()[2:]]
    # CasADi's best case: every input already a DM (no numpy conversion in the call).
    law_params_dm = [casadi.DM(p) for p in law_params]
    dm_pairs = [(casadi.DM(a), casadi.DM(b)) for a, b in pairs]

    # Same answer from the binding and ctypes (both run the same C).
    u_bind = ctl.step(*pairs[0])
    cstep(ctypes.addressof(cbuf), *cpairs[0], u_out.ctypes.data)
    same = bool(np.array_equal(u_bind, u_out))

    variants = {
        "binding": lambda loops: loop_binding(ctl.step, pairs, loops),
        "ctypes": lambda loops: loop_ctypes(cstep, ctypes.addressof(cbuf), u_out.ctypes.data, cpairs, loops),
        "casadi_python": lambda loops: loop_casadi(law, law_params, pairs, loops),
        "casadi_python_dm": lambda loops: loop_casadi(law, law_params_dm, dm_pairs, loops),
        "loop_overhead": lambda loops: loop_empty(operator.is_, pairs, loops),
    }
    # Calibrate like timeit.autorange: loops (of npairs calls) per rep to last ~rep_seconds.
    loops = {}
    for name, fn in variants.items():
        fn(1)  # warm-up
        t0 = time.perf_counter()
        fn(1)
        once = max(time.perf_counter() - t0, 1e-7)
        loops[name] = max(1, int(rep_seconds / once))
    times: dict[str, list[float]] = {k: [] for k in variants}
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        for r in range(reps):
            names = list(variants)
            names = names[r % len(names):] + names[: r % len(names)]
            for name in names:
                t0 = time.perf_counter()
                variants[name](loops[name])
                times[name].append((time.perf_counter() - t0) / (loops[name] * npairs) * 1e6)
    finally:
        if gc_was_enabled:
            gc.enable()
    result = {"unit": "us/step", "calls_per_rep": {k: v * npairs for k, v in loops.items()},
              "input_sets": npairs, "binding_equals_ctypes": same}
    result.update({k: summarize(v) for k, v in times.items()})
    result["ratio_binding_vs_ctypes"] = ratios(times["binding"], times["ctypes"])
    result["ratio_binding_vs_casadi_python"] = ratios(times["binding"], times["casadi_python"])
    result["target_us"] = TARGET_PY_US
    result["target_met"] = result["binding"]["median"] <= TARGET_PY_US
    return result


# ---------------------------------------------------------------------------------------
# Report


def fmt(x: float, digits: int = 4) -> str:
    return f"{x:.{digits}g}"


def row(label: str, s: dict, unit: str, extra: str = "") -> str:
    return (f"  {label:<36}{fmt(s['median']):>10} {unit:<3}  {fmt(s['p25'])}-{fmt(s['p75']):<12}"
            f"{fmt(s['min']):>10}{fmt(s['p90']):>10}  {extra}").rstrip()


def ratio_row(label: str, s: dict) -> str:
    line = f"  {label:<36}{fmt(s['median'], 3):>9}x       {fmt(s['p25'], 3)}-{fmt(s['p75'], 3)}"
    if s["median"] < 0.1:
        line += f"   (baseline {fmt(1 / s['median'], 3)}x slower)"
    return line


def report(res: dict) -> str:
    m = res["machine"]
    head = f"  {'':<36}{'median':>14}  {'IQR (p25-p75)':<20}{'min':>7}{'p90':>10}"
    lines = [f"smcgen spine benchmark  ({res['robot']})",
             f"  {m['cpu_model']}, {m['cpu_count']} cores, Python {m['python']}, {m['compiler']}",
             f"  casadi {m['casadi']}, numpy {m['numpy']}, smcgen {m['smcgen']}, "
             f"load avg at start {m['loadavg_start'][0]:.2f}", ""]
    c = res.get("c_step")
    if c:
        lines += [f"1. C step [us/step]: cc {' '.join(res['config']['cflags'])}, {c['steps_per_rep']:.0e} steps/rep "
                  f"over {c['input_sets']} input sets, {c['step']['n']} interleaved reps", head,
                  row(f"smcgen {res['robot']}_step", c["step"], "us")]
        if "law_only" in c:
            lines.append(row("  smcgen law alone (no checks/clip)", c["law_only"], "us"))
        lines += [row("baseline: CasADi codegen law()", c["casadi"], "us"),
                  ratio_row("ratio step / CasADi (per rep)", c["ratio_step_vs_casadi"])]
        if "law_only" in c:
            lines.append(ratio_row("ratio law alone / CasADi (per rep)", c["ratio_law_only_vs_casadi"]))
        ck = c["check"]
        if ck:
            lines.append(f"  outputs agree with CasADi to {ck['max_rel_diff_vs_casadi']:.2g} (rel); "
                         f"{ck['saturated_sets']}/{ck['input_sets']} input sets saturate")
        lines.append("  " + _bench.verdict(c["step"]["median"], TARGET_C_US, "us"))
        cg = res.get("callgrind")
        if cg is None:
            lines.append("  callgrind: skipped (no valgrind, or --no-callgrind)")
        elif "error" in cg:
            lines.append(f"  callgrind: {cg['error']}")
        else:
            law = f", law alone {cg['law']:.0f}" if "law" in cg else ""
            lines.append(f"  callgrind Ir/call: step {cg['step']:.0f}{law}, CasADi {cg['casadi']:.0f} "
                         f"(step / CasADi {cg['ratio_step_vs_casadi']:.3f}x)")
        lines.append("")
    p = res.get("python_step")
    if p:
        lines += [f"2. Python step [us/step]: numpy float64 inputs, {p['input_sets']} input sets cycled, "
                  f"{p['binding']['n']} interleaved reps", head,
                  row("smcgen binding ctl.step(y, ref)", p["binding"], "us"),
                  row("baseline: ctypes call of the C step", p["ctypes"], "us"),
                  row("baseline: CasADi Function call", p["casadi_python"], "us"),
                  row("  same, inputs pre-converted to DM", p["casadi_python_dm"], "us"),
                  row("(for-loop + empty C call overhead)", p["loop_overhead"], "us"),
                  ratio_row("ratio binding / ctypes (per rep)", p["ratio_binding_vs_ctypes"]),
                  ratio_row("ratio binding / CasADi (per rep)", p["ratio_binding_vs_casadi_python"]),
                  "  " + _bench.verdict(p["binding"]["median"], TARGET_PY_US, "us"), ""]
    b = res.get("build")
    if b:
        lines += [f"3. Build [s]: `smcgen build` into a fresh folder, subprocess, {b['build']['n']} reps", head,
                  row("smcgen build (incl. compilation)", b["build"], "s"),
                  row("baseline: python -c 'import smcgen'", b["import_smcgen"], "s"),
                  row("(python -c pass)", b["python_startup"], "s"),
                  f"  ratio build / import smcgen (medians) {b['ratio_build_vs_import']:.3g}x",
                  "  " + _bench.verdict(b["build"]["median"], TARGET_BUILD_S, "s"), ""]
    lines.append(f"total benchmark time {res['elapsed_s']:.1f} s")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", type=Path, default=DEFAULT_ROBOT, help="robot file (default: the pneumatic leg)")
    ap.add_argument("--json", type=Path, default=None, help="write the results (with raw samples) here")
    ap.add_argument("--quick", action="store_true", help="fewer/shorter reps (smoke test, ~20 s)")
    ap.add_argument("--c-steps", type=int, default=1_000_000, help="C steps per rep (default 1e6)")
    ap.add_argument("--c-reps", type=int, default=15)
    ap.add_argument("--py-reps", type=int, default=15)
    ap.add_argument("--py-rep-seconds", type=float, default=0.06, help="target duration of one Python rep")
    ap.add_argument("--build-reps", type=int, default=5)
    ap.add_argument("--cflags", default="-O2", help="flags for the C driver, smcgen's and CasADi's code")
    ap.add_argument("--no-callgrind", action="store_true")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder and print its path")
    args = ap.parse_args(argv)
    if args.quick:
        args.c_steps, args.c_reps, args.py_reps, args.build_reps = 200_000, 5, 5, 2
        args.py_rep_seconds = 0.03

    import smcgen

    start = time.perf_counter()
    cc = os.environ.get("CC", "cc")
    cflags = args.cflags.split()
    res: dict = {"robot": args.robot.stem, "machine": machine_info(cc),
                 "config": {"cflags": cflags, "c_steps": args.c_steps, "c_reps": args.c_reps,
                            "py_reps": args.py_reps, "build_reps": args.build_reps, "input_sets": NSETS,
                            "seed": SEED, "robot_file": str(args.robot)}}
    tmp = Path(tempfile.mkdtemp(prefix="smcgen-bench-"))
    try:
        print(f"[1/4] smcgen build x{args.build_reps} (and baselines) ...", file=sys.stderr, flush=True)
        res["build"], folder = bench_build(args.robot, tmp, args.build_reps)
        manifest = json.loads((folder / naming.MANIFEST).read_text())
        res["robot"] = manifest["robot"]
        r = smcgen.load(args.robot)
        law = r.control_law.function
        params = r.default_params()
        y, ref = make_inputs(manifest)

        print("[2/4] compiling the C driver and CasADi's code ...", file=sys.stderr, flush=True)
        prep = prepare_c(folder, manifest, law, params, tmp / "c", cc, cflags, y, ref)
        prep["step_symbol"], prep["casadi_symbol"] = f"{manifest['robot']}_step", law.name()
        print(f"[3/4] C step timing ({args.c_reps} reps x {args.c_steps} steps x 3) ...", file=sys.stderr, flush=True)
        res["c_step"] = bench_c(prep, args.c_steps, args.c_reps)
        res["callgrind"] = None if args.no_callgrind else bench_callgrind(prep, 2000 if args.quick else 10000)

        print(f"[4/4] Python step timing ({args.py_reps} reps) ...", file=sys.stderr, flush=True)
        res["python_step"] = bench_python(folder, manifest, law, params, prep, y, ref, args.py_reps,
                                          args.py_rep_seconds)
    finally:
        if args.keep:
            print(f"kept {tmp}", file=sys.stderr)
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    res["machine"]["loadavg_end"] = list(os.getloadavg())
    res["elapsed_s"] = time.perf_counter() - start
    print(report(res))
    if args.json:
        args.json.write_text(json.dumps(res, indent=2) + "\n")
        print(f"wrote {args.json}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except RuntimeError as err:  # a failed subprocess (build, compiler): say which, briefly
        print(f"bench_spine: error: {err}", file=sys.stderr)
        sys.exit(1)
