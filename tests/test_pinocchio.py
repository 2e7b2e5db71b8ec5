"""Cross-validation against Pinocchio: M, C (computeCoriolisMatrix), G, nle, tau and tau_dot.

tau_dot = (∂tau/∂q) qd + (∂tau/∂qd) qdd + M qddd from computeRNEADerivatives, against
M qddd + Mdot qdd + C qdd + Cdot qd + Gdot from smcgen (friction excluded: Pinocchio's RNEA has
none; so are nle and tau against nonLinearEffects and rnea). 200 seeded random states per robot, 1e-9 relative to the largest entry of the reference.
Pinocchio parses the same URDF itself, so the URDF conventions are checked too.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from pin_support import example_robot_data, pin_q, rel, robot_file

from smcgen.description.load import parse_urdf_robot
from smcgen.model.robot import RobotModel

pin = pytest.importorskip("pinocchio")

ROOT = Path(__file__).resolve().parents[1]
STATES = 200
TOL = 1e-9


# name -> (urdf path factory, extra robot-file keys, armature per joint name, gravity)
CASES = {
    "ur5": (lambda: ROOT / "examples" / "urdf" / "ur5_robot.urdf", {}, {}, None),
    "double_pendulum": (
        lambda: example_robot_data("double_pendulum_description/urdf/double_pendulum.urdf"),
        # its URDF limits are all zero (lower = upper = 0, velocity 0)
        {"default_limits": {"position": [-3.0, 3.0], "velocity": 5.0, "acceleration": 50.0}},
        {},
        None,
    ),
    "prismatic": (
        lambda: ROOT / "tests" / "urdf" / "prismatic.urdf",
        {"joints": {"swing": {"armature": 0.05}, "extend": {"armature": 0.3}}, "gravity": [0.5, -1.0, -9.7]},
        {"swing": 0.05, "extend": 0.3},
        np.array([0.5, -1.0, -9.7]),
    ),
    "tree": (lambda: ROOT / "tests" / "urdf" / "tree.urdf", {"joints": {"neck": {"armature": 0.02}}}, {"neck": 0.02}, None),
    # right-angle frames given as rpy = ±π/2, two prismatic fingers on a rotated hand
    "panda": (lambda: example_robot_data("panda_description/urdf/panda.urdf"), {}, {}, None),
    # continuous joints; right angles written as 3.14159265359 (dense rotations)
    "kinova": (lambda: example_robot_data("kinova_description/robots/kinova.urdf"), {}, {}, None),
    # right angles rounded to 1.5708 (cos = -3.7e-6): twists stay dense in any frame
    "xarm7": (lambda: example_robot_data("xarm_description/urdf/xarm7.urdf"), {}, {}, None),
    # the arm whose placements change most in chosen body frames (smcgen.model.frames)
    "so100": (lambda: example_robot_data("so_arm_description/urdf/so100.urdf"), {}, {}, None),
    # a tree of four legs
    "solo12": (lambda: example_robot_data("solo_description/robots/solo12.urdf"), {}, {}, None),
}


@pytest.fixture(scope="module", params=sorted(CASES))
def pair(request):
    """(smcgen RobotModel, pinocchio Model, index of each smcgen joint in Pinocchio's v, q layout)."""
    make_path, extra, armature, gravity = CASES[request.param]
    urdf = make_path()
    robot = RobotModel(parse_urdf_robot(robot_file(urdf, **extra), str(ROOT / "robot.yaml")))
    model = pin.buildModelFromUrdf(str(urdf))
    if gravity is not None:
        model.gravity.linear = gravity
    ids = [model.getJointId(name) for name in robot.joint_names]
    assert model.nv == robot.n and all(i < model.njoints for i in ids)
    for name, value in armature.items():
        model.armature[model.joints[model.getJointId(name)].idx_v] = value
    return request.param, robot, model, ids


def test_matches_pinocchio(pair) -> None:
    name, robot, model, ids = pair
    data = model.createData()
    v = np.array([model.joints[j].idx_v for j in ids])  # smcgen index k -> Pinocchio v index
    rng = np.random.default_rng(20261214)
    worst = {"M": 0.0, "C": 0.0, "G": 0.0, "MCG": 0.0, "nle": 0.0, "tau": 0.0, "tau_dot": 0.0}
    for _ in range(STATES):
        q, qd, qdd, qddd = (rng.uniform(-2.0, 2.0, robot.n) for _ in range(4))
        pq = pin_q(model, ids, q)
        pqd, pqdd, pqddd = (np.zeros(model.nv) for _ in range(3))
        pqd[v], pqdd[v], pqddd[v] = qd, qdd, qddd
        m_ref = pin.crba(model, data, pq)
        m_ref = np.triu(m_ref) + np.triu(m_ref, 1).T
        c_ref = pin.computeCoriolisMatrix(model, data, pq, pqd)
        g_ref = pin.computeGeneralizedGravity(model, data, pq)
        nle_ref = pin.nonLinearEffects(model, data, pq, pqd).copy()
        tau_ref = pin.rnea(model, data, pq, pqd, pqdd).copy()
        dtau_dq, dtau_dv, _ = pin.computeRNEADerivatives(model, data, pq, pqd, pqdd)
        tau_dot_ref = dtau_dq @ pqd + dtau_dv @ pqdd + m_ref @ pqddd
        sel = np.ix_(v, v)
        m, c = robot.M(q), robot.C(q, qd)
        tau_dot = m @ qddd + robot.Mdot(q, qd) @ qdd + c @ qdd + robot.Cdot(q, qd, qdd) @ qd + robot.Gdot(q, qd)
        worst["M"] = max(worst["M"], rel(m, m_ref[sel]))
        worst["C"] = max(worst["C"], rel(c, c_ref[sel]))
        worst["G"] = max(worst["G"], rel(robot.G(q), g_ref[v]))
        fused = zip(robot.MCG(q, qd), (m_ref[sel], c_ref[sel], g_ref[v]))  # the one function of all three
        worst["MCG"] = max(worst["MCG"], *(rel(a, b) for a, b in fused))
        fv = robot.Fv(qd)  # smcgen's nle and tau include the model's friction, Pinocchio's none
        worst["nle"] = max(worst["nle"], rel(robot.nle(q, qd) - fv, nle_ref[v]))
        worst["tau"] = max(worst["tau"], rel(robot.tau(q, qd, qdd) - fv, tau_ref[v]))
        worst["tau_dot"] = max(worst["tau_dot"], rel(tau_dot, tau_dot_ref[v]))
    assert max(worst.values()) < TOL, f"{name}: {worst}"


def test_mdot_minus_two_c_is_skew(pair) -> None:
    _, robot, _, _ = pair
    rng = np.random.default_rng(7)
    for _ in range(20):
        q, qd = rng.uniform(-2, 2, robot.n), rng.uniform(-2, 2, robot.n)
        n = robot.Mdot(q, qd) - 2 * robot.C(q, qd)
        assert np.abs(n + n.T).max() < 1e-12 * max(1.0, np.abs(n).max())
