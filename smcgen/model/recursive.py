"""Recursive rigid-body algorithms in CasADi SX: small expressions for trees of any size.

A direct Lagrange expansion (Jacobians, then Christoffel sums) is exact but its expressions
grow very fast with the number of joints (docs/equations.md §1: about 348,000 operations for a UR5).
Here the same quantities come from Featherstone's recursions written in body coordinates:

- ``tau(q, qd, qdd)``: recursive Newton-Euler (RNEA), ``M qdd + C qd + G`` in O(n);
- ``M(q)``: composite rigid bodies (CRBA), O(n * depth);
- ``G(q) = tau(q, 0, 0)``; ``C qd = tau(q, qd, 0) - G`` with gravity off;
- ``C(q, qd)``: the Christoffel matrix by a composite-body recursion, O(n * depth) (:func:`coriolis`).

The Christoffel matrix is also ``½ ∂h/∂qd`` of the velocity product ``h(q, qd) = C(q, qd) qd``:
the Christoffel symbols ``c_ijk`` are symmetric in ``i, j``, so ``h`` is the quadratic form of
the symmetric bilinear map ``Γ(x, y)_k = Σ_ij c_ijk x_i y_j``, and ``C(q, qd) v = Γ(qd, v) =
½ (∂h/∂qd) v``. Products ``C v`` therefore need one directional derivative of the RNEA, never the
matrix (the law's matrix-free products); the matrix itself comes from :func:`coriolis`, which
costs fewer operations than the Jacobian (and is checked against it and against Pinocchio).

Vectors are split into 3-vectors: a motion ``(ω, v)`` (angular velocity, velocity of the
body-frame origin) and a force ``(n, f)`` (moment about the body-frame origin, force), all in
body coordinates. Numeric structure (axes, placements) folds into the expressions; inertial
parameters may be numbers (the true model) or symbols (the controller's nominal model).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .frames import choose_frames, reframe_params, snap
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
        r0 = snap(kin.origin[k, :3, :3])
        t0 = kin.origin[k, :3, 3]
        a = kin.axis[k]
        if kin.revolute[k]:
            # A chosen body frame may turn the joint angle by a constant (frames.choose_frames).
            angle = q[k] if kin.offset is None or kin.offset[k] == 0.0 else q[k] + float(kin.offset[k])
            r = ca.mtimes(ca.SX(r0), _axis_rotation(a, ca.cos(angle), ca.sin(angle)))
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


def _sym_similarity(r: ca.SX, s: ca.SX) -> ca.SX:
    """r s rᵀ (3,3) for a symmetric s, computing its 6 distinct entries once."""
    a = ca.mtimes(r, s)
    out = ca.SX.zeros(3, 3)
    for i in range(3):
        for j in range(i, 3):
            out[i, j] = ca.dot(a[i, :].T, r[j, :].T)
            out[j, i] = out[i, j]
    return out


def _transform_inertia(ib: BodyInertia, r: ca.SX, t: ca.SX) -> BodyInertia:
    """The same body's inertia about the parent origin, in parent axes (x_p = R x + t).

    I_p = R I_O Rᵀ - ([h]x[t]x + [t]x[h]x) - m [t]x[t]x with h = R h_body, written entry by
    entry from [a]x[b]x = b aᵀ - (a·b) 1 (symmetric: 6 entries, no 3x3 products).
    """
    hr = ca.mtimes(r, ib.h)
    io = _sym_similarity(r, ib.io)
    ht, tt = ca.dot(hr, t), ca.dot(t, t)
    for i in range(3):
        for j in range(i, 3):
            shift = -(t[i] * hr[j] + hr[i] * t[j]) - ib.mass * t[i] * t[j]
            if i == j:
                shift = shift + 2 * ht + ib.mass * tt
            io[i, j] = io[i, j] + shift
            io[j, i] = io[i, j]
    return BodyInertia(ib.mass, hr + ib.mass * t, io)


def composite_inertias(kin: Kinematics, inertias: list[BodyInertia], xs: list[tuple[ca.SX, ca.SX]]) -> list[BodyInertia]:
    """Per joint k: the inertia of its whole subtree about body k's origin, in body k axes."""
    comp = list(inertias)
    for k in reversed(range(kin.n)):
        p = kin.parent[k]
        if p >= 0:
            moved = _transform_inertia(comp[k], *xs[k])
            comp[p] = BodyInertia(comp[p].mass + moved.mass, comp[p].h + moved.h, comp[p].io + moved.io)
    return comp


def _inertia_times(ib: BodyInertia, w: ca.SX, v: ca.SX) -> tuple[ca.SX, ca.SX]:
    """I (ω, v) = (I_O ω + h x v, m v - h x ω): the force (moment about the origin, force)."""
    return ca.mtimes(ib.io, w) + ca.cross(ib.h, v), ib.mass * v - ca.cross(ib.h, w)


def _subspace(kin: Kinematics, k: int) -> tuple[ca.SX, ca.SX]:
    """The motion subspace S_k (ω, v) in body k coordinates: (a, 0) revolute, (0, a) prismatic."""
    a = ca.SX(kin.axis[k])
    return (a, _zero3()) if kin.revolute[k] else (_zero3(), a)


def _force_to_parent(r: ca.SX, t: ca.SX, n: ca.SX, f: ca.SX) -> tuple[ca.SX, ca.SX]:
    """A force (n about the body origin, f) in body axes -> about the parent origin, parent axes."""
    fp = ca.mtimes(r, f)
    return ca.mtimes(r, n) + ca.cross(t, fp), fp


def _pair(m: tuple[ca.SX, ca.SX], f: tuple[ca.SX, ca.SX]) -> ca.SX:
    """The scalar product of a motion (ω, v) and a force (n, f)."""
    return ca.dot(m[0], f[0]) + ca.dot(m[1], f[1])


def crba(kin: Kinematics, inertias: list[BodyInertia], armature, q: ca.SX) -> ca.SX:
    """Mass matrix M(q) (n,n) by composite rigid bodies; armature on the diagonal."""
    n = kin.n
    xs = placements(kin, q)
    comp = composite_inertias(kin, inertias, xs)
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


def composite_gravity(kin: Kinematics, inertias: list[BodyInertia], gravity: list[ca.SX], q: ca.SX) -> ca.SX:
    """G(q) (n,) from the composite inertias CRBA and the Coriolis recursion build anyway.

    V = -Σ gᵀ (m_j p_j + R_j h_j); turning joint k moves its subtree rigidly, so with g_k the
    gravity in body k axes and H_k, m_k the subtree's first moment about body k's origin and its
    mass (composite_inertias): G_k = -a_k · (H_k x g_k) for a revolute joint, -m_k a_k · g_k for a
    prismatic one. g_k = R_kᵀ g_parent, one rotation per body down the tree.
    """
    xs = placements(kin, q)
    comp = composite_inertias(kin, inertias, xs)
    g_body: list[ca.SX] = []
    out = ca.SX.zeros(kin.n, 1)
    for k in range(kin.n):
        p = kin.parent[k]
        g_body.append(ca.mtimes(xs[k][0].T, ca.vertcat(*gravity) if p < 0 else g_body[p]))
        a = ca.SX(kin.axis[k])
        if kin.revolute[k]:
            out[k] = -ca.dot(a, ca.cross(comp[k].h, g_body[k]))
        else:
            out[k] = -comp[k].mass * ca.dot(a, g_body[k])
    return out


def body_velocities(kin: Kinematics, xs: list[tuple[ca.SX, ca.SX]], qd: ca.SX) -> list[tuple[ca.SX, ca.SX]]:
    """Per body: its velocity (ω, v) in body coordinates, v that of the body-frame origin."""
    out: list[tuple[ca.SX, ca.SX]] = []
    for k in range(kin.n):
        r, t = xs[k]
        p = kin.parent[k]
        w, v = (_zero3(), _zero3()) if p < 0 else (ca.mtimes(r.T, out[p][0]), ca.mtimes(r.T, out[p][1] + ca.cross(out[p][0], t)))
        s_w, s_v = _subspace(kin, k)
        out.append((w + s_w * qd[k], v + s_v * qd[k]))
    return out


def coriolis(kin: Kinematics, inertias: list[BodyInertia], q: ca.SX, qd: ca.SX) -> ca.SX:
    """The Christoffel matrix C(q, qd) (n,n) in O(n * depth) operations; qd must be symbolic.

    C = Σ_k J_kᵀ (I_k J̇_k + B_k J_k) with the body Coriolis matrix of Echeandia and Wensing,
    B(I, v) = ½ ((v x*) I - I (v x) + (I v) x̄*), which makes C exactly the Christoffel matrix
    (the factorisation Pinocchio's computeCoriolisMatrix uses). Entries vanish unless one joint
    is an ancestor of the other; for b an ancestor of a (or a itself), with composite subtree
    inertia Ic_a, composite momentum p_a = Σ I_k v_k, Ṡ = v x S and F1 = Ic S (the CRBA column):

        C_ab = Ṡ_b · F1_a + S_b · F2_a,   C_ba = S_b · F3_a,
        F3 = ½ (Ḟ1 + Ic Ṡ + S x* p),      F2 = Ḟ1 - F3,

    because Bc S = ½ (İc S + S x* p) and Bcᵀ S = ½ (İc S - S x* p). Ḟ1, the derivative of F1
    along the motion, is d/dt of its body coordinates (forward AD along qd) plus v x* F1. The
    three forces are carried from a to each ancestor b with the force transform, as in CRBA.
    """
    n = kin.n
    xs = placements(kin, q)
    vel = body_velocities(kin, xs, qd)
    comp = composite_inertias(kin, inertias, xs)
    mom = [_inertia_times(inertias[k], *vel[k]) for k in range(n)]
    for k in reversed(range(n)):
        p = kin.parent[k]
        if p >= 0:
            pn, pf = _force_to_parent(*xs[k], *mom[k])
            mom[p] = (mom[p][0] + pn, mom[p][1] + pf)
    sub = [_subspace(kin, k) for k in range(n)]
    sdot = [(ca.cross(w, s_w), ca.cross(w, s_v) + ca.cross(v, s_w)) for (w, v), (s_w, s_v) in zip(vel, sub)]
    f1 = [_inertia_times(comp[k], *sub[k]) for k in range(n)]
    # Body coordinates of F1 change only through q: one forward sweep along qd gives them all.
    d1 = ca.jtimes(ca.vertcat(*[ca.vertcat(*f) for f in f1]), q, qd)
    c = ca.SX.zeros(n, n)
    for a in range(n):
        (w, v), (n1, f1a), (s_w, s_v), (p_n, p_f) = vel[a], f1[a], sub[a], mom[a]
        fd = (d1[6 * a : 6 * a + 3] + ca.cross(w, n1) + ca.cross(v, f1a), d1[6 * a + 3 : 6 * a + 6] + ca.cross(w, f1a))
        isd = _inertia_times(comp[a], *sdot[a])
        sxp = (ca.cross(s_w, p_n) + ca.cross(s_v, p_f), ca.cross(s_w, p_f))
        f3 = (0.5 * (fd[0] + isd[0] + sxp[0]), 0.5 * (fd[1] + isd[1] + sxp[1]))
        f2 = (fd[0] - f3[0], fd[1] - f3[1])
        c[a, a] = _pair(sub[a], f3)
        fa, b = f1[a], a
        while kin.parent[b] >= 0:
            r, t = xs[b]
            fa, f2, f3 = _force_to_parent(r, t, *fa), _force_to_parent(r, t, *f2), _force_to_parent(r, t, *f3)
            b = kin.parent[b]
            c[b, a] = _pair(sub[b], f3)
            c[a, b] = _pair(sdot[b], fa) + _pair(sub[b], f2)
    return c


class Recursive:
    """The rigid-body model of one parameter set, as matrix-free products and matrices.

    Every method takes SX columns of length n and returns SX of the stated shape.
    """

    def __init__(self, kin: Kinematics, par: RigidParams, reframe: bool = False) -> None:
        self.reframed = False  # whether chosen frames differ from the URDF's
        if reframe:
            # Sparser placements in chosen body frames; the parameters follow (frames.py).
            frames = choose_frames(kin, par)
            kin, par, self.reframed = frames.kin, reframe_params(par, frames), frames.changed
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

    def nonlinear_effects(self, q: ca.SX, qd: ca.SX) -> ca.SX:
        """C qd + G (n,), friction excluded: one RNEA at zero acceleration (cheaper than h + G)."""
        return rnea(self.kin, self.inertias, self.armature, q, qd, self._zeros(), self.gravity)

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

    def gravity_composite(self, q: ca.SX) -> ca.SX:
        """The same G(q) (n,) from the subtrees' composite inertias: fewer operations on most arms, and
        beside M and C it shares their placements and composite inertias."""
        return composite_gravity(self.kin, self.inertias, self.gravity, q)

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
        """Christoffel C(q, qd) (n,n) by the composite-body recursion; qd must be symbolic."""
        return coriolis(self.kin, self.inertias, q, qd)

    def coriolis_jacobian(self, q: ca.SX, qd: ca.SX) -> ca.SX:
        """The same matrix as ½ ∂h/∂qd (n,n): fewer operations for trees of depth 2 (planar legs)."""
        return 0.5 * ca.jacobian(self.velocity_product(q, qd), qd)
