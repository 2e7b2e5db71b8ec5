"""The true plant with its parameters as inputs, for runs with parameter errors or uncertainty.

smcgen.simulate.Plant takes the rigid-body model as callables; here they come from one CasADi
function of (q, qd, tau, p) with p the parameter vector of :data:`FIELDS` order, built once per
robot, so that each run only changes p.
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from .. import actuators
from ..errors import AnalysisError
from ..model.kinematics import RigidParams, friction
from ..model.rigid import coriolis, mass_matrix_and_potential
from ..simulate import Plant
from .parameters import Params

# name -> entries per joint (gravity: 3 in all)
RIGID_FIELDS = (("mass", 1), ("com", 3), ("inertia", 6), ("viscous", 1), ("coulomb", 1), ("armature", 1))


def _rigid_vector(params: Params, n: int) -> np.ndarray:
    return np.concatenate([np.asarray(params[k], dtype=float).reshape(w * n) for k, w in RIGID_FIELDS]
                          + [np.asarray(params["gravity"], dtype=float).reshape(3)])


@lru_cache(maxsize=8)
def _functions(robot) -> tuple[ca.Function, ca.Function]:
    """(forward_dynamics(q, qd, tau, p) -> qdd, gravity(q, p) -> G) of a robot model."""
    n, kin = robot.n, robot.kinematics
    size = sum(w for _, w in RIGID_FIELDS) * n + 3
    p = ca.SX.sym("p", size)
    parts, at = {}, 0
    for k, w in RIGID_FIELDS:
        parts[k], at = p[at : at + w * n], at + w * n
    parts["gravity"] = p[at : at + 3]
    rigid = RigidParams(**parts)
    q, qd, tau = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("tau", n)
    m, potential = mass_matrix_and_potential(kin, rigid, q)
    g = ca.gradient(potential, q)
    qdd = ca.solve(m, tau - ca.mtimes(coriolis(m, q, qd), qd) - g - friction(kin, rigid, qd))
    opts = {"cse": True}
    return (ca.Function("fd", [q, qd, tau, p], [qdd], opts), ca.Function("G", [q, p], [g], opts))


SUPPORTED = ("pneumatic", "torque")


def require_supported(robot) -> str:
    """The robot's single actuator kind, if this module has a parametric plant for it."""
    kinds = {k.name for k in actuators.kinds_of(robot.description)}
    if len(kinds) != 1 or not kinds <= set(SUPPORTED):
        raise AnalysisError(f"{robot.name}: parameter errors and the vector runner support "
                            f"{' or '.join(SUPPORTED)} actuators only (this robot: {', '.join(sorted(kinds))})")
    return kinds.pop()


def plant_with(robot, params: Params) -> Plant:
    """A smcgen.simulate.Plant of `robot`'s structure with the parameter set `params`."""
    require_supported(robot)
    n = robot.n
    fd, grav = _functions(robot)
    p = _rigid_vector(params, n)

    def forward(q, qd, tau):
        return np.asarray(fd(q, qd, tau, p)).reshape(n)

    def gravity(q):
        return np.asarray(grav(q, p)).reshape(n)

    if "J" in params:
        return Plant(n, forward, gravity, params["J"], params["B"], params["E"])
    return Plant(n, forward, gravity)


# --------------------------------------------------------------------------- sampled, vectorised


def _plant_vector(params: Params, n: int, pneumatic: bool) -> np.ndarray:
    rigid = _rigid_vector(params, n)
    if not pneumatic:
        return rigid
    return np.concatenate([rigid, *(np.asarray(params[k], dtype=float).reshape(n) for k in ("J", "B", "E"))])


@lru_cache(maxsize=8)
def sampled_functions(robot, sample_time: float, substeps: int) -> tuple[ca.Function, ca.Function, ca.Function]:
    """(step(x, u, p) -> x after one held sample by `substeps` RK4 steps, measure(x, p) -> y,
    rest(q0, p) -> x0), for p = rigid parameters (+ J, B, E pneumatic), as CasADi functions.

    State x = (q, qd, tau) pneumatic or (q, qd) torque (smcgen.simulate.Plant's); y stacks the
    controller's measured signals.
    """
    n = robot.n
    desc = robot.description
    pneumatic = require_supported(robot) == "pneumatic"
    fd, grav = _functions(robot)
    size = fd.size1_in(3)
    p = ca.SX.sym("p", size + (3 * n if pneumatic else 0))
    rigid = p[:size]
    nx = 3 * n if pneumatic else 2 * n
    x, u, q0 = ca.SX.sym("x", nx), ca.SX.sym("u", n), ca.SX.sym("q0", n)

    def rhs(z):
        q, qd = z[:n], z[n : 2 * n]
        tau = z[2 * n :] if pneumatic else u
        parts = [qd, fd(q, qd, tau, rigid)]
        if pneumatic:
            J, B, E = p[size : size + n], p[size + n : size + 2 * n], p[size + 2 * n :]
            parts.append(J * u - B * tau - E * qd)
        return ca.vertcat(*parts)

    h = sample_time / substeps
    z = x
    for _ in range(substeps):
        k1 = rhs(z)
        k2 = rhs(z + h / 2 * k1)
        k3 = rhs(z + h / 2 * k2)
        k4 = rhs(z + h * k3)
        z = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    q, qd = x[:n], x[n : 2 * n]
    tau = x[2 * n :] if pneumatic else ca.SX.zeros(n)
    blocks = {"q": q, "qd": qd, "qdd": fd(q, qd, tau, rigid)}
    y = ca.vertcat(*[blocks[b] for b in desc.controller.measured])
    rest = ca.vertcat(q0, ca.SX.zeros(n), *([grav(q0, rigid)] if pneumatic else []))
    opts = {"cse": True}
    return (ca.Function("step", [x, u, p], [z], opts), ca.Function("measure", [x, p], [y], opts),
            ca.Function("rest", [q0, p], [rest], opts))


def plant_vectors(robot, params: list[Params]) -> np.ndarray:
    """(np, R) parameter columns for :func:`sampled_functions`, one run per column."""
    pneumatic = require_supported(robot) == "pneumatic"
    return np.column_stack([_plant_vector(p, robot.n, pneumatic) for p in params])
