"""Systematic errors in the written intervals (issue 21 item 6, smcgen/identify/bias.py).

- the Panda of examples/panda_mixed.yaml on a q, u log as a rig gives it (2^18 encoder, 1e-4 rad
  noise, the file's J 10 % above the plant's, B, E, masses off): every written value holds the
  truth. Under the previous rule (a held value's spread added in quadrature to the noise's
  3 sigma) panda_joint3.Iyy + ... was written 0.39 +- 0.32 against a truth of 0.060: its noise
  error and its shift from the held J have the same sign, so they add;
- the processing's spread is the largest change of the refits at 0.75 and 1.25 times the
  cut-off, checked against identifications run at those cut-offs, and added to 3 sigma;
- on a clean log (noise-free, J right) the intervals stay tight and hold the truth.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from identify_support import write_log
from robots import ROOT

import smcgen
from smcgen.identify.bias import CUTOFF_FACTORS
from smcgen.identify.excite import optimise, table
from smcgen.identify.fit import K_SIGMA
from smcgen.identify.filter import DEFAULT_CUTOFF
from smcgen.identify.regressor import prior_vector
from smcgen.identify.run import Options, identify
from smcgen.rig.effects import RigEffects
from smcgen.sim import simulate_batch

BASE = 0.2
OPTIONS = Options(known=frozenset({"J"}), base_frequency=BASE, output_error=False)
TRUTH = {"J": 1 / 1.1, "B": 1.15, "E": 0.85, "mass": 1.05}  # the plant against the Panda's file (the bench's)
COUNTS = 2**18
NOISE = 1e-4


def _log(model, ctl, duration: float, tmp, name: str, **sim) -> tuple:
    """smcgen excite's trajectory (seed 0) run in closed loop; the log's t, q, u written to tmp/name."""
    names = list(model.joint_names)
    n = len(names)
    _, rows = table(optimise(model, harmonics=5, base_frequency=BASE, seed=0), duration,
                    model.description.controller.sample_time, names)
    res = simulate_batch(ctl, rows[:, 1:], duration, q0=rows[0, 1 : 1 + n], record=("q", "u"), **sim)
    return rows[:, 0], res.q[0], res.u[0], tmp / name


@pytest.fixture(scope="module")
def panda(builds, tmp_path_factory):
    model = smcgen.load(ROOT / "examples" / "panda_mixed.yaml")
    names = list(model.joint_names)
    step = 2 * np.pi / COUNTS
    t, q, u, path = _log(model, builds.controller("panda_mixed"), 10.0, tmp_path_factory.mktemp("panda"), "qu.csv",
                         plant_scale=TRUTH, rig=RigEffects(n=len(names), encoder_step=np.full(len(names), step)))
    measured = np.round(q / step) * step + NOISE * np.random.default_rng(0).standard_normal(q.shape)
    return model, identify(model, [write_log(path, t, names, q=measured, u=u)], OPTIONS)


def _panda_truth(model, ident) -> dict[str, float]:
    """Base parameters of the plant (every link's mass x TRUTH["mass"], com and inertia about it kept)
    and its actuator parameters."""
    robot = model.description
    heavier = [j.model_copy(update={"body": j.body.model_copy(update={"mass": j.body.mass * TRUTH["mass"]})})
               for j in robot.joints]
    fit = ident.fit
    beta = fit.base.matrix(fit.free.size) @ prior_vector(robot.model_copy(update={"joints": heavier}))[fit.free]
    joints = {j.name: j for j in robot.joints}
    return {e.name: (getattr(joints[e.joint].actuator, e.key) * TRUTH[e.key] if e.joint else float(beta[i]))
            for i, e in enumerate(ident.estimates)}


def test_panda_written_values_hold_the_truth(panda) -> None:
    model, ident = panda
    truth = _panda_truth(model, ident)
    written = [e for e in ident.estimates if e.identifiable and not e.reason]
    for e in written:
        assert abs(e.value - truth[e.name]) <= K_SIGMA * e.sigma, (e.name, e.value, truth[e.name], K_SIGMA * e.sigma)
    names = {e.name for e in written}
    for j in (1, 2, 3):  # the pneumatic joints' B and E are written, with intervals not absurdly wide
        for key in ("B", "E"):
            e = next(e for e in written if e.name == f"panda_joint{j}.{key}")
            assert K_SIGMA * e.sigma < 0.5 * abs(e.value), e
    # not bought by writing nothing: 28 of the 62 base parameters written (31 under the old rule, one wrong)
    assert sum(e.joint is None for e in written) >= 25, names
    assert any("refiltered at 6 and 10 Hz" in note for note in ident.notes), ident.notes


@pytest.fixture(scope="module")
def leg(builds, tmp_path_factory):
    """The pneumatic leg's noise-free q, u log; the plant is the file's."""
    model = builds.model("pneumatic_leg")
    t, q, u, path = _log(model, builds.controller("pneumatic_leg"), 10.0, tmp_path_factory.mktemp("leg"), "leg.csv")
    return model, write_log(path, t, list(model.joint_names), q=q, u=u)


EXACT = replace(OPTIONS, known_uncertainty=(("J", 0.0),))


def test_processing_spread_is_the_refits_change(leg) -> None:
    """sigma = sigma of the fit alone + (largest change at 0.75 and 1.25 x the cut-off) / K_SIGMA, the
    changes from identifications run at those cut-offs."""
    model, path = leg
    alone = {e.name: e for e in identify(model, [path], replace(EXACT, processing_bias=False)).estimates}
    widened = {e.name: e for e in identify(model, [path], EXACT).estimates}
    refits = [{e.name: e.value for e in identify(model, [path], replace(EXACT, processing_bias=False,
                                                                       cutoff=f * DEFAULT_CUTOFF)).estimates}
              for f in CUTOFF_FACTORS]
    moved = 0
    for name, e in alone.items():
        if e.reason.startswith("held"):
            assert widened[name].sigma == e.sigma
            continue
        spread = max(abs(r[name] - e.value) for r in refits)
        assert widened[name].value == e.value
        assert widened[name].sigma == pytest.approx(e.sigma + spread / K_SIGMA, rel=1e-9, abs=1e-15), name
        moved += spread > 0.1 * e.sigma
    assert moved >= 4  # the filter does move the estimates, by a fair part of their noise


def test_clean_log_stays_tight(leg) -> None:
    """Noise-free log, J right and held exact: the written intervals hold the truth and are at most
    1.5 x the noise's alone (measured: 1.07-1.35 x, 1.1-5.0 % of the value)."""
    model, path = leg
    alone = {e.name: e for e in identify(model, [path], replace(EXACT, processing_bias=False)).estimates}
    ident = identify(model, [path], EXACT)
    fit = ident.fit
    beta = fit.base.matrix(fit.free.size) @ ident.pi0[fit.free]
    joints = {j.name: j for j in model.description.joints}
    written = [(i, e) for i, e in enumerate(ident.estimates) if e.identifiable and not e.reason and e.sigma > 0]
    assert {"knee.Iyy", "knee.mcz", "hip.B", "hip.E", "knee.B", "knee.E"} <= {e.name for _, e in written}
    for i, e in written:
        truth = getattr(joints[e.joint].actuator, e.key) if e.joint else float(beta[i])
        assert abs(e.value - truth) <= K_SIGMA * e.sigma, e
        assert e.sigma <= 1.5 * alone[e.name].sigma, (e.name, e.sigma / alone[e.name].sigma)
        if e.joint or e.name.endswith(("Iyy", "mcz")):
            assert K_SIGMA * e.sigma < 0.1 * abs(e.value), e
