"""Body frames chosen for sparse placements: an exact reparametrisation of the model (DH-like).

A body's coordinate frame can be any frame fixed to it. With x_parent = R0 Rot(a, q) x + t0 for
joint k, new body coordinates x = Q x' + d (Q a constant rotation, d a constant along the joint
axis a) give a joint of the same form:

    R0' = Q_pᵀ R0 Q,   a' = Qᵀ a,   t0' = Q_pᵀ (R0 d + t0 - d_p),

(Q_p, d_p) the parent's choice (the base keeps its frame: gravity is given in it). With a' = e_z
and the parent's x axis along the common normal of the two joint axes, R0' is a twist Rx(α)
times a rotation about e_z, which a revolute joint takes as an angle offset θ (one addition:
Rot(a', q + θ)); that is the modified Denavit-Hartenberg form, reached here without rounding
anything, so URDFs that write their right angles rounded (xArm7 1.5708, Kinova 1.57079632679)
lose the dense 3x3 rotations of their rpy compositions while the model stays theirs to round-off.

Which frame each body takes is chosen by dynamic programming over the tree from a few candidates
(the URDF frame itself first, so a robot whose placements are already signed permutations keeps
them): the cost of a joint is the number of non-trivial entries of its placement. Joint-space
quantities (M, C, G, τ) do not depend on the frames; the inertial parameters are re-expressed per
body (:func:`reframe_params`: m unchanged, com' = Qᵀ (com - d), I' = Qᵀ I Q).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from .kinematics import Kinematics, RigidParams

# Two axes closer than this (sine of their angle) have no well-conditioned common normal: the
# parallel-axis candidate (x towards the other axis) is used instead.
_PARALLEL = 1e-3
_ROUND = 1e-14  # only round-off is removed (see snap)
# Turns about a joint's own axis closer than this to a quarter turn stay in the placement (no angle
# offset): the UR arms' 1.57079632679 (4.9e-12 off) taken as offsets saved 26 of 246 operations
# in M but measured slower every time (M 107 -> 114 ns, with the sincos kernel 70 -> 83 ns, the
# pneumatic step 561 -> 588 ns), so exactly what it buys is not worth it there.
_TINY_OFFSET = 1e-9
Frame = tuple[np.ndarray, np.ndarray]  # (Q (3,3), d (3,)): x_urdf = Q x' + d


@dataclass(frozen=True)
class Frames:
    """A Kinematics in chosen body frames, and the frames: x_urdf = rotation[k] x' + shift[k].

    kin: the same joints (offsets set); rotation (n, 3, 3); shift (n, 3) along each joint axis.
    """

    kin: Kinematics
    rotation: np.ndarray
    shift: np.ndarray

    @property
    def changed(self) -> bool:
        """Whether any body took another frame or joint an angle offset (else nothing to build)."""
        same = np.array_equal(self.rotation, np.broadcast_to(np.eye(3), self.rotation.shape))
        return not same or bool(self.shift.any()) or bool(np.any(self.kin.offset))


def snap(r: np.ndarray) -> np.ndarray:
    """Entries within round-off (1e-14) of 0 or ±1 made exact (arrays of any shape).

    URDF angles such as rpy = π/2 give cos = 6.1e-17 instead of 0: a dense rotation where an
    exact one is a signed permutation, which costs every product that goes through it. Only
    round-off is removed: an angle written with 12 digits (1.57079632679, cos = 4.9e-12) is a
    rotation of its own and stays as written, so the model is the URDF's to 1e-14.
    """
    out = np.where(np.abs(r) < _ROUND, 0.0, r)
    return np.where(np.abs(np.abs(out) - 1.0) < _ROUND, np.sign(out), out)


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation (3,3) about a unit axis (Rodrigues)."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _frame(z: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Orthonormal Q (3,3) with third column z and first column x made orthogonal to z."""
    x = _unit(x - np.dot(x, z) * z)
    return np.column_stack([x, np.cross(z, x), z])


def _candidates(kin: Kinematics, k: int, children: list[int]) -> list[Frame]:
    """Frames (Q (3,3), d (3,)) body k may take: the URDF frame first, then z along its axis
    with x along the common normal to each child's axis (origin at its foot, or unmoved)."""
    a = kin.axis[k]
    out = [(np.eye(3), np.zeros(3))]
    for c in children:
        b, t = kin.origin[c, :3, :3] @ kin.axis[c], kin.origin[c, :3, 3]
        n = np.cross(a, b)
        if np.linalg.norm(n) > _PARALLEL:
            cb = float(np.dot(a, b))
            foot = (np.dot(a, t) - cb * np.dot(b, t)) / (1.0 - cb * cb)
            # Nearly parallel axes meet far away: a large shift would cost round-off.
            foot = foot if abs(foot) <= 10.0 * np.linalg.norm(t) else 0.0
            x = n
        else:  # parallel axes: x towards the child's axis, origin level with the child's
            foot = float(np.dot(a, t))
            x = t - foot * a
        if np.linalg.norm(x - np.dot(x, a) * a) < 1e-9:
            continue  # the axes coincide: no direction to align with
        q = _frame(a, x)
        out += [(q, foot * a), (q, np.zeros(3))]
    # Any frame with z along the axis (x from the URDF's): for leaves and prismatic joints.
    e = np.eye(3)
    x = e[int(np.argmin(np.abs(a)))]
    out.append((_frame(a, x), np.zeros(3)))
    return out


def _joint(kin: Kinematics, k: int, parent: Frame, own: Frame) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Joint k's (R0' (3,3), a' (3,), t0' (3,), θ) in the given parent's and own frames; the
    offset θ (revolute joints with a coordinate axis) is taken when it makes R0' cheaper."""
    (qp, dp), (qk, dk) = parent, own
    r0, t0 = kin.origin[k, :3, :3], kin.origin[k, :3, 3]
    r = snap(qp.T @ r0 @ qk)
    a = snap(qk.T @ kin.axis[k])
    t = snap(qp.T @ (r0 @ dk + t0 - dp))
    best = (r, a, t, 0.0)
    i = int(np.argmax(np.abs(a)))
    if kin.revolute[k] and abs(a[i]) == 1.0:
        j, m = (i + 1) % 3, (i + 2) % 3
        # R0' = R'' Rot(e_i, φ) with R''[i, j] = 0: row i of R0' is (sα sin φ, sα cos φ) in (j, m).
        phi = float(np.arctan2(r[i, j], r[i, m])) * a[i]
        # Quarter turns are signed permutations that R'' takes for free; a small offset keeps
        # |q + θ| as small as |q|, where libm's sin and cos are fastest.
        phi -= round(phi / (np.pi / 2)) * (np.pi / 2)
        if abs(phi) > _TINY_OFFSET:
            r2 = snap(r @ _rot(a, -phi))
            if _cost(r2, a, t, True) < _cost(r, a, t, False):
                best = (r2, a, t, phi)
    return best


def _cost(r: np.ndarray, a: np.ndarray, t: np.ndarray, offset: bool) -> float:
    """Entries a placement costs in every product: 2 per non-trivial, 1 per ±1 of the rotation
    (twice in the columns the joint rotation mixes), 3 per translation entry, more for an axis
    off the coordinate axes, 1 for an angle offset."""

    def entries(m: np.ndarray) -> float:
        nz = m != 0.0
        return float(2 * np.count_nonzero(nz & (np.abs(m) != 1.0)) + np.count_nonzero(np.abs(m) == 1.0))

    axis_cost = 0.0 if np.count_nonzero(a) == 1 else 6.0 + entries(a)
    # The columns of R0' that the joint rotation mixes (those orthogonal to a coordinate axis)
    # become products with cos and sin: count them twice.
    mixed = r[:, np.abs(a) != 1.0] if np.count_nonzero(a) == 1 else r
    return entries(r) + entries(mixed) + axis_cost + 3.0 * np.count_nonzero(t) + (1.0 if offset else 0.0)


def _body_cost(q: np.ndarray, d: np.ndarray, com: np.ndarray, inertia: np.ndarray) -> float:
    """What numeric inertial parameters cost in frame (Q, d): per com entry 3 (h = m c enters
    cross products), per off-diagonal inertia entry 2 (I ω, I α); the diagonal is always there."""
    c = snap(q.T @ (com - d))
    i = snap(q.T @ inertia @ q)
    return 3.0 * np.count_nonzero(c) + 2.0 * np.count_nonzero(i[np.triu_indices(3, 1)])


def _transform_cost(q: np.ndarray, d: np.ndarray) -> float:
    """Operations com' = Qᵀ (com - d) and I' = Qᵀ I Q take with symbolic parameters, roughly:
    a signed permutation only relabels; each non-trivial entry of Q costs in both products."""
    return 8.0 * np.count_nonzero((q != 0.0) & (np.abs(q) != 1.0)) + float(np.count_nonzero(d))


def _inertia_rows(par: RigidParams, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Body k's com (3,) and inertia (3,3) from numeric parameters."""
    ixx, ixy, ixz, iyy, iyz, izz = (float(par.inertia[6 * k + i]) for i in range(6))
    com = np.array([float(par.com[3 * k + i]) for i in range(3)])
    return com, np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def choose_frames(kin: Kinematics, par: RigidParams | None = None) -> Frames:
    """The cheapest body frames by dynamic programming over the tree (ties keep URDF frames).

    par: numeric parameters, whose sparsity in each candidate frame then counts too (a UR5's
    diagonal inertias stay diagonal); symbolic ones, whose re-expression then counts; None
    counts the placements only.
    """
    n = kin.n
    children: list[list[int]] = [[] for _ in range(n)]
    for k, p in enumerate(kin.parent):
        if p >= k:
            raise ValueError("joints must come after their parents")
        if p >= 0:
            children[p].append(k)
    cands = [_candidates(kin, k, children[k]) for k in range(n)]
    own_cost = [[0.0] * len(c) for c in cands]
    if par is not None and isinstance(par.com, np.ndarray) and isinstance(par.inertia, np.ndarray):
        for k in range(n):
            com, inertia = _inertia_rows(par, k)
            own_cost[k] = [_body_cost(q, d, com, inertia) for q, d in cands[k]]
    elif par is not None:  # symbols: re-expressing them costs operations at every call
        own_cost = [[_transform_cost(q, d) for q, d in c] for c in cands]
    base = (np.eye(3), np.zeros(3))
    # sub[k][i]: cost of body k's subtree below it, body k taking candidate i.
    sub: list[list[float]] = [[] for _ in range(n)]
    pick: list[list[list[int]]] = [[] for _ in range(n)]  # per candidate: each child's choice

    def best_child(c: int, parent: Frame) -> tuple[float, int]:
        costs = []
        for i, own in enumerate(cands[c]):
            r, a, t, th = _joint(kin, c, parent, own)
            costs.append(_cost(r, a, t, th != 0.0) + own_cost[c][i] + sub[c][i])
        i = int(np.argmin(costs))  # the first of equals: URDF frame preferred
        return costs[i], i

    for k in reversed(range(n)):
        for cand in cands[k]:
            picks = [best_child(c, cand) for c in children[k]]
            sub[k].append(sum(p[0] for p in picks))
            pick[k].append([p[1] for p in picks])
    choice = [0] * n
    for k in range(n):
        if kin.parent[k] < 0:
            choice[k] = best_child(k, base)[1]
        for c, i in zip(children[k], pick[k][choice[k]]):
            choice[c] = i
    frames = [cands[k][choice[k]] for k in range(n)]
    origin = np.zeros((n, 4, 4))
    axis = np.zeros((n, 3))
    offset = np.zeros(n)
    for k in range(n):
        p = kin.parent[k]
        r, a, t, th = _joint(kin, k, base if p < 0 else frames[p], frames[k])
        origin[k, :3, :3], origin[k, :3, 3], origin[k, 3, 3] = r, t, 1.0
        axis[k], offset[k] = a, th
    new = replace(kin, axis=axis, origin=origin, offset=offset)
    return Frames(new, np.array([f[0] for f in frames]), np.array([f[1] for f in frames]))


def frames_change(kin: Kinematics) -> bool:
    """Whether chosen frames for symbolic parameters (law, observer, plant) differ from the
    URDF's: callers skip building the second form if not."""
    n = kin.n
    sym = RigidParams(*(ca.SX.sym(name, size) for name, size in
                        (("m", n), ("c", 3 * n), ("i", 6 * n), ("v", n), ("f", n), ("a", n), ("g", 3))))
    return choose_frames(kin, sym).changed


def reframe_params(par: RigidParams, frames: Frames) -> RigidParams:
    """The same bodies' com (3n,) and inertia (6n,) in the chosen frames: com' = Qᵀ (com - d),
    I' = Qᵀ I Q; numbers stay numbers (no operations), symbols become expressions."""
    numeric = isinstance(par.com, np.ndarray) and isinstance(par.inertia, np.ndarray)
    com, inertia = [], []
    for k in range(frames.kin.n):
        q, d = frames.rotation[k], frames.shift[k]
        c = [par.com[3 * k + i] for i in range(3)]
        ixx, ixy, ixz, iyy, iyz, izz = (par.inertia[6 * k + i] for i in range(6))
        rows = [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]
        if numeric:
            c2 = q.T @ (np.array(c) - d)
            i2 = q.T @ np.array(rows) @ q
        else:
            c2 = ca.mtimes(ca.SX(q.T), ca.vertcat(*c) - ca.SX(d))
            i2 = ca.mtimes([ca.SX(q.T), ca.blockcat(rows), ca.SX(q)])
        com += [c2[i] for i in range(3)]
        inertia += [i2[0, 0], i2[0, 1], i2[0, 2], i2[1, 1], i2[1, 2], i2[2, 2]]
    if numeric:
        return replace(par, com=np.array(com, dtype=float), inertia=np.array(inertia, dtype=float))
    return replace(par, com=ca.vertcat(*com), inertia=ca.vertcat(*inertia))
