"""The sliding-mode law of a robot whose joints' orders mix (docs/mixed.md).

Third-order joints P (pneumatic, hydraulic: docs/equations.md §3.1) and second-order joints T
(direct torque, §3.2) in one law: each row keeps its order's law, the torque rows at the
fluid-power torques held at the sample, the rate rows with the torque joints' reference jerk.
The same CasADi function signature as :mod:`smcgen.control.law` (y = (q, qd, qdd), ref = 4n).
"""

from __future__ import annotations

import casadi as ca

from ..actuators import constant_gain, input_gain, orders, third_order_be
from ..description import Robot
from ..model.kinematics import Kinematics
from .pivots import GuardedSolve, guarded_solve
from .law import Law, NominalModel, _in_names, _out_names
from .params import layout_of, nominal_actuators, nominal_rigid, order_joints
from .switching import implicit_rate, sat_or_sign, super_twisting


def build_mixed_law(robot: Robot, kin: Kinematics, reframe: bool) -> Law:
    """The law of a robot whose joints' orders mix (docs/mixed.md): third-order joints P (fluid
    power, s = ë + Λ1 ė + Λ2 e, §3.1) and second-order joints T (direct torque, s = ė + Λ e, §3.2).

    Torque rows: u_T = [M̂ z + Ĉ q̇ + Ĝ + F̂_v]_T + u_fb,T with z_T = q̈_r,T and z_P the P
    accelerations that go with it at the P torques the actuators hold now,
    z_P = q̈_P - M̂_PP⁻¹ M̂_PT (z_T - q̈_T); the loop is then S ṡ_T = u_fb,T + δ_T with the Schur
    complement S = M_TT - M_TP M_PP⁻¹ M_PT = ((M⁻¹)_TT)⁻¹, whatever the P joints do.
    Rate rows: ĝ u_P = [M̂ c + Ĉ d + Ĥ]_P + u_fb,P with c_P = q⃛_r,P, d_P = q̈_r,P, and on the
    T joints d_T = q̈_T and c_T = q⃛_d - Λ ë (the derivative of q̈_r,T); the loop is then
    M_PP ṡ_P + C_PP s_P = u_fb,P + δ_P - M_PT s̈_T, which the torque rows drive to zero: a cascade.
    The implicit and super-twisting terms enter as accelerations (in z_T, c_P), so they are
    multiplied by S and M̂_PP, the masses of the two loops.
    """
    n = kin.n
    layout = layout_of(robot)
    f = {fld.name: ca.SX.sym(fld.name, fld.size) for fld in layout.fields}
    ny, nref = 3 * n, 4 * n
    y, ref = ca.SX.sym("y", ny), ca.SX.sym("ref", nref)
    ctl = robot.controller
    stateful = ctl.switching == "super_twisting"
    w = ca.SX.sym("w", n) if stateful else None
    q, qd, qdd = y[:n], y[n : 2 * n], y[2 * n :]
    r0, r1, r2, r3 = (ref[k * n : (k + 1) * n] for k in range(4))
    model = NominalModel(robot, kin, nominal_rigid(f), q, qd, qdd, reframe)
    e, ed, edd = q - r0, qd - r1, qdd - r2
    P, T = order_joints(robot, 3), order_joints(robot, 2)
    lam1, lam2, lam = _scatter(f["lambda1"], P, n), _scatter(f["lambda2"], P, n), _scatter(f["lambda"], T, n)
    s = ca.vertcat(*[edd[k] + lam1[k] * ed[k] + lam2[k] * e[k] if k in P else ed[k] + lam[k] * e[k]
                     for k in range(n)])
    # Accelerations the switching terms add per loop (implicit: (s~ - s)/T_s; super-twisting: nu).
    m_hat, diagonal = model.matrix()
    # A full M-hat_PP is solved with its pivots checked against floors, L against bounds (control/pivots.py).
    solve = None if diagonal else guarded_solve(robot, layout, q, f, m_hat[list(P), list(P)])
    blocks = _loop_masses(m_hat, solve, P, T)
    w_next = None
    if ctl.switching == "implicit":
        extra = ca.SX.zeros(n)
        for idx, (mass, diag) in zip((P, T), blocks):
            sub = implicit_rate(mass, s[list(idx)], f["F"][list(idx)], f["K"][list(idx)], float(ctl.sample_time),
                                ctl.sweeps, diag)
            for i, k in enumerate(idx):
                extra[k] = sub[i]
    elif stateful:
        extra, w_next = super_twisting(s, w, f["k1"], f["k2"], float(ctl.sample_time), ctl.discretisation)
    else:
        extra = ca.SX.zeros(n)
    # Torque rows: z_T = qdd_r,T (+ extra_T); z_P from the P rows' balance at the P torques held.
    z_t = ca.vertcat(*[r2[k] - lam[k] * ed[k] + extra[k] for k in T])
    if diagonal:
        z_p = qdd[list(P)]
    else:
        dz = z_t - qdd[list(T)]
        assert solve is not None
        z_p = qdd[list(P)] - solve(ca.mtimes(m_hat[list(P), list(T)], dz))
    z = _merge(z_p, P, z_t, T, n)
    torque = model.torque_term(qd, z)
    # Rate rows: qdd_r on P (d), the measured qdd on T; qddd_r (+ extra) on P, dq_r,T/dt on T (c).
    d = ca.vertcat(*[r2[k] - lam1[k] * ed[k] - lam2[k] * e[k] if k in P else qdd[k] for k in range(n)])
    c = ca.vertcat(*[r3[k] - lam1[k] * edd[k] - lam2[k] * ed[k] + extra[k] if k in P else r3[k] - lam[k] * edd[k]
                     for k in range(n)])
    with_h = ctl.nominal.H == "full"
    b, e_diag = third_order_be(robot, nominal_actuators(robot, f), q, qd)  # 0 on the torque joints
    rate = model.torque_rate_term(d, c, b, e_diag, with_h)
    base = ca.vertcat(*[rate[k] if k in P else torque[k] for k in range(n)])
    if ctl.switching in ("sat", "sign"):
        phi = f["phi"] if ctl.switching == "sat" else None
        rhs = base - f["F"] * s - f["K"] * sat_or_sign(s, phi, ctl.switching)
    elif stateful:
        rhs = base - f["F"] * s
    else:
        rhs = base
    u = _command_mixed(robot, f, model, rhs, P)
    ins = [y, ref, *([w] if stateful else []), *(f[fld.name] for fld in layout.fields)]
    outs = [u, s, *([w_next] if stateful else []), *([solve.ok] if solve is not None else [])]
    fn = ca.Function("law", ins, outs, _in_names(layout, stateful), _out_names(stateful, solve is not None),
                     {"cse": True})
    return Law(fn, layout, n, ny, nref, 3, n if stateful else 0, orders(robot), solve.floors if solve else ())


def _scatter(v: ca.SX, idx: tuple[int, ...], n: int) -> list[ca.SX]:
    """(n,) entries: v (len(idx),) at the joints idx, 0 elsewhere (never read there)."""
    out = [ca.SX(0)] * n
    for i, k in enumerate(idx):
        out[k] = v[i]
    return out


def _merge(a: ca.SX, ia: tuple[int, ...], b: ca.SX, ib: tuple[int, ...], n: int) -> ca.SX:
    """(n,) from a at the joints ia and b at the joints ib."""
    out = [ca.SX(0)] * n
    for v, idx in ((a, ia), (b, ib)):
        for i, k in enumerate(idx):
            out[k] = v[i]
    return ca.vertcat(*out)


def _loop_masses(m_hat: ca.SX, solve: GuardedSolve | None, P: tuple[int, ...],
                 T: tuple[int, ...]) -> list[tuple[ca.SX, bool]]:
    """The masses of the mixed law's two surface loops, each as (matrix or diagonal, diagonal):
    M̂_PP of the rate rows and the Schur complement M̂_TT - M̂_TP M̂_PP⁻¹ M̂_PT of the torque rows
    (docs/mixed.md); a diagonal M̂ (solve None) gives the diagonals, a 1x1 block its one entry.
    solve: M̂_PP's guarded solve."""
    if solve is None:
        return [(m_hat[list(P)], True), (m_hat[list(T)], True)]
    p, t = list(P), list(T)
    m_pp, m_pt, m_tt = m_hat[p, p], m_hat[p, t], m_hat[t, t]
    cols = [solve(m_pt[:, j]) for j in range(len(t))]
    schur = m_tt - ca.mtimes(m_pt.T, ca.horzcat(*cols))
    out = []
    for mass in (m_pp, schur):
        if mass.shape[0] == 1:
            out.append((mass[0, 0] * ca.SX.ones(1), True))
        else:
            out.append((mass, False))
    return out


def _command_mixed(robot: Robot, f: dict[str, ca.SX], model: NominalModel, rhs: ca.SX, P: tuple[int, ...]) -> ca.SX:
    """u (n,): the third-order rows divided by their input gain (as :func:`_command`), the torque
    rows as they are."""
    vals = nominal_actuators(robot, f)
    if robot.controller.nominal.gain == "constant":
        gain = constant_gain(robot, vals)
    else:
        gain = input_gain(robot, vals, model.q, model.tau_hat(), ca.sign(rhs))
    return ca.vertcat(*[rhs[k] / gain[k] if k in P else rhs[k] for k in range(rhs.shape[0])])
