"""The command line: exit codes and one-line errors, never a traceback."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from robots import PNEUMATIC_LEG, ROOT

from smcgen import naming

BAD = sorted((ROOT / "tests" / "bad_inputs").glob("*.yaml"))


def smcgen_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "smcgen.cli", *args], capture_output=True, text=True)


def test_build_succeeds_with_exit_zero(tmp_path):
    proc = smcgen_cli("build", str(PNEUMATIC_LEG), "--out", str(tmp_path / "leg"), "--no-python")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "leg" / naming.files("pneumatic_leg").header).exists()


def test_at_least_fifteen_bad_inputs():
    assert len(BAD) >= 15


@pytest.mark.parametrize("bad", BAD, ids=[p.stem for p in BAD])
def test_bad_input_gives_one_clear_line(bad: Path, tmp_path):
    out = tmp_path / "out"
    proc = smcgen_cli("build", str(bad), "--out", str(out))
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert bad.name in lines[0] or f"{bad.stem}.urdf" in lines[0]  # the robot file, or its URDF
    assert not out.exists()


def test_missing_file_is_an_error_not_a_traceback(tmp_path):
    proc = smcgen_cli("build", str(tmp_path / "nowhere.yaml"))
    assert proc.returncode != 0 and len(proc.stderr.strip().splitlines()) == 1
    assert "nowhere.yaml" in proc.stderr and "Traceback" not in proc.stderr


def test_help_documents_the_options():
    proc = smcgen_cli("build", "--help")
    assert proc.returncode == 0
    for option in ("--out", "--no-python"):
        assert option in proc.stdout


def test_the_command_line_imports_no_heavy_library_up_front():
    # Every smcgen command (and each bad-input case above) pays for what `smcgen.cli` imports:
    # SciPy, matplotlib, Dask, CMA-ES and SymPy belong to the commands that use them.
    heavy = ("scipy", "matplotlib", "dask", "cma", "sympy", "ruamel")
    code = f"import sys, smcgen.cli; print(','.join(m for m in {heavy!r} if m in sys.modules))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == "", f"imported by smcgen.cli: {proc.stdout.strip()}"
