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
from ..rig import RigEffects
from ..rig.delay import DelayLine
from ..rig.encoder import Readout
from ..rig.jitter import SENSOR_STREAM, offsets
from ..rig.valve import Valve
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
    controllers ((N, 4n) with d-hat for the estimator of measured [q, tau], docs/estimator.md; else
    None); y (N, ny): what the controller was given (after ``sensor``).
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
    measured: tuple[str, ...] = ()  # the blocks of y, e.g. ("q", "qd", "qdd")
    u_act: Array | None = None  # (N, n) the actuator's input at t_k (after the rig's delay and valve)
    tau_m: Array | None = None  # (N, n) the actuator torque as the rig's pressure/torque sensor measured it

    def measured_signal(self, name: str) -> Array:
        """The block `name` ("q", "qd" or "qdd") of y (N, n): what the controller was given, where
        traj.q, traj.qd, traj.qdd are the true plant's."""
        if self.y is None or name not in self.measured:
            raise KeyError(f"{name!r} was not measured (measured: {', '.join(self.measured) or 'nothing'})")
        n = self.q.shape[1]
        k = self.measured.index(name)
        return self.y[:, k * n : (k + 1) * n]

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
    """The plant's functions at one parameter vector p, numerically (p folded into constants).

    With a valve (smcgen.rig.valve) the integrated state is z = (x, v): the plant's state and the
    valves'; the plant's input is then the valves' output v[:n] and u their input.
    """

    def __init__(self, plant: Plant, p: Array, valve: Valve | None = None) -> None:
        x, u = ca.SX.sym("x", plant.nx), ca.SX.sym("u", plant.n)
        pv = ca.DM(p)
        if valve is None:
            z, rhs = x, plant.rhs(x, u, pv)
        else:
            v = ca.SX.sym("v", valve.states(plant.n))
            z, rhs = ca.vertcat(x, v), ca.vertcat(plant.rhs(x, valve.output(v, u, plant.n), pv),
                                                  valve.rate(v, u, plant.n))
        self._rhs = ca.Function("rhs", [z, u], [rhs])
        self._signals = ca.Function("signals", [x, u], plant.signals(x, u, pv))

    def rhs(self, x: Array, u: Array) -> Array:
        return self._rhs(x, u).full()[:, 0]

    def signals(self, x: Array, u: Array) -> dict[str, Array]:
        return {name: v.full()[:, 0] for name, v in zip(SIGNALS, self._signals(x, u))}


def _reaching(z: Array, nx: int, valve: Valve | None, delayed: Array) -> Array:
    """What reaches the actuators (n,): the valve's output where a joint has one, else the
    delay line's command."""
    if valve is None:
        return delayed
    n = len(delayed)
    return np.where(valve.valved, z[nx : nx + n], delayed)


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
    rig: RigEffects | None = None,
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
    rig: the test rig's effects (smcgen.rig.RigEffects, e.g. ``smcgen.rig.rig_of(robot.description)``);
        default none. Its valve adds plant states, its delay events at t_k + d (both integrated
        exactly: the solver stops at every arrival), its encoder quantises the measured q (q̇, q̈
        by differences), its friction sets the plant's rig_* parameters, its jitter moves t_k.

    y_k stacks the robot file's measured signals (controller.measured, e.g. q, qd, qdd) at t_k;
    qdd is the plant's acceleration at t_k under the command held until then (u_{k-1}, 0 before
    the first: what the batch C measures too; it differs from the recorded qdd, taken under u_k,
    only on torque joints' rows). Returns a :class:`Trajectory` of N = round(duration/T_s) + 1
    samples (t_0 = 0 ... t_{N-1} = duration).
    """
    n = robot.n
    plant: Plant = robot.plant
    p = plant.defaults if params is None else np.asarray(params, dtype=float).reshape(plant.layout.size)
    fx = rig if rig is not None and not rig.ideal else None
    offsets_p = plant.layout.offsets()
    if fx is not None and fx.plant_values():
        p = p.copy()
        for name, value in fx.plant_values().items():
            a, size = offsets_p[name]
            p[a : a + size] = value
    valve = fx.valve if fx is not None else None
    bound = _Bound(plant, p, valve)
    step: Step = controller_step.step if hasattr(controller_step, "step") else controller_step
    if reset and hasattr(controller_step, "reset"):
        controller_step.reset()
    Ts = float(sample_time or getattr(controller_step, "sample_time", None) or robot.description.controller.sample_time)
    n_samples = int(round(duration / Ts)) + 1
    u_min, u_max = (p[offsets_p[k][0] : offsets_p[k][0] + n].copy() for k in ("u_min", "u_max"))
    records = ("u_raw", "s", "status", "xhat", "y", "u_act", "tau_m")
    has = {k: hasattr(controller_step, k) for k in records}
    has["y"] = True
    has["u_act"] = fx is not None
    has["tau_m"] = fx is not None and fx.sensor is not None

    timed = fx is not None and fx.timed
    times = np.arange(n_samples) * Ts + (offsets(fx.jitter, n_samples, fx.seed) if fx is not None else 0.0)
    line = DelayLine(fx.delay, n) if timed else None
    readout = Readout(fx.encoder_step, Ts) if fx is not None and fx.encoder_step is not None else None
    sensor_rng = np.random.default_rng([fx.seed, SENSOR_STREAM]) if fx is not None else None

    start = np.zeros(n) if q0 is None else np.asarray(q0, dtype=float).reshape(n)
    nv = valve.states(n) if valve is not None else 0
    z = np.concatenate([plant.rest(start, p).full()[:, 0], np.zeros(nv)])  # the valves start at rest
    atol_z = atol * np.concatenate([plant.atol_scale, np.ones(nv)])
    out: dict[str, list[Any]] = {k: [] for k in ("t", *SIGNALS, "x", "u", "q_d", "qd_d", "qdd_d", "qddd_d", *records)}
    first_step: float | None = Ts
    held = np.zeros(n)  # the command the plant runs on when it is measured (none before the first)
    for k in range(n_samples):
        t = float(times[k])
        ref = at(reference, k * Ts, n)  # the controller's clock: it does not see the jitter
        x = z[: plant.nx]
        # qdd at t_k, before the new command: of a torque joint it depends on the one acting until
        # then (the held one, the delay line's or the valve's output), as the batch C has it.
        before = _reaching(z, plant.nx, valve, line.active()) if line is not None else held
        sig = bound.signals(x, before)
        seen = dict(sig) if readout is None else {**sig, **readout(sig["q"], sig["qd"], sig["qdd"])}
        if has["tau_m"]:  # the rig's pressure/torque sensor: what a measured tau reads
            seen["tau"] = fx.sensor.measure(sig["tau"], sensor_rng)
        y = np.concatenate([seen[name] for name in plant.measured])
        if sensor is not None:
            y = np.asarray(sensor(y), dtype=float).reshape(y.shape)
        u = np.array(step(y, np.concatenate(ref)), dtype=float).reshape(n)
        if not np.all(np.isfinite(u)):
            raise SimulationError(f"non-finite command {u} at t = {t:.6g} s (sample {k}), y = {y}")
        if enforce_limits:
            u = np.clip(u, u_min, u_max)
        if line is not None:
            line.push(t, u)
        acting = _reaching(z, plant.nx, valve, line.active()) if line is not None else u
        if not plant.command_free:  # a torque joint's qdd depends on the command acting now
            sig = bound.signals(x, acting)
        held = u
        for name in SIGNALS:
            out[name].append(sig[name])
        out["x"].append(x.copy())
        out["t"].append(t)
        out["u"].append(u)
        for name, r in zip(("q_d", "qd_d", "qdd_d", "qddd_d"), ref):
            out[name].append(r)
        values = {"y": y, "u_act": acting, "tau_m": seen["tau"] if has["tau_m"] else None}
        for name in records:
            if has[name]:
                value = values[name] if name in values else getattr(controller_step, name)
                out[name].append(np.array(value, dtype=float if name != "status" else int))
        if k == n_samples - 1:
            break
        pieces = line.segments(t, float(times[k + 1])) if line is not None else [(t, t + Ts, u)]
        for a, b, held in pieces:
            if not timed:
                a, b = 0.0, Ts  # exactly one sample, as without a rig
            if b <= a:
                continue
            sol = solve_ivp(  # the plant is time-invariant: integrate on [0, b - a] in local time
                lambda _t, w, h=held: bound.rhs(w, h), (0.0, b - a), z, method=method, rtol=rtol, atol=atol_z,
                first_step=None if first_step is None else min(first_step, b - a),
            )
            if not sol.success or not np.all(np.isfinite(sol.y[:, -1])):
                raise SimulationError(f"plant integration failed on [{t:.6g}, {times[k + 1]:.6g}] s: {sol.message}")
            z = sol.y[:, -1]
            # Start the next piece with the largest step this one accepted (its length when one step
            # did): the error control is unchanged, the solver's own initial-step guess is just skipped.
            first_step = min(Ts, float(np.max(np.diff(sol.t)))) if len(sol.t) > 1 else None

    arrays = {k: np.array(v) for k, v in out.items() if k not in records}
    extra = {k: np.array(out[k]) if has[k] else None for k in records}
    return Trajectory(sample_time=Ts, u_min=u_min, u_max=u_max, measured=tuple(plant.measured), **arrays, **extra)
