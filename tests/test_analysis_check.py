"""smcgen check: each check computes what equations.md says, and can fail."""

from __future__ import annotations

import json

import casadi as ca
import numpy as np
import pytest
from analysis_helpers import smcgen_cli, variant
from robots import PNEUMATIC_LEG, TORQUE_LEG

import smcgen
from smcgen.actuators.hydraulic import Cylinder, lever_arm_values
from smcgen.analysis.check import loop
from smcgen.analysis.check import report as checks
from smcgen.description.perjoint import hurwitz_cubic
from smcgen.analysis.check.gainbound import model_error


def test_sampled_loop_radius_reproduces_equations_md(leg_model):
    """§3.3: leg at q = 0, F = diag(10, 5), K = diag(5, 5), Φ = 1/1.3: 2.06 (φ = 0.5), 1.39 (φ = 1)."""
    m0 = leg_model.M(np.zeros(2))
    phi_gain = np.full(2, 1 / 1.3)
    for phi, expected in ((0.5, 2.06), (1.0, 1.39)):
        f_eff = np.array([10.0, 5.0]) + np.array([5.0, 5.0]) / phi
        assert loop.sampled_loop_radius(m0, 1e-3, phi_gain, f_eff) == pytest.approx(expected, abs=0.005)


def test_sampled_loop_check_fails_past_the_limit(tmp_path, builds):
    good = checks.run_checks(builds.model("pneumatic_leg"), samples=64, seed=1)
    bad_file = variant(PNEUMATIC_LEG, tmp_path, "leg_phi05", {"controller": {"phi": 0.5}})
    bad = checks.run_checks(smcgen.load(bad_file), samples=64, seed=1)
    by = lambda rep: {c.name: c for c in rep.checks}  # noqa: E731
    name = "sampled surface loop (§3.3)"
    assert by(good)[name].status == "pass" and by(good)[name].values["radius_at_first_q"] == pytest.approx(1.388, abs=1e-3)
    assert by(bad)[name].status == "fail" and by(bad)[name].values["radius_at_first_q"] == pytest.approx(2.061, abs=1e-3)
    assert bad.exit_code() == 1


def test_mass_bounds_match_the_closed_form(leg_model):
    """α0, α1 over the samples bracket the eigenvalues of the Appendix M at sampled q."""
    rep = checks.run_checks(leg_model, samples=300, seed=3)
    vals = {c.name: c.values for c in rep.checks}["alpha0, alpha1 (M bounds)"]
    m1, m2, l1, l2 = 1.5, 1.0, 0.15, 0.125
    i1, i2 = m1 * (2 * l1) ** 2 / 3, m2 * (2 * l2) ** 2 / 3
    a = i1 + i2 + 4 * m2 * l1**2
    # M depends on q2 only (range [-2, 2]); both extremes are at q2 = 0, which the samples include.
    eig = lambda c2: np.linalg.eigvalsh([[a + 4 * m2 * l1 * l2 * c2, i2 + 2 * m2 * l1 * l2 * c2],  # noqa: E731
                                         [i2 + 2 * m2 * l1 * l2 * c2, i2]])
    grid = np.array([eig(np.cos(q2)) for q2 in np.linspace(-2, 2, 4001)])
    lo, hi = grid[:, 0].min(), grid[:, 1].max()
    assert vals["alpha0"] == pytest.approx(lo, rel=1e-9) and vals["alpha1"] == pytest.approx(hi, rel=1e-9)


class _WrongC:
    """A robot whose C is not the Christoffel one (C + 0.1 M: Ṁ - 2C is no longer skew)."""

    def __init__(self, robot):
        self.robot, self.functions = robot, dict(robot.functions)
        q, qd = ca.SX.sym("q", robot.n), ca.SX.sym("qd", robot.n)
        wrong = robot.functions["C"](q, qd) + 0.1 * robot.functions["M"](q) * ca.sum1(qd)
        self.functions["C"] = ca.Function("C", [q, qd], [wrong])


def test_skew_symmetry_passes_and_can_fail(leg_model):
    rng = np.random.default_rng(0)
    q, qd = rng.uniform(-1, 1, (50, 2)), rng.uniform(-3, 3, (50, 2))
    assert checks.skew_symmetry(leg_model, q, qd).status == "pass"
    assert checks.skew_symmetry(_WrongC(leg_model), q, qd).status == "fail"


def test_hurwitz_and_spr_conditions():
    w = 100.0
    assert hurwitz_cubic(3 * w, 3 * w**2, w**3)
    assert not hurwitz_cubic(1.0, 1.0, 2.0) and not hurwitz_cubic(1.0, -1.0, 0.5)
    # Re H(jω) ∝ λk + (f - λm)ω²: SPR iff λ < f/m (k ≥ 0).
    assert loop.spr_margin(1.0, 2.0, 3.0, 0.0) == (True, 0.5)
    assert loop.spr_margin(2.0, 2.0, 3.0, 1.0)[0] is False


def test_spr_check_on_the_torque_leg_and_a_failing_variant(tmp_path, torque_leg_model):
    name = "SPR (p + lambda)/(m p^2 + f p + k)"
    ok = {c.name: c for c in checks.run_checks(torque_leg_model, samples=64, seed=0).checks}[name]
    assert ok.status == "pass"
    # m_max of the hip is M11 at q2 = 0 (a sample): λ = 20 < (f_v + F)/M11 = (0.05 + 10)/0.230833.
    assert ok.values["margin"][0] == pytest.approx((0.05 + 10) / 0.2308333333 - 20, rel=1e-6)
    slow = variant(TORQUE_LEG, tmp_path, "torque_F2", {"controller": {"F": [2, 3]}})
    bad = {c.name: c for c in checks.run_checks(smcgen.load(slow), samples=64, seed=0).checks}[name]
    assert bad.status == "fail"


def test_lever_arm_is_the_derivative_of_the_cylinder_length():
    la, lb, th0 = 0.35, 0.08, 1.3
    q = np.linspace(-1.0, 1.0, 11)
    length = lambda x: np.sqrt(la**2 + lb**2 - 2 * la * lb * np.cos(x + th0))  # noqa: E731
    h = 1e-6
    lever = lambda th: lever_arm_values(Cylinder(la, lb, th), q)  # noqa: E731 (the one lever-arm function)
    assert np.allclose(lever(th0), (length(q + h) - length(q - h)) / (2 * h), atol=1e-9)
    assert lever_arm_values(Cylinder(la, lb, 0.0), np.zeros(1))[0] == 0.0  # (0.5.1) without offset: zero gain


def test_model_error_is_delta_of_equation_0_3_6(leg_model):
    """δ = Φ(M q⃛_r + C q̈_r + Ĥ) - (M q⃛_r + C q̈_r + H) on the surface, A1 errors, from the model."""
    rng = np.random.default_rng(5)
    q, qd, qdd, j = (rng.uniform(-b, b, (6, 2)) for b in (1.0, 3.0, 50.0, 20.0))
    plant = leg_model.plant.defaults
    delta, phi = model_error(leg_model, q, qd, qdd, j, [plant] * 6)
    J, B, E = np.array([4000.0, 3000.0]), np.array([10.0, 10.0]), np.array([17.0, 12.0])
    Jh, Bh, Eh = 1.3 * J, B / 1.3, 1.3 * E
    assert np.allclose(phi, J / Jh)
    m = leg_model
    for k in range(6):
        M, C, G, Fv = m.M(q[k]), m.C(q[k], qd[k]), m.G(q[k]), m.Fv(qd[k])
        common = M @ j[k] + C @ qdd[k] + m.Mdot(q[k], qd[k]) @ qdd[k] + m.Cdot(q[k], qd[k], qdd[k]) @ qd[k] \
            + m.Gdot(q[k], qd[k]) + m.Fvdot(qd[k], qdd[k])
        h_of = lambda b, e: b * (M @ qdd[k]) + b * (C @ qd[k]) + e * qd[k] + b * G + b * Fv  # noqa: E731
        expected = (J / Jh) * (common + h_of(Bh, Eh)) - (common + h_of(B, E))
        assert np.allclose(delta[k], expected, rtol=1e-9, atol=1e-9)


def test_k_bound_is_zero_without_error_and_grows_with_uncertainty(tmp_path):
    exact = variant(TORQUE_LEG, tmp_path, "exact", {"controller": {"nominal": None}, "uncertainty": None})
    rep = checks.run_checks(smcgen.load(exact), samples=64, seed=0)
    k0 = {c.name: c for c in rep.checks}["K against eta (Lemmas 5-6)"]
    assert np.all(np.asarray(k0.values["K_needed"]) < 1e-9) and k0.status == "pass"
    small = variant(TORQUE_LEG, tmp_path, "small", {"uncertainty": {"mass": 0.05}})
    large = variant(TORQUE_LEG, tmp_path, "large", {"uncertainty": {"mass": 0.3}})
    need = [np.asarray({c.name: c for c in checks.run_checks(smcgen.load(p), 64, 0).checks}
                       ["K against eta (Lemmas 5-6)"].values["K_needed"]) for p in (small, large)]
    assert np.all(need[1] > need[0])


def test_check_cli_exit_codes_and_json(tmp_path):
    ok = smcgen_cli("check", str(TORQUE_LEG), "--samples", "50", "--json")
    assert ok.returncode == 0, ok.stderr
    report = json.loads(ok.stdout)
    assert report["samples"] == 50 and len(report["checks"]) == 13  # main's 11, the rig loop, the rig measurements
    strict = smcgen_cli("check", str(TORQUE_LEG), "--samples", "50", "--strict")
    assert strict.returncode == 1 and "WARN" in strict.stdout  # K is below the limits-box bound
    bad = variant(PNEUMATIC_LEG, tmp_path, "leg_phi05", {"controller": {"phi": 0.5}})
    failing = smcgen_cli("check", str(bad), "--samples", "20")
    assert failing.returncode == 1 and "FAIL  sampled surface loop" in failing.stdout


@pytest.mark.parametrize("args", [("check", "tests/bad_inputs/negative_mass.yaml"),
                                  ("check", "examples/torque_leg.yaml", "--samples", "0"),
                                  ("check", "examples/torque_leg.yaml", "--motion", "sideways"),
                                  ("check", "nowhere.yaml")])
def test_check_bad_input_is_one_line_exit_2(args):
    proc = smcgen_cli(*args)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert "Traceback" not in proc.stderr


def test_fitted_kappa_envelopes_the_samples_and_recovers_a_known_form():
    from smcgen.analysis.check.gainbound import fit_kappa, lemma_features

    rng = np.random.default_rng(9)
    qd, qdd, j = (rng.uniform(-b, b, (400, 2)) for b in (5.0, 100.0, 10.0))
    feats = lemma_features(qd, qdd, j)
    truth = np.array([0.5, 0.0, 0.2, 0.01, 0.0, 0.3])
    bound = feats @ truth
    kappa = fit_kappa(feats, bound)
    assert np.all(kappa >= 0) and np.all(feats @ kappa >= bound - 1e-9)
    assert np.allclose(kappa, truth, atol=1e-6)  # the tightest envelope of an exact form is that form


def test_urdf_based_files_take_the_analysis_sections(tmp_path):
    """The sections pass through the URDF expansion; their lengths count the moving joints."""
    from robots import EXAMPLES

    from smcgen.description import load_description
    from smcgen.errors import DescriptionError

    src = EXAMPLES / "ur5_torque.yaml"
    text = src.read_text(encoding="utf-8")
    assert "urdf: urdf/" in text  # relative to the example: made absolute for the copies here
    text = text.replace("urdf: urdf/", f"urdf: {src.parent}/urdf/", 1)
    base = tmp_path / "ur5.yaml"
    base.write_text(text + "\nuncertainty: {mass: [0.1, 0.1, 0.1, 0.1, 0.1, 0.2]}\n"
                    "scenario: {duration: 1.0, reference: {type: step, target: 0.1}}\n", encoding="utf-8")
    desc = load_description(base)
    assert desc.uncertainty.mass[-1] == 0.2 and desc.scenario.reference.type == "step"
    bad = tmp_path / "ur5_bad.yaml"
    bad.write_text(text + "\nuncertainty: {mass: [0.1, 0.1]}\n", encoding="utf-8")
    with pytest.raises(DescriptionError, match="uncertainty.mass: has 2 values but the robot has 6 joints"):
        load_description(bad)
