"""Reference closed-loop simulator: the true plant integrated between samples, the command held.

The loop is the sampled one of docs/equations.md §3.3: at sample k (t_k = k T_s) the measurement y_k is
taken from the plant state, the controller computes u_k = law(y_k, ref(t_k)), and u_k is applied
unchanged on [t_k, t_{k+1}) (zero-order hold, no computation delay). Between samples the plant is
integrated by SciPy ``solve_ivp`` (DOP853, rtol 1e-10, atol 1e-12 by default, scaled per state
entry by its unit: the hydraulic pressure's tolerance is 1e8 times larger).

The plant is the robot's one plant (smcgen.model.plant: the rigid body and every joint's actuator
with its own state, e.g. the hydraulic chain in (q, qd, P)), with its parameter vector p: the
robot file's values, or any other (parameter errors, uncertainty draws).

Typical use::

    robot = smcgen.load("examples/pneumatic_leg.yaml")
    ctl = smcgen.load_controller(smcgen.build("examples/pneumatic_leg.yaml", out="build/leg"))
    traj = simulate(robot, ctl, Sine(0.2, np.pi), duration=4.0)
    print(metrics(traj, after=1.0).summary(amplitude=0.2))
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Callable, Sequence

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from ..errors import SimulationError
from ..model.plant import SIGNALS, Plant
from .metrics import window_mask
from .references import Reference, at

Array = np.ndarray
Step = Callable[[Array, Array], Array]



@dataclass(frozen=True)
class Trajectory:
    """One closed-loop run, sampled at t_k = k T_s (N samples, n joints).

    t (N,); q, qd, qdd, tau (N, n): plant signals at t_k (tau: the actuators' torque);
    x (N, nx): the plant state (smcgen.model.plant: q, qd, then the actuator states);
    u (N, n): command applied on [t_k, t_{k+1}) (after actuator limits, if enforced);
    u_raw, s (N, n) and status (N,): the controller's unsaturated command, surface and status bits,
    where the step object exposes them (else None); q_d, qd_d, qdd_d, qddd_d (N, n): reference.
    xhat (N, 3n): the observer's estimate (q, qd, qdd)-hat after each step, for position-only
    controllers (else None); y (N, ny): what the controller was given (after ``sensor``).
    """

    t: Array
    q: Array
    qd: Array
    qdd: Array
    tau: Array
    x: Array
    u: Array
    q_d: Array
    qd_d: Array
    qdd_d: Array
    qddd_d: Array
    sample_time: float
    u_min: Array  # actuator range (n,) of the plant
    u_max: Array
    u_raw: Array | None = None
    s: Array | None = None
    status: Array | None = None
    xhat: Array | None = None
    y: Array | None = None

    def __post_init__(self) -> None:
        for f in fields(self):  # frozen means frozen: the arrays are read-only too
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray):
                value.flags.writeable = False

    @property
    def e(self) -> Array:
        """Tracking error q - q_d (N, n)."""
        return self.q - self.q_d

    @property
    def ed(self) -> Array:
        return self.qd - self.qd_d

    def window(self, t0: float = 0.0, t1: float | None = None) -> Array:
        """Boolean mask (N,) of the samples with t0 <= t_k <= t1 (to rounding)."""
        return window_mask(self.t, self.sample_time, t0, t1)


class _Bound:
    """The plant's functions at one parameter vector p, numerically (p folded into constants)."""

    def __init__(self, plant: Plant, p: Array) -> None:
        x, u = ca.SX.sym("x", plant.nx), ca.SX.sym("u", plant.n)
        pv = ca.DM(p)
        self._rhs = ca.Function("rhs", [x, u], [plant.rhs(x, u, pv)])
        self._signals = ca.Function("signals", [x, u], plant.signals(x, u, pv))

    def rhs(self, x: Array, u: Array) -> Array:
        return self._rhs(x, u).full()[:, 0]

    def signals(self, x: Array, u: Array) -> dict[str, Array]:
        return {name: v.full()[:, 0] for name, v in zip(SIGNALS, self._signals(x, u))}


def simulate(
    robot: Any,
    controller_step: Any,
    reference: Reference,
    duration: float,
    sample_time: float | None = None,
    q0: Sequence[float] | None = None,
    *,
    params: Array | None = None,
    enforce_limits: bool = True,
    reset: bool = True,
    method: str = "DOP853",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    sensor: Callable[[Array], Array] | None = None,
) -> Trajectory:
    """Simulate the sampled closed loop for ``duration`` seconds.

    robot: a RobotModel (smcgen.load); its plant (``robot.plant``) is simulated.
    controller_step: a Controller (smcgen.load_controller: its .step is called, and .u_raw, .s,
        .status, .xhat are recorded after every step; .reset() is called first if ``reset``) or
        any callable (y (ny,), ref (4n,)) -> u (n,).
    reference: t -> (q_d, qd_d, qdd_d, qddd_d), e.g. :class:`smcgen.sim.Sine`.
    sample_time: T_s [s]; default the controller's .sample_time, else the robot file's.
    q0: initial joint positions (n,), default zeros; the plant starts at rest there.
    params: the plant's parameter vector p (np,) (``robot.plant.params(...)``); default the
        robot file's values. Its u_min, u_max are the actuator range.
    enforce_limits: clip the applied command to the actuator range (what the hardware does);
        the controller's own saturation is recorded separately in u_raw/status.
    sensor: y (ny,) -> y as measured (noise, quantisation), applied at every sample before the step.

    y_k stacks the robot file's measured signals (controller.measured, e.g. q, qd, qdd) at t_k;
    qdd is the plant's acceleration at t_k under the command held until then (u_{k-1}, 0 before
    the first: what the batch C measures too; it differs from the recorded qdd, taken under u_k,
    only on torque joints' rows). Returns a :class:`Trajectory` of N = round(duration/T_s) + 1
    samples (t_0 = 0 ... t_{N-1} = duration).
    """
    n = robot.n
    plant: Plant = robot.plant
    p = plant.defaults if params is None else np.asarray(params, dtype=float).reshape(plant.layout.size)
    bound = _Bound(plant, p)
    step: Step = controller_step.step if hasattr(controller_step, "step") else controller_step
    if reset and hasattr(controller_step, "reset"):
        controller_step.reset()
    Ts = float(sample_time or getattr(controller_step, "sample_time", None) or robot.description.controller.sample_time)
    n_samples = int(round(duration / Ts)) + 1
    offsets = plant.layout.offsets()
    u_min, u_max = (p[offsets[k][0] : offsets[k][0] + n].copy() for k in ("u_min", "u_max"))
    records = ("u_raw", "s", "status", "xhat", "y")
    has = {k: hasattr(controller_step, k) for k in records}
    has["y"] = True

    start = np.zeros(n) if q0 is None else np.asarray(q0, dtype=float).reshape(n)
    x = plant.rest(start, p).full()[:, 0]
    atol_x = atol * plant.atol_scale
    out: dict[str, list[Any]] = {k: [] for k in ("t", *SIGNALS, "x", "u", "q_d", "qd_d", "qdd_d", "qddd_d", *records)}
    first_step: float | None = Ts
    held = np.zeros(n)  # the command the plant runs on when it is measured (none before the first)
    for k in range(n_samples):
        t = k * Ts
        ref = at(reference, t, n)
        # qdd at t_k, before the new command: of a torque joint it depends on the held one (as the batch C).
        sig = bound.signals(x, held)
        y = np.concatenate([sig[name] for name in plant.measured])
        if sensor is not None:
            y = np.asarray(sensor(y), dtype=float).reshape(y.shape)
        u = np.array(step(y, np.concatenate(ref)), dtype=float).reshape(n)
        if not np.all(np.isfinite(u)):
            raise SimulationError(f"non-finite command {u} at t = {t:.6g} s (sample {k}), y = {y}")
        if enforce_limits:
            u = np.clip(u, u_min, u_max)
        if not plant.command_free:  # a torque joint's qdd depends on the command just computed
            sig = bound.signals(x, u)
        held = u
        for name in SIGNALS:
            out[name].append(sig[name])
        out["x"].append(x.copy())
        out["t"].append(t)
        out["u"].append(u)
        for name, r in zip(("q_d", "qd_d", "qdd_d", "qddd_d"), ref):
            out[name].append(r)
        for name in records:
            if has[name]:
                value = y if name == "y" else getattr(controller_step, name)
                out[name].append(np.array(value, dtype=float if name != "status" else int))
        if k == n_samples - 1:
            break
        sol = solve_ivp(  # the plant is time-invariant: integrate on [0, Ts] in local time
            lambda _t, z: bound.rhs(z, u), (0.0, Ts), x, method=method, rtol=rtol, atol=atol_x, first_step=first_step
        )
        if not sol.success or not np.all(np.isfinite(sol.y[:, -1])):
            raise SimulationError(f"plant integration failed on [{t:.6g}, {t + Ts:.6g}] s: {sol.message}")
        x = sol.y[:, -1]
        # Start the next interval with the largest step this one accepted (Ts when one step did):
        # the error control is unchanged, the solver's own initial-step guess is just skipped.
        first_step = min(Ts, float(np.max(np.diff(sol.t)))) if len(sol.t) > 1 else None

    arrays = {k: np.array(v) for k, v in out.items() if k not in records}
    extra = {k: np.array(out[k]) if has[k] else None for k in records}
    return Trajectory(sample_time=Ts, u_min=u_min, u_max=u_max, **arrays, **extra)
