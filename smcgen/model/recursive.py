"""Recursive rigid-body algorithms in CasADi SX: small expressions for trees of any size.

A direct Lagrange expansion (Jacobians, then Christoffel sums) is exact but its expressions
grow very fast with the number of joints (equations.md §1: about 348,000 operations for a UR5).
Here the same quantities come from Featherstone's recursions written in body coordinates:

- ``tau(q, qd, qdd)``: recursive Newton-Euler (RNEA), ``M qdd + C qd + G`` in O(n);
- ``M(q)``: composite rigid bodies (CRBA), O(n * depth);
- ``G(q) = tau(q, 0, 0)``; ``C qd = tau(q, qd, 0) - G`` with gravity off.

The Christoffel matrix follows from the velocity product ``h(q, qd) = C(q, qd) qd`` alone: the
Christoffel symbols ``c_ijk`` are symmetric in ``i, j``, so ``h`` is the quadratic form of the
symmetric bilinear map ``Γ(x, y)_k = Σ_ij c_ijk x_i y_j``, and ``C(q, qd) v = Γ(qd, v) =
½ (∂h/∂qd) v``. Hence ``C = ½ ∂h/∂qd`` exactly (so ``Mdot - 2C`` is skew), and products
``C v`` need one directional derivative of the RNEA, never the matrix.

Vectors are split into 3-vectors: a motion ``(ω, v)`` (angular velocity, velocity of the
body-frame origin) and a force ``(n, f)`` (moment about the body-frame origin, force), all in
body coordinates. Numeric structure (axes, placements) folds into the expressions; inertial
parameters may be numbers (the true model) or symbols (the controller's nominal model).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .kinematics import Kinematics, RigidParams


@dataclass(frozen=True)
class BodyInertia:
    """Spatial inertia about the body-frame origin, in body axes.

    mass (scalar), h = mass * com (3,), io (3,3) rotational inertia about the origin.
    """

    mass: ca.SX
    h: ca.SX
    io: ca.SX


def _skew(v: ca.SX) -> ca.SX:
    """[v]x (3,3), so that [v]x w = v x w."""
    return ca.vertcat(
        ca.horzcat(0, -v[2], v[1]), ca.horzcat(v[2], 0, -v[0]), ca.horzcat(-v[1], v[0], 0)
    )


def body_inertias(kin: Kinematics, par: RigidParams) -> list[BodyInertia]:
    """Per moving body: (m, m c, I_c + m([c]x)^T [c]x) from the centre-of-mass parameters."""
    out = []
    for k in range(kin.n):
        m = ca.SX(par.mass[k])
        c = ca.vertcat(*[ca.SX(par.com[3 * k + i]) for i in range(3)])
        ixx, ixy, ixz, iyy, iyz, izz = (ca.SX(par.inertia[6 * k + i]) for i in range(6))
        ic = ca.vertcat(ca.horzcat(ixx, ixy, ixz), ca.horzcat(ixy, iyy, iyz), ca.horzcat(ixz, iyz, izz))
        cx = _skew(c)
        # Parallel axis: I_O = I_c - m [c]x [c]x.
        out.append(BodyInertia(m, m * c, ic - m * ca.mtimes(cx, cx)))
    return out


def _axis_rotation(a: np.ndarray, c: ca.SX, s: ca.SX) -> ca.SX:
    """Rotation (3,3) by angle (cos c, sin s) about the constant unit axis a.

    Coordinate axes get the exact sparse matrix: Rodrigues' formula would leave
    c + (1 - c) terms that SX does not fold to 1.
    """
    for i in range(3):
        e = np.zeros(3)
        e[i] = 1.0
        for sign in (1.0, -1.0):
            if np.array_equal(a, sign * e):
                j, k = (i + 1) % 3, (i + 2) % 3
                r = ca.SX.zeros(3, 3)
                r[i, i] = 1
                r[j, j], r[k, k] = c, c
                r[k, j], r[j, k] = sign * s, -sign * s
                return r
    skew = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return c * ca.SX(np.eye(3) - np.outer(a, a)) + s * ca.SX(skew) + ca.SX(np.outer(a, a))


def placements(kin: Kinematics, q: ca.SX) -> list[tuple[ca.SX, ca.SX]]:
    """Per moving body: (R (3,3), t (3,)) with x_parent = R x_body + t."""
    out = []
    for k in range(kin.n):
        r0 = kin.origin[k, :3, :3]
        t0 = kin.origin[k, :3, 3]
        a = kin.axis[k]
        if kin.revolute[k]:
            r = ca.mtimes(ca.SX(r0), _axis_rotation(a, ca.cos(q[k]), ca.sin(q[k])))
            t = ca.SX(t0)
        else:
            r = ca.SX(r0)
            t = ca.SX(t0) + ca.SX(r0 @ a) * q[k]
        out.append((r, t))
    return out


def _zero3() -> ca.SX:
    return ca.SX.zeros(3, 1)


def rnea(
    kin: Kinematics, inertias: list[BodyInertia], armature, q: ca.SX, qd: ca.SX, qdd: ca.SX,
    gravity,
) -> ca.SX:
    """Inverse dynamics tau = M(q) qdd + C(q, qd) qd + G(q) (n,), friction excluded.

    gravity (3,) in the base frame, or None for none. Armature adds armature_k qdd_k.
    Passing zeros (SX.zeros) for qd, qdd or gravity lets SX drop the corresponding terms.
    """
    n = kin.n
    xs = placements(kin, q)
    # Angular velocity ω, angular acceleration α and the classical (not spatial) acceleration
    # a of each body origin, in body coordinates; the linear velocity is never needed.
    w: list[ca.SX] = []
    dw: list[ca.SX] = []
    acc: list[ca.SX] = []
    base_acc = _zero3() if gravity is None else -ca.vertcat(*[gravity[i] for i in range(3)])
    for k in range(n):
        r, t = xs[k]
        e = r.T
        p = kin.parent[k]
        a = ca.SX(kin.axis[k])
        s = a * qd[k]
        if p < 0:
            # The base does not move: gravity enters as an upward acceleration of the base.
            wk, dwk, ak = _zero3(), _zero3(), ca.mtimes(e, base_acc)
        else:
            wp, dwp = w[p], dw[p]
            # The body origin sits at t in the parent frame (t moves with q if prismatic).
            ak = ca.mtimes(e, acc[p] + ca.cross(dwp, t) + ca.cross(wp, ca.cross(wp, t)))
            wk, dwk = ca.mtimes(e, wp), ca.mtimes(e, dwp)
        if kin.revolute[k]:
            wk = wk + s
            dwk = dwk + a * qdd[k] + ca.cross(wk, s)
        else:
            # Sliding along a: relative acceleration a qdd and Coriolis 2 ω x a qd.
            ak = ak + a * qdd[k] + 2 * ca.cross(wk, s)
        w.append(wk)
        dw.append(dwk)
        acc.append(ak)
    nf: list[ca.SX] = []
    ff: list[ca.SX] = []
    for k in range(n):
        ib = inertias[k]
        # Newton-Euler about the body origin o with its classical acceleration a_o
        # (the spatial I a + v x* I v, in fewer operations):
        # f = m a_o + α x h + ω x (ω x h),  n = I_O α + ω x (I_O ω) + h x a_o.
        a_o = acc[k]
        f = ib.mass * a_o + ca.cross(dw[k], ib.h) + ca.cross(w[k], ca.cross(w[k], ib.h))
        n_ = ca.mtimes(ib.io, dw[k]) + ca.cross(w[k], ca.mtimes(ib.io, w[k])) + ca.cross(ib.h, a_o)
        nf.append(n_)
        ff.append(f)
    tau = [ca.SX(0)] * n
    for k in reversed(range(n)):
        a = ca.SX(kin.axis[k])
        tau[k] = ca.dot(a, nf[k] if kin.revolute[k] else ff[k]) + armature[k] * qdd[k]
        p = kin.parent[k]
        if p >= 0:
            r, t = xs[k]
            f_par = ca.mtimes(r, ff[k])
            nf[p] = nf[p] + ca.mtimes(r, nf[k]) + ca.cross(t, f_par)
            ff[p] = ff[p] + f_par
    return ca.vertcat(*tau)


def _transform_inertia(ib: BodyInertia, r: ca.SX, t: ca.SX) -> BodyInertia:
    """The same body's inertia about the parent origin, in parent axes (x_p = R x + t)."""
    hr = ca.mtimes(r, ib.h)
    tx, hx = _skew(t), _skew(hr)
    io = ca.mtimes([r, ib.io, r.T]) - (ca.mtimes(hx, tx) + ca.mtimes(tx, hx)) - ib.mass * ca.mtimes(tx, tx)
    return BodyInertia(ib.mass, hr + ib.mass * t, io)


def crba(kin: Kinematics, inertias: list[BodyInertia], armature, q: ca.SX) -> ca.SX:
    """Mass matrix M(q) (n,n) by composite rigid bodies; armature on the diagonal."""
    n = kin.n
    xs = placements(kin, q)
    comp = list(inertias)
    for k in reversed(range(n)):
        p = kin.parent[k]
        if p >= 0:
            moved = _transform_inertia(comp[k], *xs[k])
            comp[p] = BodyInertia(comp[p].mass + moved.mass, comp[p].h + moved.h, comp[p].io + moved.io)
    m = ca.SX.zeros(n, n)
    for k in range(n):
        a = ca.SX(kin.axis[k])
        ib = comp[k]
        # F = I_c S: revolute S = (a, 0) -> (I_O a, -h x a); prismatic S = (0, a) -> (h x a, m a).
        if kin.revolute[k]:
            nk, fk = ca.mtimes(ib.io, a), -ca.cross(ib.h, a)
        else:
            nk, fk = ca.cross(ib.h, a), ib.mass * a
        m[k, k] = ca.dot(a, nk if kin.revolute[k] else fk) + armature[k]
        j = k
        while kin.parent[j] >= 0:
            r, t = xs[j]
            fk = ca.mtimes(r, fk)
            nk = ca.mtimes(r, nk) + ca.cross(t, fk)
            j = kin.parent[j]
            aj = ca.SX(kin.axis[j])
            m[k, j] = m[j, k] = ca.dot(aj, nk if kin.revolute[j] else fk)
    return m


class Recursive:
    """The rigid-body model of one parameter set, as matrix-free products and matrices.

    Every method takes SX columns of length n and returns SX of the stated shape.
    """

    def __init__(self, kin: Kinematics, par: RigidParams) -> None:
        self.kin = kin
        self.par = par
        self.n = kin.n
        self.inertias = body_inertias(kin, par)
        # SX, not numpy scalars: numpy * SX would build object arrays instead of SX terms.
        self.armature = [ca.SX(par.armature[k]) for k in range(kin.n)]
        self.gravity = [ca.SX(par.gravity[i]) for i in range(3)]

    def _zeros(self) -> ca.SX:
        return ca.SX.zeros(self.n, 1)

    def tau(self, q: ca.SX, qd: ca.SX, qdd: ca.SX) -> ca.SX:
        """M qdd + C qd + G (n,), friction excluded."""
        return rnea(self.kin, self.inertias, self.armature, q, qd, qdd, self.gravity)

    def mass_matrix(self, q: ca.SX) -> ca.SX:
        """M(q) (n,n)."""
        return crba(self.kin, self.inertias, self.armature, q)

    def potential(self, q: ca.SX) -> ca.SX:
        """V(q) = -Σ_k gᵀ (m_k p_k + R_k h_k) (scalar): body origins p_k, orientations R_k."""
        g = ca.vertcat(*self.gravity)
        frames: list[tuple[ca.SX, ca.SX]] = []
        v = ca.SX(0)
        for k, (r, t) in enumerate(placements(self.kin, q)):
            p = self.kin.parent[k]
            if p < 0:
                rk, pk = r, t
            else:
                rp, pp = frames[p]
                rk, pk = ca.mtimes(rp, r), pp + ca.mtimes(rp, t)
            frames.append((rk, pk))
            ib = self.inertias[k]
            v -= ca.dot(g, ib.mass * pk + ca.mtimes(rk, ib.h))
        return v

    def gravity_torque(self, q: ca.SX) -> ca.SX:
        """G(q) = ∂V/∂q (n,), by reverse-mode AD of the potential: cheaper than an RNEA at rest."""
        return ca.gradient(self.potential(q), q)

    def velocity_product(self, q: ca.SX, qd: ca.SX) -> ca.SX:
        """h = C(q, qd) qd (n,)."""
        return rnea(self.kin, self.inertias, self.armature, q, qd, self._zeros(), None)

    def mass_times(self, q: ca.SX, v: ca.SX) -> ca.SX:
        """M(q) v (n,) without forming M."""
        return rnea(self.kin, self.inertias, self.armature, q, self._zeros(), v, None)

    def coriolis_times(self, q: ca.SX, qd: ca.SX, v: ca.SX) -> ca.SX:
        """C(q, qd) v = ½ (∂h/∂qd) v (n,); qd must be symbolic."""
        return 0.5 * ca.jtimes(self.velocity_product(q, qd), qd, v)

    def coriolis_matrix(self, q: ca.SX, qd: ca.SX) -> ca.SX:
        """Christoffel C(q, qd) = ½ ∂h/∂qd (n,n); qd must be symbolic."""
        return 0.5 * ca.jacobian(self.velocity_product(q, qd), qd)
