"""Euler-Lagrange quantities and their time derivatives (equations.md §1, §2.4)."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .kinematics import Kinematics, RigidParams, friction, time_derivative
from .recursive import Recursive


@dataclass(frozen=True)
class Dynamics:
    """Symbolic model at (q, qd, qdd); every field an SX of the stated shape.

    M, C, Mdot, Cdot (n,n); G, Fv, Gdot, Fvdot (n,).
    """

    q: ca.SX
    qd: ca.SX
    qdd: ca.SX
    M: ca.SX
    C: ca.SX
    G: ca.SX
    Fv: ca.SX
    Mdot: ca.SX
    Cdot: ca.SX
    Gdot: ca.SX
    Fvdot: ca.SX

    def inverse_dynamics(self) -> ca.SX:
        """tau = M qdd + C qd + G + Fv (0.2.2)."""
        return ca.mtimes(self.M, self.qdd) + ca.mtimes(self.C, self.qd) + self.G + self.Fv


def dynamics(kin: Kinematics, par: RigidParams, q: ca.SX, qd: ca.SX, qdd: ca.SX) -> Dynamics:
    """M, C, G by the recursions of :mod:`smcgen.model.recursive`; the dots by forward AD.

    qd must be symbolic (C is a derivative with respect to it).
    """
    rec = Recursive(kin, par)
    m = rec.mass_matrix(q)
    g = rec.gravity_torque(q)
    c = rec.coriolis_matrix(q, qd)
    fv = friction(kin, par, qd)
    x, xd = ca.vertcat(q, qd), ca.vertcat(qd, qdd)
    return Dynamics(
        q=q,
        qd=qd,
        qdd=qdd,
        M=m,
        C=c,
        G=g,
        Fv=fv,
        Mdot=time_derivative(m, q, qd),
        Cdot=time_derivative(c, x, xd),
        Gdot=time_derivative(g, q, qd),
        Fvdot=time_derivative(fv, qd, qdd),
    )


def third_order_h(
    m: ca.SX, c: ca.SX, g: ca.SX, fv: ca.SX, m_dot: ca.SX, c_dot: ca.SX, g_dot: ca.SX, fv_dot: ca.SX,
    qd: ca.SX, qdd: ca.SX, b: ca.SX, e: ca.SX,
) -> ca.SX:
    """H = (Mdot + B M) qdd + (Cdot + B C + E) qd + Gdot + Fvdot + B G + B Fv (§2.4).

    b, e are the diagonals (n,) of B and E; passing the pieces (rather than a Dynamics)
    lets the controller build H-hat from reduced nominal matrices.
    """
    bm = ca.diag(b)
    return (
        ca.mtimes(m_dot + ca.mtimes(bm, m), qdd)
        + ca.mtimes(c_dot + ca.mtimes(bm, c) + ca.diag(e), qd)
        + g_dot + fv_dot + ca.mtimes(bm, g) + ca.mtimes(bm, fv)
    )
