"""The sincos kernel of double builds (templates/trig.j2; docs/generated-c.md, "Trigonometry").

Required, compiled as the generated code is (gcc -O2 and -O3 -march=native, fused multiply-adds
on and off, clang), over seeded random arguments in every range (|x| <= pi, <= 100, <= the
reduction's limit 4096, the doubles nearest to multiples of pi/2 and their neighbours, arguments
just outside the band around them that libm takes, tiny, subnormal, huge) and the special values:
  - error below KERNEL_ULP = 1 ulp of the true sin and cos (long double sinl and cosl the
    truth), as fdlibm's kernels give (measured: 0.77 ulp), and within 1 ulp of libm's result;
  - where libm takes over (beyond the limit, NaN, +-Inf, within |n| 2^-28 of n pi/2, n != 0),
    libm's results exactly (NaN for Inf);
  - sin(+-0) = +-0, sin(x) = x for subnormal x;
  - under -ffast-math and -Ofast (which reassociate the kernel's exact steps: clang -Ofast made
    cos(0) = -1) libm's sin and cos (the kernel steps aside when __FAST_MATH__ is defined).
And the emitter: the sin and cos of input angles (q[k], q[k] + c) come from the kernel when a
function has TRIG_MIN_ANGLES of them or more, every other sin and cos from libm, and the function equals CasADi's evaluation at random arguments,
large and non-finite ones included; float builds keep sinf and cosf.
"""

from __future__ import annotations

import ctypes
import math
import subprocess
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from c_support import C_DIR, STRICT, check, require, run

from smcgen.emit.cexpr import DOUBLE, FLOAT, TRIG_MIN_ANGLES, emit_function
from smcgen.emit.render import sincos_kernel

KERNEL_ULP = 1.0  # required: below 1 ulp of the true value
LIMIT = 4096.0  # the kernel's own range; libm's beyond (templates/trig.j2)
BAND = 2.0**-28  # and libm's within |n| BAND of n pi/2, n != 0
FLAGS = {
    "gcc -O2 (generated build)": ("gcc", ["-O2", "-ffp-contract=fast"]),
    "gcc -O2 no fma": ("gcc", ["-O2", "-ffp-contract=off"]),
    "gcc -O3 -march=native": ("gcc", ["-O3", "-march=native", "-ffp-contract=fast"]),
    "clang -O3 -march=native": ("clang", ["-O3", "-march=native", "-ffp-contract=fast"]),
}
_P = ctypes.POINTER(ctypes.c_double)


def _ptr(a: np.ndarray) -> "ctypes._Pointer[ctypes.c_double]":
    """The data of a float64 array as a double* argument."""
    return a.ctypes.data_as(_P)


def _library(tmp: Path, cc: str, flags: list[str], body: str, name: str) -> ctypes.CDLL:
    """body compiled (strict flags and `flags`) into tmp/name.so, loaded; tests/c/ on the include path."""
    src = tmp / f"{name}.c"
    src.write_text(body)
    lib = tmp / f"{name}.so"
    check(run([require(cc), "-std=c99", *STRICT, *flags, "-fPIC", "-shared", f"-I{C_DIR}", src, "-o", lib, "-lm"]))
    return ctypes.CDLL(str(lib))


def _arguments() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(20261222)
    k = np.arange(-2608, 2609) * (np.pi / 2)
    near = np.concatenate([k, np.nextafter(k, np.inf), np.nextafter(k, -np.inf), np.nextafter(np.nextafter(k, 0), 0)])
    n = np.arange(-2608, 2609)
    n = n[n != 0]
    kept = n * (np.pi / 2) + rng.choice([-1, 1], n.size) * np.abs(n) * BAND * rng.uniform(1.01, 3.0, n.size)
    return {
        "|x| <= pi": rng.uniform(-np.pi, np.pi, 100_000),
        "|x| <= 100": rng.uniform(-100, 100, 100_000),
        "|x| <= limit": np.concatenate([rng.uniform(-LIMIT, LIMIT, 100_000), [LIMIT, -LIMIT]]),
        "near k pi/2": near[np.abs(near) <= LIMIT],
        "just outside the band": kept[np.abs(kept) <= LIMIT],
        "tiny": rng.uniform(-1, 1, 20_000) * 10.0 ** rng.uniform(-307, -4, 20_000),
        "subnormal": rng.uniform(-1, 1, 20_000) * 2.0**-1023,
        "huge": np.concatenate([rng.choice([-1, 1], 20_000) * 10.0 ** rng.uniform(np.log10(LIMIT), 308, 20_000),
                                [np.nextafter(LIMIT, np.inf), 1.7976931348623157e308]]),
        "special": np.array([0.0, -0.0, np.inf, -np.inf, np.nan, -np.nan, 5e-324, -5e-324]),
    }


@pytest.fixture(scope="module")
def arguments() -> dict[str, np.ndarray]:
    return _arguments()


@pytest.mark.parametrize("build", list(FLAGS))
def test_kernel_is_within_one_ulp_and_libm_outside_its_range(build, arguments, tmp_path, record_property):
    cc, flags = FLAGS[build]
    body = "#include <math.h>\n" + sincos_kernel("trig_kernel") + '\n#include "trig_ulp.c"\n'
    lib = _library(tmp_path, cc, flags, body, "trig")
    if lib.trig_truth_digits() < 64:
        pytest.skip("long double has no more digits than double here: no reference for the ulp error")
    worst = []
    for name, x0 in arguments.items():
        x = np.ascontiguousarray(np.concatenate([x0, np.zeros(-len(x0) % 4)]))
        s, c, err = np.empty_like(x), np.empty_like(x), np.empty(4 * len(x))
        lib.trig_run(_ptr(x), _ptr(s), _ptr(c), ctypes.c_int(len(x)))
        lib.trig_ulp(_ptr(x), _ptr(s), _ptr(c), _ptr(err), ctypes.c_long(len(x)))
        err = err.reshape(-1, 4)
        ls = np.array([math.sin(v) if math.isfinite(v) else math.nan for v in x.tolist()])
        lc = np.array([math.cos(v) if math.isfinite(v) else math.nan for v in x.tolist()])
        n = np.rint(x * (2 / np.pi))
        with np.errstate(invalid="ignore"):
            inside = (np.abs(x) <= LIMIT) & ~((np.abs(x - n * (np.pi / 2)) < np.abs(n) * BAND * 0.99) & (n != 0))
        fin = np.isfinite(x)
        es, ec = err[fin, 0].max(), err[fin, 1].max()
        worst.append(f"{name}: sin {es:.3f}, cos {ec:.3f} ulp (libm {err[fin, 2].max():.3f}, {err[fin, 3].max():.3f})")
        assert es < KERNEL_ULP and ec < KERNEL_ULP, f"{build}, {name}: {worst[-1]}"
        # within 1 ulp of libm's value (the last bit may differ)
        assert np.all(np.abs(s - ls)[fin] <= np.spacing(np.abs(ls[fin]))), f"{build}, {name}: sin off libm's"
        assert np.all(np.abs(c - lc)[fin] <= np.spacing(np.abs(lc[fin]))), f"{build}, {name}: cos off libm's"
        # where libm takes over, its results bit for bit (math.sin is the C library's sin)
        out = ~inside
        assert np.array_equal(s[out], ls[out], equal_nan=True) and np.array_equal(c[out], lc[out], equal_nan=True)
        assert np.array_equal(np.isnan(s), np.isnan(ls)) and np.array_equal(np.isnan(c), np.isnan(lc))
        zero = x == 0
        assert np.array_equal(np.signbit(s[zero]), np.signbit(x[zero])) and np.all(c[zero] == 1.0)
        if name == "subnormal":
            assert np.array_equal(s, x) and np.all(c == 1.0)
    record_property("trig_ulp_" + build, "; ".join(worst))


@pytest.mark.parametrize("cc, flags", [("gcc", ["-O2", "-ffast-math"]), ("gcc", ["-Ofast", "-march=native"]),
                                       ("clang", ["-Ofast", "-march=native"])])
def test_under_fast_math_the_kernel_is_libm(cc, flags, arguments, tmp_path):
    body = "#include <math.h>\n" + sincos_kernel("trig_kernel") + '\n#include "trig_ulp.c"\n'
    lib = _library(tmp_path, cc, flags, body, "trig_fast")
    x = np.ascontiguousarray(np.concatenate([arguments["|x| <= limit"][:20000], arguments["near k pi/2"][:4000]]))
    assert 0.0 in x  # the argument clang -Ofast got wrong without the guard
    s, c = np.empty_like(x), np.empty_like(x)
    lib.trig_run(_ptr(x), _ptr(s), _ptr(c), ctypes.c_int(len(x)))
    ls, lc = np.array([math.sin(v) for v in x.tolist()]), np.array([math.cos(v) for v in x.tolist()])
    assert np.array_equal(s, ls) and np.array_equal(c, lc)


def test_kernel_loop_is_vectorised_by_gcc_at_O2(tmp_path):
    """The angle loop (the first of the kernel) becomes vector code at the generated build's -O2."""
    gcc = require("gcc")
    major = int(subprocess.run([gcc, "-dumpversion"], capture_output=True, text=True).stdout.split(".")[0])
    if major < 12:
        pytest.skip(f"gcc {major} does not vectorise at -O2 (gcc >= 12 does)")
    src = tmp_path / "k.c"
    src.write_text("#include <math.h>\n" + sincos_kernel("trig_kernel")
                   # As the generated functions call it: on local arrays (the kernel takes arrays, not
                   # restrict pointers, for MISRA 8.14), so the compiler knows they do not alias.
                   + "\nvoid f(const double *x, double *s, double *c)\n{\n    double xl[8];\n    double sl[8];\n"
                   "    double cl[8];\n    int k;\n    for (k = 0; k < 8; ++k) { xl[k] = x[k]; }\n"
                   "    trig_kernel(xl, sl, cl, 8);\n"
                   "    for (k = 0; k < 8; ++k) { s[k] = sl[k]; c[k] = cl[k]; }\n}\n")
    line = next(i for i, t in enumerate(src.read_text().splitlines(), 1) if "for (i = 0; i < 4; ++i)" in t)
    proc = check(run([gcc, "-std=c99", "-O2", "-ffp-contract=fast", "-fopt-info-vec-optimized", "-c", src,
                      "-o", tmp_path / "k.o"]), quiet=False)
    assert f"k.c:{line}:" in proc.stderr and "loop vectorized" in proc.stderr, proc.stderr


def _function() -> ca.Function:
    """sin and cos of inputs, of an input plus a constant, and of an expression (libm's)."""
    q, v = ca.SX.sym("q", 3), ca.SX.sym("v", 2)
    out = ca.vertcat(ca.sin(q[0]) * ca.cos(q[0]) + v[0], ca.cos(q[1] + 0.25) * v[1], ca.sin(q[2] - 1.5),
                     ca.sin(q[0] * q[1]), ca.cos(v[0]), ca.sin(q[2]) + ca.cos(q[1]))
    return ca.Function("f", [q, v], [out])


def test_emitted_function_takes_input_angles_from_the_kernel(tmp_path):
    fn = _function()
    c = emit_function(fn, "f", ["q", "v"], ["out"], DOUBLE, static=False, trig="f_sincos4")
    assert c.trig == "f_sincos4"
    text = c.text
    # six angles in the order of first use, padded to two blocks of 4
    for angle in ("trig_x[0] = q[0];", "trig_x[1] = (q[1] + 0.25);", "trig_x[2] = (q[2] - 1.5);", "trig_x[3] = v[0];",
                  "trig_x[4] = q[2];", "trig_x[5] = q[1];", "trig_x[6] = 0.0;", "trig_x[7] = 0.0;", "trig_x[8];"):
        assert angle in text, text
    assert text.count("sin(") == 1 and "cos(" not in text  # sin(q0 q1) only: not an input angle
    assert "f_sincos4(trig_x, trig_s, trig_c, 8);" in text
    body = "#include <math.h>\n" + sincos_kernel("f_sincos4") + "\n" + text
    lib = _library(tmp_path, "gcc", ["-O2", "-ffp-contract=fast"], body, "f")  # STRICT: no unused local
    rng = np.random.default_rng(7)
    cases = [rng.uniform(-4, 4, 5) for _ in range(200)] + [rng.uniform(-1e6, 1e6, 5) for _ in range(50)]
    cases += [np.array([np.nan, 0.3, -0.0, 1.0, 2.0]), np.array([np.inf, -np.inf, 5000.0, np.nan, 0.5])]
    for a in cases:
        q, v, out = np.ascontiguousarray(a[:3]), np.ascontiguousarray(a[3:]), np.empty(6)
        lib.f(_ptr(q), _ptr(v), _ptr(out))
        want = np.asarray(fn(q, v)).ravel()
        assert np.array_equal(np.isnan(out), np.isnan(want)), (a, out, want)
        ok = ~np.isnan(want)
        np.testing.assert_allclose(out[ok], want[ok], rtol=1e-15, atol=1e-15)


def test_without_a_kernel_name_in_float_or_with_two_angles_the_text_is_libm_only():
    fn = _function()
    plain = emit_function(fn, "f", ["q", "v"], ["out"], DOUBLE)
    single = emit_function(fn, "f", ["q", "v"], ["out"], FLOAT, trig="f_sincos4")
    assert plain.trig == "" and "trig_" not in plain.text and plain.text.count("sin(") == 4
    assert single.trig == "" and "trig_" not in single.text and single.text.count("sinf(") == 4
    q = ca.SX.sym("q", TRIG_MIN_ANGLES - 1)
    few = ca.Function("g", [q], [ca.vertcat(*(ca.sin(q[i]) * ca.cos(q[i]) for i in range(q.numel())))])
    two = emit_function(few, "g", ["q"], ["out"], DOUBLE, trig="g_sincos4")
    assert two.trig == "" and "trig_" not in two.text and two.text == emit_function(few, "g", ["q"], ["out"], DOUBLE).text
