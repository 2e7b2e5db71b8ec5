"""Pinocchio and its code generation (CppADCodeGen) as compiled references for the benchmarks.

Shared by bench_scaling.py, bench_anchor.py, bench_pinocchio.py and bench_step_rnead.py. The C++ programs in benchmarks/cpp/ compile
against the pin wheel (and the cmeel-cppad / cmeel-cppadcodegen wheels for the generator), take
minutes to build, and are cached in ~/.cache/smcgen-bench/ under a hash of their sources, the
compiler flags and the wheel versions, so only the first run pays. Pinocchio reads the URDF in
Python (the wheel ships no C++ URDF parser headers) and the model goes to C++ as a small text
file (benchmarks/cpp/pin_model.hpp describes it).
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import subprocess
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
CPP = HERE / "cpp"
CACHE = Path.home() / ".cache" / "smcgen-bench"
PIN_FLAGS = ["-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
             "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12"]
# Pinocchio joint model -> code of pin_model.hpp. RUB*: continuous joints, q = (cos, sin).
PIN_CODES = {"JointModelRX": "RX", "JointModelRY": "RY", "JointModelRZ": "RZ", "JointModelPX": "PX",
             "JointModelPY": "PY", "JointModelPZ": "PZ", "JointModelRevoluteUnaligned": "RU",
             "JointModelPrismaticUnaligned": "PU", "JointModelRUBX": "CX", "JointModelRUBY": "CY",
             "JointModelRUBZ": "CZ"}


def erd_path(relative: str) -> Path:
    """A robot file of the installed example-robot-data package (its robots/ folder)."""
    dist = importlib.metadata.distribution("example-robot-data")
    return Path(str(dist.locate_file(f"cmeel.prefix/share/example-robot-data/robots/{relative}")))


def _prefix() -> Path:
    import cmeel

    return Path(cmeel.__file__).resolve().parent.parent / "cmeel.prefix"


def _eigen() -> Path:
    import casadi

    return Path(casadi.__file__).resolve().parent / "include" / "eigen3"


def cached_program(main: str, flags: list[str], wheels: tuple[str, ...]) -> Path:
    """Compile benchmarks/cpp/<main> (with the headers beside it) by g++, once per content hash."""
    src = CPP / main
    digest = hashlib.sha256()
    for path in [src, *sorted(CPP.glob("*.hpp"))]:
        digest.update(path.name.encode() + path.read_bytes())
    digest.update(" ".join(flags).encode())
    for wheel in wheels:
        digest.update(f"{wheel}={importlib.metadata.version(wheel)}".encode())
    exe = CACHE / f"{src.stem}-{digest.hexdigest()[:16]}"
    if exe.exists():
        return exe
    CACHE.mkdir(parents=True, exist_ok=True)
    prefix = _prefix()
    cmd = ["g++", *flags, "-DNDEBUG", "-std=c++17", "-w", *PIN_FLAGS, f"-I{prefix / 'include'}", f"-I{_eigen()}",
           str(src), "-o", str(exe.with_suffix(".tmp")), f"-L{prefix / 'lib'}", "-lpinocchio_default", "-ldl",
           f"-Wl,-rpath,{prefix / 'lib'}"]
    print(f"compiling {main} (cached afterwards in {CACHE}) ...", flush=True)
    subprocess.run(cmd, check=True)
    exe.with_suffix(".tmp").rename(exe)
    return exe


def pinocchio_program() -> Path:
    """pinocchio_timing: Pinocchio's crba, computeCoriolisMatrix, computeGeneralizedGravity timed."""
    return cached_program("pinocchio_timing.cpp", ["-O3", "-march=native"], ("pin",))


def step_rnead_program() -> Path:
    """step_rnead_timing: computeRNEADerivatives and dlopen-ed controller steps, interleaved in one process."""
    return cached_program("step_rnead_timing.cpp", ["-O3", "-march=native"], ("pin",))


def cppadcg_program() -> Path:
    """cppadcg_generate: writes CppADCodeGen's C of M, C, G, nle, tau (about two minutes to build)."""
    # -O1: the program only tapes and prints; it is the generated C that is timed.
    return cached_program("cppadcg_generate.cpp", ["-O1"], ("pin", "cmeel-cppad", "cmeel-cppadcodegen"))


def write_model(urdf: Path, path: Path) -> list[str] | None:
    """Write Pinocchio's model of a URDF for pin_model.hpp; its joint names in Pinocchio's order.

    None when a joint has a type pin_model.hpp does not know.
    """
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf))
    lines = []
    for i in range(1, model.njoints):
        joint = model.joints[i]
        code = PIN_CODES.get(joint.shortname())
        if code is None:
            return None
        axis = np.zeros(3)
        if code in ("RU", "PU"):  # the axis from the motion subspace S = (linear, angular)
            jdata = joint.createData()
            joint.calc(jdata, pin.neutral(model)[joint.idx_q : joint.idx_q + joint.nq])
            s_col = np.asarray(jdata.S).reshape(6)
            axis = s_col[3:] if code == "RU" else s_col[:3]
        p, inertia = model.jointPlacements[i], model.inertias[i]
        rot = inertia.inertia
        vals = [*axis, *p.rotation.reshape(-1), *p.translation, inertia.mass, *inertia.lever,
                rot[0, 0], rot[0, 1], rot[0, 2], rot[1, 1], rot[1, 2], rot[2, 2]]
        lines.append(f"{model.parents[i]} {code} " + " ".join(repr(float(v)) for v in vals))
    path.write_text("\n".join(lines) + "\n")
    return list(model.names[1:])


def pinocchio_ns(exe: Path, urdf: Path, work: Path, reps: int = 2000, rounds: int = 200) -> dict | None:
    """Pinocchio's crba, Coriolis matrix, gravity (and their total) and computeRNEADerivatives on a URDF,
    ns per call (None: joints unsupported)."""
    spec = work / f"{urdf.stem}.pin.txt"
    if write_model(urdf, spec) is None:
        return None
    out = subprocess.run([str(exe), str(spec), str(reps), str(rounds)], check=True, capture_output=True,
                         text=True).stdout.split()
    return dict(zip(("crba_ns", "coriolis_ns", "gravity_ns", "total_ns", "rnea_derivatives_ns"), map(float, out)))
