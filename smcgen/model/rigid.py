"""Rigid-body Lagrange model (equations.md §1) as CasADi SX expressions.

Kinematic structure (joint types, axes, placements) is fixed at generation time; the
inertial and friction parameters are arguments, so the same code builds the robot's
true model (numbers, constant-folded by SX) and the controller's nominal model
(symbols, changeable at run time in the generated C).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..description import Robot
from ..description.tree import merge_fixed, pose, rpy_matrix  # noqa: F401 (rpy_matrix re-exported)


@dataclass(frozen=True)
class Kinematics:
    """Fixed structure of a chain or tree; all arrays in the parent joint frame."""

    parent: tuple[int, ...]  # -1 for the base
    revolute: tuple[bool, ...]
    axis: np.ndarray  # (n, 3) unit vectors
    origin: np.ndarray  # (n, 4, 4) homogeneous placement of joint k in its parent frame
    coulomb_eps: np.ndarray  # (n,)

    @property
    def n(self) -> int:
        return len(self.parent)


@dataclass(frozen=True)
class RigidParams:
    """Inertial and friction parameters; each entry is a float array or an SX column.

    mass (n,), com (3n,) body by body, inertia (6n,) per body (ixx, ixy, ixz, iyy, iyz, izz),
    viscous (n,), coulomb (n,), armature (n,), gravity (3,).
    """

    mass: object
    com: object
    inertia: object
    viscous: object
    coulomb: object
    armature: object
    gravity: object


def kinematics_of(robot: Robot) -> Kinematics:
    """Structure of a robot whose fixed joints are merged (see merge_fixed): parents by index."""
    robot = merge_fixed(robot)
    n = len(robot.joints)
    index = {j.name: k for k, j in enumerate(robot.joints)}
    origin = np.zeros((n, 4, 4))
    for k, j in enumerate(robot.joints):
        origin[k] = pose(j)
    return Kinematics(
        parent=tuple(index.get(j.parent, -1) for j in robot.joints),
        revolute=tuple(j.type in ("revolute", "continuous") for j in robot.joints),
        axis=np.array([j.axis for j in robot.joints], dtype=float),
        origin=origin,
        coulomb_eps=np.array([j.friction.coulomb_eps for j in robot.joints], dtype=float),
    )


def true_params(robot: Robot) -> RigidParams:
    """The robot's own parameter values, from its description (fixed joints merged)."""
    js = merge_fixed(robot).joints

    def inertia6(j) -> list[float]:
        i = j.body.inertia
        return [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz]

    return RigidParams(
        mass=np.array([j.body.mass for j in js]),
        com=np.array([c for j in js for c in j.body.com]),
        inertia=np.array([c for j in js for c in inertia6(j)]),
        viscous=np.array([j.friction.viscous for j in js]),
        coulomb=np.array([j.friction.coulomb for j in js]),
        armature=np.array([j.armature for j in js]),
        gravity=np.array(robot.gravity, dtype=float),
    )


def _axis_rotation(a: np.ndarray, angle: ca.SX) -> ca.SX:
    """Rodrigues' formula; a is a constant unit vector so most terms fold away."""
    skew = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return ca.cos(angle) * np.eye(3) + ca.sin(angle) * skew + (1 - ca.cos(angle)) * np.outer(a, a)


def _entry(v: object, i: int) -> object:
    return v[i]


def body_frames(kin: Kinematics, q: ca.SX) -> list[tuple[ca.SX, ca.SX, ca.SX]]:
    """Per body: (R (3,3) world orientation, p (3,) world origin, z (3,) world joint axis)."""
    frames: list[tuple[ca.SX, ca.SX, ca.SX]] = []
    for k in range(kin.n):
        if kin.parent[k] < 0:
            r_parent, p_parent = ca.SX.eye(3), ca.SX.zeros(3)
        else:
            r_parent, p_parent = frames[kin.parent[k]][0], frames[kin.parent[k]][1]
        r_joint = ca.mtimes(r_parent, ca.SX(kin.origin[k, :3, :3]))
        p_joint = p_parent + ca.mtimes(r_parent, ca.SX(kin.origin[k, :3, 3]))
        z = ca.mtimes(r_joint, ca.SX(kin.axis[k]))
        if kin.revolute[k]:
            r_body, p_body = ca.mtimes(r_joint, _axis_rotation(kin.axis[k], q[k])), p_joint
        else:
            r_body, p_body = r_joint, p_joint + z * q[k]
        frames.append((r_body, p_body, z))
    return frames


def _ancestors(kin: Kinematics, k: int) -> list[int]:
    out = []
    while k >= 0:
        out.append(k)
        k = kin.parent[k]
    return out


def mass_matrix_and_potential(kin: Kinematics, par: RigidParams, q: ca.SX) -> tuple[ca.SX, ca.SX]:
    """M(q) (n,n) from the kinetic energy of every body, and V(q) = -sum m g^T p_c.

    The direct Lagrange expansion (equations.md §1), kept as an independent reference for
    the tests and the scaling benchmark; the model uses :mod:`smcgen.model.recursive`.
    """
    n = kin.n
    frames = body_frames(kin, q)
    m_total = ca.SX.zeros(n, n)
    potential = ca.SX(0)
    g = ca.vertcat(*[_entry(par.gravity, i) for i in range(3)])
    for k, (r, p, _) in enumerate(frames):
        mass = _entry(par.mass, k)
        com = ca.vertcat(*[_entry(par.com, 3 * k + i) for i in range(3)])
        ixx, ixy, ixz, iyy, iyz, izz = (_entry(par.inertia, 6 * k + i) for i in range(6))
        inertia = ca.blockcat([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        p_c = p + ca.mtimes(r, com)
        j_v = ca.jacobian(p_c, q)
        j_w = ca.SX.zeros(3, n)
        for a in _ancestors(kin, k):
            if kin.revolute[a]:
                j_w[:, a] = frames[a][2]
        i_world = ca.mtimes([r, inertia, r.T])
        m_total += mass * ca.mtimes(j_v.T, j_v) + ca.mtimes([j_w.T, i_world, j_w])
        potential -= mass * ca.dot(g, p_c)
    m_total += ca.diag(ca.vertcat(*[_entry(par.armature, k) for k in range(n)]))
    return m_total, potential


def coriolis(m: ca.SX, q: ca.SX, qd: ca.SX) -> ca.SX:
    """C(q, qd) by Christoffel symbols of the first kind, so Mdot - 2C is skew (reference).

    C = ½ (Mdot + ∂(M qd)/∂q - (∂(M qd)/∂q)ᵀ), which is the Christoffel sum written as
    Jacobians (equations.md §1).
    """
    m_dot = ca.reshape(ca.jtimes(ca.vec(m), q, qd), m.shape)
    jac = ca.jacobian(ca.mtimes(m, qd), q)
    return 0.5 * (m_dot + jac - jac.T)


def friction(kin: Kinematics, par: RigidParams, qd: ca.SX) -> ca.SX:
    """F_v = f_v qd + f_c tanh(qd / eps), smooth so that its derivative exists."""
    return ca.vertcat(
        *[
            _entry(par.viscous, k) * qd[k]
            # Times 1/eps, not divided by eps: a constant product instead of a division
            # (and no division in the derivative either).
            + _entry(par.coulomb, k) * ca.tanh(qd[k] * (1.0 / float(kin.coulomb_eps[k])))
            for k in range(kin.n)
        ]
    )


def time_derivative(expr: ca.SX, state: ca.SX, state_dot: ca.SX) -> ca.SX:
    """d/dt expr along state_dot (a directional derivative, same shape as expr)."""
    return ca.reshape(ca.jtimes(ca.vec(expr), state, state_dot), expr.shape)
