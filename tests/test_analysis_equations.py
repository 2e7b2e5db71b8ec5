"""smcgen equations: the leg's M, C, G equal the Appendix 0.5.1 closed form (with equations.md §5)."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from analysis_helpers import smcgen_cli, variant
from robots import PNEUMATIC_LEG, TORQUE_LEG

from smcgen.analysis.equations import derive, simplified, to_latex, to_markdown
from smcgen.description import load_description
from smcgen.errors import AnalysisError


@pytest.fixture(scope="module")
def leg_equations():
    return simplified(derive(load_description(PNEUMATIC_LEG)), budget=120)


def _closed_form():
    """equations.md §1 (Appendix 0.5.1 corrected): l_i half-lengths, I_i about the joint axis."""
    m1, m2, l2, g, q1, q2, qd1, qd2 = sp.symbols("m_1 m_2 l_2 g q_1 q_2 qdot_1 qdot_2", real=True)
    i1c, i2c = sp.symbols("I_1yy I_2yy", real=True)  # the robot file's moments about the centre of mass
    l1 = sp.Rational(3, 20)  # the file's knee sits at 2 l1 = 0.30 m: l1 is fixed by the kinematics
    I1, I2 = i1c + m1 * l1**2, i2c + m2 * l2**2
    A = I1 + I2 + 4 * m2 * l1**2
    c2, s2, s1, s12 = sp.cos(q2), sp.sin(q2), sp.sin(q1), sp.sin(q1 + q2)
    M = sp.Matrix([[A + 4 * m2 * l1 * l2 * c2, I2 + 2 * m2 * l1 * l2 * c2], [I2 + 2 * m2 * l1 * l2 * c2, I2]])
    C = sp.Matrix([[-2 * m2 * l1 * l2 * qd2 * s2, -2 * m2 * l1 * l2 * (qd1 + qd2) * s2],
                   [2 * m2 * l1 * l2 * qd1 * s2, 0]])
    G = sp.Matrix([(m1 * l1 + 2 * m2 * l1) * g * s1 + m2 * g * l2 * s12, m2 * g * l2 * s12])
    return M, C, G, l1, l2


def test_leg_matches_the_appendix_closed_form(leg_equations):
    eq = leg_equations
    assert eq.simplified, eq.unsimplified
    M, C, G, l1, l2 = _closed_form()
    sym = {s.name: s for s in eq.parameters}
    # The file's centres of mass are at (0, 0, -l_i): c_1z = -l1 (a number, as above), c_2z = -l2.
    subs = {sym["c_1z"]: -l1, sym["c_2z"]: -l2}
    assert float(eq.parameters[sym["c_1z"]]) == -0.15
    for derived, closed in ((eq.M, M), (eq.C, C), (eq.G, G)):
        rename = {s: sp.Symbol(s.name, real=True) for s in derived.free_symbols}
        for a, b in zip(derived.subs(subs).xreplace(rename), closed):
            assert sp.simplify(a - b) == 0, (a, b)


def test_closed_form_differs_from_the_misprinted_appendix(leg_equations):
    """The printed G_1 = m2 g l2 s12 + m1 g l1 s1 (without the lower link's 2 m2 l1) is not it."""
    _, _, _, l1, l2 = _closed_form()
    sym = {s.name: s for s in leg_equations.parameters}
    m1, m2, g = (sp.Symbol(n, real=True) for n in ("m_1", "m_2", "g"))
    q1, q2 = sp.symbols("q_1 q_2", real=True)
    printed = m2 * g * l2 * sp.sin(q1 + q2) + m1 * g * l1 * sp.sin(q1)
    g1 = leg_equations.G[0].subs({sym["c_1z"]: -l1, sym["c_2z"]: -l2})
    g1 = g1.xreplace({s: sp.Symbol(s.name, real=True) for s in g1.free_symbols})
    assert sp.simplify(g1 - printed) != 0


@pytest.mark.parametrize("path", [PNEUMATIC_LEG, TORQUE_LEG], ids=["pneumatic_leg", "torque_leg"])
def test_numeric_form_agrees_with_the_casadi_model(path, builds):
    model = builds.model(path.stem)
    eq = derive(load_description(path), numeric=True)
    f = sp.lambdify([eq.q, eq.qd], [eq.M, eq.C, eq.G], "numpy")
    rng = np.random.default_rng(2)
    for _ in range(5):
        q, qd = rng.uniform(-1.5, 1.5, 2), rng.uniform(-3, 3, 2)
        M, C, G = (np.asarray(x, dtype=float) for x in f(q, qd))
        assert np.allclose(M, model.M(q), rtol=1e-12, atol=1e-14)
        assert np.allclose(C, model.C(q, qd), rtol=1e-12, atol=1e-14)
        assert np.allclose(G.ravel(), model.G(q), rtol=1e-12, atol=1e-12)


def test_zero_budget_falls_back_to_unsimplified_and_says_so():
    eq = simplified(derive(load_description(TORQUE_LEG)), budget=0)
    assert not eq.simplified and "M[0,0]" in eq.unsimplified
    assert "Not simplified within the time budget" in to_markdown(eq)
    assert "not simplified" in to_latex(eq)


def test_more_than_three_joints_is_refused(tmp_path):
    import yaml

    data = yaml.safe_load(TORQUE_LEG.read_text())
    for k in range(2):
        j = dict(data["joints"][1], name=f"extra{k}")
        data["joints"].append(j)
    path = variant(TORQUE_LEG, tmp_path, "four", {"joints": data["joints"], "controller": {"lambda": 20, "F": 5, "K": 1},
                                                  "uncertainty": None, "requirements": None, "scenario": None})
    with pytest.raises(AnalysisError, match="up to 3 joints"):
        derive(load_description(path))
    proc = smcgen_cli("equations", str(path))
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1 and "up to 3 joints" in proc.stderr


def test_equations_cli_latex_and_markdown(tmp_path):
    out = tmp_path / "leg.tex"
    proc = smcgen_cli("equations", str(TORQUE_LEG), "--format", "latex", "--out", str(out), "--time-budget", "60")
    assert proc.returncode == 0, proc.stderr
    assert "\\begin{bmatrix}" in out.read_text() and "\\sin" in out.read_text()
    md = smcgen_cli("equations", str(TORQUE_LEG), "--numeric", "--time-budget", "0")
    assert md.returncode == 0 and "## Mass matrix" in md.stdout and "not simplified" in md.stderr


TREE = """
version: 1
name: tree3
gravity: [0.3, 0, -9.81]
joints:
  - {name: waist, type: revolute, axis: [0, 0, 1], xyz: [0, 0, 0.1],
     body: {mass: 2.0, com: [0.01, 0, 0.05], inertia: {ixx: 0.02, iyy: 0.03, izz: 0.025, ixy: 0.001}},
     friction: {viscous: 0.1}, limits: {position: [-2, 2], velocity: 3, acceleration: 50},
     actuator: {type: torque, torque: {min: -20, max: 20}}}
  - {name: bracket, type: fixed, parent: waist, xyz: [0, 0.05, 0.2], rpy: [0.2, 0, 0.1],
     body: {mass: 0.5, com: [0, 0, 0.02], inertia: {ixx: 0.001, iyy: 0.001, izz: 0.001}}}
  - {name: arm, type: revolute, parent: bracket, axis: [0, 1, 0], xyz: [0, 0.02, 0.05],
     body: {mass: 1.0, com: [0.15, 0, 0], inertia: {ixx: 0.001, iyy: 0.008, izz: 0.008}},
     limits: {position: [-2, 2], velocity: 3, acceleration: 50},
     actuator: {type: torque, torque: {min: -20, max: 20}}}
  - {name: slide, type: prismatic, parent: waist, axis: [1, 0, 0], xyz: [0, -0.1, 0.1],
     body: {mass: 0.7, com: [0, 0, -0.03], inertia: {ixx: 0.002, iyy: 0.002, izz: 0.001}},
     limits: {position: [-0.2, 0.2], velocity: 1, acceleration: 20},
     actuator: {type: torque, torque: {min: -20, max: 20}}}
controller: {lambda: 10, F: 2, K: 1, phi: 0.5, sample_time: 0.001, measured: [q, qd]}
"""


def test_numeric_form_of_a_tree_with_fixed_and_prismatic_joints(tmp_path):
    """Branches (two children of the waist), a fixed bracket merged on load, a prismatic joint,
    gravity off-axis: the SymPy form equals the CasADi model."""
    import smcgen

    path = tmp_path / "tree3.yaml"
    path.write_text(TREE, encoding="utf-8")
    model = smcgen.load(path)
    assert model.n == 3
    eq = derive(load_description(path), numeric=True)
    f = sp.lambdify([eq.q, eq.qd], [eq.M, eq.C, eq.G], "numpy")
    rng = np.random.default_rng(8)
    for _ in range(5):
        q, qd = rng.uniform(-1, 1, 3) * [2, 2, 0.2], rng.uniform(-2, 2, 3)
        M, C, G = (np.asarray(x, dtype=float) for x in f(q, qd))
        assert np.allclose(M, model.M(q), rtol=1e-12, atol=1e-14)
        assert np.allclose(C, model.C(q, qd), rtol=1e-12, atol=1e-14)
        assert np.allclose(G.ravel(), model.G(q), rtol=1e-12, atol=1e-12)
