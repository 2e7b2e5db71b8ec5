"""Reference closed-loop simulator: the true plant integrated between samples, the command held.

The loop is the sampled one of equations.md §3.3: at sample k (t_k = k T_s) the measurement y_k is
taken from the plant state, the controller computes u_k = law(y_k, ref(t_k)), and u_k is applied
unchanged on [t_k, t_{k+1}) (zero-order hold, no computation delay). Between samples the plant is
integrated by SciPy ``solve_ivp`` (DOP853, rtol 1e-10, atol 1e-12 by default).

Plants (true parameters of the robot file):

- pneumatic (§2.1), state x = (q, qd, tau):  M qdd = tau - C qd - G - Fv,  taudot = J i - B tau - E qd
- torque (§2.3), state x = (q, qd):          M qdd = u - C qd - G - Fv
- with any hydraulic joint (§2.2), state x = (q, qd, a), a = P (hydraulic) or tau (pneumatic):
  the physical chain of :class:`smcgen.plant.ThirdOrderPlant` (orifice law with its clamp,
  continuity equation, |P| <= P_s), tau = J_p A_2 P

Typical use::

    robot = smcgen.load("examples/pneumatic_leg.yaml")
    ctl = smcgen.load_controller(smcgen.build("examples/pneumatic_leg.yaml", out="build/leg"))
    traj = simulate(robot, ctl, sine_reference(0.2, np.pi), duration=4.0)
    print(metrics(traj, window=(1.0, None)).summary(amplitude=0.2))
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Callable, Sequence

import numpy as np
from scipy.integrate import solve_ivp

from .actuators import command_ranges, kinds_of
from .errors import SmcgenError

Array = np.ndarray
# ref(t) -> (q_d, qd_d, qdd_d, qddd_d), each (n,) (or broadcastable to it), or one (4n,) array.
Reference = Callable[[float], Any]
Step = Callable[[Array, Array], Array]


class SimulationError(SmcgenError):
    """The closed loop could not be simulated (non-finite command, integrator failure)."""


# --------------------------------------------------------------------------- references


@dataclass(frozen=True)
class SineReference:
    """q_d(t) = offset + amplitude sin(omega t + phase), per joint; derivatives to the 4th.

    ``ref(t)`` returns (q_d, qd_d, qdd_d, qddd_d), each of the broadcast shape of the parameters.
    """

    amplitude: Array
    omega: Array
    offset: Array
    phase: Array

    def derivative(self, t: float, order: int) -> Array:
        """d^order q_d / dt^order at t (order 0..4)."""
        if not 0 <= order <= 4:
            raise ValueError(f"order {order} is not in 0..4")
        w, arg = self.omega, self.omega * t + self.phase
        # d^k/dt^k sin(arg) = w^k sin(arg + k pi/2)
        val = self.amplitude * w**order * np.sin(arg + order * np.pi / 2)
        return val + (self.offset if order == 0 else 0.0)

    def __call__(self, t: float) -> tuple[Array, Array, Array, Array]:
        return tuple(self.derivative(t, k) for k in range(4))  # type: ignore[return-value]


def sine_reference(
    amplitude: float | Sequence[float],
    omega: float | Sequence[float],
    offset: float | Sequence[float] = 0.0,
    phase: float | Sequence[float] = 0.0,
) -> SineReference:
    """q_d = offset + A sin(w t + phase) with its first three derivatives (and the 4th by ``.derivative``).

    Scalars apply to every joint; sequences give one value per joint.
    """
    arr = lambda v: np.atleast_1d(np.asarray(v, dtype=float))  # noqa: E731
    return SineReference(arr(amplitude), arr(omega), arr(offset), arr(phase))


# --------------------------------------------------------------------------- plant


class Plant:
    """The true plant as an ODE x_dot = rhs(x, u), with the measured signals it produces.

    ``forward_dynamics(q, qd, tau) -> qdd`` and ``gravity(q) -> G`` are (n,) -> (n,) maps;
    J, B, E (n,) make it pneumatic (state (q, qd, tau), 3n), None makes it direct torque (state 2n).
    """

    def __init__(
        self,
        n: int,
        forward_dynamics: Callable[[Array, Array, Array], Array],
        gravity: Callable[[Array], Array],
        J: Array | None = None,
        B: Array | None = None,
        E: Array | None = None,
    ) -> None:
        self.n = n
        self.forward_dynamics = forward_dynamics
        self.gravity = gravity
        self.pneumatic = J is not None
        if self.pneumatic:
            self.J, self.B, self.E = (np.asarray(v, dtype=float).reshape(n) for v in (J, B, E))
        self.nx = 3 * n if self.pneumatic else 2 * n

    @property
    def has_actuator_state(self) -> bool:
        """True when qdd follows from the state alone (the torque is a state, not the command)."""
        return self.pneumatic

    def atol_scale(self) -> float:
        """Factor on the integrator's absolute tolerance (per state entry, or one for all)."""
        return 1.0

    @classmethod
    def from_robot(cls, robot: Any) -> Any:
        """The plant of a RobotModel with its TRUE parameters (from the robot file).

        A robot with a hydraulic joint gets a :class:`smcgen.plant.ThirdOrderPlant` (physical state).
        """
        n = robot.n
        if any(k.name == "hydraulic" for k in kinds_of(robot.description)):
            from .plant import ThirdOrderPlant

            return ThirdOrderPlant(robot)
        fd = getattr(robot, "forward_dynamics", None)
        if fd is None:

            def fd(q: Array, qd: Array, tau: Array) -> Array:
                return np.linalg.solve(robot.M(q), tau - robot.C(q, qd) @ qd - robot.G(q) - robot.Fv(qd))

        joints = robot.description.joints
        kind = joints[0].actuator.type
        if kind == "pneumatic":
            J, B, E = (np.array([getattr(j.actuator, k) for j in joints], dtype=float) for k in "JBE")
            return cls(n, _vector(fd, n), _vector(robot.G, n), J, B, E)
        if kind == "torque":
            return cls(n, _vector(fd, n), _vector(robot.G, n))
        raise SimulationError(f"no plant model for actuator type {kind!r}")

    def tau(self, x: Array, u: Array) -> Array:
        """Actuator torque (n,): the state's tau (pneumatic) or the command (torque)."""
        return x[2 * self.n :] if self.pneumatic else u

    def rhs(self, x: Array, u: Array) -> Array:
        """x_dot (nx,) for state x (nx,) and held command u (n,)."""
        n = self.n
        q, qd = x[:n], x[n : 2 * n]
        tau = self.tau(x, u)
        qdd = self.forward_dynamics(q, qd, tau)
        if not self.pneumatic:
            return np.concatenate([qd, qdd])
        return np.concatenate([qd, qdd, self.J * u - self.B * tau - self.E * qd])

    def initial_state(self, q0: Array) -> Array:
        """At rest at q0; pneumatic torque balancing gravity (tau = G(q0))."""
        rest = [q0, np.zeros(self.n)]
        return np.concatenate(rest + ([self.gravity(q0)] if self.pneumatic else []))

    def signals(self, x: Array, u: Array) -> dict[str, Array]:
        """q, qd, qdd, tau (n,) each at state x with command u."""
        n = self.n
        q, qd, tau = x[:n], x[n : 2 * n], self.tau(x, u)
        return {"q": q, "qd": qd, "qdd": self.forward_dynamics(q, qd, tau), "tau": tau}


def _vector(f: Callable[..., Any], n: int) -> Callable[..., Array]:
    return lambda *args: np.asarray(f(*args), dtype=float).reshape(n)


# --------------------------------------------------------------------------- trajectory


@dataclass(frozen=True)
class Trajectory:
    """One closed-loop run, sampled at t_k = k T_s (N samples, n joints).

    t (N,); q, qd, qdd, tau (N, n): plant signals at t_k (tau: pneumatic state, or the applied
    torque); u (N, n): command applied on [t_k, t_{k+1}) (after actuator limits, if enforced);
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
    u: Array
    q_d: Array
    qd_d: Array
    qdd_d: Array
    qddd_d: Array
    sample_time: float
    u_min: Array  # actuator range (n,) from the robot file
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
        tol = 1e-9 * self.sample_time
        hi = np.inf if t1 is None else t1 + tol
        return (self.t >= t0 - tol) & (self.t <= hi)


def _read_ref(reference: Reference, t: float, n: int) -> list[Array]:
    r = reference(t)
    if isinstance(r, np.ndarray) and r.ndim == 1 and r.shape[0] == 4 * n:
        parts = [r[k * n : (k + 1) * n] for k in range(4)]
    else:
        parts = list(r)
        if len(parts) != 4:
            raise ValueError("reference(t) must give (q_d, qd_d, qdd_d, qddd_d) or one (4n,) array")
    return [np.broadcast_to(np.asarray(p, dtype=float), (n,)).copy() for p in parts]


def _actuator_range(robot: Any) -> tuple[Array, Array]:
    lo, hi = command_ranges(robot.description)
    return np.array(lo, dtype=float), np.array(hi, dtype=float)


def simulate(
    robot: Any,
    controller_step: Any,
    reference: Reference,
    duration: float,
    sample_time: float | None = None,
    q0: Sequence[float] | None = None,
    *,
    plant: Plant | None = None,
    enforce_limits: bool = True,
    reset: bool = True,
    method: str = "DOP853",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    sensor: Callable[[Array], Array] | None = None,
) -> Trajectory:
    """Simulate the sampled closed loop for ``duration`` seconds.

    robot: a RobotModel (smcgen.load); its true model is the plant unless ``plant`` is given.
    controller_step: a Controller (smcgen.load_controller: its .step is called, and .u_raw, .s,
        .status are recorded after every step; .reset() is called first if ``reset``) or any
        callable (y (ny,), ref (4n,)) -> u (n,).
    reference: t -> (q_d, qd_d, qdd_d, qddd_d), e.g. :func:`sine_reference`.
    sample_time: T_s [s]; default the controller's .sample_time, else the robot file's.
    q0: initial joint positions (n,), default zeros; the plant starts at rest there (§ case studies).
    enforce_limits: clip the applied command to the actuator range of the robot file (what the
        hardware does); the controller's own saturation is recorded separately in u_raw/status.
    sensor: y (ny,) -> y as measured (noise, quantisation), applied at every sample before the step.

    y_k stacks the robot file's measured signals (controller.measured, e.g. q, qd, qdd) at t_k;
    qdd is the plant's acceleration at t_k. Returns a :class:`Trajectory` of N = round(duration/T_s) + 1
    samples (t_0 = 0 ... t_{N-1} = duration).
    """
    n = robot.n
    plant = plant or Plant.from_robot(robot)
    step: Step = controller_step.step if hasattr(controller_step, "step") else controller_step
    if reset and hasattr(controller_step, "reset"):
        controller_step.reset()
    Ts = float(sample_time or getattr(controller_step, "sample_time", None) or robot.description.controller.sample_time)
    measured = list(robot.description.controller.measured)
    n_samples = int(round(duration / Ts)) + 1
    u_min, u_max = _actuator_range(robot)
    records = ("u_raw", "s", "status", "xhat", "y")
    has = {k: hasattr(controller_step, k) for k in records}
    has["y"] = True

    x = plant.initial_state(np.zeros(n) if q0 is None else np.asarray(q0, dtype=float).reshape(n))
    atol = atol * plant.atol_scale()
    out: dict[str, list[Any]] = {k: [] for k in ("t", "q", "qd", "qdd", "tau", "u", "q_d", "qd_d", "qdd_d", "qddd_d", *records)}
    first_step: float | None = Ts
    for k in range(n_samples):
        t = k * Ts
        ref = _read_ref(reference, t, n)
        sig = plant.signals(x, np.zeros(n))  # q, qd and (pneumatic) qdd do not depend on u
        y = np.concatenate([sig[name] for name in measured])
        if sensor is not None:
            y = np.asarray(sensor(y), dtype=float).reshape(y.shape)
        u = np.array(step(y, np.concatenate(ref)), dtype=float).reshape(n)
        if not np.all(np.isfinite(u)):
            raise SimulationError(f"non-finite command {u} at t = {t:.6g} s (sample {k}), y = {y}")
        if enforce_limits:
            u = np.clip(u, u_min, u_max)
        if not plant.has_actuator_state:  # the torque plant's qdd depends on the command just computed
            sig = plant.signals(x, u)
        for name in ("q", "qd", "qdd", "tau"):
            out[name].append(np.array(sig[name]))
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
            lambda _t, z: plant.rhs(z, u), (0.0, Ts), x, method=method, rtol=rtol, atol=atol, first_step=first_step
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


# --------------------------------------------------------------------------- metrics


@dataclass(frozen=True)
class Metrics:
    """Figures of one run, per joint (n,) each.

    max_abs_e, rms_e: tracking error over ``window``; mean_abs_du: mean |u_k - u_{k-1}| over pairs
    of samples both in ``window``; saturated_share: share of samples in ``saturation_window`` where
    the command was clipped (u != u_raw when u_raw was recorded, else u at the actuator range).
    """

    window: tuple[float, float | None]
    saturation_window: tuple[float, float | None]
    max_abs_e: Array
    rms_e: Array
    mean_abs_du: Array
    saturated_share: Array

    def as_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def summary(self, amplitude: float | Sequence[float] | None = None, unit: str = "") -> str:
        """One line per figure; with ``amplitude`` the errors also in % of it."""
        fmt = lambda a: "[" + ", ".join(f"{v:.4g}" for v in np.atleast_1d(a)) + "]"  # noqa: E731
        lines = [f"max|e| {fmt(self.max_abs_e)} rad, rms e {fmt(self.rms_e)} rad over t in {self.window}"]
        if amplitude is not None:
            amp = np.asarray(amplitude, dtype=float)
            lines.append(f"max|e| {fmt(100 * self.max_abs_e / amp)} % of amplitude")
        lines.append(f"saturated {fmt(100 * self.saturated_share)} % of samples in {self.saturation_window}")
        lines.append(f"mean|du| {fmt(self.mean_abs_du)} {unit} over {self.window}".rstrip())
        return "\n".join(lines)


def metrics(
    traj: Trajectory,
    window: tuple[float, float | None] = (0.0, None),
    saturation_window: tuple[float, float | None] = (0.0, None),
) -> Metrics:
    """Tracking, saturation and smoothness figures of a run (see :class:`Metrics`)."""
    mask = traj.window(*window)
    if not mask.any():
        raise ValueError(f"no sample in window {window}")
    e = traj.e[mask]
    pairs = mask[1:] & mask[:-1]
    du = np.abs(np.diff(traj.u, axis=0))[pairs]
    if traj.u_raw is not None:
        clipped = traj.u != traj.u_raw
    else:
        clipped = (traj.u <= traj.u_min) | (traj.u >= traj.u_max)
    sat = clipped[traj.window(*saturation_window)]
    return Metrics(
        window=window,
        saturation_window=saturation_window,
        max_abs_e=np.max(np.abs(e), axis=0),
        rms_e=np.sqrt(np.mean(e**2, axis=0)),
        mean_abs_du=du.mean(axis=0) if len(du) else np.full(traj.u.shape[1], np.nan),
        saturated_share=sat.mean(axis=0),
    )
