"""Chosen body frames (smcgen.model.frames) are an exact reparametrisation of the model.

On seeded random trees (dense and rounded placements, mixed revolute and prismatic joints,
arbitrary and coordinate axes, dense inertias), the recursions in chosen frames give the same
M, C, G, Mdot, Cdot, Gdot, nle and tau as in the URDF's frames to 1e-12 relative; the frames
really differ (else the comparison would prove nothing), and symbolic parameters re-expressed
give the numeric re-expression.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from smcgen.description.tree import rpy_matrix
from smcgen.model.frames import choose_frames, reframe_params
from smcgen.model.kinematics import Kinematics, RigidParams, time_derivative
from smcgen.model.recursive import Recursive

TOL = 1e-12
# Right angles as URDFs write them: exact, rounded to 5 digits (xArm7), to 12 (Kinova), or none.
ANGLES = (np.pi / 2, -np.pi / 2, np.pi, 1.5708, -1.5708, 1.57079632679, 3.14159265359, 0.0)


def _axis(rng: np.random.Generator) -> np.ndarray:
    """A coordinate axis (signed) half the time, else a random unit vector."""
    if rng.random() < 0.5:
        a = np.zeros(3)
        a[rng.integers(3)] = rng.choice([-1.0, 1.0])
        return a
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def random_tree(seed: int, n: int) -> tuple[Kinematics, RigidParams]:
    """A tree of n joints: placements from right angles (exact or rounded) or random angles."""
    rng = np.random.default_rng(seed)
    parent = tuple(-1 if k == 0 else int(rng.integers(-1 if k < 2 else 0, k)) for k in range(n))
    origin = np.zeros((n, 4, 4))
    for k in range(n):
        rpy = rng.choice(ANGLES, 3) if rng.random() < 0.7 else rng.uniform(-np.pi, np.pi, 3)
        origin[k, :3, :3] = rpy_matrix(rpy)
        t = rng.uniform(-0.4, 0.4, 3)
        t[rng.random(3) < 0.4] = 0.0  # URDFs often place joints on an axis
        origin[k, :3, 3], origin[k, 3, 3] = t, 1.0
    kin = Kinematics(parent=parent, revolute=tuple(bool(rng.random() < 0.75) for _ in range(n)),
                     axis=np.array([_axis(rng) for _ in range(n)]), origin=origin, coulomb_eps=np.full(n, 0.01))
    inertia = []
    for _ in range(n):
        a = rng.normal(size=(3, 3))
        i = a @ a.T * 0.05 + 0.01 * np.eye(3)
        inertia += [i[0, 0], i[0, 1], i[0, 2], i[1, 1], i[1, 2], i[2, 2]]
    par = RigidParams(mass=rng.uniform(0.5, 3.0, n), com=rng.uniform(-0.2, 0.2, 3 * n), inertia=np.array(inertia),
                      viscous=np.zeros(n), coulomb=np.zeros(n), armature=rng.uniform(0.0, 0.1, n),
                      gravity=np.array([0.3, -0.5, -9.81]))
    return kin, par


def _quantities(rec: Recursive, q: ca.SX, qd: ca.SX, qdd: ca.SX) -> ca.Function:
    m, c, g = rec.mass_matrix(q), rec.coriolis_matrix(q, qd), rec.gravity_torque(q)
    x, xd = ca.vertcat(q, qd), ca.vertcat(qd, qdd)
    outs = [m, c, g, time_derivative(m, q, qd), time_derivative(c, x, xd), time_derivative(g, q, qd),
            rec.nonlinear_effects(q, qd), rec.tau(q, qd, qdd), rec.coriolis_jacobian(q, qd)]
    return ca.Function("f", [q, qd, qdd], outs)


@pytest.mark.parametrize("seed", range(6))
def test_chosen_frames_give_the_same_model(seed: int) -> None:
    n = 4 + seed % 4
    kin, par = random_tree(seed, n)
    frames = choose_frames(kin, par)
    moved = [k for k in range(n) if not (np.array_equal(frames.rotation[k], np.eye(3)) and not frames.shift[k].any())]
    assert moved, "no body took another frame: nothing is tested"
    q, qd, qdd = (ca.SX.sym(s, n) for s in ("q", "qd", "qdd"))
    ref, new = (_quantities(Recursive(kin, par, reframe=r), q, qd, qdd) for r in (False, True))
    rng = np.random.default_rng(100 + seed)
    names = ("M", "C", "G", "Mdot", "Cdot", "Gdot", "nle", "tau", "C (Jacobian)")
    for _ in range(20):
        args = [rng.uniform(-2.0, 2.0, n) for _ in range(3)]
        for name, a, b in zip(names, ref(*args), new(*args)):
            a, b = np.asarray(a), np.asarray(b)
            assert np.abs(a - b).max() <= TOL * max(1.0, np.abs(a).max()), name


def test_chosen_frames_are_sparser_on_rounded_right_angles() -> None:
    """A joint turned by a rounded right angle about its own axis (1.5708, as xArm7 writes them)
    takes it as an angle offset: its placement becomes a signed permutation."""
    kin, par = random_tree(0, 2)
    origin = kin.origin.copy()
    origin[1, :3, :3] = rpy_matrix(np.array([0.0, 1.5708, 0.0]))
    kin = Kinematics(parent=(-1, 0), revolute=(True, True), axis=np.array([[0.0, 0, 1], [0, 1, 0]]), origin=origin,
                     coulomb_eps=kin.coulomb_eps)
    frames = choose_frames(kin)
    r = frames.kin.origin[1, :3, :3]
    assert set(np.abs(r).ravel()) == {0.0, 1.0}
    assert frames.kin.offset[1] != 0.0


def test_symbolic_parameters_are_re_expressed_like_numbers() -> None:
    kin, par = random_tree(3, 5)
    frames = choose_frames(kin, par)
    num = reframe_params(par, frames)
    com, inertia = ca.SX.sym("c", 3 * kin.n), ca.SX.sym("i", 6 * kin.n)
    sym = reframe_params(RigidParams(par.mass, com, inertia, par.viscous, par.coulomb, par.armature, par.gravity), frames)
    f = ca.Function("f", [com, inertia], [sym.com, sym.inertia])
    c, i = f(par.com, par.inertia)
    assert np.allclose(np.asarray(c).ravel(), num.com, rtol=0, atol=1e-15)
    assert np.allclose(np.asarray(i).ravel(), num.inertia, rtol=0, atol=1e-15)


def _same_functions(ref: ca.Function, new: ca.Function, nominal: list[np.ndarray], seed: int) -> None:
    """ref and new agree (1e-12 relative) at seeded random leading inputs and perturbed trailing
    (parameter) inputs around nominal."""
    rng = np.random.default_rng(seed)
    for _ in range(10):
        args = [rng.uniform(-1.5, 1.5, ref.size1_in(i)) for i in range(ref.n_in() - len(nominal))]
        args += [v * rng.uniform(0.8, 1.2, v.shape) for v in nominal]
        for a, b in zip(ref.call(args), new.call(args)):
            a, b = np.asarray(a), np.asarray(b)
            assert np.abs(a - b).max() <= TOL * max(1.0, np.abs(a).max()), (ref.name(), np.abs(a - b).max())


@pytest.mark.parametrize("example", ["ur5_torque", "ur5_pneumatic_observer"])
def test_law_observer_plant_are_the_same_in_chosen_frames(example: str) -> None:
    """The law, observer and plant with symbolic parameters in chosen frames equal their URDF-frame
    versions (the parameters stay in the URDF's frames and are re-expressed inside)."""
    from robots import SHIPPED

    import smcgen
    from smcgen.control.law import _build_law
    from smcgen.control.observer import _build_observer
    from smcgen.model.plant import _build_plant

    robot = smcgen.load(SHIPPED[example])
    d, kin = robot.description, robot.kinematics
    laws = [_build_law(d, kin, r) for r in (False, True)]
    fields = [np.asarray(f.default, dtype=float) for f in laws[0].layout.fields]
    _same_functions(laws[0].function, laws[1].function, fields, 5)
    plants = [_build_plant(d, kin, r) for r in (False, True)]
    _same_functions(plants[0].rhs, plants[1].rhs, [plants[0].layout.default_vector()], 6)
    _same_functions(plants[0].signals, plants[1].signals, [plants[0].layout.default_vector()], 7)
    if d.controller.observer is not None:
        obs = [_build_observer(d, kin, r) for r in (False, True)]
        for a, b in ((o.model, obs[1].model) for o in obs[:1]):
            if a is not None:
                _same_functions(a, b, fields, 8)
        _same_functions(obs[0].substep, obs[1].substep, fields, 9)
