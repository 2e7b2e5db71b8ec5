"""Identification that tells the truth (issue 21 item 6), beyond tests/test_identify_truth.py: progress
inside the long stages, the output-error refinement stopped at its deadline and its consistency test
only on a closed first solve, a pneumatic cylinder's chamber pressures used.

Logs: the batch simulator (generated controller and true plant, compiled C, RK4) tracking smcgen
excite's trajectory, noise seeded, as in test_identify_cases.py; true plants are the files' with
the factors below.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from identify_support import plant_scale, write_log
from robots import PNEUMATIC_LEG

from smcgen.cli import main
from smcgen.errors import IdentificationError
from smcgen.description.log import read_log
from smcgen.identify import fit, outputerror
from smcgen.identify.excite import optimise, table
from smcgen.identify.outputerror import refine
from smcgen.identify.run import Options, identify, state_signals
from smcgen.sim import simulate_batch

DURATION = 10.0
BASE_FREQUENCY = 0.2
NOISE_Q = 1e-4  # rad
JOINTS = ["hip", "knee"]
TRUE = {"B": [1.2, 0.8], "E": [0.8, 1.2]}  # the leg's true plant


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
def leg_log(leg, tmp_path_factory):
    model, ctl, rows = leg
    return _log(tmp_path_factory.mktemp("honest") / "leg.csv", model, ctl, rows, TRUE, seed=3)


def test_progress_inside_the_long_stages(leg, leg_log, monkeypatch) -> None:
    """The CLI's stderr has a line per Levenberg-Marquardt batch and per Ipopt batch of iterations
    (every PROGRESS_EVERY s; here every one), and the refinement's set-up; stdout stays the report."""
    monkeypatch.setattr(fit, "PROGRESS_EVERY", 0.0)
    monkeypatch.setattr(outputerror, "PROGRESS_EVERY", 0.0)
    result = CliRunner().invoke(main, ["identify", str(PNEUMATIC_LEG), str(leg_log), "--known", "J",
                                       "--base-frequency", str(BASE_FREQUENCY)])
    assert result.exit_code == 0, result.output
    lines = result.stderr.splitlines()
    assert any("equation-error fit, pass 2 of 2:" in line and "evaluations, cost" in line for line in lines), lines
    assert any("node states set up" in line for line in lines), lines
    assert any("output-error refinement (" in line and "iteration" in line and "RMS q error" in line
               for line in lines), lines
    assert "identify:" not in result.stdout


def test_the_deadline_stops_ipopt(leg, leg_log) -> None:
    """A budget shorter than the first solve: Ipopt is stopped at the deadline (one iteration past it
    at most), the equation-error estimate stays, and open gaps are never called consistent."""
    model, _, _ = leg
    ident = identify(model, [leg_log], Options(known=frozenset({"J"}), base_frequency=BASE_FREQUENCY,
                                               output_error=False))
    before = list(ident.estimates)
    log = read_log(leg_log, JOINTS, state_signals(model.description))
    started = time.monotonic()
    report = refine(ident, [log], 8.0, budget=1e-3)
    spent = time.monotonic() - started
    assert report.kept == "equation-error" and "out of time (budget 0.001 s) in the first solve" in report.reason, report
    assert report.iterations <= 1 and ident.estimates == before, report
    unbounded = time.monotonic()
    full = refine(identify(model, [leg_log], Options(known=frozenset({"J"}), base_frequency=BASE_FREQUENCY,
                                                     output_error=False)), [log], 8.0)
    assert full.iterations > report.iterations and spent < time.monotonic() - unbounded, (full, spent)


def test_a_consistent_estimate_is_not_refined(leg, tmp_path) -> None:
    """The file's own plant, J known, noise 1e-4 rad: the equation-error estimate (biased by the
    differentiated noise) is refined down to the noise level; refining that again stops after the
    first solve, as the estimate is then consistent, and says so."""
    model, ctl, rows = leg
    path = _log(tmp_path / "own.csv", model, ctl, rows, {}, seed=4)
    ident = identify(model, [path], Options(known=frozenset({"J"}), base_frequency=BASE_FREQUENCY))
    first = ident.output_error
    assert first.kept == "output-error" and first.after < first.before, first
    estimates = list(ident.estimates)
    again = refine(ident, [read_log(path, JOINTS, state_signals(model.description))], 8.0)
    assert again.kept == "equation-error" and again.reason.startswith("skipped"), again
    assert again.before <= 1.5 * NOISE_Q and ident.estimates == estimates, again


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
    for k, joint in enumerate(model.description.joints):
        e = next(e for e in ident.estimates if e.name == f"{joint.name}.viscous")
        truth = joint.friction.viscous * factors["viscous"][k]
        assert e.identifiable and abs(e.value / truth - 1) < 0.05, (e, truth)
    log = read_log(path, JOINTS, state_signals(model.description))
    without = write_log(tmp_path / "cyl_p.csv", log.t, JOINTS, q=log.get("q", JOINTS), u=log.get("u", JOINTS),
                        P_p=log.get("P_p", JOINTS))
    with pytest.raises(IdentificationError, match="neither the torque nor an actuator equation"):
        identify(model, [without], Options(base_frequency=BASE_FREQUENCY))  # one chamber alone gives no torque
