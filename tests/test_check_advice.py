"""smcgen check that guides (issue 21 item 4): failing properties name the joints and the
configuration and propose per-joint gains, which pass when written into the file and checked
again; the K the check suggests is set against the sampled loop's limit it enforces.

The joints' shares of the radius are checked against finite differences of the radius itself
(loop.sampled_loop_radius, not the advice's eigenvectors)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from analysis_helpers import variant
from robots import ROOT

import smcgen
from smcgen.analysis.check import run_checks
from smcgen.analysis.check import loop
from smcgen.analysis.check.report import _mapped

SAMPLES = 200
UR5 = ROOT / "examples" / "ur5_torque.yaml"


def _check(path: Path, name: str):
    report = run_checks(smcgen.load(path), samples=SAMPLES)
    return next(c for c in report.checks if c.name.startswith(name))


def _lists(gains: dict) -> dict:
    return {("lambda" if k == "lambda_" else k): [float(x) for x in v] for k, v in gains.items()}


@pytest.fixture(scope="module")
def stiff(tmp_path_factory) -> Path:
    """ur5_torque with shoulder and elbow feedback the 1 kHz loop cannot take."""
    folder = tmp_path_factory.mktemp("advice")
    (folder / "urdf").symlink_to(ROOT / "examples" / "urdf")
    return variant(UR5, folder, "stiff", {"controller": {"F": [400, 400, 400, 5, 5, 5], "K": 1}})


def test_sampled_loop_names_joints_and_gains_that_pass(stiff: Path) -> None:
    check = _check(stiff, "sampled surface loop")
    assert check.status == "fail"
    v = check.values
    robot = smcgen.load(stiff)
    names = list(robot.joint_names)
    top = names[int(np.argmax(v["limiting_share"]))]
    assert f"limited by {top} (" in check.summary and f"at q = [" in check.summary
    # the share is d ln rho / d ln F_eff_j at the worst q: finite differences of the radius
    desc = robot.description
    mass = _mapped(robot.functions["M"], np.asarray(v["at_q"])[None, :])[0]
    ratio, f_eff = loop.actuator_gain_ratio(desc), loop.effective_feedback(desc)
    rho = loop.sampled_loop_radius(mass, desc.controller.sample_time, ratio, f_eff)
    for j in range(robot.n):
        bumped = f_eff.copy()
        bumped[j] *= 1 + 1e-6
        slope = (np.log(loop.sampled_loop_radius(mass, desc.controller.sample_time, ratio, bumped)) - np.log(rho)) / 1e-6
        assert slope == pytest.approx(v["limiting_share"][j], abs=1e-4)
    # the proposal, written into the file and checked again, passes; joints that do not limit keep their gains
    fixed = variant(stiff, stiff.parent, "fixed", {"controller": _lists(v["proposal"])})
    again = _check(fixed, "sampled surface loop")
    assert again.status == "pass" and again.values["max_radius"] == pytest.approx(v["proposal_radius"])
    assert v["proposal"]["F"][names.index("wrist_3_joint")] == 5


def test_spr_names_joints_and_gains_that_pass(stiff: Path) -> None:
    check = _check(stiff, "SPR")
    assert check.status == "fail" and "fails on wrist_1_joint (max M_jj" in check.summary
    fixed = variant(stiff, stiff.parent, "spr", {"controller": _lists(check.values["proposal"])})
    assert _check(fixed, "SPR").status == "pass"


def test_suggested_k_is_set_against_the_loop_limit(tmp_path: Path) -> None:
    leg = ROOT / "examples" / "pneumatic_leg.yaml"
    check = _check(leg, "K against eta")
    v = check.values
    assert check.status == "warn" and "the sampled loop (§3.3) admits only hip K <= " in check.summary
    limit = np.asarray(v["K_loop_limit"])
    assert np.any(limit < v["K_needed"])  # the file's phi cannot take the suggested K ...
    fixed = variant(leg, tmp_path, "wide", {"controller": _lists(v["proposal"])})
    for name in ("sampled surface loop", "K against eta"):  # ... the proposal's wider phi can
        assert _check(fixed, name).status == "pass", name
