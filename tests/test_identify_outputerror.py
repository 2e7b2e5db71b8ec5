"""Output-error refinement (smcgen/identify/outputerror.py): from a perturbed start back to the truth.

A noise-free log of the pneumatic leg's own plant (the generated controller and plant, RK4 at
the log's rate) tracking smcgen excite's trajectory; the equation-error estimate is replaced by
one 10 % off in every refined parameter (the rigid body's free per-body values times 1.1, the
actuator's B and E times 1.1); the refinement must bring B, E and the base parameters back
within 1 % and keep the output error it reports honest (after < before, after near zero).
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from click.testing import CliRunner
from identify_support import write_log
from robots import PNEUMATIC_LEG

from smcgen.cli import main
from smcgen.description.log import read_log
from smcgen.identify.excite import optimise, table
from smcgen.identify.outputerror import refinable, refine
from smcgen.identify.run import Options, identify, state_signals
from smcgen.sim import simulate_batch

DURATION = 10.0
BASE_FREQUENCY = 0.2


@pytest.fixture(scope="module")
def leg_log(builds, tmp_path_factory):
    model, ctl = builds.model("pneumatic_leg"), builds.controller("pneumatic_leg")
    names = list(model.joint_names)
    _, rows = table(optimise(model, harmonics=5, base_frequency=BASE_FREQUENCY, seed=0), DURATION, 1e-3, names)
    res = simulate_batch(ctl, rows[:, 1:], DURATION, q0=rows[0, 1:3], record=("q", "u"))
    return model, write_log(tmp_path_factory.mktemp("oe") / "leg.csv", rows[:, 0], names, q=res.q[0], u=res.u[0])


def test_cli_reports_the_refinement_as_json(leg_log) -> None:
    """The default with only q and u: the JSON (stdout clean, parseable) says which estimate was kept."""
    _, path = leg_log
    result = CliRunner().invoke(main, ["identify", str(PNEUMATIC_LEG), str(path), "--known", "J",
                                       "--base-frequency", str(BASE_FREQUENCY), "--json"])
    assert result.exit_code == 0, result.output
    oe = json.loads(result.stdout)["output_error"]
    assert oe["kept"] == "output-error" and oe["rms_q_after"] < oe["rms_q_before"], oe


def test_refinement_recovers_a_perturbed_start(leg_log) -> None:
    model, path = leg_log
    names = list(model.joint_names)
    # J exact (the log's plant is the file's): the assumed error of --known J, propagated after the
    # fit, would mark the weakly determined estimates unidentifiable, and the refinement frees only
    # the identifiable ones (identify() refines before it propagates)
    options = Options(known=frozenset({"J"}), known_uncertainty=(("J", 0.0),), base_frequency=BASE_FREQUENCY,
                      output_error=False)
    ident = identify(model, [path], options)
    assert ident.output_error is None  # switched off
    fit = ident.fit
    rows_b = fit.base.matrix(fit.free.size)
    true_beta = rows_b @ ident.pi0[fit.free]  # the log's plant is the file's
    # The perturbed start: every refined quantity 10 % high.
    ident.pi = ident.pi.copy()
    ident.pi[fit.free] = ident.pi0[fit.free] * 1.1
    for i, e in enumerate(ident.estimates):
        if e.joint is not None and e.key in ("B", "E"):
            ident.estimates[i] = replace(e, value=e.prior * 1.1)
    refined = refinable(ident)
    log = read_log(path, names, state_signals(model.description))
    report = refine(ident, [log], options.cutoff)
    assert report.kept == "output-error", report
    assert report.after < 1e-3 * report.before, report
    for r in refined:
        e = ident.estimates[r.index]
        truth = e.prior if e.joint is not None else true_beta[r.index]
        assert abs(e.value / truth - 1) < 0.01, (e.name, e.value, truth)
        assert e.sigma > 0, e.name
    # the per-body values follow the base parameters that are written (identifiable: not those the
    # data cannot separate, e.g. the viscous friction from the pneumatic E with only q and u logged)
    ok = np.array([e.identifiable for e in ident.estimates[: fit.base.rank]])
    np.testing.assert_allclose((rows_b @ ident.pi[fit.free])[ok], fit.beta[ok], rtol=0,
                               atol=1e-9 * np.abs(fit.beta).max())


def test_too_short_a_log_keeps_the_equation_error_estimate(leg_log) -> None:
    """Logs shorter than three windows: nothing refined, the estimate as it was, the reason said."""
    model, path = leg_log
    names = list(model.joint_names)
    ident = identify(model, [path], Options(known=frozenset({"J"}), base_frequency=BASE_FREQUENCY, output_error=False))
    before = list(ident.estimates), ident.pi.copy()
    log = read_log(path, names, state_signals(model.description))
    short = replace(log, t=log.t[:1000], columns={k: v[:1000] for k, v in log.columns.items()})
    report = refine(ident, [short], 8.0)
    assert report.kept == "equation-error" and "shorter" in report.reason, report
    assert ident.estimates == before[0] and np.array_equal(ident.pi, before[1])
