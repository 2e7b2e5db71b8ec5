"""smcgen robustness: seeded draws within the bounds, figures equal simulate's, and a real
Dask cluster on loopback gives exactly the local results."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from analysis_helpers import smcgen_cli, variant
from robots import HYDRAULIC_ARM, PNEUMATIC_LEG, ROOT, TORQUE_LEG

import smcgen
from smcgen.analysis import robustness as campaign
from smcgen.analysis.robustness import runners
from smcgen.analysis.uncertainty import campaign_factors, draw_factors
from smcgen.errors import AnalysisError
from smcgen.sim import metrics, simulate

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
    small, large = campaign_factors(desc, 5, 3), campaign_factors(desc, 5, 50)
    assert all(np.array_equal(a[k], b[k]) for a, b in zip(small, large) for k in a)
    assert not np.array_equal(large[0]["mass"], large[1]["mass"])
    assert not np.array_equal(campaign_factors(desc, 6, 1)[0]["mass"], small[0]["mass"])


def test_plant_with_factors_is_the_scaled_robot(leg_model):
    """The plant at (true x factors) is the plant of a robot file with those values."""
    plant = leg_model.plant
    p = plant.params(factors={"mass": np.array([1.2, 0.9]), "J": np.array([1.0, 0.8])})
    joints = [j.model_copy(update={"body": j.body.model_copy(update={"mass": j.body.mass * f}),
                                   "actuator": j.actuator.model_copy(update={"J": j.actuator.J * g})})
              for j, f, g in zip(leg_model.description.joints, (1.2, 0.9), (1.0, 0.8))]
    scaled = smcgen.RobotModel(leg_model.description.model_copy(update={"joints": joints}))
    np.testing.assert_allclose(p, scaled.plant.defaults, rtol=1e-15)
    x, u = np.array([0.3, -0.4, 1.0, -2.0, 0.5, 0.2]), np.array([0.01, -0.005])
    q, qd, tau = x[:2], x[2:4], x[4:]
    qdd = plant.rhs(x, u, p).full()[2:4, 0]
    assert np.allclose(qdd, scaled.forward_dynamics(q, qd, tau), rtol=1e-12)
    assert np.allclose(plant.rest(q, p).full()[4:, 0], scaled.G(q), rtol=1e-12)


def test_python_runner_figures_equal_simulate_metrics(builds):
    """The campaign's per-run figures are the simulate command's metrics of the same run."""
    spec = _spec(builds, "torque_leg", runner="python")
    robot, ctl = builds.model("torque_leg"), builds.controller("torque_leg")
    factors = {"mass": np.array([1.1, 0.95])}
    got = runners.run_python(spec, [campaign.Sample(0, factors)])[0]
    traj = simulate(robot, ctl, spec.reference, spec.duration, params=robot.plant.params(factors=factors))
    m = metrics(traj, after=AFTER)
    assert got.finite
    assert np.array_equal(got.max_error, m.max_error) and np.array_equal(got.chattering, m.chattering)
    assert np.array_equal(got.saturated_share, m.saturated_share)


@pytest.mark.parametrize("name", ["pneumatic_leg", "torque_leg"])
def test_vector_runner_agrees_with_the_reference_integrator(name, builds):
    """Compiled RK4 plants (2 steps per sample) against DOP853 at rtol 1e-10, same draws."""
    robot = builds.model(name)
    samples = [campaign.Sample(i, f) for i, f in enumerate(draw_factors(robot.description, 3, np.random.default_rng(1)))]
    fast = runners.run_vector(_spec(builds, name, runner="vector", chunk=4), samples)
    ref = runners.run_python(_spec(builds, name, runner="python"), samples)
    n_samples = int(round(SHORT / robot.description.controller.sample_time)) + 1
    for a, b in zip(fast, ref):
        assert a.index == b.index and a.finite and b.finite
        assert np.allclose(a.max_error, b.max_error, rtol=0, atol=1e-9)
        assert np.allclose(a.rms_error, b.rms_error, rtol=0, atol=1e-9)
        assert np.allclose(a.chattering, b.chattering, rtol=1e-6, atol=1e-12)
        assert np.all(np.abs(a.saturated_share - b.saturated_share) <= 1.0 / n_samples + 1e-12)


def test_batch_runner_agrees_with_the_vector_runner(builds):
    """The C batch simulator gives the vector figures."""
    name = "pneumatic_leg"
    if not campaign.batch_available(str(builds.controller(name).folder)):
        pytest.skip("the folder has no C plant for the batch simulator")
    robot = builds.model(name)
    samples = [campaign.Sample(i, f) for i, f in enumerate(campaign_factors(robot.description, 2, 5))]
    batch = runners.run_batch(_spec(builds, name, runner="batch"), samples)
    vector = runners.run_vector(_spec(builds, name, runner="vector", chunk=5), samples)
    for a, b in zip(batch, vector):
        assert a.index == b.index and a.finite and b.finite
        assert np.allclose(a.max_error, b.max_error, rtol=0, atol=1e-9)
        assert np.allclose(a.chattering, b.chattering, rtol=1e-6, atol=1e-12)


def test_hydraulic_robot_runs_with_rigid_and_actuator_uncertainty(tmp_path):
    """The one plant makes every runner work for hydraulic joints: factors on the rigid body and on
    the hydraulic keys (supply pressure, bulk modulus, leakage, valve gain) act on the C plant, the
    compiled vector plant and the reference integrator alike."""
    path = variant(HYDRAULIC_ARM, tmp_path, "hyd_unc", {
        "scenario": {"duration": SHORT, "reference": {"type": "step", "target": [0.15, 0.2]}},
        "uncertainty": {"mass": 0.1, "supply_pressure": 0.1, "bulk_modulus": 0.2, "leakage": 0.3, "valve_gain": 0.1}})
    robot = smcgen.load(path)
    ctl = smcgen.load_controller(smcgen.build(path, out=tmp_path / "build"))
    folder = str(ctl.folder)
    assert campaign.batch_available(folder)
    samples = [campaign.Sample(i, f) for i, f in enumerate(campaign_factors(robot.description, 4, 3))]
    assert set(samples[0].factors) == {"mass", "supply_pressure", "bulk_modulus", "leakage", "valve_gain"}
    spec = lambda runner, chunk=None: campaign.make_spec(robot, str(path), folder, runner, SHORT, AFTER, chunk)  # noqa: E731
    ref = runners.run_python(spec("python"), samples)
    vector, batch = runners.run_vector(spec("vector", 4), samples), runners.run_batch(spec("batch"), samples)
    for a, b, c in zip(vector, batch, ref):
        assert a.index == b.index == c.index and a.finite and b.finite and c.finite
        # RK4 (2 steps per sample) against DOP853: the bound of the B1 batch test (test_hydraulic.py).
        assert np.allclose(a.max_error, c.max_error, rtol=0, atol=1e-6)
        assert np.allclose(a.rms_error, c.rms_error, rtol=0, atol=1e-6)
        # The C plant and the compiled vector plant are the same functions under the same RK4.
        assert np.allclose(a.max_error, b.max_error, rtol=0, atol=1e-12)
    # The draws matter: distinct plants give distinct runs.
    assert len({tuple(r.rms_error) for r in ref}) == len(samples)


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


def test_robustness_writes_into_the_temporary_folder_by_default(tmp_path, builds):
    """Without --out nothing lands in the working folder: the report goes under $TMPDIR, printed."""
    import subprocess
    import sys

    folder = str(builds.controller("torque_leg").folder)
    work, tmp = tmp_path / "checkout", tmp_path / "tmp"
    work.mkdir()
    tmp.mkdir()  # tempfile.gettempdir() only takes an existing $TMPDIR
    env = {**os.environ, "TMPDIR": str(tmp_path / "tmp"),
           "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.run([sys.executable, "-m", "smcgen.cli", "robustness", str(TORQUE_LEG), "--samples", "1",
                           "--duration", str(SHORT), "--after", str(AFTER), "--controller", folder, "--no-plots",
                           "--workers", "1"], capture_output=True, text=True, cwd=work, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "tmp" / "smcgen-robustness" / "torque_leg"
    assert (out / "robustness.json").is_file() and f"writing into {out}" in proc.stderr
    assert list(work.iterdir()) == []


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
