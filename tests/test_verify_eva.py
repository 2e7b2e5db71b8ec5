"""Frama-C EVA on the harness emitted with every controller (<robot>_eva.c, docs/verification.md).

On the leg (double and float builds; the checked-in folder for double), every scenario: (a)
inputs in the declared ranges, 0 alarms under EVA's default float checks; (b) arbitrary inputs
and (c) parameters written arbitrarily between calls, 0 alarms with NaN allowed (so 0 undefined
behaviour); in all three the proven range of u inside the file's [u_min, u_max] and the
harness's assertions valid; (c') limits written arbitrarily too: 0 alarms and u proven finite.
(a) also on the hydraulic arm, the implicit law, the hydraulic arm with observer, HyQ and the
Panda (mixed law), each 0 alarms.
And the check can fail: a step without its final clamp leaves u_in_limits unproven.

frama-c is not on PyPI: .ci/run installs Debian's frama-c-base when it can; without it these
tests are skipped with one line saying that the proofs were not run.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from c_support import float_controller, robot_name
from robots import ROOT

from smcgen import naming
from smcgen.verify import eva, wp

SCENARIOS = {s.entry: s for s in eva.SCENARIOS}


@pytest.fixture(autouse=True)
def _frama_c():
    if shutil.which(eva.FRAMA_C) is None:
        pytest.skip("frama-c is not installed (Debian frama-c-base): the EVA proofs were NOT run")


def _limits(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    import json

    params = {p["name"]: p for p in json.loads((folder / naming.MANIFEST).read_text())["params"]}
    return np.array(params["u_min"]["default"]), np.array(params["u_max"]["default"])


def _check(folder: Path, entry: str, real_max: float) -> eva.EvaResult:
    import json

    n = json.loads((folder / naming.MANIFEST).read_text())["n"]
    r = eva.run(folder, robot_name(folder), n, SCENARIOS[entry])
    assert "====== ANALYSIS SUMMARY ======" in r.log
    assert r.alarms == 0, (entry, r.kinds, [line for line in r.log.splitlines() if "alarm" in line][:20])
    assert r.unknown == 0 and r.invalid == 0 and r.valid > 0, (entry, r.valid, r.unknown, r.invalid)
    assert len(r.u) == n and not any(u.nan for u in r.u), r.u
    lo, hi = _limits(folder)
    for i, u in enumerate(r.u):
        assert -real_max <= u.lo <= u.hi <= real_max, (entry, i, u)  # finite
        if SCENARIOS[entry].limits_fixed:
            assert lo[i] <= u.lo and u.hi <= hi[i], (entry, i, u, lo[i], hi[i])
    return r


@pytest.mark.parametrize("entry", list(SCENARIOS))
def test_leg_double(entry, record_property):
    r = _check(ROOT / naming.GENERATED / "pneumatic_leg", entry, 1.7976931348623157e308)
    record_property("figures", f"leg {entry}: {r.alarms} alarms, u {[(u.lo, u.hi) for u in r.u]}, {r.seconds:.1f} s")


@pytest.mark.parametrize("name", ["hydraulic_arm", "pneumatic_leg_implicit", "hydraulic_arm_observer", "hyq_stand",
                                  "panda_mixed"])
def test_declared_ranges_have_no_alarm(name, record_property):
    """(a) on the controllers whose alarms had a cause (docs/verification.md): the hydraulic arm's
    divisor sin(q + theta0) (EVA's sin/cos builtins, replaced by the harness's contracts), the
    implicit law's pivots of M-hat (the knee's range in pieces), the observer's estimate (its
    box in the generated C, and the estimate's knee angle in pieces), HyQ's cylinders (sin q,
    cos q from the sincos kernel, which EVA bounds only by [-20, 20]: the law's guards of the lever
    geometry, 112 alarms and 8 unknown sqrt preconditions without them) and the Panda's M-hat_PP
    solve over seven joints (its pivot floors and L bounds, docs/generated-c.md)."""
    r = _check(ROOT / naming.GENERATED / name, "eva_declared", 1.7976931348623157e308)
    record_property("figures", f"{name} eva_declared: {r.alarms} alarms, {r.seconds:.1f} s")


@pytest.mark.parametrize("name, n", [("pneumatic_leg", 2), ("hyq_stand", 12), ("hyq_stand_observer", 12)])
def test_make_verify_runs_the_same_command_lines(name, n):
    """The folder's `make verify` is eva.run's command, scenario by scenario ((c') as the first part
    of the WP session, wp.command, which starts with eva.run's command of (c')); for HyQ (4 n = 48
    > 32) with the step's per-joint loops unrolled (eva.unroll: without it the observer's box is a
    weak update and its (a) does not finish in 16 min), for the leg without the option."""
    text = (ROOT / naming.GENERATED / name / "Makefile").read_text()
    lines = [line.strip() for line in text.splitlines() if line.strip().startswith("$(FRAMA_C) ")]
    assert lines == ["$(FRAMA_C) " + " ".join(eva.command(name, n, s)) for s in eva.SCENARIOS if s is not wp.SCENARIO]
    session = [line.strip() for line in text.splitlines() if "-wp " in line]
    assert session == [f"WHY3CONFIG=$(BUILD)/why3.conf $(FRAMA_C) {' '.join(wp.command(name, n))}"]
    assert " ".join(wp.command(name, n)).startswith(" ".join(eva.command(name, n, wp.SCENARIO)) + " -then ")
    assert all(("-eva-auto-loop-unroll 48" in line) == (n == 12) for line in lines + session)


@pytest.mark.parametrize("entry", ["eva_declared", "eva_inputs"])
def test_leg_float(entry, builds, tmp_path_factory):
    folder = Path(float_controller(builds, tmp_path_factory, "pneumatic_leg").folder)
    _check(folder, entry, 3.4028234663852886e38)


def test_a_step_without_its_clamp_is_not_proven(tmp_path):
    """The proof depends on the code: with the clip taken out of the step (the command u_raw
    as it is) EVA can no longer show u inside the limits, and says so."""
    folder = ROOT / naming.GENERATED / "pneumatic_leg"
    files = naming.files("pneumatic_leg")
    for name in (files.header, files.model_header, files.eva):
        shutil.copy(folder / name, tmp_path / name)
    text = (folder / files.source).read_text()
    old = "clipped = (v < lo) ? lo : ((v > hi) ? hi : v);"
    assert text.count(old) == 1
    (tmp_path / files.source).write_text(text.replace(old, "clipped = v;"))
    r = eva.run(tmp_path, "pneumatic_leg", 2, SCENARIOS["eva_declared"])
    assert r.unknown + r.invalid > 0 and "u_in_limits" in r.log
    assert any(u.hi > 0.02 or math.isnan(u.hi) for u in r.u), r.u


def test_smcgen_verify_command(tmp_path):
    """The CLI: one line per scenario, exit 0 when proven; a bad scenario is a one-line usage error."""
    import subprocess
    import sys

    robot = ROOT / "examples" / "pneumatic_leg.yaml"
    cmd = [sys.executable, "-m", "smcgen.cli", "verify", str(robot), "--out", str(tmp_path / "leg")]
    proc = subprocess.run([*cmd, "--scenario", "eva_declared"], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert lines[0].startswith("eva_declared: 0 alarms;") and "0 unknown, 0 invalid" in lines[0], lines
    assert "u in [-0.02, 0.02], [-0.02, 0.02]" in lines[0] and lines[-1].startswith("proven")
    bad = subprocess.run([*cmd, "--scenario", "eva_nothing"], capture_output=True, text=True, cwd=ROOT)
    assert bad.returncode == 2 and "eva_nothing" in bad.stderr and "Traceback" not in bad.stderr
