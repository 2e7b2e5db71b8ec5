"""Output-error refinement of the equation-error estimate, when only q and u are logged (docs/equations.md §7).

The equation-error fit differentiates a noisy q three times (through the filter); the output
error compares the plant's simulated q with the measured one and needs no derivative. It is
kept small and robust:

- WINDOWS short windows (WINDOW s each) spread evenly over the logs, away from their ends;
- multiple shooting: a node every NODE_STEPS samples, between nodes NODE_STEPS RK4 steps of the
  one plant (smcgen.model.plant) at the log's sample time with the logged command held over
  each sample (as the controller applied it), clipped to the actuator range;
- decision variables: the identified parameters in relative form, p = p_eq (1 + delta) with
  |delta| <= BOUND (the identifiable base parameters, the identified actuator parameters), and
  the scaled shooting states; the rigid body's per-body values follow the base parameters by the
  minimum-norm change (the dynamics depend on the base parameters only);
- two Ipopt solves (CasADi's bundled): first the states alone with the equation-error
  parameters (the simulated output error of that estimate, and the start), then the states and
  delta together, both with a bounded iteration count (Gauss-Newton Hessian) and within a
  wall-time budget (the second skipped when the first is already at the logged q's noise level);
- kept only if it lowers the simulated output error (RMS of q over the windows' nodes) and the
  shooting gaps are closed; otherwise the equation-error estimate stays and the report says why.

sigma: the Gauss-Newton covariance s² (Jᵀ J)⁻¹ of the single-shooting sensitivities of the node
outputs to (each window's initial state, delta) at the optimum, s² the residual variance.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from .. import actuators
from ..description.log import Log
from .consistent import project
from .filter import derivative, lowpass

WINDOWS = 4
WINDOW = 0.5  # s
NODE_STEPS = 5  # samples between shooting nodes
BOUND = 0.5  # |delta| <= 50 %
ITERATIONS = 60  # Ipopt's iteration cap, per solve
GAP_TOL = 1e-6
PROGRESS_EVERY = 5.0  # s between progress lines of a solve
CONSISTENT = 1.5  # the equation-error estimate is kept without refining within this x the noise level
Q_SCALE = 1e-3  # rad: the output error's unit in the objective  # largest scaled shooting gap of an accepted solution


@dataclass(frozen=True)
class OutputError:
    """What the refinement did: which estimate was kept, the RMS output errors [rad] before and after."""

    kept: str  # "output-error" or "equation-error"
    before: float
    after: float
    reason: str
    iterations: int
    windows: int
    parameters: tuple[str, ...]

    def as_dict(self) -> dict:
        return {"kept": self.kept, "rms_q_before": self.before, "rms_q_after": self.after, "reason": self.reason,
                "iterations": self.iterations, "windows": self.windows, "parameters": list(self.parameters)}


@dataclass(frozen=True)
class _Refined:
    """The refined parameters: index among the estimates, the equation-error value."""

    index: int
    value: float


def _plant_parameters(ident, refined: list[_Refined], delta: ca.SX) -> ca.SX:
    """The plant's p (np,) as a function of delta: the identified values, the refined ones times (1 + delta)."""
    fit, plant, robot = ident.fit, ident.model.plant, ident.model.description
    n = len(robot.joints)
    values = {r.index: r.value * (1 + delta[i]) for i, r in enumerate(refined)}
    pi = ca.SX(ca.DM(ident.pi))
    if fit.base is not None:
        rows = fit.base.matrix(fit.free.size)  # beta = rows @ pi[free]
        beta_hat = rows @ ident.pi[fit.free]
        change = ca.vertcat(*[values[i] - beta_hat[i] if i in values else ca.SX(0) for i in range(fit.base.rank)])
        step = ca.mtimes(ca.DM(np.linalg.pinv(rows)), change)  # the minimum-norm change of pi[free]
        for k, col in enumerate(fit.free):
            pi[int(col)] = pi[int(col)] + step[k]
    p = ca.SX(ca.DM(plant.defaults))
    offsets = plant.layout.offsets()

    def put(name: str, entries: list) -> None:
        at = offsets[name][0]
        for i, v in enumerate(entries):
            p[at + i] = v

    mass, com, inertia = [], [], []
    for k in range(n):
        b = pi[10 * k : 10 * k + 10]
        m, mc = b[0], b[1:4]
        c = mc / m
        # Inertia about the com: I_o - m (|c|² 1 - c cᵀ).
        shift = lambda a, bb: (ca.dot(c, c) if a == bb else 0) - c[a] * c[bb]  # noqa: E731
        mass.append(m)
        com += [c[0], c[1], c[2]]
        for (a, bb), io in zip(((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)), (4, 5, 6, 7, 8, 9)):
            inertia.append(b[io] - m * shift(a, bb))
    put("mass", mass)
    put("com", com)
    put("inertia", inertia)
    for i, name in enumerate(("viscous", "coulomb", "armature")):
        put(name, [pi[10 * n + i * n + k] for k in range(n)])
    names = [j.name for j in robot.joints]
    for idx, e in enumerate(ident.estimates):
        if e.joint is None or e.key not in offsets or not (e.identifiable or idx in values):
            continue
        field = plant.layout.field(e.key)
        at = offsets[e.key][0] + list(field.joints).index(names.index(e.joint))
        p[at] = values.get(idx, ca.SX(e.value))
    return p


def refinable(ident) -> list[_Refined]:
    """The estimates the refinement frees: identifiable (or only not separable) base parameters and
    actuator parameters in the plant."""
    offsets = ident.model.plant.layout.offsets()
    rank = ident.fit.base.rank if ident.fit.base is not None else 0
    out = []
    beta_hat = ident.fit.base.matrix(ident.fit.free.size) @ ident.pi[ident.fit.free] if rank else np.zeros(0)
    for i, e in enumerate(ident.estimates):
        # the output error may separate what the equation error could not; such a value stays
        # unwritten all the same (its reason is kept), the others follow it
        free = e.identifiable or e.reason.startswith("not separable")
        if i < rank:
            if free and beta_hat[i] != 0:
                out.append(_Refined(i, float(beta_hat[i])))
        elif free and e.sigma > 0 and e.key in offsets and e.value != 0:
            out.append(_Refined(i, float(e.value)))
    return out


def _windows(logs: list[Log]) -> list[tuple[Log, int, int]]:
    """(log, first sample, samples) of WINDOWS windows spread evenly over the logs, a window's length from their ends."""
    out = []
    per = [max(1, round(WINDOWS * lg.duration / sum(x.duration for x in logs))) for lg in logs]
    for lg, count in zip(logs, per):
        dt = lg.sample_time
        length = NODE_STEPS * max(2, int(round(WINDOW / dt / NODE_STEPS)))
        usable = len(lg.t) - 3 * length
        if usable < 0:
            continue
        for w in range(count):
            out.append((lg, length + (usable * w) // max(count - 1, 1) if count > 1 else length + usable // 2, length))
    return out[:WINDOWS]


def _interval(plant, p_of_delta: ca.Function, dt: float) -> ca.Function:
    """F(x (nx,), U (n, NODE_STEPS), delta) -> x after NODE_STEPS RK4 steps of dt, U[:, s] held over step s."""
    x = ca.SX.sym("x", plant.nx)
    us = ca.SX.sym("U", plant.n, NODE_STEPS)
    delta = ca.SX.sym("delta", p_of_delta.size1_in(0))
    p = p_of_delta(delta)
    xe = x
    for s in range(NODE_STEPS):
        u = us[:, s]
        k1 = plant.rhs(xe, u, p)
        k2 = plant.rhs(xe + 0.5 * dt * k1, u, p)
        k3 = plant.rhs(xe + 0.5 * dt * k2, u, p)
        k4 = plant.rhs(xe + dt * k3, u, p)
        xe = xe + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("F", [x, us, delta], [xe], {"cse": True})


def _start(ident, lg: Log, first: int, count: int, cutoff: float) -> np.ndarray:
    """Initial guess of the node states (nx, count + 1): filtered q, its derivative, the kinds' states of the model's torque."""
    robot, reg = ident.model.description, ident.reg
    names = [j.name for j in robot.joints]
    dt = lg.sample_time
    q = lowpass(lg.get("q", names), dt, cutoff)
    qd = derivative(q, dt)
    qdd = derivative(qd, dt)
    nodes = first + NODE_STEPS * np.arange(count + 1)
    tau = reg.evaluate(q[nodes], qd[nodes], qdd[nodes]) @ ident.pi  # (nodes, n)
    states = [q[nodes].T, qd[nodes].T]
    for k, (kind, joint) in enumerate(zip(actuators.kinds_of(robot), robot.joints)):
        if kind.state is not None:
            states.append(np.asarray(kind.ident_state(joint, q[nodes, k], tau[:, k]), dtype=float)[None])
    return np.vstack(states)


def refine(ident, logs: list[Log], cutoff: float, budget: float = 60.0,
           progress: Callable[[str], None] | None = None) -> OutputError:
    """Refine `ident` in place (estimates, pi, theta) when the output error drops; the report of what was done.

    budget: seconds of wall time for the refinement, set-up included (the first solve until a third
    of it, the second the rest; Ipopt's iteration callback stops a solve at its deadline, and a
    solve out of time leaves its gaps open: the equation-error estimate stays). The first solve
    runs on the plant with the equation-error values as numbers (a much smaller expression than
    the joint problem, which is built only when needed). progress: a line every PROGRESS_EVERY s. The second solve is skipped when the first shows the
    equation-error estimate already simulating the windows to the noise level of the logged q
    (RMS within CONSISTENT x the RMS of q minus its low-passed self).
    """
    started = time.monotonic()
    say = progress or (lambda _text: None)
    plant, robot = ident.model.plant, ident.model.description
    n, nx = plant.n, plant.nx
    names = [j.name for j in robot.joints]
    refined = refinable(ident)
    labels = tuple(ident.estimates[r.index].name for r in refined)
    windows = _windows(logs)
    if not refined or not windows:
        why = "nothing to refine" if not refined else f"the logs are shorter than 3 windows of {WINDOW:g} s"
        return OutputError("equation-error", float("nan"), float("nan"), why, 0, 0, labels)
    delta = ca.SX.sym("delta", len(refined))
    p_of = ca.Function("p", [delta], [_plant_parameters(ident, refined, delta)])
    dt = windows[0][0].sample_time
    lo, hi = actuators.command_ranges(robot)
    x0s, us, qm, counts = [], [], [], []
    for lg, first, length in windows:
        count = length // NODE_STEPS
        u = np.clip(lg.get("u", names)[first : first + length], lo, hi)  # (length, n)
        us.append(u.T)  # (n, NODE_STEPS * count): interval c holds columns c NODE_STEPS ...
        qm.append(lg.get("q", names)[first : first + length + 1 : NODE_STEPS].T)  # (n, count + 1)
        x0s.append(_start(ident, lg, first, count, cutoff))
        counts.append(count)
    xs = np.maximum(np.max(np.abs(np.hstack(x0s)), axis=1), 1e-6)[:, None]  # state scales (nx, 1)
    noise = _noise_level(windows, names, cutoff)
    k = len(refined)
    say(f"output-error refinement: {len(windows)} windows, {k} parameters, budget {budget:g} s")

    def left() -> float:
        return budget - (time.monotonic() - started)

    def out_of_time(before: float, after: float, iters: int, where: str) -> OutputError:
        return OutputError("equation-error", before, after, f"out of time (budget {budget:g} s) {where}", iters,
                           len(windows), labels)

    # The first solve (states alone) on the plant with the equation-error values as numbers: a far
    # smaller expression than with the parameters symbolic, so the consistency test is cheap and
    # the joint problem is only built when it is needed.
    p0 = ca.Function("p0", [ca.SX.sym("d", 0)], [ca.SX(p_of(np.zeros(k)))])
    states_only = _Solver(_interval(plant, p0, dt), 0, us, qm, counts, xs, n, say, started)
    start = np.concatenate([(x0 / xs).ravel(order="F") for x0 in x0s])
    w1, before, gap1, it1, stopped = states_only.solve(start, 0.0, budget / 3 - (time.monotonic() - started),
                                                        "the equation-error estimate's output error")
    if gap1 > GAP_TOL:
        # open gaps: `before` is no simulated output error, so nothing can be concluded from it (stopped
        # with the gaps closed, it is one, if not the least: the test below may only be pessimistic)
        return out_of_time(before, before, it1, f"in the first solve, its shooting gaps still open ({gap1:.2g})") \
            if stopped else OutputError("equation-error", before, before, f"the first solve's shooting gaps did not "
                                        f"close ({gap1:.2g})", it1, len(windows), labels)
    if before <= CONSISTENT * noise:
        return OutputError("equation-error", before, before,
                           f"skipped: the equation-error estimate already simulates q to the noise level "
                           f"({before:.3g} rad against the logged q's {noise:.3g} rad)", it1, len(windows), labels)
    if left() <= 1.0:
        return out_of_time(before, before, it1, "after the first solve")
    F = _interval(plant, p_of, dt)
    joint = _Solver(F, k, us, qm, counts, xs, n, say, started)
    if left() <= 1.0:
        return out_of_time(before, before, it1, "setting up the joint solve")
    w2, after, gap2, it2, stopped = joint.solve(np.concatenate([np.zeros(k), w1]), BOUND, left(),
                                                "states and parameters")
    iters = it1 + it2
    if gap2 > GAP_TOL and stopped:
        return out_of_time(before, after, iters, f"before the shooting gaps closed ({gap2:.2g})")
    if gap2 > GAP_TOL:
        return OutputError("equation-error", before, after, f"the shooting gaps did not close ({gap2:.2g})", iters,
                           len(windows), labels)
    if not after < before:
        return OutputError("equation-error", before, after, "the output error did not drop", iters, len(windows), labels)
    dv = w2[: len(refined)]
    sigma = _sigma(F, w2, xs, us, qm, counts, len(refined), nx, n)
    _apply(ident, refined, dv, sigma)
    return OutputError("output-error", before, after, "lower simulated output error", iters, len(windows), labels)


class _Solver:
    """The multiple-shooting problem of F over the windows, decision variables (delta (k,), each
    window's scaled node states), and its Ipopt solver (Gauss-Newton Hessian, the monitor)."""

    def __init__(self, F: ca.Function, k: int, us: list, qm: list, counts: list[int], xs: np.ndarray, n: int,
                 say: Callable[[str], None], started: float) -> None:
        nx = xs.shape[0]
        d = ca.MX.sym("d", k)
        zs = [ca.MX.sym(f"z{w}", nx, c + 1) for w, c in enumerate(counts)]
        gaps, res = [], []
        qscale = Q_SCALE * np.sqrt(sum(q.size for q in qm))  # the objective is the mean square in units of Q_SCALE
        for z, u, q, c in zip(zs, us, qm, counts):
            x = z * ca.DM(xs)
            step = F.map(c)(x[:, :-1], ca.DM(u), ca.repmat(d, 1, c))
            gaps.append(ca.vec((x[:, 1:] - step) / ca.DM(xs)))
            res.append(ca.vec((x[:n, :] - ca.DM(q)) / qscale))
        r = ca.vertcat(*res)
        w = ca.vertcat(d, *[ca.vec(z) for z in zs])
        nlp = {"x": w, "f": 0.5 * ca.dot(r, r), "g": ca.vertcat(*gaps)}
        self.k, self.size = k, w.shape[0]
        self.zero_g = np.zeros(nlp["g"].shape[0])
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.tol": 1e-10, "ipopt.sb": "yes",
                "ipopt.max_iter": ITERATIONS}
        # Gauss-Newton: the objective is quadratic in the states, so its (constant) Hessian without the
        # constraints' curvature is the Gauss-Newton Hessian of the multiple-shooting problem: an exact
        # Hessian through the RK4 steps costs several times more and converges no better here.
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", nlp["g"].shape[0])
        hess = ca.triu(ca.hessian(nlp["f"], w)[0])
        opts["hess_lag"] = ca.Function("gn", [w, ca.MX.sym("p", 0), lam_f, lam_g], [lam_f * hess])
        self.monitor = _Monitor(self.size, self.zero_g.size, say, started)
        self.solver = ca.nlpsol("oe", "ipopt", nlp, opts | {"iteration_callback": self.monitor})
        say(f"output-error refinement: {k} parameters and {self.size - k} node states set up "
            f"({time.monotonic() - started:.1f} s)")

    def solve(self, w0: np.ndarray, bound: float, seconds: float, stage: str) -> tuple[np.ndarray, float, float, int, bool]:
        """(w, RMS q error [rad], largest scaled gap, iterations, stopped at the deadline) from w0, |delta| <= bound."""
        self.monitor.start(stage, seconds)
        lbx, ubx = np.full(self.size, -np.inf), np.full(self.size, np.inf)
        lbx[: self.k], ubx[: self.k] = -bound, bound
        sol = self.solver(x0=w0, lbx=lbx, ubx=ubx, lbg=self.zero_g, ubg=self.zero_g)
        wv = sol["x"].full().ravel()
        gap = float(np.max(np.abs(sol["g"].full()))) if self.zero_g.size else 0.0
        rms = Q_SCALE * float(np.sqrt(2 * float(sol["f"])))
        return wv, rms, gap, int(self.solver.stats()["iter_count"]), self.monitor.stopped


class _Monitor(ca.Callback):
    """Ipopt's iteration callback: a progress line every PROGRESS_EVERY s (iteration, RMS q error,
    elapsed), and the stop at the solve's deadline (a non-zero return ends Ipopt: user stop)."""

    def __init__(self, nx: int, ng: int, say: Callable[[str], None], started: float) -> None:
        ca.Callback.__init__(self)
        self.nx, self.ng, self.say, self.started = nx, ng, say, started
        self.start("", float("inf"))
        self.construct(f"oe_monitor_{id(self)}", {})

    def start(self, stage: str, seconds: float) -> None:
        """A new solve: its name for the progress lines and its wall-clock allowance [s]."""
        self.stage, self.count, self.stopped = stage, 0, False
        self.last = time.monotonic()
        self.deadline = self.last + seconds

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg: list) -> list:
        self.count += 1
        now = time.monotonic()
        if now - self.last >= PROGRESS_EVERY:
            self.last = now
            rms = Q_SCALE * float(np.sqrt(2 * float(arg[1])))
            self.say(f"output-error refinement ({self.stage}): iteration {self.count}, RMS q error {rms:.3g} rad, "
                     f"{now - self.started:.0f} s")
        if now > self.deadline:
            self.stopped = True
            return [1]
        return [0]


def _noise_level(windows, names: list[str], cutoff: float) -> float:
    """RMS [rad] of the logged q minus its zero-phase low-passed self over the windows: the noise
    the output error cannot go below."""
    parts = []
    for lg, first, length in windows:
        q = lg.get("q", names)
        parts.append((q - lowpass(q, lg.sample_time, cutoff))[first : first + length])
    return float(np.sqrt(np.mean(np.concatenate(parts) ** 2)))


def _sigma(F: ca.Function, w: np.ndarray, xs: np.ndarray, us: list, qm: list, counts: list[int], k: int,
           nx: int, n: int) -> np.ndarray:
    """sigma of delta (k,): Gauss-Newton covariance of the single-shooting node outputs (module docstring)."""
    x_in, u_in, d_in = ca.MX.sym("x", nx), ca.MX.sym("U", n, NODE_STEPS), ca.MX.sym("d", k)
    out = F(x_in, u_in, d_in)
    jf = ca.Function("JF", [x_in, u_in, d_in], [ca.jacobian(out, x_in), ca.jacobian(out, d_in)])
    delta = w[:k]
    at = k
    blocks, resid = [], []
    total_w = len(counts)
    for wi, (u, q, c) in enumerate(zip(us, qm, counts)):
        x = (w[at : at + nx * (c + 1)].reshape(c + 1, nx).T) * xs
        at += nx * (c + 1)
        sx, sd = np.eye(nx), np.zeros((nx, k))
        rows = np.zeros((n * (c + 1), nx * total_w + k))
        for node in range(c + 1):
            rows[n * node : n * node + n, nx * wi : nx * wi + nx] = sx[:n]
            rows[n * node : n * node + n, nx * total_w :] = sd[:n]
            if node < c:
                ax, ad = jf(x[:, node], u[:, NODE_STEPS * node : NODE_STEPS * node + NODE_STEPS], delta)
                ax, ad = ax.full(), ad.full()
                sx, sd = ax @ sx, ax @ sd + ad
        blocks.append(rows)
        resid.append((x[:n] - q).T.ravel())
    jac, r = np.vstack(blocks), np.concatenate(resid)
    s2 = float(r @ r) / max(r.size - jac.shape[1], 1)
    norms = np.where(np.linalg.norm(jac, axis=0) > 0, np.linalg.norm(jac, axis=0), 1.0)
    cov = s2 * np.linalg.pinv((jac / norms).T @ (jac / norms)) / np.outer(norms, norms)
    return np.sqrt(np.maximum(np.diag(cov)[-k:], 0.0))


def _apply(ident, refined: list[_Refined], delta: np.ndarray, sigma: np.ndarray) -> None:
    """Write the refined values into ident: estimates (value, sigma), the base parameters, pi, theta."""
    from .fit import K_SIGMA

    fit, robot = ident.fit, ident.model.description
    kinds = actuators.kinds_of(robot)
    names = [j.name for j in robot.joints]
    for r, dv, sd in zip(refined, delta, sigma):
        value, sig = r.value * (1 + dv), abs(r.value) * sd
        e = ident.estimates[r.index]
        ident.estimates[r.index] = replace(e, value=float(value), sigma=float(sig),
                                           identifiable=bool(abs(value) > K_SIGMA * sig) and not e.reason)
        if e.joint is not None:
            j = names.index(e.joint)
            if e.key in kinds[j].ident_theta:
                fit.theta[j][kinds[j].ident_theta.index(e.key)] = value
    if fit.base is not None:
        rank = fit.base.rank
        rows = fit.base.matrix(fit.free.size)
        beta = rows @ ident.pi[fit.free]
        for r, dv in zip(refined, delta):
            if r.index < rank:
                beta[r.index] = r.value * (1 + dv)
        fit.beta = beta
        ok = np.array([e.identifiable for e in ident.estimates[:rank]])
        ident.pi = project(ident.pi0, fit.free, rows[ok], beta[ok], len(names))
