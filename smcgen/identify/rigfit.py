"""The rig's valve and delay, with the joints' J, B, E, from a log that holds the actuator torque (docs/rig.md).

A log of a pneumatic joint on the rig holds the command u_k, the position q_k (so q̇) and the
torque τ_k (from the chamber pressures). Between them sit the rig's delay d and valve (first
order T, or second order f, ζ; or none) and the actuator τ̇ = J i_v − B τ − E q̇ (equations.md
§2.1). The fit is output error on τ: for candidate values the chain is simulated exactly per
sample — u held (zero-order hold, the delay split into whole samples and a fraction, as the rig
applies it), q̇ linear between samples (first-order hold) — from the log's first τ with the
valve at rest and 0 acting before the first command (the rig's own convention, as smcgen
simulate starts), and SciPy's least_squares minimises the τ residual over every joint and log
(one valve and one delay for the whole rig, as the rig section has). J, B, E of each joint may
be fitted with them: the equation-error J, B, E take u for the valve's output and are biased
by the lag (2–8 % with a 100 Hz valve and 1 ms delay).

Per sample the chain is linear with constant matrices, so it is one discrete state space
x_{k+1} = A x_k + G w_k, w_k = (u_{k−m−1}, u_{k−m}, q̇_k, slope_k), m the whole samples of
delay; its τ is computed by scipy.signal.lfilter (one transfer function per input), the first
τ's free response likewise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import expm
from scipy.optimize import least_squares
from scipy.signal import lfilter, ss2tf

from ..errors import IdentificationError

Array = np.ndarray
LAGS = 200  # samples of residual correlation in the sigmas (0.2 s at 1 kHz: the actuator's 1/B)


@dataclass(frozen=True)
class RigFit:
    """The identified valve and delay; rms: the τ residual's RMS [N m], rel: against τ's RMS.

    sigma: the standard deviation of each fitted value by name ("time_constant", "frequency",
    "damping", "delay", "<joint index>.J", ...); actuator: per joint (J, B, E) as fitted (or as
    given when not fitted).
    """

    order: int
    time_constant: float | None
    frequency: float | None
    damping: float | None
    delay: float
    rms: float
    rel: float
    sigma: dict[str, float] = field(default_factory=dict)
    actuator: tuple[tuple[float, float, float], ...] = ()

    def section(self) -> dict:
        """As the robot file's rig keys (valve, delay)."""
        valve = (None if self.order == 0 else {"time_constant": self.time_constant} if self.order == 1
                 else {"frequency": self.frequency, "damping": self.damping})
        return {"valve": valve, "delay": self.delay}


def _pieces(a: Array, b_u: Array, b_q: Array, h: float) -> Array:
    """e^{Ã h} of the chain with u constant and q̇ linear: states (x, u, q̇, q̈)."""
    n = a.shape[0]
    big = np.zeros((n + 3, n + 3))
    big[:n, :n], big[:n, n], big[:n, n + 1] = a, b_u, b_q
    big[n + 1, n + 2] = 1.0
    return expm(big * h)


def _chain(order: int, values: Array, J: float, B: float, E: float) -> tuple[Array, Array, Array]:
    """(A, b_u, b_q) of valve + actuator, states (i_v[, i̇_v], τ); order 0: no valve, state τ."""
    if order == 0:
        return np.array([[-B]]), np.array([J]), np.array([-E])
    if order == 1:
        T = values[0]
        a = np.array([[-1.0 / T, 0.0], [J, -B]])
        return a, np.array([1.0 / T, 0.0]), np.array([0.0, -E])
    w, z = 2.0 * math.pi * values[0], values[1]
    a = np.array([[0.0, 1.0, 0.0], [-w * w, -2.0 * z * w, 0.0], [J, 0.0, -B]])
    return a, np.array([0.0, w * w, 0.0]), np.array([0.0, 0.0, -E])


def _sample_map(order: int, values: Array, delay: float, ts: float, J: float, B: float,
                E: float) -> tuple[Array, Array, int]:
    """(A (s, s), G (s, 4), m): one sample of the chain, x_{k+1} = A x_k + G (u_{k-m-1}, u_{k-m}, q̇_k, slope_k)."""
    a, b_u, b_q = _chain(order, values, J, B, E)
    s = a.shape[0]
    m = int(math.floor(delay / ts + 1e-12))
    frac = delay - m * ts
    early, late = _pieces(a, b_u, b_q, frac), _pieces(a, b_u, b_q, ts - frac)

    def step(x: Array, before: float, now: float, qd: float, slope: float) -> Array:
        z = early @ np.concatenate([x, [before, qd, slope]])
        z[s] = now  # the delayed command arriving within the sample
        return (late @ z)[:s]

    zero = np.zeros(s)
    A = np.column_stack([step(e, 0.0, 0.0, 0.0, 0.0) for e in np.eye(s)])
    G = np.column_stack([step(zero, *w) for w in np.eye(4)])
    return A, G, m


def simulate_torque(order: int, values: Array, delay: float, ts: float, u: Array, qd: Array, tau0: float,
                    J: float, B: float, E: float) -> Array:
    """τ_k (N,) of one joint: valve `values` (T) or (f, ζ) of order 1 or 2 (0: none, values empty),
    delay d [s], command u (N,), velocity qd (N,), τ_0 the first τ; the valve at rest at t_0 and
    0 acting before the first command arrives."""
    A, G, m = _sample_map(order, values, delay, ts, J, B, E)
    s, N = A.shape[0], u.shape[0]
    c = np.zeros(s)
    c[-1] = 1.0
    shifted = lambda lag: np.concatenate([np.zeros(min(lag, N)), u[: max(N - lag, 0)]])  # noqa: E731
    inputs = (shifted(m + 1), shifted(m), qd, np.append(np.diff(qd) / ts, 0.0))
    out = np.zeros(N)
    for g, w in zip(G.T, inputs):
        num, den = ss2tf(A, g[:, None], c[None, :], np.zeros((1, 1)))
        out += lfilter(num[0], den, w)  # y_k from w_0..w_{k-1}: num's leading zero is the one-sample lag
    x0 = np.zeros(s)
    x0[-1] = tau0
    num, den = ss2tf(A, (A @ x0)[:, None], c[None, :], np.zeros((1, 1)))
    impulse = np.zeros(N)
    impulse[0] = 1.0
    out += lfilter(num[0], den, impulse)  # c A^k x0 for k >= 1
    out[0] += tau0
    return out


@dataclass(frozen=True)
class Series:
    """One log's signals for the fit: t (N,), u, qd, tau (N, n) of the joints fitted."""

    t: Array
    u: Array
    qd: Array
    tau: Array


def fit_rig(series: list[Series], J: Array, B: Array, E: Array, order: int, valve0: Array | None = None,
            delay0: float | None = None, fit_valve: bool = True, fit_delay: bool = True,
            fit_actuator: str = "") -> RigFit:
    """The valve (order 0, 1 or 2), delay and the keys of "JBE" in fit_actuator of each joint's
    J, B, E (n,) that best explain the logs' τ; valve0, delay0: the values held when not fitted
    (and a start when fitted); J, B, E: held, or the start of those fitted.

    Raises IdentificationError for a bad order or nothing to fit.
    """
    if order not in (0, 1, 2):
        raise IdentificationError(f"valve order must be 0, 1 or 2 (got {order})")
    if order == 0:
        fit_valve = False
    if not (fit_valve or fit_delay or fit_actuator):
        raise IdentificationError("nothing to fit: give the valve, the delay or the actuator")
    ts = float(np.median(np.diff(series[0].t)))
    n = series[0].u.shape[1]
    J, B, E = (np.asarray(v, dtype=float).copy() for v in (J, B, E))
    scale = float(np.sqrt(np.mean(np.concatenate([s.tau.ravel() for s in series]) ** 2))) or 1.0
    valve_names = () if order == 0 else ("time_constant",) if order == 1 else ("frequency", "damping")
    held_valve = np.asarray(valve0, dtype=float) if valve0 is not None else np.zeros(len(valve_names))
    held_delay = float(delay0 or 0.0)
    names = [*(valve_names if fit_valve else ()), *(("delay",) if fit_delay else ()),
             *(f"{j}.{k}" for j in range(n) for k in fit_actuator)]
    free = [c for c, k in enumerate("JBE") if k in fit_actuator]

    def unpack(p: Array) -> tuple[Array, float, Array, Array, Array]:
        i = 0
        values = held_valve
        if fit_valve:
            values, i = p[: len(valve_names)], len(valve_names)
        delay = held_delay
        if fit_delay:
            delay, i = p[i], i + 1
        jbe = np.column_stack([J, B, E])
        if free:
            jbe[:, free] = p[i:].reshape(n, len(free))
        return values, float(delay), jbe[:, 0], jbe[:, 1], jbe[:, 2]

    def residual(p: Array) -> Array:
        values, delay, jj, bb, ee = unpack(p)
        out = []
        for s in series:
            sim = np.column_stack([simulate_torque(order, values, delay, ts, s.u[:, j], s.qd[:, j], s.tau[0, j],
                                                   jj[j], bb[j], ee[j]) for j in range(n)])
            out.append((sim - s.tau).T.ravel())  # joint by joint: _sigmas reads each series' correlation
        return np.concatenate(out) / scale

    lo, hi, starts = _bounds_and_starts(order, ts, fit_valve, fit_delay, held_valve if valve0 is not None else None,
                                        delay0)
    if free:
        jbe = np.column_stack([J, B, E])[:, free].ravel()
        lo, hi = np.concatenate([lo, 1e-3 * jbe]), np.concatenate([hi, 1e3 * jbe])
        starts = [np.concatenate([p0, jbe]) for p0 in starts]
    best = None
    for p0 in starts:
        sol = least_squares(residual, p0, bounds=(lo, hi), x_scale=np.maximum(np.abs(p0), ts), xtol=1e-12,
                            ftol=1e-12, gtol=1e-12)
        if best is None or sol.cost < best.cost:
            best = sol
    r = best.fun * scale
    rms = float(np.sqrt(np.mean(r ** 2)))
    sigma = dict(zip(names, _sigmas(best.jac * scale, r)))
    values, delay, jj, bb, ee = unpack(best.x)
    actuator = tuple((float(a), float(b), float(c)) for a, b, c in zip(jj, bb, ee))
    common = dict(delay=delay, rms=rms, rel=rms / scale, sigma=sigma, actuator=actuator)
    if order == 0:
        return RigFit(0, None, None, None, **common)
    if order == 1:
        return RigFit(1, float(values[0]), None, None, **common)
    return RigFit(2, None, float(values[0]), float(values[1]), **common)


def _bounds_and_starts(order: int, ts: float, fit_valve: bool, fit_delay: bool, valve0: Array | None,
                       delay0: float | None) -> tuple[Array, Array, list[Array]]:
    """Bounds and the two starts of the valve and delay parameters that are fitted."""
    if order == 1:
        v_starts, v_lo, v_hi = [[2 * ts], [20 * ts]], [ts / 100], [1.0]
    else:
        v_starts, v_lo, v_hi = [[0.05 / ts, 0.7], [0.01 / ts, 0.7]], [1e-3 / ts, 0.05], [0.5 / ts, 5.0]
    if valve0 is not None and fit_valve:
        v_starts = [list(valve0), v_starts[0]]
    d_starts = [0.5 * ts, 1.5 * ts] if delay0 is None else [float(delay0), 0.5 * ts]
    lo, hi, starts = [], [], [[], []]
    if fit_valve:
        lo, hi = lo + v_lo, hi + v_hi
        starts = [s + list(v) for s, v in zip(starts, v_starts)]
    if fit_delay:
        lo, hi = lo + [0.0], hi + [50 * ts]
        starts = [s + [max(d, 0.0)] for s, d in zip(starts, d_starts)]
    return np.array(lo, dtype=float), np.array(hi, dtype=float), [np.array(s, dtype=float) for s in starts]


def _sigmas(jac: Array, r: Array) -> Array:
    """Standard deviations of the fitted values: s² (JᵀJ)⁻¹, s² the residual variance, widened by
    the residual's correlation (the effective samples N / (1 + 2 Σ w_k ρ_k), Bartlett weights
    w_k = 1 − k/(L+1) over L = LAGS samples, Newey–West): model error makes the residual
    coloured, and white-noise σ would then claim too much. r is the joints' series one after another."""
    N, p = jac.shape
    s2 = float(r @ r) / max(N - p, 1)
    rc = r - r.mean()
    var = float(rc @ rc) or 1.0
    lags = min(LAGS, N // 4)
    rho = np.array([float(rc[:-k] @ rc[k:]) / var for k in range(1, lags + 1)])
    weights = 1.0 - np.arange(1, lags + 1) / (lags + 1)
    factor = max(1.0, 1.0 + 2.0 * float(weights @ rho))
    jtj = jac.T @ jac
    norm = np.sqrt(np.maximum(np.diag(jtj), 1e-300))
    cov = np.linalg.pinv(jtj / np.outer(norm, norm)) / np.outer(norm, norm)
    return np.sqrt(np.maximum(np.diag(cov), 0.0) * s2 * factor)


def fit_valve_delay(t: Array, u: Array, qd: Array, tau: Array, J: Array, B: Array, E: Array,
                    order: int = 1) -> RigFit:
    """The valve (order 1 or 2) and delay that best explain a log: t (N,), u, qd, tau (N, n) and
    the joints' J, B, E (n,), held."""
    if order not in (1, 2):
        raise IdentificationError(f"valve order must be 1 or 2 (got {order})")
    u, qd, tau = (np.atleast_2d(np.asarray(v, dtype=float).T).T for v in (u, qd, tau))
    return fit_rig([Series(np.asarray(t, dtype=float), u, qd, tau)], J, B, E, order)
