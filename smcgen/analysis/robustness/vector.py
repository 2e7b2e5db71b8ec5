"""The vector runner's plant: CasADi functions mapped over many runs, compiled to C, called through ctypes.

The vector campaign runner advances a whole chunk of plants (smcgen.model.plant, one parameter
vector per run) by one held sample per call (:func:`held_sample`);
CasADi's own Python call costs more than the arithmetic for small robots, so the mapped
function is generated as C (casadi.CodeGenerator), compiled once per process (cached by the
hash of its code in the temporary folder) and called with raw pointers into numpy arrays.

Memory layout: CasADi matrices are column-major, so a (rows, runs) CasADi input is exactly a
C-contiguous numpy array of shape (runs, rows).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import subprocess
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

from ...errors import AnalysisError

_CASADI_INT = ctypes.c_longlong  # casadi_int in generated code (64-bit by default)
_LOADED: dict[str, ctypes.CDLL] = {}


def _compile(code_dir: Path, c_file: Path) -> Path:
    lib = c_file.with_suffix(".so")
    if not lib.exists():
        cc = os.environ.get("CC", "cc")
        tmp = lib.with_suffix(f".{os.getpid()}.tmp.so")
        proc = subprocess.run([cc, "-O2", "-fPIC", "-shared", str(c_file), "-o", str(tmp), "-lm"],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            raise AnalysisError(f"compiling the vector plant failed: {(proc.stderr or proc.stdout).strip()[:200]}")
        os.replace(tmp, lib)  # atomic: concurrent workers never load a half-written library
    return lib


class MappedC:
    """fn mapped over `runs` columns, compiled; call(outputs, *inputs) with (runs, rows) arrays."""

    def __init__(self, fn: ca.Function, runs: int, tag: str) -> None:
        name = f"smcgen_{tag}_{fn.name()}_{runs}"
        mapped = fn.map(name, "serial", runs, [], [])
        folder = Path(tempfile.gettempdir()) / "smcgen-vector"
        folder.mkdir(exist_ok=True)
        gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        gen.add(mapped)
        staging = Path(tempfile.mkdtemp(dir=folder))
        gen.generate(str(staging) + os.sep)
        code = (staging / f"{name}.c").read_bytes()
        digest = hashlib.sha256(code).hexdigest()[:16]
        c_file = folder / f"{name}-{digest}.c"
        if not c_file.exists():
            os.replace(staging / f"{name}.c", c_file)
        for leftover in staging.iterdir():
            leftover.unlink()
        staging.rmdir()
        path = str(_compile(folder, c_file))
        if path not in _LOADED:
            _LOADED[path] = ctypes.CDLL(path)
        self._fn = getattr(_LOADED[path], name)
        self._fn.restype = ctypes.c_int
        self._fn.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int]
        self.n_in, self.n_out = mapped.n_in(), mapped.n_out()
        self.shapes_in = [(runs, fn.size1_in(i)) for i in range(fn.n_in())]
        self.shapes_out = [(runs, fn.size1_out(i)) for i in range(fn.n_out())]
        self._arg = (ctypes.c_void_p * max(mapped.sz_arg(), 1))()
        self._res = (ctypes.c_void_p * max(mapped.sz_res(), 1))()
        self._iw = (_CASADI_INT * max(mapped.sz_iw(), 1))()
        self._w = np.zeros(max(mapped.sz_w(), 1))
        self._w_ptr = self._w.ctypes.data

    def __call__(self, outputs: list[np.ndarray], *inputs: np.ndarray) -> None:
        for k, a in enumerate(inputs):
            self._arg[k] = a.ctypes.data
        for k, a in enumerate(outputs):
            self._res[k] = a.ctypes.data
        if self._fn(self._arg, self._res, self._iw, self._w_ptr, 0) != 0:
            raise AnalysisError("the compiled vector plant failed")


def column_block(a: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """a as a C-contiguous float64 (runs, rows) array (checked, so the pointers are right)."""
    out = np.ascontiguousarray(a, dtype=np.float64)
    if out.shape != shape:
        raise AnalysisError(f"internal: array of shape {out.shape}, expected {shape}")
    return out


def held_sample(plant, sample_time: float, substeps: int) -> ca.Function:
    """(x (nx,), u (n,), p (np,)) -> x after one sample with u held, by `substeps` classical RK4
    steps of the plant's rhs (the integration of the C batch simulator)."""
    x, u, p = ca.SX.sym("x", plant.nx), ca.SX.sym("u", plant.n), ca.SX.sym("p", plant.layout.size)
    h = sample_time / substeps
    z = x
    for _ in range(substeps):
        k1 = plant.rhs(z, u, p)
        k2 = plant.rhs(z + h / 2 * k1, u, p)
        k3 = plant.rhs(z + h / 2 * k2, u, p)
        k4 = plant.rhs(z + h * k3, u, p)
        z = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("step", [x, u, p], [z], {"cse": True})
