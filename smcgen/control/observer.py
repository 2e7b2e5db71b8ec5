"""Sliding-mode observer (0.4.2) for position-only measurement (equations.md §4).

State x-hat = (x1, x2, x3)-hat = (q, qd, qdd)-hat, stacked blockwise (3n,). With
x1-tilde = x1-hat - y and w = Lambda2-o sw(x1-tilde):

    dx1-hat = -Gamma1 x1-tilde + x2-hat - Lambda1-o sw(x1-tilde)
    dx2-hat = -Gamma2 x1-tilde + x3-hat - w
    dx3-hat = -Gamma3 x1-tilde + f4-hat(x-hat, i) - Lambda3-o sw(x1-tilde) + v,   v = -beta02 w / |w|

f4-hat(x, i) = M-hat^-1 [J-hat k-hat_o i - C-hat x3 - H-hat(x)], the controller's nominal model
(pneumatic or hydraulic, the valve gain J-hat(q, tau-hat, sgn i) for hydraulic joints) with the
observer's structure options. Lambda3-o is a constant diagonal, or the formula
(Q - M-hat^-1 dM-hat/dt - M-hat^-1 C-hat - M-hat^-1 B-hat M-hat) Lambda2-o of §4.

Sampled (§4): at sample k the observer is integrated over [t_{k-1}, t_k] with y_k and u_{k-1}
held, by `substeps` fixed steps of explicit Euler or RK4. One such sub-step is one CasADi
function here; the C step loops over it.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ..actuators import constant_gain, input_gain, third_order_be
from ..description import Robot
from ..description.schema import Nominal
from ..model.kinematics import Kinematics
from .law import NominalModel
from .switching import sat_or_sign
from .params import ParamLayout, layout_of, nominal_actuators, nominal_rigid


@dataclass(frozen=True)
class ObserverFunctions:
    """The observer as CasADi functions; every one takes the parameter fields after its signals.

    rhs: (xhat (3n,), y (n,), u (n,), *params) -> xhat_dot (3n,)
    substep: (xhat (3n,), y (n,), u (n,), *params) -> xhat after one sub-step of h (3n,)
    """

    rhs: ca.Function
    substep: ca.Function
    layout: ParamLayout
    n: int
    method: str
    substeps: int
    h: float  # sub-step [s] = sample_time / substeps
    lambda3_formula: bool


def observer_nominal(robot: Robot) -> Nominal:
    """The controller's nominal options with the observer's overrides (scale and gain are shared)."""
    obs, nom = robot.controller.observer, robot.controller.nominal
    assert obs is not None
    over = {k: getattr(obs.nominal, k) for k in ("H", "C", "M", "M_at") if getattr(obs.nominal, k) is not None}
    if over.get("M") in ("full", "median"):
        over["M_at"] = None
    return nom.model_copy(update=over)


def _observer_robot(robot: Robot) -> Robot:
    """The robot as the observer's model sees it: the controller's nominal options replaced by the
    observer's (NominalModel reads them from the description; nothing is validated again)."""
    ctl = robot.controller.model_copy(update={"nominal": observer_nominal(robot)})
    return robot.model_copy(update={"controller": ctl})


def _mass_matrix(model: NominalModel) -> ca.SX:
    """M-hat (n, n) of the nominal model's option: full M(q), constant diagonal, or M(q_med)."""
    if model.m_mode == "constant_diagonal":
        return ca.diag(model.m0)
    if model.m_mode == "median":
        return model.m_med
    return model.rec.mass_matrix(model.q)


def _rhs(robot: Robot, kin: Kinematics, f: dict[str, ca.SX], xhat: ca.SX, y: ca.SX, u: ca.SX) -> ca.SX:
    """x-hat_dot (3n,) of (0.4.2) for held y (n,) and command u (n,)."""
    obs, n = robot.controller.observer, kin.n
    assert obs is not None
    x1, x2, x3 = xhat[:n], xhat[n : 2 * n], xhat[2 * n :]
    seen = _observer_robot(robot)
    # f4-hat uses estimated states only (§4: read x2-hat where the chapter writes x2).
    model = NominalModel(seen, kin, nominal_rigid(f), x1, x2, x3)
    vals = nominal_actuators(seen, f)
    b, e_diag = third_order_be(seen, vals, x1, x2)
    # C-hat x3 + H-hat: the law's torque-rate term with qdd_r = x3 and qddd_r = 0.
    rate = model.torque_rate_term(x3, ca.SX.zeros(n), b, e_diag, seen.controller.nominal.H == "full")
    if seen.controller.nominal.gain == "constant":
        gain = constant_gain(seen, vals)
    else:
        gain = input_gain(seen, vals, x1, model.tau_hat(), ca.sign(u))
    x1t = x1 - y
    sw = sat_or_sign(x1t, f["obs_phi"], obs.switching)
    w = f["obs_lambda2"] * sw
    torque_rate = gain * u - rate
    if "obs_Q" in f:
        # Lambda3-o sw = Q w - M^-1 (dM/dt + C + B M) w: folded into the one solve with f4-hat.
        lam3_sw = f["obs_Q"] * w
        torque_rate += model.m_dot(w) + model.c(w) + b * model.m(w)
    else:
        lam3_sw = f["obs_lambda3"] * sw
    f4 = ca.solve(_mass_matrix(model), torque_rate)
    norm = ca.norm_2(w)
    # v only adds gain on sw(x1-tilde); at x1-tilde = 0 it is 0 (w = 0), never 0/0.
    v = -f["beta02"] * w / (norm + (norm == 0))
    return ca.vertcat(
        -f["Gamma1"] * x1t + x2 - f["obs_lambda1"] * sw,
        -f["Gamma2"] * x1t + x3 - w,
        -f["Gamma3"] * x1t + f4 - lam3_sw + v,
    )


def _substep(method: str, rhs: ca.Function, xhat: ca.SX, rest: list[ca.SX], h: float) -> ca.SX:
    """One explicit step of size h with everything but x-hat held."""
    k1 = rhs(xhat, *rest)
    if method == "euler":
        return xhat + h * k1
    k2 = rhs(xhat + 0.5 * h * k1, *rest)
    k3 = rhs(xhat + 0.5 * h * k2, *rest)
    k4 = rhs(xhat + h * k3, *rest)
    return xhat + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)


def build_observer(robot: Robot, kin: Kinematics) -> ObserverFunctions:
    """The observer of a robot whose controller has an observer section."""
    obs = robot.controller.observer
    if obs is None:
        raise ValueError(f"robot {robot.name!r} has no observer section")
    n, layout = kin.n, layout_of(robot)
    names = [fld.name for fld in layout.fields]
    f = {fld.name: ca.SX.sym(fld.name, fld.size) for fld in layout.fields}
    xhat, y, u = ca.SX.sym("xhat", 3 * n), ca.SX.sym("y", n), ca.SX.sym("u", n)
    params = [f[k] for k in names]
    ins, in_names = [xhat, y, u, *params], ["xhat", "y", "u", *names]
    rhs = ca.Function("observer_rhs", ins, [_rhs(robot, kin, f, xhat, y, u)], in_names, ["xhat_dot"], {"cse": True})
    h = robot.controller.sample_time / obs.substeps
    nxt = _substep(obs.method, rhs, xhat, [y, u, *params], h)
    # Calling an SX function on SX inlines it: one flat, CSE'd expression, straight-line in C.
    sub = ca.Function("observer_substep", ins, [nxt], in_names, ["xhat_next"], {"cse": True})
    return ObserverFunctions(
        rhs=rhs, substep=sub, layout=layout, n=n, method=obs.method, substeps=obs.substeps, h=h,
        lambda3_formula="obs_Q" in f,
    )
