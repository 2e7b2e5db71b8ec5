"""The true plant with its parameters as inputs, for runs with parameter errors or uncertainty.

smcgen.simulate.Plant takes the rigid-body model as callables; here they come from one CasADi
function of (q, qd, tau, p) with p the parameter vector of :data:`FIELDS` order, built once per
robot, so that each run only changes p.
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from ..model.rigid import RigidParams, coriolis, friction, mass_matrix_and_potential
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


def plant_with(robot, params: Params) -> Plant:
    """A smcgen.simulate.Plant of `robot`'s structure with the parameter set `params`."""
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
