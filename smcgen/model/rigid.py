"""The direct Lagrange expansion of M, C, G (docs/equations.md §1): the benchmark's baseline only.

Jacobians of every body's velocity, then Christoffel sums: exact, but its expressions grow very
fast with the number of joints, which is what benchmarks/bench_scaling.py measures against the
recursive model (smcgen.model.recursive) that smcgen uses. Nothing in smcgen imports this
module: only benchmarks/bench_scaling.py does.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .kinematics import Kinematics, RigidParams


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

    The direct Lagrange expansion (docs/equations.md §1), kept as an independent reference for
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
    Jacobians (docs/equations.md §1).
    """
    m_dot = ca.reshape(ca.jtimes(ca.vec(m), q, qd), m.shape)
    jac = ca.jacobian(ca.mtimes(m, qd), q)
    return 0.5 * (m_dot + jac - jac.T)
