"""Identification against independent computations (equations.md §7).

- the regressor Y = ∂tau/∂pi by AD of smcgen's recursive model equals Pinocchio's
  computeJointTorqueRegressor (inertial columns; friction and armature columns are qd, tanh, qdd);
- the base-parameter count equals the SVD rank of Pinocchio's stacked regressor (with the
  friction and armature columns);
- from a noise-free UR5 log whose torque Pinocchio's RNEA computed, smcgen identify's base
  parameters equal the least-squares solution on Pinocchio's regressor (1e-6 relative), and the
  identified file predicts the torque.
"""

from __future__ import annotations

import numpy as np
import pytest
from identify_support import fourier, write_log
from robots import UR5_TORQUE

from smcgen.identify.regressor import Regressor
from smcgen.identify.run import Options, identify, random_stack
from smcgen.pipeline import load

pin = pytest.importorskip("pinocchio")

# our per-body order (m, mc, Ixx, Ixy, Ixz, Iyy, Iyz, Izz) -> Pinocchio's (m, mc, Ixx, Ixy, Iyy, Ixz, Iyz, Izz)
TO_PIN = [0, 1, 2, 3, 4, 5, 7, 6, 8, 9]


@pytest.fixture(scope="module")
def ur5():
    robot = load(UR5_TORQUE)
    model = pin.buildModelFromUrdf(str(UR5_TORQUE.parent / "urdf" / "ur5_robot.urdf"))
    ids = [model.getJointId(name) for name in robot.joint_names]
    assert ids == list(range(1, 7))  # q is Pinocchio's q: no reordering needed below
    reg = Regressor(robot.kinematics, np.array(robot.description.gravity), list(robot.joint_names))
    return robot, model, reg


def pin_regressor(model, data, q, qd, qdd, eps) -> np.ndarray:
    """Pinocchio's regressor in smcgen's column order, with friction and armature columns (n, 13 n)."""
    n = model.nv
    yp = pin.computeJointTorqueRegressor(model, data, q, qd, qdd)
    out = np.zeros((n, 13 * n))
    for k in range(n):
        out[:, 10 * k : 10 * k + 10] = yp[:, [10 * k + i for i in TO_PIN]]
    out[:, 10 * n : 11 * n] = np.diag(qd)
    out[:, 11 * n : 12 * n] = np.diag(np.tanh(qd / eps))
    out[:, 12 * n :] = np.diag(qdd)
    return out


def test_regressor_and_base_count_match_pinocchio(ur5) -> None:
    robot, model, reg = ur5
    data = model.createData()
    rng = np.random.default_rng(20261222)
    eps = robot.kinematics.coulomb_eps
    stack = []
    for _ in range(60):
        q, qd, qdd = (rng.uniform(-2.0, 2.0, 6) for _ in range(3))
        ours = reg.evaluate(q[None], qd[None], qdd[None])[0]
        ref = pin_regressor(model, data, q, qd, qdd, eps)
        assert np.max(np.abs(ours - ref)) < 1e-9 * np.max(np.abs(ref))
        stack.append(ref)
    rank = np.linalg.matrix_rank(np.vstack(stack))
    ours = load_base(robot, reg)
    assert ours.rank == rank == 52  # 36 inertial, 4 armatures not merged, 12 friction


def load_base(robot, reg):
    from smcgen.identify.regressor import base_of

    return base_of(random_stack(reg, robot.description))


def test_ur5_base_parameters_from_a_noise_free_log(ur5, tmp_path) -> None:
    robot, model, reg = ur5
    data = model.createData()
    t = np.arange(0.0, 6.0, 1e-3)
    q, qd, qdd = fourier(t, 6, seed=3, base=0.2, harmonics=5, amplitude=1.0)
    tau = np.array([pin.rnea(model, data, *s) for s in zip(q, qd, qdd)])
    log = write_log(tmp_path / "ur5.csv", t, list(robot.joint_names), q=q, qd=qd, qdd=qdd, u=tau)
    ident = identify(robot, [log], Options(base_frequency=0.2))
    fit = ident.fit
    assert fit.base.rank == 52
    # Independent: least squares on Pinocchio's regressor over the same samples, restricted to our
    # independent columns (the others are combinations of them).
    eps = robot.kinematics.coulomb_eps
    rows = np.vstack([pin_regressor(model, data, *s, eps) for s in zip(q[::5], qd[::5], qdd[::5])])
    cols = fit.free[fit.base.independent]
    beta_ref, *_ = np.linalg.lstsq(rows[:, cols], tau[::5].reshape(-1), rcond=None)
    scale = np.abs(beta_ref).max()
    assert np.max(np.abs(fit.beta - beta_ref)) < 1e-6 * scale
    # and they are the file's own (Pinocchio read the same URDF): K pi0 within 1e-6
    assert np.max(np.abs(fit.beta - fit.base.of(ident.pi0[fit.free]))) < 1e-6 * scale
    # the per-body values reproduce the base parameters and are physically consistent
    from smcgen.identify.consistent import consistent, scales

    assert np.max(np.abs(fit.base.of(ident.pi[fit.free]) - fit.beta)) < 1e-6 * scale
    assert consistent(ident.pi, 6, scales(ident.pi0, 6))
