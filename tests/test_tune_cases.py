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
