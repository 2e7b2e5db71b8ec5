"""The generated C compiles without a single warning under gcc and clang with the strict flags,
for every shipped example, in double and float builds; the float build cross-compiles for a
Cortex-M4F with only single-precision arithmetic.

Flags (smcgen.bind.compile.STRICT_FLAGS): -std=c99 -Wall -Wextra -Werror -pedantic -Wshadow
-Wconversion -Wdouble-promotion -Wvla. Files: the core <robot>.c (with <robot>.h), the plant and
batch simulator <robot>_plant.c, <robot>_batch.c and example_main.c; not the Python binding
<robot>_py.c, which includes Python.h and is compiled with the interpreter's own flags.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from c_support import STRICT, check, core_sources, float_controller, require, robot_name, run
from robots import FULL_STATE

from smcgen import naming

LEG = naming.files("pneumatic_leg")
COMPILERS = ("gcc", "clang")
PRECISIONS = ("double", "float")
ARM = "arm-none-eabi-gcc"
CORTEX_M4F = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard"]
# The C99 math functions in double precision: a float build must call none of them.
DOUBLE_MATH = {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "sqrt", "exp",
               "log", "pow", "fmin", "fmax", "fabs", "hypot", "copysign", "fmod", "floor", "ceil", "erf",
               "expm1", "log1p", "asinh", "acosh", "atanh", "sincos"}


def folder_of(builds, tmp_path_factory, name: str, precision: str):
    if precision == "double":
        return builds.controller(name).folder
    return float_controller(builds, tmp_path_factory, name).folder


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("name", sorted(FULL_STATE))
@pytest.mark.parametrize("cc", COMPILERS)
def test_strict_flags_no_warning(builds, tmp_path_factory, tmp_path, cc, name, precision):
    compiler = require(cc)
    folder = folder_of(builds, tmp_path_factory, name, precision)
    sources = core_sources(folder)
    assert {p.name for p in sources} >= {*naming.files(name).core_sources, naming.EXAMPLE}
    for src in sources:
        check(run([compiler, *STRICT, "-O2", "-c", src, "-o", tmp_path / (src.stem + ".o")], cwd=folder))


def test_strict_flags_are_the_issue_list():
    for flag in ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wshadow", "-Wconversion",
                 "-Wdouble-promotion"):
        assert flag in STRICT


def test_strict_flags_reject_a_violation(tmp_path):
    """The check can fail: code that converts implicitly (double -> float) is refused."""
    src = tmp_path / "bad.c"
    src.write_text("float f(double x) { return x; }\n")
    proc = run([require("gcc"), *STRICT, "-c", src, "-o", tmp_path / "bad.o"])
    assert proc.returncode != 0 and "conversion" in proc.stderr


def _undefined(obj, nm: str = "nm") -> set[str]:
    out = check(run([nm, "-P", obj])).stdout
    return {f[0] for f in (line.split() for line in out.splitlines()) if len(f) >= 2 and f[1] == "U"}


@pytest.mark.parametrize("name", sorted(FULL_STATE))
def test_float_build_cross_compiles_for_cortex_m4f(builds, tmp_path_factory, tmp_path, name):
    """arm-none-eabi-gcc, Cortex-M4 with its single-precision FPU (hard float ABI): the float core
    compiles warning-free and uses no double arithmetic (no soft-float __aeabi_d* helper and no
    double math function is referenced)."""
    arm = require(ARM, "gcc-arm-none-eabi")
    folder = float_controller(builds, tmp_path_factory, name).folder
    undefined: set[str] = set()
    for src in naming.files(name).core_sources:  # the controller and every model function
        obj = tmp_path / f"{Path(src).stem}.arm.o"
        check(run([arm, *CORTEX_M4F, *STRICT, "-O2", "-c", folder / src, "-o", obj]))
        undefined |= _undefined(obj, require("arm-none-eabi-nm", "binutils-arm-none-eabi"))
    soft_double = sorted(s for s in undefined if s.startswith("__aeabi_d") or s in ("__aeabi_f2d", "__aeabi_d2f"))
    assert not soft_double, f"double-precision operations in the float build: {soft_double}"
    assert not (undefined & DOUBLE_MATH), f"double math in the float build: {sorted(undefined & DOUBLE_MATH)}"
    assert any(s.endswith("f") for s in undefined), undefined  # it does call float math (sinf, ...)


def test_double_build_also_cross_compiles(builds, tmp_path):
    """The double build compiles for the same target too (its doubles in software)."""
    arm = require(ARM, "gcc-arm-none-eabi")
    folder = builds.controller("pneumatic_leg").folder
    for src in LEG.core_sources:
        check(run([arm, *CORTEX_M4F, *STRICT, "-O2", "-c", folder / src, "-o", tmp_path / f"{Path(src).stem}.arm.o"]))


def test_float_build_has_no_double_in_the_core(builds, tmp_path_factory):
    """Source-level view of the same property: no 'double' token in a float core or header."""
    folder = float_controller(builds, tmp_path_factory, "pneumatic_leg").folder
    for f in (*LEG.core_sources, LEG.header, LEG.model_header):
        text = (folder / f).read_text()
        code = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
        assert not re.search(r"\bdouble\b", code), f
    assert "typedef float pneumatic_leg_real_t;" in (folder / LEG.model_header).read_text()
    assert robot_name(folder) == "pneumatic_leg"
