"""Embedding: example_main.c (a 1 kHz loop) builds and runs, by hand, with make and with CMake;
`smcgen build --no-python` emits and checks the C core alone; the build options of the CLI.
(The static library through CMake add_subdirectory and make is tested in tests/test_build.py.)
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys

import numpy as np
import pytest
from c_support import STRICT, check, require, run
from robots import PNEUMATIC_LEG, FULL_STATE

from smcgen import naming
from smcgen.actuators import command_ranges

LEG = naming.files("pneumatic_leg")

LINE = re.compile(r"^(\d+) ticks, (\d+) with an error status, (\d+) saturated; last status (\d+), u\[0\] = (\S+)$")


@pytest.mark.parametrize("name", sorted(FULL_STATE))
@pytest.mark.parametrize("cc", ("gcc", "clang"))
def test_example_main_builds_strict_and_runs(builds, tmp_path, cc, name):
    folder = builds.controller(name).folder
    text = (folder / naming.EXAMPLE).read_text()
    assert "1 kHz" in text and "clock_nanosleep" in text and f"{name}_step(&ctl, y, ref, u)" in text
    exe = tmp_path / "example"
    check(run([require(cc), *STRICT, "-O2", folder / naming.EXAMPLE, folder / naming.files(name).source, "-lm", "-o",
               exe]))
    proc = check(run([exe, "50"]))
    m = LINE.match(proc.stdout.strip())
    assert m, proc.stdout
    # At rest at q = 0 on a zero reference joint 0's command is the law's there (the stand-in
    # sensors read zeros): zero up to rounding for the arms and legs hanging straight (the UR5's
    # recursive gravity term leaves ~1e-31 A), 2.9e-7 V for HyQ's hip abduction (its hip assembly's
    # centre of mass is off the axis: G_0(0) = 8.6e-4 N m). Printed with 9 digits.
    model = builds.model(name)
    lo, hi = (np.asarray(b, dtype=float) for b in command_ranges(model.description))
    law_u0 = float(np.clip(model.law(np.zeros(model.control_law.ny), np.zeros(model.control_law.nref))[0], lo, hi)[0])
    assert int(m.group(1)) == 50 and int(m.group(2)) == 0
    assert abs(float(m.group(5)) - law_u0) <= 1e-15 + 1e-8 * abs(law_u0), (m.group(5), law_u0)


def test_example_loop_keeps_its_period(builds, tmp_path):
    """200 ticks at T_s = 1 ms take about 0.2 s (absolute deadlines: no drift, no busy loop)."""
    import time

    folder = builds.controller("pneumatic_leg").folder
    exe = tmp_path / "example"
    check(run([require("gcc"), *STRICT, "-O2", folder / naming.EXAMPLE, folder / LEG.source, "-lm",
               "-o", exe]))
    start = time.perf_counter()
    check(run([exe, "200"]))
    assert 0.19 <= time.perf_counter() - start <= 2.0


def test_make_example_target(builds, tmp_path):
    core = tmp_path / "core"
    shutil.copytree(builds.controller("pneumatic_leg").folder, core, ignore=shutil.ignore_patterns(naming.BUILD))
    subprocess.run(["make", "-C", str(core), "example"], check=True, capture_output=True)
    out = subprocess.run([str(core / naming.BUILD / "example"), "3"], check=True, capture_output=True, text=True).stdout
    assert LINE.match(out.strip())


def test_cmake_standalone_builds_the_example(builds, tmp_path):
    cmake = require("cmake")
    core = tmp_path / "core"
    shutil.copytree(builds.controller("pneumatic_leg").folder, core, ignore=shutil.ignore_patterns(naming.BUILD))
    subprocess.run([cmake, "-S", str(core), "-B", str(tmp_path / "b")], check=True, capture_output=True)
    subprocess.run([cmake, "--build", str(tmp_path / "b")], check=True, capture_output=True)
    out = subprocess.run([str(tmp_path / "b" / "pneumatic_leg_example"), "2"], check=True, capture_output=True,
                         text=True).stdout
    assert LINE.match(out.strip())


def smcgen_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "smcgen.cli", *map(str, args)], capture_output=True, text=True)


@pytest.mark.parametrize("precision", ("double", "float"))
def test_no_python_build_is_the_checked_c_core_alone(tmp_path, precision):
    out = tmp_path / "leg"
    proc = smcgen_cli("build", PNEUMATIC_LEG, "--out", out, "--no-python", "--precision", precision)
    assert proc.returncode == 0, proc.stderr
    products = sorted(p.name for p in (out / naming.BUILD).iterdir())
    assert "pneumatic_leg.o" in products  # the strict compile ran
    assert not [p for p in products if p.endswith((".so", ".pyd"))] and naming.STAMP not in products
    header = (out / LEG.model_header).read_text()  # included by LEG.header
    assert f"typedef {precision} pneumatic_leg_real_t;" in header
    # what an embedded user copies compiles on its own, without Python or the simulation files
    exe = tmp_path / "ex"
    check(run([require("gcc"), *STRICT, "-O2", out / naming.EXAMPLE, out / LEG.source, "-lm", "-o", exe]))


def test_no_python_build_fails_on_a_compile_error(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", "false")
    proc = smcgen_cli("build", PNEUMATIC_LEG, "--out", tmp_path / "leg", "--no-python")
    assert proc.returncode != 0 and len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "leg").exists()


def test_cli_help_documents_the_build_options():
    proc = smcgen_cli("build", "--help")
    assert proc.returncode == 0
    for option in ("--out", "--no-python", "--precision", "float"):
        assert option in proc.stdout


def test_cli_refuses_an_unknown_precision(tmp_path):
    proc = smcgen_cli("build", PNEUMATIC_LEG, "--out", tmp_path / "leg", "--precision", "half")
    assert proc.returncode != 0 and "Traceback" not in proc.stderr
    assert not (tmp_path / "leg").exists()


def test_float_and_double_builds_are_deterministic(tmp_path):
    import smcgen

    for precision in ("double", "float"):
        a = smcgen.build(PNEUMATIC_LEG, out=tmp_path / f"a-{precision}", python=False, precision=precision)
        b = smcgen.build(PNEUMATIC_LEG, out=tmp_path / f"b-{precision}", python=False, precision=precision)
        files = sorted(p.name for p in a.iterdir() if p.is_file())
        assert files == sorted(p.name for p in b.iterdir() if p.is_file())
        for f in files:
            assert (a / f).read_bytes() == (b / f).read_bytes(), f
