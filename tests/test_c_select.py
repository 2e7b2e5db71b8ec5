"""CasADi's fmin and fmax as compare-selects in the generated C (smcgen/emit/select.py,
templates/select.j2; docs/generated-c.md "fmin and fmax").

Through the compiled C of an emitted function (gcc and clang -O2, -O0, double and float), on seeded
values and every pair of the special ones (NaN, +-Inf, +-0, subnormals, the largest finite):
  - the value of C99's fmin/fmax: numpy's np.fmin/np.fmax and libm's fmin/fmax (called in the
    same file, -fno-builtin) the references; NaN exactly where they give NaN; +0 and -0, whose
    choice C99 leaves open, compared as values, and the helper's own rule (b of equal arguments)
    checked on its sign bit;
  - CasADi's evaluation of the same function (the C-vs-symbolic cross-check);
  - no library call left: no fmin/fmax relocation in the object, x86's maxsd/maxss instead (gcc
    and clang -O2), and no fminf/fmaxf call in the Cortex-M4F float build;
and the emitter: a select is printed only where used, named after the file's owner, and no
CasADi instruction of a shipped folder calls libm's fmin or fmax.
"""

from __future__ import annotations

import ctypes
import itertools
import re
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from c_support import STRICT, check, require, run

from smcgen import naming
from smcgen.emit.cexpr import DOUBLE, FLOAT, Precision, emit_function
from smcgen.emit.render import select_functions
from smcgen.emit.select import Select

GENERATED = Path(__file__).resolve().parent.parent / "generated"
OWNER = "t"  # the test file's owner: its selects are t_fmin and t_fmax
CONFIGS = {"gcc -O2": ("gcc", ["-O2", "-ffp-contract=fast"]), "clang -O2": ("clang", ["-O2", "-ffp-contract=fast"]),
           "gcc -O0": ("gcc", ["-O0"])}
PRECISIONS = {"double": (DOUBLE, np.float64, ctypes.c_double), "float": (FLOAT, np.float32, ctypes.c_float)}
OUTPUTS = 4  # fmax(a, b), fmin(a, b), fmax(a, 0.25), fmin(-3, b)


def _function() -> ca.Function:
    """(a (1,), b (1,)) -> the four outputs above (a constant operand as CasADi leaves it)."""
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    return ca.Function("f", [a, b], [ca.vertcat(ca.fmax(a, b), ca.fmin(a, b), ca.fmax(a, 0.25), ca.fmin(-3.0, b))])


def _source(prec: Precision) -> str:
    """The emitted function with its selects, a loop over arrays, and libm's fmin/fmax beside it."""
    c = emit_function(_function(), "f", ["a", "b"], ["out"], prec, select=OWNER)
    real, s = prec.ctype, prec.math_suffix
    return ("#include <math.h>\n" + select_functions(c.selects, real) + c.text + f"""
void run({real} const a[], {real} const b[], {real} out[], {real} libm[], int n)
{{
    int i;
    for (i = 0; i < n; ++i) {{
        f(&a[i], &b[i], &out[{OUTPUTS} * i]);
        libm[2 * i] = fmax{s}(a[i], b[i]);
        libm[2 * i + 1] = fmin{s}(a[i], b[i]);
    }}
}}
""")


def _values(dtype: type) -> tuple[np.ndarray, np.ndarray]:
    """Seeded pairs (a, b): every pair of the special values, equal pairs, random ones of all scales."""
    info = np.finfo(dtype)
    tiny = info.smallest_subnormal
    special = np.array([0.0, -0.0, np.inf, -np.inf, np.nan, tiny, -tiny, info.tiny, -info.tiny, tiny * 3,
                        info.max, -info.max, 1.0, -1.0, 0.25, -3.0], dtype=dtype)
    pairs = np.array(list(itertools.product(special, special)), dtype=dtype)
    rng = np.random.default_rng(20261225)
    scale = (10.0 ** rng.uniform(-40 if dtype == np.float32 else -320, 38, (4000, 2))).astype(dtype)
    rand = rng.choice([-1, 1], (4000, 2)).astype(dtype) * scale
    rand[rng.random(4000) < 0.1, 0] = np.nan
    rand[rng.random(4000) < 0.1, 1] = np.nan
    same = rng.standard_normal(500).astype(dtype)
    every = np.concatenate([pairs, rand, np.stack([same, same], 1)])
    return np.ascontiguousarray(every[:, 0]), np.ascontiguousarray(every[:, 1])


def _same(got: np.ndarray, want: np.ndarray) -> bool:
    """Equal values (+0 == -0) and NaN at the same places."""
    nan = np.isnan(want)
    return bool(np.array_equal(np.isnan(got), nan) and np.array_equal(got[~nan], want[~nan]))


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> dict[tuple[str, str], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """(config, precision) -> (a, b, out (n, 4), libm (n, 2)) through the compiled C."""
    tmp = tmp_path_factory.mktemp("select")
    out = {}
    for (label, (cc, flags)), (pname, (prec, dtype, ctype)) in itertools.product(CONFIGS.items(), PRECISIONS.items()):
        name = f"{label.replace(' ', '').replace('-', '_')}_{pname}"
        src, lib = tmp / f"{name}.c", tmp / f"{name}.so"
        src.write_text(_source(prec))
        check(run([require(cc), *STRICT, *flags, "-fno-builtin", "-fPIC", "-shared", src, "-o", lib, "-lm"]))
        a, b = _values(dtype)
        got, libm = np.empty((a.size, OUTPUTS), dtype), np.empty((a.size, 2), dtype)
        ptr = ctypes.POINTER(ctype)
        ctypes.CDLL(str(lib)).run(*(x.ctypes.data_as(ptr) for x in (a, b, got, libm)), ctypes.c_int(a.size))
        out[label, pname] = (a, b, got, libm)
    return out


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("config", CONFIGS)
def test_selects_are_c99_fmin_and_fmax(results, config, precision):
    a, b, got, libm = results[config, precision]
    dtype = PRECISIONS[precision][1]
    for j, (want, what) in enumerate([(np.fmax(a, b), "fmax(a, b)"), (np.fmin(a, b), "fmin(a, b)"),
                                      (np.fmax(a, dtype(0.25)), "fmax(a, 0.25)"), (np.fmin(dtype(-3.0), b), "fmin(-3, b)")]):
        assert _same(got[:, j], want), f"{what} differs from numpy at {np.flatnonzero(~np.isclose(got[:, j], want, equal_nan=True))[:5]}"
    assert _same(got[:, 0], libm[:, 0]) and _same(got[:, 1], libm[:, 1])  # libm agrees too
    # NaN ignored: the other argument, bit for bit; a NaN only from two.
    for j, op in ((0, np.fmax), (1, np.fmin)):
        one = np.isnan(a) != np.isnan(b)
        assert np.array_equal(got[one, j].view(np.uint8), np.where(np.isnan(a), b, a)[one].view(np.uint8))
        assert np.array_equal(np.isnan(got[:, j]), np.isnan(a) & np.isnan(b))
    # Of equal arguments (+0 and -0 among them) b: the helper's stated rule, on the sign bit.
    equal = a == b
    assert equal.sum() > 500 and np.array_equal(np.signbit(got[equal, 0]), np.signbit(b[equal]))
    assert np.array_equal(np.signbit(got[equal, 1]), np.signbit(b[equal]))
    # Special and subnormal operands are among the checked ones.
    assert np.isinf(a).any() and np.isnan(b).any() and ((a != 0) & (np.abs(a) < np.finfo(dtype).tiny)).any()


def test_selects_equal_casadi_on_the_same_function(results):
    """CasADi's own evaluation (double) of the emitted function: the C-vs-symbolic cross-check."""
    fn = _function()
    a, b, got, _ = results["gcc -O2", "double"]
    want = np.asarray(fn.map(a.size)(a[None, :], b[None, :])).T
    for j in range(OUTPUTS):
        assert _same(got[:, j], want[:, j]), j


def _relocations(obj: Path, objdump: str = "objdump") -> str:
    return check(run([objdump, "-dr", obj])).stdout


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("cc", ("gcc", "clang"))
def test_selects_compile_to_min_max_without_a_call(tmp_path, cc, precision):
    prec = PRECISIONS[precision][0]
    c = emit_function(_function(), "f", ["a", "b"], ["out"], prec, static=False, select=OWNER)
    src, obj = tmp_path / "f.c", tmp_path / "f.o"
    src.write_text("#include <math.h>\n" + select_functions(c.selects, prec.ctype) + c.text)
    check(run([require(cc), *STRICT, "-O2", "-c", src, "-o", obj]))
    text = _relocations(obj)
    assert not re.search(r"R_X86_64_\w+\s+f(min|max)f?\b", text), text
    suffix = "sd" if precision == "double" else "ss"
    # x86's max and min instructions (gcc also makes an fmin next to the fmax of the same arguments
    # a masked blend, cmpltss/andps/andnps/orps, or a compare and a branch: no call either way)
    assert f"max{suffix}" in text and ("min" + suffix in text or "cmplt" + suffix in text), text
    # the same function with libm's forms (select="") is what calls: the check can fail
    src.write_text("#include <math.h>\n" + emit_function(_function(), "f", ["a", "b"], ["out"], prec, static=False).text)
    check(run([require(cc), *STRICT, "-O2", "-fno-builtin", "-c", src, "-o", obj]))
    assert re.search(r"R_X86_64_\w+\s+fmax", _relocations(obj))


def test_cortex_m4f_float_build_calls_no_fminf_fmaxf(tmp_path):
    cc = require("arm-none-eabi-gcc", "gcc-arm-none-eabi")
    objdump = require("arm-none-eabi-objdump", "binutils-arm-none-eabi")
    c = emit_function(_function(), "f", ["a", "b"], ["out"], FLOAT, static=False, select=OWNER)
    src, obj = tmp_path / "f.c", tmp_path / "f.o"
    src.write_text("#include <math.h>\n" + select_functions(c.selects, "float") + c.text)
    check(run([cc, *STRICT, "-O2", "-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-c", src,
               "-o", obj]))
    text = _relocations(obj, objdump)
    assert not re.search(r"R_ARM_\w+\s+f(min|max)f?\b", text), text
    assert "vcmp" in text


def test_emitter_prints_a_select_only_where_used():
    fn = _function()
    plain = emit_function(fn, "f", ["a", "b"], ["out"], DOUBLE)
    assert plain.selects == () and "fmax(" in plain.text and "t_fmax" not in plain.text
    c = emit_function(fn, "f", ["a", "b"], ["out"], FLOAT, select=OWNER)
    assert c.selects == (Select("t_fmax", "fmax"), Select("t_fmin", "fmin"))
    assert "t_fmax(w0, w1)" in c.text and "fmaxf(" not in c.text and "fminf(" not in c.text
    a = ca.SX.sym("a")
    only_max = emit_function(ca.Function("g", [a], [ca.fmax(a, 1.0) * a]), "g", ["a"], ["out"], DOUBLE, select="t_g")
    assert only_max.selects == (Select(naming.select("t_g", "fmax"), "fmax"),)


_CASADI_LINE = re.compile(r"^  w\d+ = .*\bf(min|max)f?\(", re.M)
_DEFINED = re.compile(r"^static inline \w+ (\w+_f(?:min|max))\(", re.M)


def test_shipped_folders_call_no_libm_fmin_fmax_from_casadi_code():
    """Every checked-in C file: CasADi's instructions call only their file's selects, each printed
    select is called, and the library's selects are named per file (MISRA C:2012 5.9)."""
    seen = 0
    for folder in sorted(p for p in GENERATED.iterdir() if p.is_dir()):
        library: dict[str, str] = {}
        for src in sorted(folder.glob("*.c")):
            text = src.read_text()
            assert not _CASADI_LINE.search(text), f"{src}: {_CASADI_LINE.search(text).group(0)}"
            for name in _DEFINED.findall(text):
                assert text.count(name + "(") >= 2, f"{src}: {name} printed but not called"
                seen += 1
                if not src.name.endswith(("_plant.c", "_batch.c", "_py.c", "_fuzz.c", "_eva.c")):
                    assert name not in library, f"{name} in {src.name} and {library.get(name)}"
                    library[name] = src.name
    assert seen >= 9  # the hydraulic builds, HyQ, Panda, the observers: their guards and floors
