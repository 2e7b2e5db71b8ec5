"""Sliding-mode control laws (equations.md §3.1 relative degree 3, §3.2 relative degree 2).

The law is one CasADi function (y, ref, *params) -> (u_raw, s): y the measured signals, ref
the reference (q_d, qd_d, qdd_d, qddd_d), then one input per run-time parameter field of
:mod:`smcgen.control.params`. Saturation and status handling live in the C step.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..description import Robot
from ..model.dynamics import dynamics, third_order_h
from ..model.rigid import Kinematics
from .params import ParamLayout, layout_of, nominal_rigid, relative_degree


@dataclass(frozen=True)
class Law:
    function: ca.Function  # (y (ny,), ref (nref,), *param fields) -> (u_raw (n,), s (n,))
    layout: ParamLayout
    n: int
    ny: int
    nref: int
    relative_degree: int


def switch(s: ca.SX, phi: ca.SX, kind: str) -> ca.SX:
    """sat(s/phi) (0.2.15) or sgn(s), element-wise."""
    if kind == "sign":
        return ca.sign(s)
    return ca.fmin(ca.fmax(s / phi, -1), 1)


def _nominal_terms(robot: Robot, dyn, q: ca.SX, nom=None) -> dict[str, ca.SX]:
    """M-hat, C-hat and their time derivatives after the reduced-model options (§3.1).

    nom: the options (a Nominal); default the controller's (the observer passes its own).
    """
    nom = nom or robot.controller.nominal
    n = q.shape[0]
    out = {"M": dyn.M, "Mdot": dyn.Mdot, "C": dyn.C, "Cdot": dyn.Cdot}
    if nom.M == "constant_diagonal":
        q0 = np.asarray(nom.M_at if nom.M_at is not None else np.zeros(n), dtype=float)
        m0 = ca.substitute(dyn.M, q, ca.DM(q0))
        out["M"], out["Mdot"] = ca.diag(ca.diag(m0)), ca.SX.zeros(n, n)
    if nom.C == "zero":
        out["C"], out["Cdot"] = ca.SX.zeros(n, n), ca.SX.zeros(n, n)
    return out


def build_law(robot: Robot, kin: Kinematics) -> Law:
    n, rd = kin.n, relative_degree(robot)
    layout = layout_of(robot)
    # One input per parameter field, so the C law reads the params struct member by member.
    f = {fld.name: ca.SX.sym(fld.name, fld.size) for fld in layout.fields}
    ny, nref = rd * n, 4 * n
    y, ref = ca.SX.sym("y", ny), ca.SX.sym("ref", nref)
    q, qd = y[:n], y[n : 2 * n]
    qdd = y[2 * n : 3 * n] if rd == 3 else ca.SX.zeros(n)
    r0, r1, r2, r3 = (ref[k * n : (k + 1) * n] for k in range(4))
    dyn = dynamics(kin, nominal_rigid(f), q, qd, qdd)
    nom = _nominal_terms(robot, dyn, q)
    e, ed = q - r0, qd - r1
    sw_kind = robot.controller.switching
    if rd == 3:
        edd = qdd - r2
        s = edd + f["lambda1"] * ed + f["lambda2"] * e
        qdd_r = r2 - f["lambda1"] * ed - f["lambda2"] * e
        qddd_r = r3 - f["lambda1"] * edd - f["lambda2"] * ed
        h = ca.SX.zeros(n)
        if robot.controller.nominal.H == "full":
            h = third_order_h(
                nom["M"], nom["C"], dyn.G, dyn.Fv, nom["Mdot"], nom["Cdot"], dyn.Gdot, dyn.Fvdot,
                qd, qdd, f["B"], f["E"],
            )
        torque_rate = ca.mtimes(nom["M"], qddd_r) + ca.mtimes(nom["C"], qdd_r) + h
        u = (torque_rate - f["F"] * s - f["K"] * switch(s, f["phi"], sw_kind)) / f["J"]
    else:
        s = ed + f["lambda"] * e
        qd_r = r1 - f["lambda"] * e
        qdd_r = r2 - f["lambda"] * ed
        tau = ca.mtimes(nom["M"], qdd_r) + ca.mtimes(nom["C"], qd_r) + dyn.G + dyn.Fv
        u = tau - f["F"] * s - f["K"] * switch(s, f["phi"], sw_kind)
    names = [fld.name for fld in layout.fields]
    fn = ca.Function(
        "law", [y, ref, *(f[k] for k in names)], [u, s], ["y", "ref", *names], ["u_raw", "s"], {"cse": True}
    )
    return Law(fn, layout, n, ny, nref, rd)
