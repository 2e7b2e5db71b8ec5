"""Euler-Lagrange quantities and their time derivatives (docs/equations.md §1, §2.4)."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TypeVar

import casadi as ca

from .frames import frames_change
from .kinematics import Kinematics, RigidParams, friction, time_derivative
from .recursive import Recursive


@dataclass(frozen=True)
class Dynamics:
    """Symbolic model at (q, qd, qdd); every field an SX of the stated shape.

    M, C, Mdot, Cdot (n,n); G, Fv, Gdot, Fvdot, nle, tau (n,).
    nle = C qd + G + Fv and tau = M qdd + nle: the model's inverse dynamics (0.2.2), friction
    included, so tau is exactly the torque that forward dynamics turns into qdd. Without
    friction in the robot file they are Pinocchio's nonLinearEffects and rnea.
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
    nle: ca.SX
    tau: ca.SX


def dynamics(kin: Kinematics, par: RigidParams, q: ca.SX, qd: ca.SX, qdd: ca.SX) -> Dynamics:
    """M, C, G, nle, tau by the recursions of :mod:`smcgen.model.recursive`; the dots by forward AD.

    qd must be symbolic (C's recursion differentiates along it). par holds numbers (the true
    model): each quantity is built in the URDF's body frames and in chosen ones (frames.py, an
    exact reparametrisation) and the form with fewer operations is kept, so chosen frames never
    cost more than the URDF's.
    """
    chosen = Recursive(kin, par, reframe=True)
    recs = (Recursive(kin, par), chosen) if chosen.reframed else (Recursive(kin, par),)
    a = [q, qd, qdd]
    m, m_dot = _smaller([(r.mass_matrix(q),) for r in recs], a, lambda e: time_derivative(e, q, qd))
    # G in two exact forms per frame set: the potential's gradient and the composite-inertia sum
    # (recursive.composite_gravity: smaller on most arms, Kinova 259 -> 202, xArm7 229 -> 179).
    gs = [(g,) for r in recs for g in (r.gravity_torque(q), r.gravity_composite(q))]
    g, g_dot = _smaller(gs, a, lambda e: time_derivative(e, q, qd))
    c, c_dot = _smaller([_christoffel(r, q, qd, qdd) for r in recs], a)
    # RNEA directly (gravity as a base acceleration): fewer operations than M qdd + C qd + G.
    nle = _smaller([(r.nonlinear_effects(q, qd),) for r in recs], a)[0]
    tau = _smaller([(r.tau(q, qd, qdd),) for r in recs], a)[0]
    fv = friction(kin, par, qd)
    return Dynamics(
        q=q,
        qd=qd,
        qdd=qdd,
        M=m,
        C=c,
        G=g,
        Fv=fv,
        Mdot=m_dot,
        Cdot=c_dot,
        Gdot=g_dot,
        Fvdot=time_derivative(fv, qd, qdd),
        nle=nle + fv,
        tau=tau + fv,
    )


def _smaller(forms: list[tuple[ca.SX, ...]], args: list[ca.SX],
             derive: Callable[[ca.SX], ca.SX] | None = None) -> tuple[ca.SX, ...]:
    """The form (a tuple of SX) with fewer operations in total, the first of equals.

    derive: if given, each form is (e,) and becomes (e, derive(e)), counted together (M with
    Mdot), so that the pick is right for both.
    """
    if derive is not None:
        forms = [(f[0], derive(f[0])) for f in forms]
    counts = [sum(_operations(e, args) for e in f) for f in forms]
    return forms[counts.index(min(counts))]


def _operations(expr: ca.SX, args: list[ca.SX]) -> int:
    """Arithmetic operations of expr after common-subexpression elimination (as emitted)."""
    return function_operations(ca.Function("count", args, [ca.densify(ca.vec(expr))], {"cse": True}))


T = TypeVar("T")


def cheapest_frames(kin: Kinematics, build: Callable[[bool], T],
                    functions: Callable[[T], Iterable[ca.Function | None]]) -> T:
    """build(reframe) in the URDF's body frames and, if chosen frames differ (frames.py), in those;
    the one whose functions have fewer operations in total (the URDF's of equals). For models
    whose parameters are symbols (law, observer, plant): re-expressing them costs operations."""
    forms = (False, True) if frames_change(kin) else (False,)
    built = [build(reframe) for reframe in forms]
    ops = [sum(function_operations(fn) for fn in functions(b) if fn is not None) for b in built]
    return built[ops.index(min(ops))]


def function_operations(fn: ca.Function) -> int:
    """Arithmetic operations of an SX function (inputs, outputs and constants not counted)."""
    skip = (ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST)
    return sum(1 for k in range(fn.n_instructions()) if fn.instruction_id(k) not in skip)


def _depth(parent: tuple[int, ...]) -> int:
    """Joints on the longest path from the base."""
    depth: list[int] = []
    for p in parent:
        depth.append(1 if p < 0 else depth[p] + 1)
    return max(depth, default=0)


def _christoffel(rec: Recursive, q: ca.SX, qd: ca.SX, qdd: ca.SX) -> tuple[ca.SX, ca.SX]:
    """C and Cdot from the smaller of two exact forms of the Christoffel matrix.

    The composite-body recursion, O(n * depth), wins from depth 3 on in every robot measured
    (C + Cdot: 3-joint arm 830 operations against 906, UR5 4,154 against 4,190, TIAGo Pro 67,917
    against 119,034); the Jacobian ½ ∂h/∂qd can win on shallow trees (two-link legs: 56 against
    63), so up to depth 3 both are built and counted, and deeper trees take the recursion
    without building the other (which would cost seconds at 33 joints).
    """
    x, xd = ca.vertcat(q, qd), ca.vertcat(qd, qdd)
    c = rec.coriolis_matrix(q, qd)
    c_dot = time_derivative(c, x, xd)
    if _depth(rec.kin.parent) > 3:
        return c, c_dot
    c_ad = rec.coriolis_jacobian(q, qd)
    c_ad_dot = time_derivative(c_ad, x, xd)
    ops = [_operations(a, [q, qd]) + _operations(b, [q, qd, qdd]) for a, b in ((c, c_dot), (c_ad, c_ad_dot))]
    return (c, c_dot) if ops[0] <= ops[1] else (c_ad, c_ad_dot)
