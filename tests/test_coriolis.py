"""The Coriolis recursion and the RNEA model functions against independent formulations.

`C(q, qd)` comes from the composite-body recursion of smcgen.model.recursive.coriolis (or, on
trees of depth 2 where it is smaller, from the Jacobian ½ ∂h/∂qd). Here the recursion is checked, at 200 seeded random states per robot, against two independent exact forms of the
Christoffel matrix: `½ ∂h/∂qd` (the Jacobian of the RNEA velocity product) and, for the small
robots, the direct Lagrange expansion (Christoffel sums written as Jacobians of M, rigid.py);
`Mdot - 2C` is skew; and `nle = C qd + G + Fv`, `tau = M qdd + nle` (the RNEA functions).
Robots: chains, trees, prismatic joints, non-axis-aligned frames and axes (1e-9 relative to the
largest entry; the Pinocchio cross-check of the same functions is tests/test_pinocchio.py).
"""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from smcgen.description.load import parse, parse_urdf_robot
from smcgen.model.recursive import Recursive, coriolis, placements
from smcgen.model.rigid import coriolis as christoffel_direct
from smcgen.model.kinematics import true_params
from smcgen.model.rigid import mass_matrix_and_potential
from smcgen.model.robot import RobotModel

ROOT = Path(__file__).resolve().parents[1]
STATES = 200
TOL = 1e-9
TORQUE = {"type": "torque", "torque": {"min": -100, "max": 100}}
CONTROLLER = {"lambda": 10, "F": 1, "K": 1, "sample_time": 0.001, "measured": ["q", "qd"]}
LIMITS = {"position": [-3.0, 3.0], "velocity": 5.0, "acceleration": 50.0}


def _urdf(name: str) -> RobotModel:
    data = {"version": 1, "name": "xval", "urdf": str(ROOT / "tests" / "urdf" / name),
            "default_actuator": TORQUE, "default_limits": {"velocity": 5.0, "acceleration": 50.0},
            "controller": CONTROLLER}
    return RobotModel(parse_urdf_robot(data, str(ROOT / "robot.yaml")))


def _chain(n: int) -> RobotModel:
    """A spatial n-link chain: skewed axes, rotated joint frames, one prismatic joint, friction."""
    rng = np.random.default_rng(n)
    joints = []
    for k in range(n):
        axis = rng.normal(size=3) if k % 3 == 2 else np.eye(3)[k % 3]
        joints.append({
            "name": f"j{k}", "type": "prismatic" if k == 1 else "revolute",
            "axis": [float(a) for a in axis / np.linalg.norm(axis)],
            "xyz": [float(x) for x in rng.uniform(-0.2, 0.2, 3)], "rpy": [float(x) for x in rng.uniform(-1, 1, 3)],
            "body": {"mass": float(rng.uniform(0.5, 2.0)), "com": [float(x) for x in rng.uniform(-0.1, 0.1, 3)],
                     "inertia": {"ixx": 0.02, "iyy": 0.03, "izz": 0.015, "ixy": 0.002, "ixz": -0.001, "iyz": 0.003}},
            "limits": LIMITS, "actuator": TORQUE,
            "friction": {"viscous": 0.1, "coulomb": 0.2, "coulomb_eps": 0.05}, "armature": 0.01 * k,
        })
    return RobotModel(parse({"version": 1, "name": f"chain{n}", "joints": joints, "controller": CONTROLLER,
                             "gravity": [0.3, -0.2, -9.8]}))


ROBOTS = {"tree": lambda: _urdf("tree.urdf"), "prismatic": lambda: _urdf("prismatic.urdf"),
          "chain3": lambda: _chain(3), "chain7": lambda: _chain(7)}


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def robot(request) -> RobotModel:
    return ROBOTS[request.param]()


def _states(n: int, seed: int = 20261216):
    rng = np.random.default_rng(seed)
    for _ in range(STATES):
        yield (rng.uniform(-2.0, 2.0, n) for _ in range(3))


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


def test_coriolis_is_the_christoffel_matrix(robot: RobotModel) -> None:
    kin, n = robot.kinematics, robot.n
    rec = Recursive(kin, true_params(robot.description))
    q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
    forms = [coriolis(kin, rec.inertias, q, qd), 0.5 * ca.jacobian(rec.velocity_product(q, qd), qd)]
    if n <= 3:  # the direct expansion grows too fast beyond
        forms.append(christoffel_direct(mass_matrix_and_potential(kin, true_params(robot.description), q)[0], q, qd))
    fn = ca.Function("forms", [q, qd], forms)
    worst = 0.0
    for qv, qdv, _ in _states(n):
        new, *refs = (m.full() for m in fn(qv, qdv))
        # robot.C: the smaller form of the two (dynamics._christoffel), either way the same matrix
        worst = max(worst, *(_rel(new, r) for r in refs), _rel(robot.C(qv, qdv), new))
    assert worst < TOL


def test_mdot_minus_two_c_is_skew(robot: RobotModel) -> None:
    for qv, qdv, _ in _states(robot.n, seed=3):
        s = robot.Mdot(qv, qdv) - 2 * robot.C(qv, qdv)
        assert np.abs(s + s.T).max() < 1e-12 * max(1.0, np.abs(s).max())


def test_nle_and_tau_match_the_matrices(robot: RobotModel) -> None:
    worst = 0.0
    for qv, qdv, qddv in _states(robot.n, seed=4):
        nle = robot.C(qv, qdv) @ qdv + robot.G(qv) + robot.Fv(qdv)
        worst = max(worst, _rel(robot.nle(qv, qdv), nle), _rel(robot.tau(qv, qdv, qddv), robot.M(qv) @ qddv + nle))
        # tau is the inverse of forward dynamics
        tau = robot.tau(qv, qdv, qddv)
        worst = max(worst, _rel(robot.forward_dynamics(qv, qdv, tau), qddv))
    assert worst < TOL


def test_rounded_right_angles_are_exact() -> None:
    """rpy = π/2 (cos = 6e-17) gives exact zeros in the placements, so SX can drop them."""
    data = {"version": 1, "name": "quarter", "controller": CONTROLLER, "joints": [
        {"name": f"j{k}", "type": "revolute", "axis": [0, 0, 1], "xyz": [0, 0.1, 0.2], "rpy": [np.pi / 2, 0, 0],
         "body": {"mass": 1.0, "com": [0, 0, 0.1], "inertia": {"ixx": 0.01, "iyy": 0.01, "izz": 0.01}},
         "limits": LIMITS, "actuator": TORQUE} for k in range(2)]}
    robot = RobotModel(parse(data))
    r, _ = placements(robot.kinematics, ca.SX.zeros(2))[1]
    assert all(abs(v) in (0.0, 1.0) for v in np.array(ca.evalf(r)).ravel())


def test_gravity_from_composites_is_the_potential_gradient(robot: RobotModel) -> None:
    """G from the composite inertias against ∂V/∂q of the recursion's potential and of rigid.py's
    (the Lagrange potential written independently), 200 seeded states."""
    kin, n = robot.kinematics, robot.n
    par = true_params(robot.description)
    rec = Recursive(kin, par)
    q = ca.SX.sym("q", n)
    v_direct = mass_matrix_and_potential(kin, par, q)[1]
    fn = ca.Function("g", [q], [rec.gravity_composite(q), rec.gravity_torque(q), ca.gradient(v_direct, q)])
    worst = 0.0
    for qv, _, _ in _states(n, seed=5):
        new, *refs = (g.full() for g in fn(qv))
        worst = max(worst, *(_rel(new, r) for r in refs), _rel(robot.G(qv)[:, None], new))
    assert worst < TOL
