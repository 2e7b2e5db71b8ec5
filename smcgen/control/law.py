"""Sliding-mode control laws (docs/equations.md §3.1 relative degree 3, §3.2 relative degree 2).

The law is one CasADi function (y, ref, *params) -> (u_raw, s): y the measured signals, ref
the reference (q_d, qd_d, qdd_d, qddd_d), then one input per run-time parameter field of
:mod:`smcgen.control.params`. Saturation and status handling live in the C step.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..actuators import constant_gain, input_gain, third_order_be
from ..description import Robot
from ..model.dynamics import cheapest_frames
from ..model.kinematics import Kinematics, friction
from ..model.recursive import Recursive
from ..actuators import orders
from .params import ParamLayout, layout_of, nominal_actuators, nominal_rigid, relative_degree
from .switching import implicit_rate, sat_or_sign, super_twisting


@dataclass(frozen=True)
class Law:
    # (y (ny,), ref (nref,), [w (n,),] *param fields) -> (u_raw (n,), s (n,)[, w_next (n,)][, pivot_ok (1,)]):
    # w, w_next only when the law has state (super_twisting's integral, `state` = n).
    function: ca.Function
    layout: ParamLayout
    n: int
    ny: int
    nref: int
    relative_degree: int  # the highest of the joints' orders: y is (q, qd, qdd) when 3
    state: int = 0
    orders: tuple[int, ...] = ()  # each joint's surface order (n,): 3 or 2
    # The floors of the M-hat pivots the law divides by (control/pivots.py), () when it divides by
    # none; with floors, a last output pivot_ok (1,), 1 when every pivot was at or above its floor.
    pivot_floors: tuple[float, ...] = ()

    @property
    def pivot_guard(self) -> bool:
        return bool(self.pivot_floors)

    @property
    def in_names(self) -> list[str]:
        """The function's inputs in order: y, ref, (w), then the parameter fields."""
        return _in_names(self.layout, self.state > 0)

    @property
    def out_names(self) -> list[str]:
        return _out_names(self.state > 0, self.pivot_guard)


def _in_names(layout: ParamLayout, stateful: bool) -> list[str]:
    return ["y", "ref", *(["w"] if stateful else []), *(f.name for f in layout.fields)]


def _out_names(stateful: bool, pivot_guard: bool = False) -> list[str]:
    return ["u_raw", "s", *(["w_next"] if stateful else []), *(["pivot_ok"] if pivot_guard else [])]


def median_configuration(robot: Robot) -> np.ndarray:
    """q_med (n,): the median of each joint's range, i.e. its midpoint (a uniform q over the range).

    The 'median' reduced model evaluates M-hat and C-hat there (§3.1, the chapter's "median
    values"): M-hat = M(q_med), C-hat = C(q_med, qd), constant in q.
    """
    # A continuous joint has no range: its median is taken as 0.
    return np.array([0.0 if j.limits.position is None else 0.5 * sum(j.limits.position) for j in robot.joints])


class NominalModel:
    """The controller's model of the robot as matrix-free products (docs/equations.md §3.1).

    Each product takes and returns (n,) SX; the reduced options replace M-hat by a constant
    diagonal or by M-hat(q_med) (so dM-hat/dt = 0), and drop C-hat (and dC-hat/dt) or take it
    at q_med (then dC-hat/dt = C-hat(q_med, qdd), C being linear in qd). Products are built from the
    recursive Newton-Euler algorithm and its directional derivatives, never from matrices, so
    the law stays in the thousands of operations for 6-7 joints.
    """

    def __init__(self, robot: Robot, kin: Kinematics, par, q: ca.SX, qd: ca.SX, qdd: ca.SX,
                 reframe: bool = False) -> None:
        # reframe: the recursions in chosen body frames (model/frames.py), par re-expressed.
        self.rec = Recursive(kin, par, reframe)
        self.kin, self.par = kin, par
        self.q, self.qd, self.qdd = q, qd, qdd
        nom = robot.controller.nominal
        self.m_mode, self.c_mode = nom.M, nom.C
        self.m_full, self.c_full = nom.M == "full", nom.C == "full"
        self.n = kin.n
        self.q_med = ca.SX(median_configuration(robot))
        if nom.M == "constant_diagonal":
            q0 = np.asarray(nom.M_at if nom.M_at is not None else np.zeros(self.n), dtype=float)
            self.m0 = ca.diag(self.rec.mass_matrix(ca.SX(q0)))
        elif nom.M == "median":
            self.m_med = self.rec.mass_matrix(self.q_med)

    def _along(self, product, v: ca.SX, wrt: ca.SX, direction: ca.SX) -> ca.SX:
        """d/dt of product(w) along wrt' = direction, with w = v held fixed."""
        w = ca.SX.sym("w", self.n)
        return ca.substitute(ca.jtimes(product(w), wrt, direction), w, v)

    def m(self, v: ca.SX) -> ca.SX:
        """M-hat v."""
        if self.m_mode == "median":
            return ca.mtimes(self.m_med, v)
        return self.rec.mass_times(self.q, v) if self.m_full else self.m0 * v

    def matrix(self) -> tuple[ca.SX, bool]:
        """(M-hat, diagonal): the diagonal (n,) when M-hat is diagonal (constant_diagonal, or one
        joint), else the (n, n) matrix (by the composite-rigid-body algorithm)."""
        if self.m_mode == "constant_diagonal":
            return self.m0, True
        full = self.m_med if self.m_mode == "median" else self.rec.mass_matrix(self.q)
        if self.n == 1:
            return ca.reshape(full, 1, 1)[0, 0] * ca.SX.ones(1), True
        return full, False

    def m_dot(self, v: ca.SX) -> ca.SX:
        """(dM-hat/dt) v along qd."""
        if not self.m_full:
            return ca.SX.zeros(self.n)
        return self._along(lambda w: self.rec.mass_times(self.q, w), v, self.q, self.qd)

    def c(self, v: ca.SX) -> ca.SX:
        """C-hat(q, qd) v."""
        if self.c_mode == "median":
            return self.rec.coriolis_times(self.q_med, self.qd, v)
        return self.rec.coriolis_times(self.q, self.qd, v) if self.c_full else ca.SX.zeros(self.n)

    def c_dot(self, v: ca.SX) -> ca.SX:
        """(dC-hat/dt) v along (qd, qdd)."""
        if self.c_mode == "median":
            return self.rec.coriolis_times(self.q_med, self.qdd, v)
        if not self.c_full:
            return ca.SX.zeros(self.n)
        x, xd = ca.vertcat(self.q, self.qd), ca.vertcat(self.qd, self.qdd)
        return self._along(lambda w: self.rec.coriolis_times(self.q, self.qd, w), v, x, xd)

    def g(self) -> ca.SX:
        return self.rec.gravity_torque(self.q)

    def g_dot(self) -> ca.SX:
        return ca.jtimes(self.g(), self.q, self.qd)

    def fv(self) -> ca.SX:
        return friction(self.kin, self.par, self.qd)

    def fv_dot(self) -> ca.SX:
        return ca.jtimes(self.fv(), self.qd, self.qdd)

    def torque_rate_term(self, qdd_r: ca.SX, qddd_r: ca.SX, b: ca.SX, e: ca.SX, with_h: bool) -> ca.SX:
        """M-hat qddd_r + C-hat qdd_r + H-hat (n,) (0.3.5), H-hat as in docs/equations.md §2.4.

        With the full nominal model this is one directional derivative of the inverse
        dynamics tau(q, qd, qdd) = M qdd + C qd + G at the measured state: its derivative along
        (qd, w, x) is (∂tau/∂q) qd + 2 C w + M x, and (∂tau/∂q) qd = Mdot qdd + Cdot qd - C qdd
        + Gdot, so the direction (qd, (qdd + qdd_r)/2, qddd_r) gives exactly
        M qddd_r + C qdd_r + Mdot qdd + Cdot qd + Gdot. The rest of H-hat is
        B (tau + Fv) + E qd + Fvdot.
        """
        q, qd, qdd = self.q, self.qd, self.qdd
        if with_h and self.m_full and self.c_full:
            tau = self.rec.tau(q, qd, qdd)
            x, xd = ca.vertcat(q, qd, qdd), ca.vertcat(qd, 0.5 * (qdd + qdd_r), qddd_r)
            return ca.jtimes(tau, x, xd) + self.fv_dot() + b * (tau + self.fv()) + e * qd
        out = self.m(qddd_r) + self.c(qdd_r)
        if with_h:
            out += (
                self.m_dot(qdd) + b * self.m(qdd) + self.c_dot(qd) + b * self.c(qd) + e * qd
                + self.g_dot() + self.fv_dot() + b * self.g() + b * self.fv()
            )
        return out

    def tau_hat(self) -> ca.SX:
        """M-hat qdd + C-hat qd + G-hat + Fv-hat (n,) of the full (scaled) nominal model: the
        torque it reconstructs from the measured state (the hydraulic valve inverse needs it)."""
        return self.rec.tau(self.q, self.qd, self.qdd) + self.fv()

    def torque_term(self, qd_r: ca.SX, qdd_r: ca.SX) -> ca.SX:
        """M-hat qdd_r + C-hat qd_r + G-hat + Fv-hat (n,) (§3.2)."""
        return self.m(qdd_r) + self.c(qd_r) + self.g() + self.fv()


def _command(robot: Robot, f: dict[str, ca.SX], model: NominalModel, rhs: ca.SX) -> ca.SX:
    """i = rhs / (J-hat k-hat_o), per joint (0.3.5), (0.3.13).

    Hydraulic, gain: full: J-hat(q, tau-hat, sgn i) with tau-hat = M-hat qdd + C-hat qd + G-hat
    + Fv-hat, the torque the nominal model reconstructs from the state; sgn i = sgn(rhs) because
    J-hat k-hat_o > 0. gain: constant: J_o k-hat_o, J_o = max J_p sqrt(P_s-hat) over the range.
    Pneumatic: J-hat.
    """
    vals = nominal_actuators(robot, f)
    if robot.controller.nominal.gain == "constant":
        gain = constant_gain(robot, vals)
    else:
        gain = input_gain(robot, vals, model.q, model.tau_hat(), ca.sign(rhs))
    return rhs / gain


def _with_feedback(
    robot: Robot, f: dict[str, ca.SX], model: NominalModel, base: ca.SX, s: ca.SX, w: ca.SX | None
) -> tuple[ca.SX, ca.SX | None]:
    """(base + u_fb (n,), w_next (n,) or None): the feedback -F s + switching of docs/equations.md §3, §6
    added to the law's model term (torque rate for relative degree 3, torque for 2). The implicit
    law's u_fb is already in `base` (see :func:`_implicit_acceleration`)."""
    ctl = robot.controller
    kind, Ts = ctl.switching, float(ctl.sample_time)
    if kind in ("sat", "sign"):
        phi = f["phi"] if kind == "sat" else None
        return base - f["F"] * s - f["K"] * sat_or_sign(s, phi, kind), None
    if kind == "implicit":
        return base, None
    nu, w_next = super_twisting(s, w, f["k1"], f["k2"], Ts, ctl.discretisation)
    return base - f["F"] * s + model.m(nu), w_next


def _implicit_acceleration(robot: Robot, f: dict[str, ca.SX], model: NominalModel, s: ca.SX) -> ca.SX:
    """(s~ - s) / T_s (n,) for the implicit law, else 0: added to the acceleration the model term
    multiplies by M-hat, so that the term carries u_fb = M-hat (s~ - s) / T_s in the same product
    (no separate M-hat product for u_fb)."""
    ctl = robot.controller
    if ctl.switching != "implicit":
        return ca.SX.zeros(model.n)
    m_hat, diagonal = model.matrix()
    return implicit_rate(m_hat, s, f["F"], f["K"], float(ctl.sample_time), ctl.sweeps, diagonal)


def build_law(robot: Robot, kin: Kinematics) -> Law:
    """The law with its nominal model in the URDF's body frames or in chosen ones (model/frames.py:
    the run-time parameters, given in the URDF's frames, are re-expressed inside the law), whichever
    has fewer operations (the URDF's of equals): the same law either way, to round-off."""
    return cheapest_frames(kin, lambda reframe: _build_law(robot, kin, reframe), lambda law: (law.function,))


def _build_law(robot: Robot, kin: Kinematics, reframe: bool) -> Law:
    if len(set(orders(robot))) > 1:
        from .mixed import build_mixed_law  # it builds on this module's NominalModel and Law

        return build_mixed_law(robot, kin, reframe)
    n, rd = kin.n, relative_degree(robot)
    layout = layout_of(robot)
    # One input per parameter field, so the C law reads the params struct member by member.
    f = {fld.name: ca.SX.sym(fld.name, fld.size) for fld in layout.fields}
    ny, nref = rd * n, 4 * n
    y, ref = ca.SX.sym("y", ny), ca.SX.sym("ref", nref)
    stateful = robot.controller.switching == "super_twisting"
    w = ca.SX.sym("w", n) if stateful else None
    q, qd = y[:n], y[n : 2 * n]
    qdd = y[2 * n : 3 * n] if rd == 3 else ca.SX.zeros(n)
    r0, r1, r2, r3 = (ref[k * n : (k + 1) * n] for k in range(4))
    model = NominalModel(robot, kin, nominal_rigid(f), q, qd, qdd, reframe)
    e, ed = q - r0, qd - r1
    if rd == 3:
        edd = qdd - r2
        s = edd + f["lambda1"] * ed + f["lambda2"] * e
        qdd_r = r2 - f["lambda1"] * ed - f["lambda2"] * e
        qddd_r = r3 - f["lambda1"] * edd - f["lambda2"] * ed
        with_h = robot.controller.nominal.H == "full"
        # Diagonals of B-hat, E-hat: constants (pneumatic) or B(q, qd), E(q) (hydraulic, §2.2).
        b, e_diag = third_order_be(robot, nominal_actuators(robot, f), q, qd)
        extra = _implicit_acceleration(robot, f, model, s)
        torque_rate = model.torque_rate_term(qdd_r, qddd_r + extra, b, e_diag, with_h)
        rhs, w_next = _with_feedback(robot, f, model, torque_rate, s, w)
        u = _command(robot, f, model, rhs)
    else:
        s = ed + f["lambda"] * e
        qd_r = r1 - f["lambda"] * e
        qdd_r = r2 - f["lambda"] * ed
        tau = model.torque_term(qd_r, qdd_r + _implicit_acceleration(robot, f, model, s))
        u, w_next = _with_feedback(robot, f, model, tau, s, w)
    ins = [y, ref, *([w] if stateful else []), *(f[fld.name] for fld in layout.fields)]
    outs = [u, s, *([w_next] if stateful else [])]
    fn = ca.Function("law", ins, outs, _in_names(layout, stateful), _out_names(stateful), {"cse": True})
    return Law(fn, layout, n, ny, nref, rd, n if stateful else 0, (rd,) * n)
