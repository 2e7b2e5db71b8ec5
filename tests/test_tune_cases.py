"""smcgen tune case studies (docs/tune.md), slow: the tuned files in studies/tune/ are what
`smcgen tune` wrote (its command is in docs/tune.md); these tests prove them again on 1,000 fresh
validation samples, against the file's own gains. The search itself is timed by
benchmarks/bench_tune.py (it takes minutes, too long for the suite)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from robots import ROOT

import smcgen
from smcgen.analysis import robustness as campaign

STUDIES = ROOT / "studies" / "tune"
VALIDATION = 1000
SEED = 1  # the validation seed of `smcgen tune --seed 0` (a fresh one: the search used seed 0)


def _campaign(builds, path, name: str = "pneumatic_leg") -> campaign.CampaignResult:
    robot = smcgen.load(path)
    folder = str(builds.controller(name).folder)  # the analysis sections do not change the code
    spec = campaign.make_spec(robot, str(path), folder, "batch")
    gains = {k: np.array(robot.description.controller.model_dump(by_alias=True)[k], dtype=float)
             for k in ("lambda1", "lambda2", "F", "K", "phi")}
    return campaign.run_campaign(robot, spec.with_params(gains), VALIDATION, SEED)


@pytest.mark.slow
def test_a1_at_20_percent_tuned_gains_meet_a_quarter_percent(builds):
    """A1 with masses, inertias and J, B, E within ±20 %: the shipped gains reach 12 % success
    against 0.25 % of the amplitude (worst 1.2 %); the tuned ones 100 %, chattering as A1's."""
    before = _campaign(builds, STUDIES / "leg_a1_20.yaml")
    after = _campaign(builds, STUDIES / "leg_a1_20_tuned.yaml")
    amplitude = 0.2
    assert before.success_rate < 0.2 and before.max_errors.max() > 0.01 * amplitude
    assert after.success_rate == 1.0 and after.max_errors.max() <= 0.0025 * amplitude
    chat = np.array([r.chattering for r in after.results])
    assert np.all(chat.mean(axis=0) <= 1e-5)  # mean |di| <= 0.01 mA per joint
    tuned = yaml.safe_load((STUDIES / "leg_a1_20_tuned.yaml").read_text())
    assert tuned["uncertainty"] == yaml.safe_load((STUDIES / "leg_a1_20.yaml").read_text())["uncertainty"]


@pytest.mark.slow
def test_hydraulic_arm_tuned_gains_settle_within_one_percent(builds):
    """Case B with masses, valve gain and bulk modulus within ±20 %, leakage ×0.3–×1.7: B1's gains
    bring about 1 % of the runs within 1 % of the setpoint at 1 s; the tuned sat law >= 95 % of
    them, each with the valve input still over the last 0.5 s (std <= 1e-4 V)."""
    from smcgen.analysis.uncertainty import campaign_factors
    from smcgen.sim import simulate_batch

    before = _campaign(builds, STUDIES / "arm_b.yaml", "hydraulic_arm")
    tuned_file = STUDIES / "arm_b_tuned.yaml"
    after = _campaign(builds, tuned_file, "hydraulic_arm")
    assert before.success_rate < 0.05 and after.success_rate >= 0.95
    # The issue's own figures, straight from the runs: |e(1 s)| <= 1 % of the setpoint, std of u.
    robot = smcgen.load(tuned_file)
    ctl = builds.controller("hydraulic_arm")
    spec = campaign.make_spec(robot, str(tuned_file), str(ctl.folder), "batch")
    gains = {k: np.array(v, dtype=float) for k, v in robot.description.controller.model_dump(by_alias=True).items()
             if k in ("lambda1", "lambda2", "F", "K", "phi")}
    rows = np.array([robot.plant.params(factors=f) for f in campaign_factors(robot.description, SEED, VALIDATION)])
    plant = {name: rows[:, a : a + s] for name, (a, s) in robot.plant.layout.offsets().items()}
    res = simulate_batch(ctl, spec.reference, spec.duration, runs=VALIDATION, plant=plant, params=gains,
                         record=("q", "u"))
    setpoint = np.array([0.15, 0.2])
    at_1s = np.all(np.abs(res.q[:, int(round(1.0 / res.sample_time))] - setpoint) <= 0.01 * setpoint, axis=1)
    still = np.all(res.u[:, res.t >= spec.duration - 0.5 - 1e-9].std(axis=1) <= 1e-4, axis=1)
    assert np.all(res.ok) and np.mean(at_1s & still) >= 0.95


@pytest.mark.slow
def test_a1_on_a_10ms_lag_tuned_within_the_whole_loop_limit(builds):
    """A1 with issue 20's 10 ms first-order valve lag (the rig in the file, its time constant within
    ±10 %): A1's gains limit-cycle (no run meets the requirements, chatter at mA level); the gains
    tune found inside its whole-loop limit meet 1 % of the peak, 5 % saturated and 0.5 mA on every
    run, their command smooth (mean |di| <= 0.02 mA)."""
    before = _campaign(builds, STUDIES / "leg_a1_lag.yaml")
    after = _campaign(builds, STUDIES / "leg_a1_lag_tuned.yaml")
    chat = {k: np.array([r.chattering for r in c.results]) for k, c in (("before", before), ("after", after))}
    assert before.success_rate == 0.0 and np.max(chat["before"]) > 1e-3
    assert after.success_rate == 1.0 and after.max_errors.max() <= 0.01 * 0.2
    assert np.max(chat["after"]) <= 2e-5
