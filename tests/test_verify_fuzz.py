"""The libFuzzer target emitted with every controller (<robot>_fuzz.c, docs/verification.md).

A short run of the checked-in folders' targets (a few seconds each, a fixed seed), and proof that
the target can fail: a core with issue 23's fuzz finding put back (the held command not clipped
into valid limits when another parameter is bad) and one whose observer keeps a NaN estimate are
caught within seconds. The long runs are benchmarks/bench_fuzz.py.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from c_support import float_controller, require, robot_name
from robots import ROOT

from smcgen import naming
from smcgen.verify import fuzz

SECONDS = 3  # per controller; libFuzzer does some 10^4 executions a second on these
# Every kind and law, observer on and off (a selection: the suite's time; the 6-joint URDF robots,
# whose sanitized compile alone takes ~20 s, are in benchmarks/bench_fuzz.py with the rest).
SHORT = ("pneumatic_leg", "pneumatic_leg_super_twisting", "pneumatic_leg_observer", "pneumatic_leg_implicit",
         "hydraulic_arm_super_twisting", "torque_leg")


def _fuzz(folder: Path, tmp_path: Path, seconds: int, source: Path | None = None) -> fuzz.FuzzRun:
    require("clang")
    name = robot_name(folder)
    exe = tmp_path / "fuzz"
    if source is None:
        fuzz.build(folder, name, exe)
    else:  # a mutant of the controller's source, compiled the same way
        import subprocess

        files = naming.files(name)
        proc = subprocess.run([fuzz.CC, *fuzz.FLAGS, f"-I{folder}", str(folder / files.fuzz), str(source), "-lm",
                               "-o", str(exe)], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
    return fuzz.run(exe, seconds, tmp_path / "corpus", artifacts=tmp_path)


@pytest.mark.parametrize("name", SHORT)
def test_short_fuzz_run_finds_nothing(name, tmp_path, record_property):
    r = _fuzz(ROOT / naming.GENERATED / name, tmp_path, SECONDS)
    assert r.crash == "", r.output[-3000:]
    assert r.executions > 1000 and r.edges > 100, (r.executions, r.edges)  # it really ran, and widely
    record_property("figures", f"{name}: {r.executions} executions in {SECONDS} s, cov {r.edges}, ft {r.features}")


def test_short_fuzz_run_of_a_float_build(builds, tmp_path_factory, tmp_path):
    folder = float_controller(builds, tmp_path_factory, "pneumatic_leg_super_twisting").folder
    r = _fuzz(Path(folder), tmp_path, SECONDS)
    assert r.crash == "" and r.executions > 1000, r.output[-3000:]


def _mutant(folder: Path, tmp_path: Path, old: str, new: str) -> Path:
    name = robot_name(folder)
    text = (folder / naming.files(name).source).read_text()
    assert text.count(old) == 1, old
    out = tmp_path / naming.files(name).source
    out.write_text(text.replace(old, new))
    return out


def test_the_target_finds_issue_23s_finding_when_it_is_put_back(tmp_path):
    """Before the fix the step clipped the held command only when every parameter was good."""
    folder = ROOT / naming.GENERATED / "pneumatic_leg"
    mutant = _mutant(folder, tmp_path, "|| ((lo <= hi) && ((isfinite(lo) != 0)",
                     "|| (0 && (lo <= hi) && ((isfinite(lo) != 0)")
    r = _fuzz(folder, tmp_path, 60, source=mutant)
    assert "command outside valid limits" in r.crash or "not the law's (or the held one) clipped" in r.crash, r.crash
    assert list(tmp_path.glob("crash-*")), "libFuzzer keeps the input that failed"


def test_the_target_finds_a_kept_nan_estimate(tmp_path):
    folder = ROOT / naming.GENERATED / "pneumatic_leg_observer"
    name = robot_name(folder)
    mutant = _mutant(folder, tmp_path, f"memset(c->xhat, 0, sizeof(c->xhat)); /* reset, as after {name}_reset",
                     f"/* memset removed */ (void)0; /* reset, as after {name}_reset")
    r = _fuzz(folder, tmp_path, 60, source=mutant)
    assert "observer estimate not finite" in r.crash, r.crash


def test_the_target_finds_an_estimate_left_outside_its_box(tmp_path):
    """The estimator's step keeps (q, qd, qdd, d)-hat in its box (docs/estimator.md, "The box of
    d-hat"); without the clamp a given or integrated estimate beyond it is kept, which the target sees."""
    folder = ROOT / naming.GENERATED / "pneumatic_leg_tau"
    mutant = _mutant(folder, tmp_path, "c->xhat[i] = b;", "c->xhat[i] = v;")
    r = _fuzz(folder, tmp_path, 60, source=mutant)
    assert "a running estimate outside its box" in r.crash, r.crash
