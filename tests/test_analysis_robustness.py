"""smcgen robustness: seeded draws within the bounds, figures equal simulate's, and a real
Dask cluster on loopback gives exactly the local results."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from analysis_helpers import smcgen_cli, variant
from robots import PNEUMATIC_LEG, TORQUE_LEG

import smcgen
from smcgen.analysis import campaign
from smcgen.analysis.metrics import run_metrics
from smcgen.analysis.parameters import apply_factors, draw_factors, true_parameters
from smcgen.analysis.plantmodel import plant_with
from smcgen.errors import AnalysisError
from smcgen.simulate import simulate

SHORT = 0.3  # s: campaign tests run a short piece of the scenario (the physics is tested elsewhere)
AFTER = 0.1  # s: their error window


def _spec(builds, name: str, runner: str | None = None, duration: float = SHORT,
          chunk: int | None = None) -> campaign.CampaignSpec:
    ctl = builds.controller(name)
    folder = str(ctl.folder)
    chosen = runner or ("batch" if campaign.batch_available(folder) else "vector")
    return campaign.make_spec(builds.model(name), str(builds.path(name)), folder, chosen, duration, AFTER, chunk)


def test_draws_are_seeded_and_within_the_bounds(leg_model):
    desc = leg_model.description
    a = draw_factors(desc, 200, np.random.default_rng(7))
    b = draw_factors(desc, 200, np.random.default_rng(7))
    assert all(np.array_equal(x[k], y[k]) for x, y in zip(a, b) for k in x)
    bounds = {"mass": 0.1, "inertia": 0.1, "viscous": 0.5, "J": 0.1, "B": 0.2, "E": 0.2}  # the example file
    assert set(a[0]) == set(bounds)
    for k, r in bounds.items():
        f = np.array([s[k] for s in a])
        assert np.all(f >= 1 - r) and np.all(f <= 1 + r)
        assert f.min() < 1 - 0.8 * r and f.max() > 1 + 0.8 * r  # uniform: the range is used


def test_campaign_sample_i_does_not_depend_on_the_campaign_size(leg_model):
    desc = leg_model.description
    small, large = campaign.campaign_factors(desc, 5, 3), campaign.campaign_factors(desc, 5, 50)
    assert all(np.array_equal(a[k], b[k]) for a, b in zip(small, large) for k in a)
    assert not np.array_equal(large[0]["mass"], large[1]["mass"])
    assert not np.array_equal(campaign.campaign_factors(desc, 6, 1)[0]["mass"], small[0]["mass"])


def test_plant_with_factors_is_the_scaled_robot(leg_model):
    """plant_with(true x factors) equals the model of a robot file with those values."""
    n = 2
    params = apply_factors(true_parameters(leg_model.description), {"mass": np.array([1.2, 0.9])}, n)
    plant = plant_with(leg_model, params)
    q, qd, tau = np.array([0.3, -0.4]), np.array([1.0, -2.0]), np.array([0.5, 0.2])
    joints = [j.model_copy(update={"body": j.body.model_copy(update={"mass": j.body.mass * f})})
              for j, f in zip(leg_model.description.joints, (1.2, 0.9))]
    scaled = smcgen.RobotModel(leg_model.description.model_copy(update={"joints": joints}))
    assert np.allclose(plant.forward_dynamics(q, qd, tau), scaled.forward_dynamics(q, qd, tau), rtol=1e-12)
    assert np.allclose(plant.gravity(q), scaled.G(q), rtol=1e-12)


def test_python_runner_figures_equal_simulate_metrics(builds):
    """The campaign's per-run figures are the simulate command's metrics of the same run."""
    spec = _spec(builds, "torque_leg", runner="python")
    robot, ctl = builds.model("torque_leg"), builds.controller("torque_leg")
    factors = {"mass": np.array([1.1, 0.95])}
    got = campaign.run_python(spec, [campaign.Sample(0, factors)])[0]
    plant = plant_with(robot, apply_factors(true_parameters(robot.description), factors, 2))
    traj = simulate(robot, ctl, spec.reference, spec.duration, plant=plant)
    m = run_metrics(traj, AFTER, np.full(2, 1e-3))
    assert got.finite
    assert np.array_equal(got.max_error, m.max_error) and np.array_equal(got.chattering, m.chattering)
    assert np.array_equal(got.saturated_share, m.saturated_share)


@pytest.mark.parametrize("name", ["pneumatic_leg", "torque_leg"])
def test_vector_runner_agrees_with_the_reference_integrator(name, builds):
    """Compiled RK4 plants (2 steps per sample) against DOP853 at rtol 1e-10, same draws."""
    robot = builds.model(name)
    samples = [campaign.Sample(i, f) for i, f in enumerate(draw_factors(robot.description, 3, np.random.default_rng(1)))]
    fast = campaign.run_vector(_spec(builds, name, runner="vector", chunk=4), samples)
    ref = campaign.run_python(_spec(builds, name, runner="python"), samples)
    n_samples = int(round(SHORT / robot.description.controller.sample_time)) + 1
    for a, b in zip(fast, ref):
        assert a.index == b.index and a.finite and b.finite
        assert np.allclose(a.max_error, b.max_error, rtol=0, atol=1e-9)
        assert np.allclose(a.rms_error, b.rms_error, rtol=0, atol=1e-9)
        assert np.allclose(a.chattering, b.chattering, rtol=1e-6, atol=1e-12)
        assert np.all(np.abs(a.saturated_share - b.saturated_share) <= 1.0 / n_samples + 1e-12)


def test_batch_runner_agrees_with_the_vector_runner(builds):
    """The C batch simulator (when the production-C work has landed) gives the vector figures."""
    name = "pneumatic_leg"
    if not campaign.batch_available(str(builds.controller(name).folder)):
        pytest.skip("smcgen.batch (the C batch simulator) is not on this branch yet")
    robot = builds.model(name)
    samples = [campaign.Sample(i, f) for i, f in enumerate(campaign.campaign_factors(robot.description, 2, 5))]
    batch = campaign.run_batch(_spec(builds, name, runner="batch"), samples)
    vector = campaign.run_vector(_spec(builds, name, runner="vector", chunk=5), samples)
    for a, b in zip(batch, vector):
        assert a.index == b.index and a.finite and b.finite
        assert np.allclose(a.max_error, b.max_error, rtol=0, atol=1e-9)
        assert np.allclose(a.chattering, b.chattering, rtol=1e-6, atol=1e-12)


def test_campaign_needs_scenario_and_uncertainty(tmp_path, builds):
    robot = smcgen.load(variant(TORQUE_LEG, tmp_path, "no_unc", {"uncertainty": None}))
    spec = _spec(builds, "torque_leg")
    with pytest.raises(AnalysisError, match="no uncertainty declared"):
        campaign.run_campaign(robot, spec, 3, 0)
    no_scenario = smcgen.load(variant(TORQUE_LEG, tmp_path, "no_scen", {"scenario": None}))
    with pytest.raises(AnalysisError, match="needs a scenario"):
        campaign.make_spec(no_scenario, "x.yaml", "folder", "python")


def _same(a: campaign.CampaignResult, b: campaign.CampaignResult) -> None:
    assert [r.index for r in a.results] == list(range(a.samples)) == [r.index for r in b.results]
    for x, y in zip(a.results, b.results):
        for field in ("max_error", "rms_error", "saturated_share", "chattering"):
            assert np.array_equal(getattr(x, field), getattr(y, field)), (x.index, field)
    assert np.array_equal(a.success, b.success)


@pytest.mark.slow
def test_dask_cluster_on_loopback_gives_the_local_results(builds):
    """A real scheduler and two worker processes on 127.0.0.1, against local processes."""
    try:
        from distributed import LocalCluster
    except ImportError:
        if os.environ.get("CI") == "true":
            raise
        pytest.skip("dask.distributed is not installed (it is in the test extra)")
    robot = builds.model("pneumatic_leg")
    spec = _spec(builds, "pneumatic_leg", chunk=8)
    samples = 24  # three tasks per worker
    local = campaign.run_campaign(robot, spec, samples, seed=11, workers=2)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        remote = campaign.run_campaign(robot, spec, samples, seed=11, scheduler=cluster.scheduler_address)
    assert remote.executor == "dask" and local.executor == "local"
    _same(local, remote)
    assert len({tuple(r.max_error) for r in local.results}) == samples  # distinct plants, distinct runs


def test_robustness_cli_report_and_failing_requirement(tmp_path, builds):
    folder = str(builds.controller("torque_leg").folder)
    proc = smcgen_cli("robustness", str(TORQUE_LEG), "--samples", "2", "--duration", str(SHORT), "--after", str(AFTER), "--seed", "3",
                      "--controller", folder, "--out", str(tmp_path / "r"), "--json", "--workers", "1")
    assert proc.returncode == 0, proc.stderr
    rep = json.loads(proc.stdout)
    assert rep["samples"] == 2 and 0.0 <= rep["success_rate"] <= 1.0 and len(rep["worst"]) == 2
    assert (tmp_path / "r" / "robustness.png").stat().st_size > 0
    assert json.loads((tmp_path / "r" / "robustness.json").read_text())["seed"] == 3
    # A requirement no run can meet: success 0, and --min-success turns it into exit code 1.
    tight = variant(TORQUE_LEG, tmp_path, "tight", {"requirements": {"max_error": 1e-9, "after": 0.0}})
    proc = smcgen_cli("robustness", str(tight), "--samples", "2", "--duration", str(SHORT), "--after", str(AFTER),
                      "--controller", folder, "--out", str(tmp_path / "t"), "--min-success", "1", "--workers", "1")
    assert proc.returncode == 1 and "success rate: 0.0 %" in proc.stdout, proc.stdout + proc.stderr


@pytest.mark.parametrize("args,needle", [
    (("--samples", "0"), "--samples"),
    (("--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", "1"), "cannot reach the Dask scheduler"),
    (("--controller", "/nonexistent/folder"), "not a generated smcgen folder"),
])
def test_robustness_bad_input_is_one_line(args, needle, tmp_path):
    proc = smcgen_cli("robustness", str(PNEUMATIC_LEG), "--out", str(tmp_path / "o"), "--duration", "0.2", "--after", "0.1", *args)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln.startswith("error")]
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in proc.stderr, proc.stderr
