"""Identification that tells the truth (issue 21 item 6) on a noise-free q, u log of the pneumatic leg.

- every value written has the truth within its interval; the others (interval wider than the
  value, or not separable from another: |correlation| > SEPARABLE) are named and not written;
- --known J's assumed error (the file's uncertainty.J = 10 %, else --known J=U, else the 10 %
  default) widens every interval by what the fit moves when J is that much off (linearised),
  checked against an identification from a file with J 10 % higher; from that file the written
  E intervals hold the true E, and with the right J and a small assumed error they are tight;
- a pressure column on a pneumatic joint is an error saying what that kind takes;
- the output-error refinement keeps to its time budget; the CLI reports its stages on stderr;
- a URDF robot's identified inertial parameters: written as link overrides where a body is one link.
"""

from __future__ import annotations

import json
import time
from dataclasses import replace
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
    """The identification with J held as exact (--known J=0: no propagation)."""
    model, path, _, _ = leg_log
    ident = identify(model, [path], replace(OPTIONS, known_uncertainty=(("J", 0.0),)))
    assert any("--known J=0: held at the file's value as exact" in note for note in ident.notes), ident.notes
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


def _shifted(tmp_path, joints: tuple[int, ...], factor: float):
    """The leg's file with J x factor on the given joints."""
    data = yaml.safe_load(PNEUMATIC_LEG.read_text())
    for k in joints:
        data["joints"][k]["actuator"]["J"] *= factor
    path = tmp_path / f"j{''.join(map(str, joints))}_{factor:g}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return smcgen.load(path)


def test_known_errors_propagate(leg_log, plain, tmp_path) -> None:
    """The widened interval against identifications from edited files: the file's uncertainty.J =
    10 % is the box J x (1 ± 0.1) per joint; the larger of each joint's larger shift at ±10 %
    summed over the joints and all joints' together is what widens the interval."""
    model, path, _, _ = leg_log
    ident = identify(model, [path], OPTIONS)
    assert any("--known J: held at the file's value, assumed within ±10 % (the file's uncertainty.J)" in note
               for note in ident.notes), ident.notes
    a, b = _by_name(plain), _by_name(ident)
    exact = replace(OPTIONS, known_uncertainty=(("J", 0.0),))
    refits = {(k, f): _by_name(identify(_shifted(tmp_path, k, f), [path], exact))
              for k in ((0,), (1,), (0, 1)) for f in (1.1, 0.9)}
    both = refits[(0, 1), 1.1]
    for name in ("knee.Iyy", "knee.mcz", "knee.B", "hip.E", "knee.E"):
        worst = {k: max(abs(refits[k, f][name].value - a[name].value) for f in (1.1, 0.9)) for k in ((0,), (1,), (0, 1))}
        spread = max(worst[0,] + worst[1,], worst[0, 1])
        assert b[name].sigma == pytest.approx(a[name].sigma + spread / K_SIGMA, rel=1e-6), name
    # the rigid body scales with J (only q and u logged: tau = J i - ... fixes the scale), B does not
    for name in ("knee.Iyy", "knee.mcz"):
        assert abs(both[name].value - a[name].value) > 0.05 * abs(a[name].value), name
        assert b[name].sigma > 3 * a[name].sigma, name
    assert both["knee.B"].value == pytest.approx(a["knee.B"].value, rel=1e-3)
    # identified from the file whose J is 10 % off: the written intervals still hold the truth
    truth = _truth(plain)
    shifted = identify(_shifted(tmp_path, (0, 1), 1.1), [path], OPTIONS)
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


def test_urdf_bodies_are_written_as_link_overrides() -> None:
    """The UR5's bodies are one link each (its ee_link and tool0 are massless): all written as
    links.<link> overrides (tests/test_link_overrides.py checks their values against Pinocchio)."""
    raw = load_description(ROOT / "examples" / "ur5_torque.yaml")
    pi0 = prior_vector(raw)
    ident = SimpleNamespace(model=SimpleNamespace(description=raw), pi=pi0 * 1.05, pi0=pi0, estimates=[])
    assert not_written(ident, raw) == []
    assert [raw.source.body_links(j.name) for j in raw.joints][-1] == ("wrist_3_link",)


def _written_e(ident, robot_file) -> dict[str, tuple[float, float]]:
    """The E the identified file would hold per joint: (value, relative half-width written)."""
    raw = load_description(robot_file)
    out = changes(ident, raw)
    width = out[("uncertainty", "E")]
    widths = width if isinstance(width, list) else [width] * len(raw.joints)
    values = {e.joint: e.value for e in ident.estimates if e.key == "E" and e.identifiable}
    return {j.name: (values[j.name], widths[k]) for k, j in enumerate(raw.joints) if j.name in values}


def test_known_without_declared_uncertainty(leg_log, tmp_path) -> None:
    """A file without uncertainty.J, J 10 % off the log's plant: `--known J` assumes the documented
    10 % and the written E interval holds the true E (not absurdly wide: below 50 %); the right J with
    `--known J=1%` gives a tight interval (below 10 %) that holds it too."""
    model, path, _, _ = leg_log
    truth = {j.name: j.actuator.E for j in model.description.joints}
    data = yaml.safe_load(PNEUMATIC_LEG.read_text())
    del data["uncertainty"]["J"]
    right = tmp_path / "right.yaml"
    right.write_text(yaml.safe_dump(data, sort_keys=False))
    for joint in data["joints"]:
        joint["actuator"]["J"] *= 1.1
    off = tmp_path / "off.yaml"
    off.write_text(yaml.safe_dump(data, sort_keys=False))
    ident = identify(smcgen.load(off), [path], OPTIONS)
    assert any("assumed within ±10 % (the default" in note for note in ident.notes), ident.notes
    written = _written_e(ident, off)
    assert set(written) == set(truth)
    for name, (value, u) in written.items():
        assert abs(value / truth[name] - 1) > 0.08, name  # the held J's error is in the value ...
        # ... and in its interval, which is wide where the joints' J may be off independently: the
        # hip's E moves by 26 % with the hip's J alone 10 % off (the joints' scales then disagree)
        assert abs(value - truth[name]) <= u * abs(value) and u < 0.5, (name, value, u)
    tight = identify(smcgen.load(right), [path], replace(OPTIONS, known_uncertainty=(("J", 0.01),)))
    for name, (value, u) in _written_e(tight, right).items():
        # the widest, the hip's: noise 4.3 %, plus the 1 % J's shift 3.6 % and the filter's 0.6 % (added
        # linearly, smcgen/identify/bias.py: widen)
        assert abs(value - truth[name]) <= u * abs(value) and u < 0.1, (name, value, u)


def test_known_option_syntax(leg_log) -> None:
    """--known J=5% and J=0.05 alike; a bad value is one line naming it."""
    from smcgen.identify.commands import _known

    assert _known("J=5%,B") == (frozenset({"J", "B"}), (("J", 0.05),))
    assert _known("J=0.05") == (frozenset({"J"}), (("J", 0.05),))
    _, path, _, _ = leg_log
    result = CliRunner().invoke(main, ["identify", str(PNEUMATIC_LEG), str(path), "--known", "J=abc"])
    assert result.exit_code == 2 and "--known J=abc: the assumed error must be a fraction" in result.output
