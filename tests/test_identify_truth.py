"""Identification that tells the truth (issue 21 item 6) on a noise-free q, u log of the pneumatic leg.

- every value written has the truth within its interval; the others (interval wider than the
  value, or not separable from another: |correlation| > SEPARABLE) are named and not written;
- --known J's declared uncertainty (the file's uncertainty.J = 10 %) widens every interval by
  what the fit moves when J is 10 % off, checked against an identification from a file with J
  10 % higher;
- a pressure column on a pneumatic joint is an error saying what that kind takes;
- the output-error refinement keeps to its time budget; the CLI reports its stages on stderr;
- a URDF robot's identified inertial parameters: the reason they are not written.
"""

from __future__ import annotations

import json
import time
from types import SimpleNamespace

import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from identify_support import write_log
from robots import PNEUMATIC_LEG, ROOT

import smcgen
from smcgen.cli import main
from smcgen.description import load_description
from smcgen.description.log import read_log
from smcgen.errors import IdentificationError
from smcgen.identify.excite import optimise, table
from smcgen.identify.fit import K_SIGMA, Estimate, _separability
from smcgen.identify.output import changes, not_written
from smcgen.identify.outputerror import refine
from smcgen.identify.regressor import prior_vector
from smcgen.identify.run import Options, identify, state_signals
from smcgen.sim import simulate_batch

DURATION = 10.0
BASE = 0.2
OPTIONS = Options(known=frozenset({"J"}), base_frequency=BASE, output_error=False)


@pytest.fixture(scope="module")
def leg_log(builds, tmp_path_factory):
    model, ctl = builds.model("pneumatic_leg"), builds.controller("pneumatic_leg")
    names = list(model.joint_names)
    _, rows = table(optimise(model, harmonics=5, base_frequency=BASE, seed=0), DURATION, 1e-3, names)
    res = simulate_batch(ctl, rows[:, 1:], DURATION, q0=rows[0, 1:3], record=("q", "u"))
    folder = tmp_path_factory.mktemp("truth")
    return model, write_log(folder / "leg.csv", rows[:, 0], names, q=res.q[0], u=res.u[0]), rows[:, 0], res


@pytest.fixture(scope="module")
def plain(leg_log, tmp_path_factory):
    """The identification with J held as exact (no propagation: the file without uncertainty.J)."""
    _, path, _, _ = leg_log
    data = yaml.safe_load(PNEUMATIC_LEG.read_text())
    del data["uncertainty"]["J"]
    exact = tmp_path_factory.mktemp("exact") / "leg.yaml"
    exact.write_text(yaml.safe_dump(data, sort_keys=False))
    ident = identify(smcgen.load(exact), [path], OPTIONS)
    assert any("--known J: held at the file's value as exact" in note for note in ident.notes), ident.notes
    return ident


def _by_name(ident) -> dict:
    return {e.name: e for e in ident.estimates}


def _truth(ident) -> dict[str, float]:
    """The log's plant is the file's: actuator parameters as written, base parameters K pi0."""
    fit = ident.fit
    beta = fit.base.matrix(fit.free.size) @ ident.pi0[fit.free]
    return {e.name: (e.prior if e.joint is not None else float(beta[i])) for i, e in enumerate(ident.estimates)}


def test_written_intervals_hold_the_truth(leg_log, plain) -> None:
    """Every estimate written (identifiable) has the truth within its ±3 sigma; the others are named."""
    truth = _truth(plain)
    written = [e for e in plain.estimates if e.identifiable and not e.reason]
    assert {"knee.viscous", "knee.B", "knee.E", "knee.Iyy"} <= {e.name for e in written}
    for e in written:
        assert abs(e.value - truth[e.name]) <= K_SIGMA * e.sigma, e
    raw = load_description(PNEUMATIC_LEG)
    notes = " ".join(not_written(plain, raw))
    for e in plain.estimates:
        if not e.identifiable:
            assert f"{e.name} ({e.why_not})" in notes
    assert not any("coulomb" in key for key in changes(plain, raw))  # not identifiable: not written


def test_inseparable_estimates_are_named() -> None:
    """|correlation| above SEPARABLE: both named as not separable from the other, not written; others kept."""
    estimates = [Estimate(name, 0.0, 1.0, 0.01, True) for name in ("a", "b", "c")]
    cov = 1e-4 * np.array([[1.0, 0.9995, 0.0], [0.9995, 1.0, 0.0], [0.0, 0.0, 1.0]])
    out = _separability(estimates, cov)
    assert [e.identifiable for e in out] == [False, False, True]
    assert out[0].why_not == "not separable from b (correlation 0.9995)" and out[1].reason.startswith("not separable from a")
    assert _separability(estimates, np.diag([1e-4] * 3)) == estimates


def test_known_errors_propagate(leg_log, plain, tmp_path) -> None:
    model, path, _, _ = leg_log
    ident = identify(model, [path], OPTIONS)  # the file declares uncertainty.J = 0.1
    assert any("--known J: its declared uncertainty ±10 %" in note for note in ident.notes), ident.notes
    data = yaml.safe_load(PNEUMATIC_LEG.read_text())
    for joint in data["joints"]:
        joint["actuator"]["J"] *= 1.1
    shifted_file = tmp_path / "j_high.yaml"
    shifted_file.write_text(yaml.safe_dump(data, sort_keys=False))
    shifted = identify(smcgen.load(shifted_file), [path], OPTIONS)
    a, b, c = _by_name(plain), _by_name(ident), _by_name(shifted)
    # the rigid body scales with J (only q and u logged: tau = J i - ... fixes the scale); B does not
    for name in ("knee.Iyy", "knee.mcz"):
        delta = abs(c[name].value - a[name].value)
        assert delta > 0.05 * abs(a[name].value), name  # J 10 % off moves it by about 10 %
        assert b[name].sigma == pytest.approx(np.hypot(a[name].sigma, delta / K_SIGMA), rel=1e-6), name
        assert b[name].sigma > 3 * a[name].sigma, name
    assert b["knee.B"].sigma == pytest.approx(a["knee.B"].sigma, rel=1e-2)
    # identified from the file whose J is 10 % off: the written intervals still hold the truth
    truth = _truth(plain)
    for e in shifted.estimates:
        if e.identifiable and not e.reason and e.name in ("hip.E", "knee.E", "knee.Iyy", "knee.mcz"):
            assert abs(e.value - truth[e.name]) <= K_SIGMA * e.sigma, e


def test_pressure_column_on_a_pneumatic_joint_is_an_error(leg_log, tmp_path) -> None:
    model, _, t, res = leg_log
    names = list(model.joint_names)
    path = write_log(tmp_path / "p.csv", t, names, q=res.q[0], u=res.u[0], P=np.ones_like(res.q[0]))
    with pytest.raises(IdentificationError, match=r"column P\[hip\]: joint 'hip' has no P; its pneumatic actuator's "
                                                  r"state is tau\[hip\]"):
        identify(model, [path], OPTIONS)


def test_output_error_keeps_its_budget(leg_log, plain) -> None:
    model, path, _, _ = leg_log
    log = read_log(path, list(model.joint_names), state_signals(model.description))
    before = list(plain.estimates)
    started = time.monotonic()
    report = refine(plain, [log], OPTIONS.cutoff, budget=0.5)
    took = time.monotonic() - started
    # out of time after the first solve (Ipopt's 1 s floor), or skipped there if that solve already
    # reached the noise level: which one depends on how far Ipopt got in its second, i.e. the load
    assert report.kept == "equation-error", report
    assert "out of time (budget 0.5 s)" in report.reason or report.reason.startswith("skipped"), report
    assert plain.estimates == before and took < 30, took


def test_cli_reports_progress_and_notes(leg_log) -> None:
    _, path, _, _ = leg_log
    result = CliRunner().invoke(main, ["identify", str(PNEUMATIC_LEG), str(path), "--known", "J", "--base-frequency",
                                       str(BASE), "--no-output-error", "--json"])
    assert result.exit_code == 0, result.output
    assert "identify: equation-error fit done" in result.stderr
    notes = json.loads(result.stdout)["notes"]
    assert any(n.startswith("not written (kept at the file's values): ") for n in notes), notes


def test_urdf_bodies_not_written_says_why() -> None:
    raw = load_description(ROOT / "examples" / "ur5_torque.yaml")
    pi0 = prior_vector(raw)
    ident = SimpleNamespace(model=SimpleNamespace(description=raw), pi=pi0 * 1.05, pi0=pi0, estimates=[])
    (line,) = not_written(ident, raw)
    assert "not written: a URDF robot's bodies are its URDF's links" in line and "shoulder_pan_joint" in line
