"""Sliding-mode observer (0.4.2) for position-only measurement (docs/equations.md §4).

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

Where f4-hat is evaluated (`observer.f4`): `sample` (the default) evaluates the model part once per
sample, at the estimate the interval starts from, and holds it over the sub-steps, which then only
integrate the cheap injection terms; with the Lambda3-o formula the matrix
M-hat^-1 (dM-hat/dt + C-hat + B-hat M-hat) is held likewise and applied to each sub-step's w.
`substep` evaluates f4-hat at every sub-step (and RK4 stage), as (0.4.2) is written. M-hat is
solved by LDL^T (symmetric positive definite, no square roots) either way.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import casadi as ca

from ..actuators import constant_gain, input_gain, orders, third_order_be
from ..description import Robot
from ..description.schema import Nominal
from ..model.dynamics import cheapest_frames
from ..model.kinematics import Kinematics
from ..model.plant import spd_solve
from .law import NominalModel
from .switching import sat_or_sign
from .params import ParamLayout, layout_of, nominal_actuators, nominal_rigid
from .pivots import guarded_solve


@dataclass(frozen=True)
class ObserverFunctions:
    """The observer as CasADi functions; every one takes the parameter fields after its signals.

    rhs: (xhat (3n,), y (n,), u (n,), *params) -> xhat_dot (3n,), f4-hat evaluated at xhat
    substep: f4 "substep": (xhat (3n,), y (n,), u (n,), *params) -> xhat after one sub-step of h (3n,);
        f4 "sample": (xhat (3n,), y (n,), held (nheld,), *params) -> the same with the model part held
    model: f4 "sample" only: (xhat (3n,), u (n,), *params) -> (held (nheld,), pivot_ok (1,)): f4-hat at
        xhat and, with the Lambda3-o formula, M-hat^-1 (dM-hat/dt + C-hat + B-hat M-hat) (n, n)
        row-major after it; pivot_ok 1 when M-hat's pivots and L passed their checks (control/pivots.py)
    """

    rhs: ca.Function
    substep: ca.Function
    model: ca.Function | None
    layout: ParamLayout
    n: int
    method: str
    substeps: int
    h: float  # sub-step [s] = sample_time / substeps
    lambda3_formula: bool
    f4: str  # "sample" or "substep"
    # Mixed orders only (docs/mixed.md): (xhat (3n,), u_old (n,), u_new (n,), *params) -> xhat (3n,),
    # the jump of qdd-hat when a torque joint's command changes, x3 += M-hat^-1 (0, u_new - u_old)_T.
    jump: ca.Function | None = None
    # The estimator only (docs/estimator.md, "The box of d-hat"): the bound D (n,) on |d-hat| [rad/s^2]
    # that the step clamps it to (control/disturbance.py). Empty for the observer, and when none exists.
    disturbance_bound: tuple[float, ...] = ()
    # The estimator only: (xhat (4n,), y (2n,), *params) -> xhat (4n,) with qdd-hat = a(q-hat, qd-hat,
    # tau) + d-hat set at the estimate, evaluated once after the sub-steps (which do not read qdd-hat).
    accel: ca.Function | None = None

    @property
    def nheld(self) -> int:
        """Reals the model part holds over a sample: f4-hat (n,), and the formula's (n, n)."""
        return self.n + (self.n * self.n if self.lambda3_formula else 0)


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


def _model_part(robot: Robot, kin: Kinematics, f: dict[str, ca.SX], xhat: ca.SX, u: ca.SX,
                w: ca.SX | None, reframe: bool = False,
                guard: bool = False) -> tuple[ca.SX, ca.SX | None, ca.SX | None]:
    """f4-hat (n,) at x-hat for command u (n,), the formula's matrix (n, n) or None, and with
    `guard` M-hat's pivots and L checked against their floors and bounds: pivot_ok (1,), else None
    (control/pivots.py).

    With the Lambda3-o formula, Lambda3-o sw = Q w - M^-1 (dM/dt + C + B M) w: given w (n,) its
    matrix part is folded into the one solve with f4-hat (and None is returned); with w None it is
    returned as the matrix M^-1 (dM/dt + C + B M), for a caller that holds it over a sample.
    """
    n = kin.n
    x1, x2, x3 = xhat[:n], xhat[n : 2 * n], xhat[2 * n :]
    seen = _observer_robot(robot)
    # f4-hat uses estimated states only (§4: read x2-hat where the chapter writes x2).
    model = NominalModel(seen, kin, nominal_rigid(f), x1, x2, x3, reframe)
    vals = nominal_actuators(seen, f)
    b, e_diag = third_order_be(seen, vals, x1, x2)
    # C-hat x3 + H-hat: the law's torque-rate term with qdd_r = x3 and qddd_r = 0.
    rate = model.torque_rate_term(x3, ca.SX.zeros(n), b, e_diag, seen.controller.nominal.H == "full")
    if seen.controller.nominal.gain == "constant":
        gain = constant_gain(seen, vals)
    else:
        gain = input_gain(seen, vals, x1, model.tau_hat(), ca.sign(u))
    torque_rate = gain * u - rate
    m_hat = _mass_matrix(model)
    ok = None
    solve: Callable[[ca.SX], ca.SX] = lambda b_: spd_solve(m_hat, b_)  # noqa: E731
    if guard:
        guarded = guarded_solve(seen, layout_of(robot), x1, f, m_hat)
        solve, ok = guarded, guarded.ok
    if "obs_Q" not in f:
        return solve(torque_rate), None, ok
    if w is not None:
        return solve(torque_rate + model.m_dot(w) + model.c(w) + b * model.m(w)), None, ok
    v = ca.SX.sym("v", n)  # the products are linear in v: their Jacobian is the matrix
    mat = ca.jacobian(model.m_dot(v) + model.c(v) + b * model.m(v), v)
    cols = [solve(mat[:, j]) for j in range(n)]
    return solve(torque_rate), ca.horzcat(*cols), ok


def _rhs(robot: Robot, f: dict[str, ca.SX], xhat: ca.SX, y: ca.SX, f4_of: Callable[[ca.SX], ca.SX]) -> ca.SX:
    """x-hat_dot (3n,) of (0.4.2) for held y (n,); f4_of(w) gives f4-hat (n,), the formula's w-terms included."""
    obs, n = robot.controller.observer, y.shape[0]
    assert obs is not None
    x1, x2, x3 = xhat[:n], xhat[n : 2 * n], xhat[2 * n :]
    x1t = x1 - y
    sw = sat_or_sign(x1t, f["obs_phi"], obs.switching)
    w = f["obs_lambda2"] * sw
    lam3_sw = f["obs_Q"] * w if "obs_Q" in f else f["obs_lambda3"] * sw
    norm = ca.norm_2(w)
    # v only adds gain on sw(x1-tilde); at x1-tilde = 0 it is 0 (w = 0), never 0/0.
    v = -f["beta02"] * w / (norm + (norm == 0))
    return ca.vertcat(
        -f["Gamma1"] * x1t + x2 - f["obs_lambda1"] * sw,
        -f["Gamma2"] * x1t + x3 - w,
        -f["Gamma3"] * x1t + f4_of(w) - lam3_sw + v,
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
    """The observer of a robot whose controller has an observer section.

    Built with the nominal model in the URDF's body frames and in chosen ones (model/frames.py),
    keeping the one whose functions have fewer operations in total (the URDF's of equals).
    """
    if robot.controller.observer is None:
        raise ValueError(f"robot {robot.name!r} has no observer section")
    return cheapest_frames(kin, lambda reframe: _build_observer(robot, kin, reframe),
                           lambda o: (o.rhs, o.substep, o.model, o.jump))


def _build_observer(robot: Robot, kin: Kinematics, reframe: bool) -> ObserverFunctions:
    obs = robot.controller.observer
    n, layout = kin.n, layout_of(robot)
    names = [fld.name for fld in layout.fields]
    f = {fld.name: ca.SX.sym(fld.name, fld.size) for fld in layout.fields}
    xhat, y, u = ca.SX.sym("xhat", 3 * n), ca.SX.sym("y", n), ca.SX.sym("u", n)
    params = [f[k] for k in names]
    ins, in_names = [xhat, y, u, *params], ["xhat", "y", "u", *names]
    opts = {"cse": True}

    def f4_at(x: ca.SX) -> Callable[[ca.SX], ca.SX]:
        return lambda w: _model_part(robot, kin, f, x, u, w, reframe)[0]

    rhs = ca.Function("observer_rhs", ins, [_rhs(robot, f, xhat, y, f4_at(xhat))], in_names, ["xhat_dot"], opts)
    h = robot.controller.sample_time / obs.substeps
    formula = "obs_Q" in f
    model = None
    if obs.f4 == "substep":
        # Calling an SX function on SX inlines it: one flat, CSE'd expression, straight-line in C.
        nxt = _substep(obs.method, rhs, xhat, [y, u, *params], h)
        sub = ca.Function("observer_substep", ins, [nxt], in_names, ["xhat_next"], opts)
    else:
        # Held over the sample, with M-hat's pivots checked once (the C restarts the estimate when one fails).
        f4, mat, ok = _model_part(robot, kin, f, xhat, u, None, reframe, guard=True)
        out = f4 if mat is None else ca.vertcat(f4, ca.vec(mat.T))  # the matrix row-major
        model = ca.Function("observer_model", [xhat, u, *params], [out, ok], ["xhat", "u", *names],
                            ["held", "pivot_ok"], opts)
        held = ca.SX.sym("held", out.shape[0])
        f4_held, mat_held = held[:n], (ca.reshape(held[n:], n, n).T if formula else None)

        def f4_of(w: ca.SX) -> ca.SX:
            return f4_held if mat_held is None else f4_held + ca.mtimes(mat_held, w)

        cheap = ca.Function("observer_injection", [xhat, y, held, *params], [_rhs(robot, f, xhat, y, f4_of)], opts)
        nxt = _substep(obs.method, cheap, xhat, [y, held, *params], h)
        sub = ca.Function("observer_substep", [xhat, y, held, *params], [nxt], ["xhat", "y", "held", *names],
                          ["xhat_next"], opts)
    return ObserverFunctions(
        rhs=rhs, substep=sub, model=model, layout=layout, n=n, method=obs.method, substeps=obs.substeps, h=h,
        lambda3_formula=formula, f4=obs.f4, jump=_jump(robot, kin, f, names, reframe),
    )


def _jump(robot: Robot, kin: Kinematics, f: dict[str, ca.SX], names: list[str], reframe: bool) -> ca.Function | None:
    """The estimate's jump at a sample where torque joints' commands change (robots whose orders mix,
    docs/mixed.md): the fluid-power torques are states and do not jump, so qdd jumps by
    M-hat^-1 (0, du_T), and x3-hat with it; None when every joint is third order."""
    torque = [k for k, o in enumerate(orders(robot)) if o == 2]
    if not torque:
        return None
    n = kin.n
    xhat, u_old, u_new = ca.SX.sym("xhat", 3 * n), ca.SX.sym("u_old", n), ca.SX.sym("u_new", n)
    model = NominalModel(_observer_robot(robot), kin, nominal_rigid(f), xhat[:n], xhat[n : 2 * n], xhat[2 * n :], reframe)
    du = ca.vertcat(*[u_new[k] - u_old[k] if k in torque else ca.SX(0) for k in range(n)])
    nxt = ca.vertcat(xhat[: 2 * n], xhat[2 * n :] + spd_solve(_mass_matrix(model), du))
    return ca.Function("observer_jump", [xhat, u_old, u_new, *(f[k] for k in names)], [nxt],
                       ["xhat", "u_old", "u_new", *names], ["xhat_next"], {"cse": True})
