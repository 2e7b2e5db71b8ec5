"""Model-based estimator for measured [q, tau] (docs/estimator.md).

With the actuator's torque measured (pneumatic, hydraulic: from the differential pressure), the
acceleration is the rigid-body model's, not the actuator model's:

    a(q, qd, tau) = M-hat(q)^-1 (tau - C-hat(q, qd) qd - G-hat(q) - Fv-hat(qd))

so the 30 % valve-gain, B and E errors of the nominal actuator model never enter it. What the rigid
model misses (unmodelled friction, mass errors) is a disturbance d estimated with the velocity by a
linear extended-state observer driven by the position error e = x1-hat + (T_s/2) x2-hat - q
(the held sample is half a sample ahead on average; see _rhs):

    dx1-hat = x2-hat - Gamma1 e
    dx2-hat = a(x1-hat, x2-hat, tau) + d-hat - Gamma2 e
    dd-hat  = -Gamma3 e

whose error dynamics have the characteristic polynomial p^3 + Gamma1 p^2 + Gamma2 p + Gamma3 per
joint without the half-sample term; with it p^3 + (Gamma1 + Gamma2 T_s/2) p^2 + (Gamma2 + Gamma3 T_s/2) p
+ Gamma3, Hurwitz whenever the former is (Routh: both middle coefficients only grow), so the
observer's Hurwitz check and triple-pole rule still apply. The state is
x-hat = (q, qd, qdd, d)-hat (4n,): the law reads its first 3n entries, the acceleration estimate
x3-hat = a(x1-hat, x2-hat, tau) + d-hat, set after every sub-step. The step keeps d-hat within the
bound of disturbance.py (the largest disturbance the declared limits allow, times a margin).

Sampled like the observer (§4): at sample k the state is integrated over [t_{k-1}, t_k] with
y_k = (q_k, tau_k) held, by `substeps` fixed Euler or RK4 steps. The functions have the observer's
shapes (ObserverFunctions with f4 "substep"), so the emitter, the C step and the binding are the
observer's; only y has 2n entries and x-hat 4n.
"""

from __future__ import annotations

import dataclasses

import casadi as ca

from ..description import Robot
from ..model.dynamics import cheapest_frames
from ..model.kinematics import Kinematics, friction
from ..model.plant import spd_solve
from ..model.recursive import Recursive
from .observer import ObserverFunctions, _substep
from .params import layout_of, nominal_rigid

BLOCKS = ("q", "qd", "qdd", "d")  # x-hat, blockwise; d the disturbance acceleration [rad/s^2]


def model_acceleration(kin: Kinematics, f: dict[str, ca.SX], q: ca.SX, qd: ca.SX, tau: ca.SX,
                       reframe: bool = False) -> ca.SX:
    """a (n,) = M-hat(q)^-1 (tau - C-hat qd - G-hat - Fv-hat) of the nominal rigid-body model, by LDL^T."""
    rigid = nominal_rigid(f)
    rec = Recursive(kin, rigid, reframe)
    bias = rec.tau(q, qd, ca.SX.zeros(kin.n)) + friction(kin, rigid, qd)
    return spd_solve(rec.mass_matrix(q), tau - bias)


def _rhs(kin: Kinematics, f: dict[str, ca.SX], z: ca.SX, y: ca.SX, reframe: bool, lead: float) -> ca.SX:
    """dz/dt (3n,) for z = (q, qd, d)-hat and held y = (q, tau) (2n,); lead = T_s / 2 [s].

    Over [t_{k-1}, t_k] the held q_k is ahead of q(t) by qd (t_k - t), qd T_s / 2 on average: fed
    as is, it puts q-hat half a sample ahead and the law's q half a sample behind q_d (0.17 % of
    A1's peak, docs/estimator.md). The innovation compares q_k with q-hat moved on by that half sample.
    """
    n = kin.n
    x1, x2, d = z[:n], z[n : 2 * n], z[2 * n :]
    e = x1 + lead * x2 - y[:n]
    a = model_acceleration(kin, f, x1, x2, y[n:], reframe)
    return ca.vertcat(x2 - f["Gamma1"] * e, a + d - f["Gamma2"] * e, -f["Gamma3"] * e)


def build_estimator(robot: Robot, kin: Kinematics) -> ObserverFunctions:
    """The estimator of a robot whose controller has an estimator section, in the URDF's body frames
    or in chosen ones (model/frames.py), whichever has fewer operations."""
    if robot.controller.estimator is None:
        raise ValueError(f"robot {robot.name!r} has no estimator section")
    from .disturbance import disturbance_bound  # here: disturbance.py imports this module

    obs = cheapest_frames(kin, lambda reframe: _build(robot, kin, reframe), lambda o: (o.substep, o.accel))
    return dataclasses.replace(obs, disturbance_bound=disturbance_bound(robot, kin))


def _build(robot: Robot, kin: Kinematics, reframe: bool) -> ObserverFunctions:
    est = robot.controller.estimator
    n, layout = kin.n, layout_of(robot)
    names = [fld.name for fld in layout.fields]
    f = {fld.name: ca.SX.sym(fld.name, fld.size) for fld in layout.fields}
    xhat, y, u = ca.SX.sym("xhat", 4 * n), ca.SX.sym("y", 2 * n), ca.SX.sym("u", n)
    params = [f[k] for k in names]
    opts = {"cse": True}
    z = ca.vertcat(xhat[: 2 * n], xhat[3 * n :])
    zdot = _rhs(kin, f, z, y, reframe, 0.5 * robot.controller.sample_time)
    inner = ca.Function("estimator_rhs", [z, y, *params], [zdot], opts)
    h = robot.controller.sample_time / est.substeps
    # One sub-step; the C step loops over it `substeps` times, as over the observer's.
    one = _substep(est.method, inner, z, [y, *params], h)
    # No sub-step reads qdd-hat: it is carried through them and set once, after the last (accel),
    # which saves substeps - 1 evaluations of the model (their sincos and tanh calls) per sample.
    out = ca.vertcat(one[: 2 * n], xhat[2 * n : 3 * n], one[2 * n :])
    ins, in_names = [xhat, y, u, *params], ["xhat", "y", "u", *names]
    sub = ca.Function("observer_substep", ins, [out], in_names, ["xhat_next"], opts)
    acc = model_acceleration(kin, f, xhat[:n], xhat[n : 2 * n], y[n:], reframe) + xhat[3 * n :]
    accel = ca.Function("observer_accel", [xhat, y, *params], [ca.vertcat(xhat[: 2 * n], acc, xhat[3 * n :])],
                        ["xhat", "y", *names], ["xhat_next"], opts)
    # rhs: x-hat_dot (4n,) with the acceleration slot's rate 0 (it is an output, reset each sub-step).
    xdot = ca.vertcat(zdot[: 2 * n], ca.SX.zeros(n), zdot[2 * n :])
    rhs = ca.Function("observer_rhs", ins, [xdot], in_names, ["xhat_dot"], opts)
    return ObserverFunctions(rhs=rhs, substep=sub, model=None, layout=layout, n=n, method=est.method,
                             substeps=est.substeps, h=h, lambda3_formula=False, f4="substep", accel=accel)
