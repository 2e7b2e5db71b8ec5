"""Identification that tells the truth (issue 21 item 6): progress, a bounded output-error refinement,
pressure columns, what is not written and why, uncertainty that carries the --known values' error.

Logs: the batch simulator (generated controller and true plant, compiled C, RK4) tracking smcgen
excite's trajectory, noise seeded, as in test_identify_cases.py; true plants are the files' with
the factors below.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from click.testing import CliRunner
from identify_support import plant_scale, write_log
from robots import PNEUMATIC_LEG, UR5_TORQUE

from smcgen.cli import main
from smcgen.description import load_description
from smcgen.description.log import read_log
from smcgen.identify.excite import optimise, table
from smcgen.identify.fit import K_SIGMA, SEPARABLE, Estimate, _reasons
from smcgen.identify.output import changes, unwritten
from smcgen.identify.outputerror import refine
from smcgen.identify.run import Options, identify, state_signals
from smcgen.sim import simulate_batch

DURATION = 10.0
BASE_FREQUENCY = 0.2
NOISE_Q = 1e-4  # rad
JOINTS = ["hip", "knee"]
J_OFF = {"J": [1.1, 1.1]}  # the true current gains 10 % above the file's (--known J is 10 % off)


def _rows(model):
    return table(optimise(model, harmonics=5, base_frequency=BASE_FREQUENCY, seed=0), DURATION, 1e-3, JOINTS)[1]


@pytest.fixture(scope="module")
def leg(builds):
    model, ctl = builds.model("pneumatic_leg"), builds.controller("pneumatic_leg")
    return model, ctl, _rows(model)


def _log(path: Path, model, ctl, rows, factors, seed: int, **extra) -> Path:
    res = simulate_batch(ctl, rows[:, 1:], DURATION, plant_scale=plant_scale(model.plant.layout, factors),
                         q0=rows[0, 1:3], record=("q", "u", "x"))
    q = res.q[0] + np.random.default_rng(seed).normal(0.0, NOISE_Q, res.q[0].shape)
    return write_log(path, rows[:, 0], JOINTS, q=q, u=res.u[0], **{k: f(res.x[0]) for k, f in extra.items()})


@pytest.fixture(scope="module")
def j_off_log(leg, tmp_path_factory):
    model, ctl, rows = leg
    return _log(tmp_path_factory.mktemp("honest") / "j_off.csv", model, ctl, rows, J_OFF, seed=3)


def test_cli_prints_progress_and_timings(leg, j_off_log) -> None:
    """Every stage says so on stderr with its elapsed time; stdout stays the JSON; seconds per stage in it."""
    result = CliRunner().invoke(main, ["identify", str(PNEUMATIC_LEG), str(j_off_log), "--known", "J",
                                       "--base-frequency", str(BASE_FREQUENCY), "--budget", "30", "--json"])
    assert result.exit_code == 0, result.output
    lines = result.stderr.splitlines()
    assert any(line.startswith("identify [") and "equation-error fit done" in line for line in lines), lines
    assert any("output-error refinement:" in line and "budget 30 s" in line for line in lines), lines
    report = json.loads(result.stdout)
    assert set(report["seconds"]) == {"prepare", "equation_error", "output_error"}, report["seconds"]
    assert report["output_error"]["seconds"] <= 30 + 5, report["output_error"]  # the set-up is not interruptible


def test_known_gain_off_by_10_percent_is_within_the_written_uncertainty(leg, j_off_log, tmp_path) -> None:
    """J held at the file's value, 10 % below the truth: the scale of everything else follows J, so
    B stays, E and the rigid body come out ~9 % low; the written uncertainty of every actuator key
    must hold the truth (before: E 1 % claimed while 9 % off), and J's own is the assumed 10 %."""
    model, _, _ = leg
    ident = identify(model, [j_off_log], Options(known=frozenset({"J"}), base_frequency=BASE_FREQUENCY,
                                                 output_error=False))
    raw = load_description(PNEUMATIC_LEG)
    out = changes(ident, raw)
    for e in ident.estimates:
        if e.joint is None or not e.identifiable:
            continue
        k = JOINTS.index(e.joint)
        truth = e.prior * J_OFF.get(e.key, [1.0, 1.0])[k]
        unc = out.get(("uncertainty", e.key))
        width = unc[k] if isinstance(unc, list) else unc
        assert width is not None, e.name
        if e.key == "J":  # the assumption itself (the file's value, 10 % assumed), not an estimate
            assert e.held and width == pytest.approx(0.1), (e, width)
            continue
        assert abs(e.value - truth) <= width * abs(e.value), (e.name, e.value, truth, width)
        if e.key == "E":
            assert abs(e.value / truth - 1) > 0.05 and e.sigma_known > 0.5 * e.sigma, e  # the case that matters


def test_propagated_sigma_matches_refits(leg, j_off_log, monkeypatch) -> None:
    """sigma_known (the linearised propagation of the held J's sigma) against re-fits with each joint's
    J moved by a tenth of its sigma: sigma_known² = sum over joints of (10 x the estimate's shift)², within 5 %
    (a tenth: the first-order term, as the propagation is)."""
    from smcgen.actuators import pneumatic

    model, _, _ = leg
    options = Options(known=frozenset({"J"}), base_frequency=BASE_FREQUENCY, output_error=False)
    base = identify(model, [j_off_log], options)
    shifts = []
    prior = pneumatic.Pneumatic.ident_prior
    for k in range(2):
        step = np.ones(3)
        step[0] += 0.1 * 0.1 / K_SIGMA  # a tenth of the held J's sigma (10 % half-width over K_SIGMA)
        monkeypatch.setattr(pneumatic.Pneumatic, "ident_prior",
                            lambda self, joint, k=k, step=step: prior(self, joint) * (step if joint.name == JOINTS[k] else 1))
        moved = identify(model, [j_off_log], options)
        shifts.append([10 * (b.value - a.value) for a, b in zip(base.estimates, moved.estimates)])
    monkeypatch.setattr(pneumatic.Pneumatic, "ident_prior", prior)
    expected = np.sqrt(np.sum(np.square(shifts), axis=0))
    for e, want in zip(base.estimates, expected):
        if e.held or want < 1e-3 * max(e.sigma, 1e-300):
            continue
        assert e.sigma_known == pytest.approx(want, rel=0.05), (e.name, e.sigma_known, want)


def test_inseparable_parameters_are_named() -> None:
    """Two estimates the data tie together (correlation beyond SEPARABLE) are both not identifiable,
    each naming the other; a third, independent one is; a held one never is flagged."""
    sd = np.array([0.01, 0.01, 0.01, 0.01])
    rho = np.eye(4)
    rho[0, 1] = rho[1, 0] = 0.5 * (1 + SEPARABLE)
    cov = rho * np.outer(sd, sd)
    values = [1.0, 2.0, 3.0, 1e-3]
    reasons = _reasons(cov, values, sd, ["a", "b", "c", "d"], [False, False, False, False])
    assert "separate it from b" in reasons[0] and "separate it from a" in reasons[1], reasons
    assert reasons[2] == "" and "wider than its value" in reasons[3], reasons
    assert _reasons(cov, values, sd, ["a", "b", "c", "d"], [True, False, False, True])[0] == ""


def test_budget_ends_the_refinement(leg, j_off_log) -> None:
    """A budget too short for the joint solve: the equation-error estimate stays, the report says why."""
    model, _, _ = leg
    ident = identify(model, [j_off_log], Options(known=frozenset({"J"}), base_frequency=BASE_FREQUENCY,
                                                 output_error=False))
    before = list(ident.estimates)
    log = read_log(j_off_log, JOINTS, state_signals(model.description))
    report = refine(ident, [log], 8.0, budget=1e-3)
    assert report.kept == "equation-error" and report.outcome == "budget" and "budget" in report.reason, report
    assert ident.estimates == before


def test_a_consistent_estimate_is_not_refined(leg, tmp_path) -> None:
    """The file's own plant, J known exactly, noise 1e-4 rad: the equation-error estimate (biased by
    the differentiated noise) is refined down to the noise level; refining that again stops after
    the first solve, as the estimate is then consistent, and says so."""
    model, ctl, rows = leg
    path = _log(tmp_path / "own.csv", model, ctl, rows, {}, seed=4)
    ident = identify(model, [path], Options(known=frozenset({"J"}), base_frequency=BASE_FREQUENCY, known_uncertainty=0.0))
    first = ident.output_error
    assert first.kept == "output-error" and first.after < first.before, first
    assert NOISE_Q / 2 < first.noise < 2 * NOISE_Q, first  # the noise level estimated from q alone
    estimates = list(ident.estimates)
    again = refine(ident, [read_log(path, JOINTS, state_signals(model.description))], 8.0)
    assert again.outcome == "skipped" and again.kept == "equation-error" and "consistent" in again.reason, again
    assert again.before <= 1.2 * again.noise and ident.estimates == estimates, again


def test_pressure_columns_of_a_pneumatic_joint_are_named_with_what_it_takes(leg, j_off_log, tmp_path) -> None:
    """P[hip] means nothing to a pneumatic joint (its state is the torque): the note says so and what
    it takes; without --known, the scale error lists the columns the kind accepts (tau[joint])."""
    model, _, _ = leg
    log = read_log(j_off_log, JOINTS, ())
    path = write_log(tmp_path / "p.csv", log.t, JOINTS, q=log.get("q", JOINTS), u=log.get("u", JOINTS),
                     P=np.zeros((len(log.t), 2)))
    result = CliRunner().invoke(main, ["identify", str(PNEUMATIC_LEG), str(path), "--base-frequency",
                                       str(BASE_FREQUENCY), "--no-output-error"])
    assert result.exit_code == 2
    assert "for pneumatic joints tau[joint] (joint torque)" in result.output, result.output
    ident = identify(model, [path], Options(known=frozenset({"J"}), base_frequency=BASE_FREQUENCY, output_error=False))
    assert any("column 'P[hip]' not used: joint 'hip' is pneumatic" in n and "tau[hip]" in n for n in ident.notes), \
        ident.notes


def test_cylinder_chamber_pressures_give_the_torque(builds, tmp_path) -> None:
    """pneumatic_cylinder joints: with P_p and P_n logged the torque D (P_p - P_n) is known, so the
    rigid body is a linear fit: the viscous friction of the true plant (x 1.3, 0.7) within 5 %."""
    model, ctl = builds.model("pneumatic_leg_cylinder"), builds.controller("pneumatic_leg_cylinder")
    rows = _rows(model)
    factors = {"viscous": [1.3, 0.7]}
    # The plant's state (q, qd, then per joint P_p, P_n): 1 kPa pressure noise, seeded.
    rng = np.random.default_rng(5)
    path = _log(tmp_path / "cyl.csv", model, ctl, rows, factors, seed=6,
                P_p=lambda x: x[:, [4, 6]] + rng.normal(0.0, 1e3, (len(x), 2)),
                P_n=lambda x: x[:, [5, 7]] + rng.normal(0.0, 1e3, (len(x), 2)))
    ident = identify(model, [path], Options(base_frequency=BASE_FREQUENCY))
    assert ident.output_error is None  # the torque is logged
    robot = model.description
    for k, joint in enumerate(robot.joints):
        e = next(e for e in ident.estimates if e.name == f"{joint.name}.viscous")
        truth = joint.friction.viscous * factors["viscous"][k]
        assert e.identifiable and abs(e.value / truth - 1) < 0.05, (e, truth)


def test_urdf_bodies_not_written_say_why() -> None:
    """A URDF robot's identified bodies are not in the robot file: the lines say which and why, and a
    not-identifiable estimate is named with its reason."""
    from smcgen.analysis.commands import load_robot
    from smcgen.identify.regressor import prior_vector

    raw = load_description(UR5_TORQUE)
    model = load_robot(UR5_TORQUE)
    pi0 = prior_vector(model.description)
    pi = pi0.copy()
    pi[0] *= 1.2  # the first body's mass
    wide = Estimate("shoulder_pan_joint.viscous", 1.0, 0.1, 1.0, False, reason="its interval ±3 sigma is wider")
    ident = SimpleNamespace(model=model, pi=pi, pi0=pi0, estimates=[wide])
    lines = unwritten(ident, raw)
    assert any("shoulder_pan_joint" in line and "URDF" in line for line in lines), lines
    assert any(line.startswith("shoulder_pan_joint.viscous: not written, its interval") for line in lines), lines
    ident.pi = pi0
    assert not any("URDF" in line for line in unwritten(ident, raw))
    assert replace(wide, identifiable=True, reason="").identifiable
