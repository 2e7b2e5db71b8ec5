"""smcgen tune: the search space and its §3.3 constraint against smcgen check, the objective's order,
common random numbers, the gains reaching the runners, the command line (writes in place, bad input,
interruption) and Dask against local. The case studies are in tests/test_tune_cases.py (slow)."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest
import yaml
from analysis_helpers import variant
from robots import HYDRAULIC_ARM, PNEUMATIC_LEG, ROOT

import smcgen
from smcgen.analysis import robustness as campaign
from smcgen.analysis.check import loop
from smcgen.analysis.check.report import sampled_loop
from smcgen.analysis.check.sampling import Box, configurations
from smcgen.analysis.uncertainty import campaign_factors, half_widths
from smcgen.errors import AnalysisError
from smcgen.tune import Budget, Objective, law_gains, make_space
from smcgen.tune.objective import combine
from smcgen.tune.search import rounded, search

SHORT, AFTER = 0.3, 0.1  # s: a short piece of the scenario (the physics is tested elsewhere)
STUDY = ROOT / "studies" / "tune" / "leg_a1_20.yaml"


def test_gains_are_the_laws_own_fields(builds):
    assert [g.name for g in law_gains(builds.model("pneumatic_leg"))] == ["lambda1", "lambda2", "F", "K", "phi"]
    assert [g.name for g in law_gains(builds.model("torque_leg"))] == ["lambda", "F", "K", "phi"]
    # The sign law never reads phi: found on the CasADi law, not from a list of names.
    assert [g.name for g in law_gains(builds.model("pneumatic_leg-sign"))] == ["lambda1", "lambda2", "F", "K"]
    # The laws of equations.md §6 contribute their own gains the same way.
    assert [g.name for g in law_gains(builds.model("pneumatic_leg_implicit"))] == ["lambda1", "lambda2", "F", "K"]
    assert [g.name for g in law_gains(builds.model("pneumatic_leg_super_twisting"))] == [
        "lambda1", "lambda2", "F", "k1", "k2"]


def test_space_maps_log_factors_to_gains_and_back(builds):
    space = make_space(builds.model("pneumatic_leg"))
    assert space.dim == 10 and np.allclose(space.upper(), np.log(10))
    z = np.linspace(-2, 2, space.dim)
    values = space.values(z)
    assert np.allclose(space.point(values), z)
    assert np.allclose(values["K"], np.array([5.0, 5.0]) * np.exp(z[6:8]))
    start = space.values(np.zeros(space.dim))  # the file's gains (phi: 1.0 for every joint)
    assert {k: v.tolist() for k, v in start.items()} == {"lambda1": [40, 90], "lambda2": [400, 900], "F": [10, 5],
                                                         "K": [5, 5], "phi": [1, 1]}


def test_radius_is_the_checks_sampled_loop(builds):
    """The constraint's radius against smcgen check's own (an independent solve per q), and the
    equations.md §3.3 figure at q = 0 (1.39 for A1's gains, 2.06 with phi = 0.5)."""
    robot = builds.model("pneumatic_leg")
    space = make_space(robot, seed=3)
    q = configurations(Box.of(robot.description), 200, np.random.default_rng(3))
    assert space.radius(space.start_values()) == pytest.approx(sampled_loop(robot, q).values["max_radius"], rel=1e-12)
    at_zero = np.linalg.inv(robot.M(np.zeros(2)))[None]
    from dataclasses import replace

    zero = replace(space, minv=at_zero)
    assert zero.radius(zero.start_values()) == pytest.approx(1.39, abs=0.005)
    assert zero.radius({**zero.start_values(), "phi": np.array([0.5, 0.5])}) == pytest.approx(2.06, abs=0.005)
    assert space.radius_max == pytest.approx(0.75 * loop.RADIUS_LIMIT)
    ok, rho = space.feasible({**space.start_values(), "F": np.array([100.0, 50.0])})
    assert not ok and rho > space.radius_max


def test_objective_is_lexicographic():
    """One more failing sample outweighs any worst error or chattering; then the worst error orders."""
    n = 200
    assert combine(1.0, 50.0, 1e6, n) < combine(1 - 1 / n, 0.0, 0.0, n) + 1.0
    assert combine(1.0, np.inf, np.inf, n) < combine(1 - 1 / n, 0.0, 0.0, n)
    assert combine(0.5, 0.3, 0.0, n) < combine(0.5, 0.4, 0.0, n)
    assert combine(0.5, 0.3, 0.5, n) == combine(0.5, 0.3, 1.0, n) < combine(0.5, 0.3, 2.0, n)


@pytest.mark.parametrize("text,seconds,evals", [("120", 120.0, None), ("2.5s", 2.5, None), ("300e", None, 300),
                                                ("7evals", None, 7)])
def test_budget_parses_seconds_or_evaluations(text, seconds, evals):
    b = Budget.parse(text)
    assert (b.seconds, b.evaluations) == (seconds, evals)


@pytest.mark.parametrize("text", ["0", "-3", "0e", "abc", "1.5e", "inf"])
def test_budget_must_be_positive(text):
    with pytest.raises(AnalysisError, match="--budget"):
        Budget.parse(text)


def _objective(builds, samples: int = 6, runner: str = "batch", chunk: int | None = None) -> Objective:
    robot = smcgen.load(STUDY)
    folder = str(builds.controller("pneumatic_leg").folder)
    spec = campaign.make_spec(robot, str(STUDY), folder, runner, SHORT, AFTER, chunk)
    return Objective(robot, spec, make_space(robot), samples, seed=5)


def test_gains_reach_every_runner_and_samples_are_common(builds):
    obj = _objective(builds)
    file_values = obj.space.start_values()
    plain = campaign.run_campaign(obj.robot, obj.spec, 6, 5, factors=obj.factors)
    same = obj.campaign(file_values)
    assert [r.max_error.tolist() for r in plain.results] == [r.max_error.tolist() for r in same.results]
    stiff = {**file_values, "K": np.array([20.0, 20.0]), "F": np.array([20.0, 10.0])}
    a, b = obj.campaign(stiff), obj.campaign(stiff)
    assert [r.max_error.tolist() for r in a.results] == [r.max_error.tolist() for r in b.results]  # CRN
    assert not np.allclose(a.max_errors, same.max_errors)
    assert [f["mass"].tolist() for f in a.factors] == [f["mass"].tolist() for f in same.factors]
    # The vector runner (binding instances, a compiled CasADi plant) gets the same gains its own way.
    vec = _objective(builds, runner="vector").campaign(stiff)
    assert np.allclose(vec.max_errors, a.max_errors, rtol=1e-6, atol=1e-9)


def test_search_plants_are_robustness_draws_and_box_vertices(builds):
    obj = _objective(builds, samples=8)
    uniform = campaign_factors(obj.robot.description, 5, 6)
    assert all(np.array_equal(a[k], b[k]) for a, b in zip(obj.factors[2:], uniform) for k in a)
    half = half_widths(obj.robot.description)
    for f in obj.factors[:2]:
        assert all(np.allclose(np.abs(f[k] - 1.0), half[k]) for k in f)
    assert len({tuple(np.concatenate(list(f.values()))) for f in obj.factors}) == 8


def test_parts_give_the_whole_campaigns_score_and_stop_early(builds):
    """Scored in parts of 4 runs: the same figures as in one part; and a candidate that already
    failed more runs than the best stops after its first part, ranked below the best."""
    whole, parts = _objective(builds, samples=8), _objective(builds, samples=8, chunk=4)
    stiff = {**whole.space.start_values(), "K": np.array([9.0, 3.0])}
    a, b = whole.score(stiff), parts.score(stiff)
    assert (a.value, a.success_rate, a.worst, a.chattering) == (b.value, b.success_rate, b.worst, b.chattering)
    parts.best_failed = -1  # a best that failed no run at all, and then some: anything stops early
    c = parts.score(stiff)
    assert c.why.startswith("stopped after 4 runs") and parts.stopped_early == 1
    first = _objective(builds, samples=4).campaign(stiff, factors=parts.factors[:4])
    assert c.success_rate == first.success_rate and c.value >= 1.0 - c.success_rate > 0


def test_search_keeps_the_best_and_stops_on_interrupt(builds):
    obj = _objective(builds, samples=4)
    calls = []

    def progress(p):
        calls.append(p.evaluations)
        if p.evaluations >= 3:
            raise KeyboardInterrupt

    res = search(obj, Budget(evaluations=50), seed=0, progress=progress)
    assert res.interrupted and res.stop == "interrupted" and res.evaluations == 3
    assert res.best.value <= res.start.value
    again = search(_objective(builds, samples=4), Budget(evaluations=4), seed=0)
    assert again.evaluations == 4 and not again.interrupted
    assert rounded({"K": np.array([4.65912, 1234567.0])})["K"].tolist() == [4.659, 1235000.0]


def _invoke(*args: str) -> SimpleNamespace:
    """The command line in this process (a subprocess costs seconds of imports per case)."""
    from click.testing import CliRunner

    from smcgen.cli import main

    try:
        runner = CliRunner(mix_stderr=False)  # click 8.1; later versions keep stderr apart anyway
    except TypeError:
        runner = CliRunner()
    res = runner.invoke(main, list(args), catch_exceptions=False)
    return SimpleNamespace(returncode=res.exit_code, stdout=res.stdout, stderr=res.stderr)


def _cli(tmp_path, builds, robot, *args):
    folder = str(builds.controller("pneumatic_leg").folder)
    return _invoke("tune", str(robot), "--controller", folder, "--duration", str(SHORT), "--after", str(AFTER),
                   "--work", str(tmp_path / "w"), "--samples", "4", "--validate", "6", *args)


def test_cli_writes_the_gains_in_place(tmp_path, builds):
    lax = tmp_path / "lax.yaml"
    text = STUDY.read_text(encoding="utf-8").replace("max_error: 0.0005 ", "max_error: 0.05   ")
    text = text.replace("max_chattering: 2.0e-5", "max_chattering: 1.0e-2")
    text = text.replace("max_saturated_share: 0.05", "max_saturated_share: 1.00")  # start-up is most of 0.3 s
    lax.write_text(text, encoding="utf-8")
    out = tmp_path / "tuned.yaml"
    proc = _cli(tmp_path, builds, lax, "--out", str(out), "--budget", "3e", "--json")
    assert proc.returncode == 0, proc.stderr
    rep = json.loads(proc.stdout)
    assert rep["written"] == str(out) and rep["search"]["evaluations"] <= 3
    assert rep["validation"]["samples"] == 6 and rep["validation"]["seed"] == 1
    tuned = yaml.safe_load(out.read_text())["controller"]
    for k, v in rep["validation"]["after"]["gains"].items():
        assert tuned[k] == v
    # Only gain lines may differ: comments and every other line kept.
    changed = [(a, b) for a, b in zip(text.splitlines(), out.read_text().splitlines()) if a != b]
    assert len(text.splitlines()) == len(out.read_text().splitlines())
    assert all(a.split(":")[0] == b.split(":")[0] and a.strip().split(":")[0] in rep["validation"]["after"]["gains"]
               for a, b in changed), changed
    assert (tmp_path / "w" / "tune.png").stat().st_size > 0


def _one_error_line(proc, needle: str, code: int = 2) -> None:
    assert proc.returncode == code, proc.stdout + proc.stderr
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln.startswith("error")]
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in proc.stderr, proc.stderr


@pytest.mark.parametrize("changes,args,needle", [
    ({"requirements": None}, (), "requirements: missing"),
    ({"uncertainty": None}, (), "uncertainty: missing"),
    ({}, ("--budget", "0"), "--budget must be positive"),
    ({}, ("--switching", "bang"), "--switching: unknown law 'bang'; laws are sat, sign"),
])
def test_bad_input_is_one_line_and_writes_nothing(changes, args, needle, tmp_path, builds):
    robot = variant(STUDY, tmp_path, "bad", changes)
    out = tmp_path / "tuned.yaml"
    out.write_text("previous\n")
    proc = _cli(tmp_path, builds, robot, "--out", str(out), "--budget", "2e", *args)
    _one_error_line(proc, needle)
    assert out.read_text() == "previous\n" and not (tmp_path / "w").exists()  # nothing built either


def test_unmeetable_requirements_say_the_best_found(tmp_path, builds):
    robot = variant(STUDY, tmp_path, "tight", {"requirements": {"max_error": 1e-9}})
    out = tmp_path / "tuned.yaml"
    out.write_text("previous\n")
    proc = _cli(tmp_path, builds, robot, "--out", str(out), "--budget", "2e")
    _one_error_line(proc, "no candidate in the search box meets them", code=1)
    assert "best found: success 0.0 %" in proc.stderr and "K [" in proc.stderr
    assert out.read_text() == "previous\n"


def test_hydraulic_arm_without_requirements_is_refused(tmp_path):
    proc = _invoke("tune", str(HYDRAULIC_ARM), "--out", str(tmp_path / "t.yaml"), "--work", str(tmp_path / "w"))
    _one_error_line(proc, "requirements: missing")
    assert not (tmp_path / "t.yaml").exists()


@pytest.mark.slow
def test_dask_on_loopback_gives_the_local_gains(builds):
    """The same tuning through a real scheduler and two worker processes: the same gains."""
    from distributed import LocalCluster

    local = search(_objective(builds, samples=8), Budget(evaluations=6), seed=2)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        obj = _objective(builds, samples=8)
        obj.scheduler = cluster.scheduler_address
        remote = search(obj, Budget(evaluations=6), seed=2)
    assert local.history == remote.history
    same = {k: v.tolist() for k, v in local.best_values.items()}
    assert same == {k: v.tolist() for k, v in remote.best_values.items()}
    assert local.best_values["K"].tolist() != [5.0, 5.0] or local.best.value == local.start.value


def _lax(tmp_path):
    """The study with requirements every short run meets (the command's paths, not the physics)."""
    return variant(STUDY, tmp_path, "lax", {"requirements": {"max_error": 0.05, "max_saturated_share": 1.0,
                                                             "max_chattering": 0.01}})


def test_switching_tunes_another_law_and_writes_it(tmp_path, builds):
    out = tmp_path / "tuned.yaml"
    folder = str(builds.controller("pneumatic_leg-sign").folder)
    proc = _invoke("tune", str(_lax(tmp_path)), "--controller", folder, "--duration", str(SHORT), "--after",
                   str(AFTER), "--work", str(tmp_path / "w"), "--samples", "4", "--validate", "4", "--budget", "2e",
                   "--switching", "sign", "--out", str(out), "--no-plots")
    assert proc.returncode == 0, proc.stderr
    ctl = yaml.safe_load(out.read_text())["controller"]
    assert ctl["switching"] == "sign" and ctl["phi"] == 1.0  # the sign law has no phi to tune
    assert "sign law" in proc.stdout
    assert not list(tmp_path.glob(".lax.tune-*.yaml"))  # the law's variant file is gone


@pytest.mark.parametrize("save", [False, True])
def test_ctrl_c_writes_only_when_asked(save, tmp_path, builds, monkeypatch):
    from smcgen.tune import command

    def interrupting():
        def show(p):
            if p.evaluations >= 2:
                raise KeyboardInterrupt
        return show

    monkeypatch.setattr(command, "_progress_line", interrupting)
    out = tmp_path / "tuned.yaml"
    out.write_text("previous\n")
    proc = _cli(tmp_path, builds, _lax(tmp_path), "--out", str(out), "--budget", "20e",
                *(["--save-partial"] if save else []))
    assert proc.returncode == 130, proc.stderr
    if save:
        assert "best gains found so far" in proc.stderr and yaml.safe_load(out.read_text())["controller"]["K"]
    else:
        assert "nothing written" in proc.stderr and out.read_text() == "previous\n"


def test_the_radius_constraint_rejects_the_stiff_explicit_gains_that_chatter(builds):
    """The steering trial's explicit half: the stiffer surface (Λ1 = (60, 120), Λ2 = (1200, 3600),
    F = (20, 10)) with the explicit sat law is outside the space (§3.3 radius 2.10 > 1.5) and chatters
    at mA level on three of four ±25 % plants. The file's gains (radius 1.39) chatter on one: light
    links with a strong actuator, where their radius is about 1.39 × 1.25 / 0.75 = 2.3 — why the
    search runs a quarter of its plants at the box's vertices."""
    from smcgen.sim import Sine, metrics, simulate_batch

    robot = builds.model("pneumatic_leg")
    space = make_space(robot)
    stiff = {**space.start_values(), "lambda1": np.array([60.0, 120.0]), "lambda2": np.array([1200.0, 3600.0]),
             "F": np.array([20.0, 10.0])}
    ok, rho = space.feasible(stiff)
    assert not ok and rho > 2.0 and space.feasible(space.start_values())[0]
    plants = [(m, j) for m in (0.75, 1.25) for j in (0.75, 1.25)]  # light/heavy links, weak/strong actuator
    scale = {"mass": [[m] * 2 for m, _ in plants], "inertia": [[m] * 12 for m, _ in plants],  # 6 per body
             "J": [[j] * 2 for _, j in plants]}
    chat = {}
    for name, gains in (("file", space.start_values()), ("stiff", stiff)):
        res = simulate_batch(builds.controller("pneumatic_leg"), Sine(0.2, np.pi), 2.0, runs=4, plant_scale=scale,
                             params=gains, record=("q", "u", "u_raw"))
        chat[name] = metrics(res, after=1.0).chattering.max(axis=1)  # (4,) A per sample, worst joint
    assert np.sum(chat["stiff"] > 1e-3) == 3
    assert (chat["file"] > 1e-4).tolist() == [False, True, False, False]  # (0.75, 1.25) only


def test_the_implicit_law_has_no_radius_constraint_and_stays_smooth(builds):
    """The steering trial's implicit half: the same stiff surface with the implicit law is inside the
    space (the §3.3 condition is n/a, as smcgen check says) and on the four ±25 % plants tracks to
    0.21 % at worst with A1's smoothness (mean |di| <= 0.0125 mA)."""
    from smcgen.sim import Sine, metrics, simulate_batch

    space = make_space(builds.model("pneumatic_leg_implicit"))
    stiff = {**space.start_values(), "lambda1": np.array([60.0, 120.0]), "lambda2": np.array([1200.0, 3600.0]),
             "F": np.array([20.0, 10.0])}
    ok, rho = space.feasible(stiff)
    assert ok and np.isnan(rho) and not space.explicit
    plants = [(m, j) for m in (0.75, 1.25) for j in (0.75, 1.25)]
    scale = {"mass": [[m] * 2 for m, _ in plants], "inertia": [[m] * 12 for m, _ in plants],
             "J": [[j] * 2 for _, j in plants]}
    res = simulate_batch(builds.controller("pneumatic_leg_implicit"), Sine(0.2, np.pi), 4.0, runs=4,
                         plant_scale=scale, params=stiff, record=("q", "u", "u_raw"))
    m = metrics(res, after=1.0)
    assert m.max_error.max() <= 0.0025 * 0.2 and m.chattering.max() <= 1.3e-5


@pytest.mark.slow
def test_switching_to_implicit_drops_phi_and_super_twisting_needs_its_gains(tmp_path):
    """Slow: it builds the implicit controller (the shipped implicit example's hash differs: it
    writes `sweeps: 5`, which the sat file may not)."""
    out = tmp_path / "tuned.yaml"
    proc = _invoke("tune", str(_lax(tmp_path)), "--duration", str(SHORT), "--after",
                   str(AFTER), "--work", str(tmp_path / "w"), "--samples", "4", "--validate", "4", "--budget", "2e",
                   "--switching", "implicit", "--out", str(out), "--no-plots")
    assert proc.returncode == 0, proc.stderr
    ctl = yaml.safe_load(out.read_text())["controller"]
    assert ctl["switching"] == "implicit" and "phi" not in ctl and "n/a" in proc.stdout
    smcgen.load(out)  # a valid robot file (the implicit law refuses a phi)
    proc = _invoke("tune", str(_lax(tmp_path)), "--out", str(out), "--switching", "super_twisting")
    _one_error_line(proc, "--switching super_twisting starts from the file's gains, and it has no k1 and k2 (or L)")


def test_ctrl_c_during_the_validation_is_an_interruption(tmp_path, builds, monkeypatch):
    from smcgen.tune import command

    def interrupting(total):
        def show(k):
            raise KeyboardInterrupt
        return show

    monkeypatch.setattr(command, "_validation_line", interrupting)
    out = tmp_path / "tuned.yaml"
    proc = _cli(tmp_path, builds, _lax(tmp_path), "--out", str(out), "--budget", "2e", "--save-partial")
    assert proc.returncode == 130 and "best gains found so far" in proc.stderr, proc.stderr
    assert yaml.safe_load(out.read_text())["controller"]["K"]


def test_past_the_rigs_critical_gain_the_search_starts_with_the_loop_gains_lowered(builds):
    """A1's sat gains on the combined rig (studies/tune/leg_a1_rig.yaml: 100 Hz valve, one sample of
    delay) are past the rig's radius limit; the search's mean starts at F and K scaled by one factor,
    which puts the radius (linear in F + K/φ) at the limit and leaves Λ1, Λ2, φ alone. Without a rig
    it starts at the file's gains."""
    robot = smcgen.load(ROOT / "studies" / "tune" / "leg_a1_rig.yaml")
    space = make_space(robot, log_range=float(np.log(30.0)))
    rho0 = space.radius(space.start_values())
    assert rho0 > space.radius_max  # the file's own gains would be rejected
    z = space.loop_start()
    lowered = space.values(z)
    assert space.radius(lowered) == pytest.approx(0.999 * space.radius_max, rel=1e-9)
    assert space.feasible(rounded(lowered))[0]
    for g in space.gains:
        ratio = lowered[g.name] / g.start
        np.testing.assert_allclose(ratio, 0.999 * space.radius_max / rho0 if g.name in ("F", "K") else 1.0, rtol=1e-12)
    assert not np.any(make_space(builds.model("pneumatic_leg")).loop_start())
