"""Equation-error fit: weighted least squares over the logs, standard deviations, identifiability.

Unknowns: the base parameters beta of the rigid body's free columns (groups "rigid": inertial
parameters and armature, "friction": viscous and Coulomb; the others are held at the file's
values), and per joint the actuator unknowns theta of its kind (group "actuators", minus
``--known`` ones). Equations per sample and joint (docs/equations.md §7):

- rigid body, where the log gives the torque: tau = Y_b beta + Y_known pi_known;
- actuator: Phi(q, qd, a, u) theta = a_dot, with the state a logged, or, where the log gives
  no torque, a = the kind's state of the rigid model's torque Y_b beta + ..., so that beta and
  theta are fitted together (nonlinear least squares, SciPy's Levenberg-Marquardt).

Each block (equation, joint) is weighted by 1 / its residual RMS from a first pass; the
covariance is s² (Aᵀ A)⁻¹ of the weighted problem, times fs' / (2 f_c): the filter leaves about
2 f_c independent samples per second, not the rate fs' of the rows kept (data.decimation: 8 per
period of the cut-off, the rates taken at the full rate first). A parameter is "not identifiable"
when its interval ± K_SIGMA sigma contains zero (is wider than the value), or when the data do
not separate it from another estimate (|correlation| > SEPARABLE in the estimates' covariance,
the delta method through the actuators' physical parameters): such a value is named with its
reason and not written. A rank-deficient log (columns the data do not excite) is an error naming
the parameters.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import least_squares

from .. import actuators
from ..errors import IdentificationError
from .data import Prepared, decimated, decimation
from .regressor import INERTIAL, RANK_TOL, Base, base_of

K_SIGMA = 3.0  # the interval is ± 3 sigma
PROGRESS_EVERY = 5.0  # s between progress lines of the nonlinear fit
SEPARABLE = 0.999  # |correlation| above which two estimates are not separated by the data


@dataclass(frozen=True)
class Estimate:
    """One identified quantity: a base parameter or an actuator parameter of one joint."""

    name: str
    prior: float
    value: float
    sigma: float
    identifiable: bool
    joint: str | None = None  # actuator parameters: the joint and its robot-file key
    key: str | None = None
    reason: str = ""  # why it is not identifiable: "" when it is, or when its interval contains zero

    @property
    def why_not(self) -> str:
        """The reason it is not written (empty when it is identifiable)."""
        if self.identifiable:
            return ""
        return self.reason or f"interval ±{K_SIGMA:g} sigma wider than the value"

    @property
    def change(self) -> float:
        """Relative change from the prior, % (nan for a zero prior)."""
        return 100.0 * (self.value - self.prior) / abs(self.prior) if self.prior else float("nan")


@dataclass
class Fit:
    """What the fit gives: base parameters (free columns `free` of pi), actuator thetas, estimates."""

    free: np.ndarray
    base: Base | None
    beta: np.ndarray
    beta_cov: np.ndarray
    beta_names: list[str]
    theta: dict[int, np.ndarray]
    theta_cov: dict[int, np.ndarray]
    estimates: list[Estimate] = field(default_factory=list)
    condition: float = float("nan")
    correlation: float = 1.0
    problem: "_Problem | None" = field(default=None, repr=False)  # the weighted equations at the estimate
    x: np.ndarray | None = field(default=None, repr=False)  # their solution (beta, free thetas)


def free_columns(names: list[str], n: int, groups: set[str]) -> np.ndarray:
    """Indices of pi that the groups free: rigid -> the 10 inertial per body and armature, friction -> viscous, coulomb."""
    out = []
    for i, name in enumerate(names):
        what = name.split(".")[-1]
        if (what in INERTIAL or what == "armature") and "rigid" in groups:
            out.append(i)
        elif what in ("viscous", "coulomb") and "friction" in groups:
            out.append(i)
    return np.array(out, dtype=int)


def held(kind, i: int, known: set[str]) -> bool:
    """Whether theta entry i of a kind is held at the file's value: --known names it or the
    physical parameter it mostly sets (ident_physical_names[i]; for hydraulic joints the lumped
    4 beta0/V_t term is held, e.g. --known bulk_modulus holds 4 beta0 A_2/V_t)."""
    return kind.ident_theta[i] in known or kind.ident_physical_names[i] in known


def _not_excited(a: np.ndarray) -> np.ndarray:
    """Columns of a (rows, k) that the others (or nothing) explain: QR with pivoting on unit-norm columns."""
    if a.shape[1] == 0:
        return np.array([], dtype=int)
    b = base_of(a)
    return b.dependent


class _Problem:
    """The stacked equations of all logs as functions of x = (beta, theta of each unknown joint)."""

    def __init__(self, robot, data: list[Prepared], pi0: np.ndarray, free: np.ndarray, base: Base | None,
                 groups: set[str], known: set[str], step: int = 1) -> None:
        self.robot, self.data, self.step = robot, data, step
        self.kinds = actuators.kinds_of(robot)
        n = len(robot.joints)
        known_cols = np.setdiff1d(np.arange(len(pi0)), free)
        self.r = base.rank if base is not None else 0
        ind = free[base.independent] if base is not None else np.array([], dtype=int)
        self.yb = [d.Y[:, :, ind] for d in data]  # (N, n, r)
        self.c = [d.Y[:, :, known_cols] @ pi0[known_cols] for d in data]  # (N, n) the held part
        self.theta_prior = {j: self.kinds[j].ident_prior(robot.joints[j]) for j in range(n) if self.kinds[j].ident_theta}
        self.theta_free = {}
        if "actuators" in groups:
            for j in self.theta_prior:
                self.theta_free[j] = np.array([i for i in range(len(self.kinds[j].ident_theta))
                                               if not held(self.kinds[j], i, known)], dtype=int)
        # Blocks: ("rigid", j) where a log gives torque; ("actuator", j) where theta is unknown or the torque is not given.
        self.rigid = [j for j in range(n) if all(d.torque_known(j) for d in data)]
        self.actuator = [j for j in self.theta_prior if (self.theta_free.get(j, np.array([])).size
                                                          or not all(d.torque_known(j) for d in data))]
        missing = [robot.joints[j].name for j in range(n) if j not in self.rigid and j not in self.actuator]
        if missing:
            raise IdentificationError(f"the logs give neither the torque nor an actuator equation for joint(s) {', '.join(missing)}")
        self.coupled = any(not d.state_known(j) for d in data for j in self.actuator)
        self.offsets: dict[int, slice] = {}
        at = self.r
        for j in self.actuator:
            k = self.theta_free.get(j, np.array([])).size
            self.offsets[j] = slice(at, at + k)
            at += k
        self.size = at
        self.weights = {("rigid", j): 1.0 for j in self.rigid} | {("actuator", j): 1.0 for j in self.actuator}
        # Per log and actuator joint whose state is not logged: a = A beta + a0, a_dot = Ad beta + ad0 (linear in beta).
        self.state_lin: list[dict[int, tuple[np.ndarray, ...]]] = []
        from .filter import derivative
        for d, yb, c in zip(data, self.yb, self.c):
            lin = {}
            for j in self.actuator:
                if not d.state_known(j):
                    kind, joint = self.kinds[j], robot.joints[j]
                    a_m = kind.ident_state(joint, d.q[:, j], yb[:, j, :])
                    a_0 = kind.ident_state(joint, d.q[:, j], c[:, j])
                    lin[j] = (a_m, a_0, derivative(a_m, d.dt), derivative(a_0, d.dt))
            self.state_lin.append(lin)
        if step > 1:  # the rates are taken at the full rate above; the equations keep every step-th sample
            self.data = [decimated(d, step) for d in data]
            self.yb = [y[::step] for y in self.yb]
            self.c = [c[::step] for c in self.c]
            self.state_lin = [{j: tuple(a[::step] for a in v) for j, v in lin.items()} for lin in self.state_lin]

    def theta_of(self, x: np.ndarray, j: int) -> np.ndarray:
        th = self.theta_prior[j].copy()
        if j in self.offsets:
            th[self.theta_free[j]] = x[self.offsets[j]]
        return th

    def x0(self, beta0: np.ndarray) -> np.ndarray:
        x = np.zeros(self.size)
        x[: self.r] = beta0
        for j, sl in self.offsets.items():
            x[sl] = self.theta_prior[j][self.theta_free[j]]
        return x

    def blocks(self, x: np.ndarray) -> dict[tuple[str, int], np.ndarray]:
        """Unweighted residuals by block, all logs stacked."""
        beta = x[: self.r]
        out: dict[tuple[str, int], list[np.ndarray]] = {key: [] for key in self.weights}
        for d, yb, c, lin in zip(self.data, self.yb, self.c, self.state_lin):
            for j in self.rigid:
                out[("rigid", j)].append(yb[:, j, :] @ beta + c[:, j] - d.tau[:, j])
            for j in self.actuator:
                kind, joint = self.kinds[j], self.robot.joints[j]
                if j in lin:
                    a_m, a_0, ad_m, ad_0 = lin[j]
                    a, a_dot = a_m @ beta + a_0, ad_m @ beta + ad_0
                    phi = kind.ident_rows(joint, d.q[:, j], d.qd[:, j], a, d.u[:, j])
                else:
                    phi, a_dot = d.phi[j]
                out[("actuator", j)].append(phi @ self.theta_of(x, j) - a_dot)
        return {key: np.concatenate(v) for key, v in out.items()}

    def residual(self, x: np.ndarray) -> np.ndarray:
        return np.concatenate([self.weights[key] * r for key, r in self.blocks(x).items()])

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """d residual / d x, stacked as residual() stacks: exact in beta and theta, the rows'
        dependence on the model's state a(beta) by a central difference in a (scalar per sample)."""
        beta = x[: self.r]
        out = []
        for key, w in self.weights.items():
            kind_, j = key
            for d, yb, lin in zip(self.data, self.yb, self.state_lin):
                if kind_ == "rigid":
                    rows = np.zeros((d.q.shape[0], self.size))
                    rows[:, : self.r] = yb[:, j, :]
                    out.append(w * rows)
                    continue
                kind, joint = self.kinds[j], self.robot.joints[j]
                th = self.theta_of(x, j)
                if j in lin:
                    a_m, a_0, ad_m, _ = lin[j]
                    a = a_m @ beta + a_0
                    phi = kind.ident_rows(joint, d.q[:, j], d.qd[:, j], a, d.u[:, j])
                    h = 1e-6 * max(float(np.max(np.abs(a))), 1e-300)
                    up = kind.ident_rows(joint, d.q[:, j], d.qd[:, j], a + h, d.u[:, j]) @ th
                    down = kind.ident_rows(joint, d.q[:, j], d.qd[:, j], a - h, d.u[:, j]) @ th
                    rows = np.zeros((phi.shape[0], self.size))
                    rows[:, : self.r] = ((up - down) / (2 * h))[:, None] * a_m - ad_m
                else:
                    phi = d.phi[j][0]
                    rows = np.zeros((phi.shape[0], self.size))
                if j in self.offsets:
                    rows[:, self.offsets[j]] = phi[:, self.theta_free[j]]
                out.append(w * rows)
        return np.concatenate(out)

    def reweight(self, x: np.ndarray) -> None:
        for key, r in self.blocks(x).items():
            rms = float(np.sqrt(np.mean(r**2)))
            self.weights[key] = 1.0 / rms if rms > 0 else 1.0


def _rows(yb: list[np.ndarray], most: int = 20000) -> np.ndarray:
    """The base regressor of all logs as rows (samples x joints, r), every k-th sample so that
    at most about `most` rows remain: rank and condition number need no more."""
    total = sum(y.shape[0] * y.shape[1] for y in yb)
    step = max(1, total // most)
    return np.concatenate([y[::step].reshape(-1, y.shape[2]) for y in yb])


def _linear_solve(a: np.ndarray, y: np.ndarray) -> np.ndarray:
    x, *_ = np.linalg.lstsq(a, y, rcond=None)
    return x


def fit(robot, reg, data: list[Prepared], pi0: np.ndarray, groups: set[str], known: set[str],
        base_stack: np.ndarray | None, cutoff: float, progress: Callable[[str], None] | None = None,
        base: Base | None = None) -> Fit:
    """The equation-error estimate (module docstring); base_stack: the regressor over random states (rows, P);
    progress: a line every PROGRESS_EVERY s of the nonlinear fit (evaluations, cost, elapsed); base: the
    base parameters of an earlier fit of the same logs (a refit: base_stack unused, excitation not rechecked)."""
    n = len(robot.joints)
    free = free_columns(reg.names, n, groups)
    refit = base is not None
    if not refit:
        base = base_of(base_stack[:, free]) if free.size else None
    prob = _Problem(robot, data, pi0, free, base, groups, known, decimation(data, cutoff))
    beta_names = base.names([reg.names[i] for i in free]) if base is not None else []
    if base is not None and not refit:
        motion = _rows(prob.yb)
        lost = _not_excited(motion)
        if lost.size:
            raise IdentificationError(
                f"the logs do not excite {lost.size} of the {prob.r} base parameters (rank tolerance {RANK_TOL:g}): "
                + "; ".join(beta_names[i] for i in lost[:6]) + ("; ..." if lost.size > 6 else "")
                + " — use a richer excitation (smcgen excite) or hold those groups at the file's values (--groups)")
    for j in prob.actuator:
        cols = prob.theta_free.get(j, np.array([], dtype=int))
        logged = [d for d in data if d.state_known(j)]
        if cols.size and logged and not refit:
            lost = _not_excited(np.concatenate([robot_rows(prob, d, j) for d in logged])[:, cols])
            if lost.size:
                names = [prob.kinds[j].ident_physical_names[cols[i]] for i in lost]
                raise IdentificationError(f"the logs do not excite {', '.join(names)} of joint {robot.joints[j].name!r} "
                                          "(its column is a combination of the others); hold it with --known")
    beta0 = base.of(pi0[free]) if base is not None else np.zeros(0)
    x0 = prob.x0(beta0)
    if prob.coupled:
        zero = prob.blocks(np.zeros(prob.size))
        at_prior = prob.blocks(x0)
        if all(np.max(np.abs(zero[k])) <= 1e-12 * max(np.max(np.abs(at_prior[k])), 1e-300) for k in zero):
            raise IdentificationError(
                "only q and u are logged and nothing is known: the rigid-body parameters, friction and the actuator "
                "gains share one unobservable scale (docs/equations.md §7): all of them times any factor fit the logs "
                "equally well, so no value would be anything but invented; fix the scale with --known J (a known "
                f"actuator gain), {_torque_columns(robot)}, or a second log with a payload of known mass at a known "
                "place")
    x = x0
    scale = np.maximum(np.abs(x0), 1e-9 * max(np.abs(x0).max(initial=1.0), 1.0))
    started = time.monotonic()
    for npass in range(2):  # a first pass sets the weights, the second is the estimate
        prob.reweight(x)
        if prob.coupled:
            # Levenberg-Marquardt (MINPACK, QR): no bounds needed, and no SVD of the tall Jacobian per step.
            residual = _reporting(prob.residual, progress, f"equation-error fit, pass {npass + 1} of 2", started)
            sol = least_squares(residual, x, jac=prob.jacobian, x_scale=scale, method="lm",
                                xtol=1e-12, ftol=1e-12, gtol=1e-12)
            x = sol.x
        else:
            x = _separate(prob, x)
    prob.reweight(x)
    jac = prob.jacobian(x)
    res = prob.residual(x)
    dof = max(res.size - x.size, 1)
    s2 = float(res @ res) / dof
    correlation = max(1.0, 1.0 / (2.0 * cutoff * data[0].dt * prob.step))  # kept samples per independent one
    norms = np.linalg.norm(jac, axis=0)
    norms = np.where(norms > 0, norms, 1.0)  # unit-norm columns: the units differ by many decades
    cov = s2 * correlation * np.linalg.pinv((jac / norms).T @ (jac / norms)) / np.outer(norms, norms)
    out = Fit(free, base, x[: prob.r], cov[: prob.r, : prob.r], beta_names, {}, {}, correlation=correlation,
              problem=prob, x=x)
    if base is not None:
        yb = _rows(prob.yb)
        norms = np.linalg.norm(yb, axis=0)
        out.condition = float(np.linalg.cond(yb / np.where(norms > 0, norms, 1.0)))
        sig = np.sqrt(np.maximum(np.diag(out.beta_cov), 0.0))
        for i, name in enumerate(beta_names):
            out.estimates.append(Estimate(name, float(beta0[i]), float(out.beta[i]), float(sig[i]),
                                          abs(out.beta[i]) > K_SIGMA * sig[i]))
    # G: d estimate / d x, for the estimates' joint covariance (separability)
    g_rows = [np.eye(prob.size)[i] for i in range(len(out.estimates))]
    for j in prob.actuator:
        th = prob.theta_of(x, j)
        tcov = np.zeros((th.size, th.size))
        if j in prob.offsets:
            sl, cols = prob.offsets[j], prob.theta_free[j]
            tcov[np.ix_(cols, cols)] = cov[sl, sl]
        out.theta[j], out.theta_cov[j] = th, tcov
        estimates, jac_p = _physical(prob.kinds[j], robot.joints[j], prob.theta_prior[j], th, tcov, known)
        out.estimates += estimates
        for row in jac_p:
            g = np.zeros(prob.size)
            if j in prob.offsets:
                g[prob.offsets[j]] = row[prob.theta_free[j]]
            g_rows.append(g)
    if out.estimates:
        out.estimates = _separability(out.estimates, np.array(g_rows) @ cov @ np.array(g_rows).T)
    return out


def _values(prob: _Problem, x: np.ndarray) -> dict[str, float]:
    """The estimates' values at x, by name (as fit() names them): base parameters, then per actuator
    joint its kind's physical parameters."""
    names = [f"beta{i}" for i in range(prob.r)]
    out = dict(zip(names, map(float, x[: prob.r])))
    for j in prob.actuator:
        joint = prob.robot.joints[j]
        for key, v in prob.kinds[j].ident_physical(joint, prob.theta_of(x, j)).items():
            out[f"{joint.name}.{key}"] = float(v)
    return out


def values(result: Fit) -> dict[str, float]:
    """The equation-error estimate's values by name (base parameters as beta0, beta1, ...)."""
    return _values(result.problem, result.x)


def _reporting(residual: Callable[[np.ndarray], np.ndarray], progress: Callable[[str], None] | None, what: str,
               started: float) -> Callable[[np.ndarray], np.ndarray]:
    """residual, telling `progress` every PROGRESS_EVERY s how many evaluations and what cost so far."""
    if progress is None:
        return residual
    state = {"calls": 0, "last": time.monotonic()}

    def wrapped(x: np.ndarray) -> np.ndarray:
        r = residual(x)
        state["calls"] += 1
        now = time.monotonic()
        if now - state["last"] >= PROGRESS_EVERY:
            state["last"] = now
            progress(f"{what}: {state['calls']} evaluations, cost {0.5 * float(r @ r):.6g}, {now - started:.0f} s")
        return r

    return wrapped


def _separability(estimates: list[Estimate], cov: np.ndarray) -> list[Estimate]:
    """Estimates that the data do not separate (|correlation| > SEPARABLE with another) marked as
    not identifiable, naming the other; cov (k, k) the estimates' covariance."""
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    live = [i for i, e in enumerate(estimates) if e.identifiable and sd[i] > 0 and not e.reason]
    out = list(estimates)
    for i in live:
        others = [(abs(cov[i, k]) / (sd[i] * sd[k]), k) for k in live if k != i]
        if not others:
            continue
        rho, k = max(others)
        if rho > SEPARABLE:
            out[i] = replace(out[i], identifiable=False,
                             reason=f"not separable from {estimates[k].name} (correlation {rho:.4f})")
    return out


def _torque_columns(robot) -> str:
    """What a log can give to fix the scale, for the kinds this robot has: the columns it reads."""
    kinds = actuators.kinds_of(robot)
    states = sorted({k.state.name for k in kinds if k.state is not None} - {"tau"})
    extra = "".join(f" or {s}[joint] ({', '.join(sorted({k.name for k in kinds if k.state and k.state.name == s}))} "
                    "joints)" for s in states)
    pneumatic = (" (of a pneumatic joint: the actuator torque), the chamber pressures P_p[joint] and P_n[joint] "
                 "(pneumatic joints with actuator.displacement)") \
        if any(k.state is not None and k.state.name == "tau" for k in kinds) else ""
    return f"a logged torque tau[joint]{pneumatic}{extra}"


def robot_rows(prob: _Problem, d: Prepared, j: int) -> np.ndarray:
    """Phi of joint j on one log whose state is logged (filtered after forming, data.Prepared.phi)."""
    return d.phi[j][0]


def _separate(prob: _Problem, x: np.ndarray) -> np.ndarray:
    """The uncoupled problem: one weighted linear least squares for beta, one per actuator joint."""
    x = x.copy()
    if prob.r:
        rows, rhs = [], []
        for d, yb, c in zip(prob.data, prob.yb, prob.c):
            for j in prob.rigid:
                w = prob.weights[("rigid", j)]
                rows.append(w * yb[:, j, :])
                rhs.append(w * (d.tau[:, j] - c[:, j]))
        if rows:
            x[: prob.r] = _linear_solve(np.concatenate(rows), np.concatenate(rhs))
    for j, sl in prob.offsets.items():
        cols = prob.theta_free[j]
        th = prob.theta_prior[j]
        fixed = np.setdiff1d(np.arange(th.size), cols)
        phi = np.concatenate([robot_rows(prob, d, j) for d in prob.data])
        target = np.concatenate([d.phi[j][1] for d in prob.data]) - phi[:, fixed] @ th[fixed]
        x[sl] = _linear_solve(phi[:, cols], target)
    return x


def _physical(kind, joint, prior: np.ndarray, theta: np.ndarray, cov: np.ndarray,
              known: set[str]) -> tuple[list[Estimate], np.ndarray]:
    """The kind's physical parameters from theta, sigma by the delta method (central differences);
    and that Jacobian d physical / d theta (k, theta.size)."""
    value, before = kind.ident_physical(joint, theta), kind.ident_physical(joint, prior)
    jac = np.zeros((len(value), theta.size))
    for i in range(theta.size):
        h = 1e-6 * max(abs(theta[i]), 1e-300)
        e = np.zeros_like(theta)
        e[i] = h
        up, down = kind.ident_physical(joint, theta + e), kind.ident_physical(joint, theta - e)
        jac[:, i] = [(up[k] - down[k]) / (2 * h) for k in value]
    sig = np.sqrt(np.maximum(np.diag(jac @ cov @ jac.T), 0.0))
    out = []
    for i, key in enumerate(value):
        fixed = held(kind, i, known)
        ok = fixed or abs(value[key]) > K_SIGMA * sig[i]
        out.append(Estimate(f"{joint.name}.{key}", before[key], value[key], float(sig[i]), ok, joint.name, key,
                            "held at the file's value (--known)" if fixed else ""))
    return out, jac
