"""The rig's valve and delay from a log that holds the actuator torque (docs/rig.md, identification).

A log of a pneumatic joint on the rig holds the command u_k, the velocity q̇_k and the torque τ_k
(from the chamber pressures). Between them sit the rig's delay d and valve (first order T, or
second order f, ζ) and the actuator τ̇ = J i_v − B τ − E q̇ (equations.md §2.1) with the file's
J, B, E. The fit is output error on τ: for candidate (T, d) or (f, ζ, d) the chain is simulated
exactly per sample — u held (zero-order hold, the delay split into whole samples and a fraction,
as the rig applies it), q̇ linear between samples (first-order hold), one matrix exponential of
the augmented system per piece — from the log's first τ with the valve at rest and 0 acting
before the first command (the rig's own convention), and SciPy's least_squares minimises the
τ residual over every joint (one valve and one delay for the whole rig, as the rig section has).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm
from scipy.optimize import least_squares

from ..errors import IdentificationError

Array = np.ndarray


@dataclass(frozen=True)
class RigFit:
    """The identified valve and delay; rms: the τ residual's RMS [N m], rel: against τ's RMS."""

    order: int
    time_constant: float | None
    frequency: float | None
    damping: float | None
    delay: float
    rms: float
    rel: float

    def section(self) -> dict:
        """As the robot file's rig keys (valve, delay)."""
        valve = ({"time_constant": self.time_constant} if self.order == 1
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
    """(A, b_u, b_q) of valve + actuator, states (i_v[, i̇_v], τ)."""
    if order == 1:
        T = values[0]
        a = np.array([[-1.0 / T, 0.0], [J, -B]])
        return a, np.array([1.0 / T, 0.0]), np.array([0.0, -E])
    w, z = 2.0 * math.pi * values[0], values[1]
    a = np.array([[0.0, 1.0, 0.0], [-w * w, -2.0 * z * w, 0.0], [J, 0.0, -B]])
    return a, np.array([0.0, w * w, 0.0]), np.array([0.0, 0.0, -E])


def simulate_torque(order: int, values: Array, delay: float, ts: float, u: Array, qd: Array, tau0: float,
                    J: float, B: float, E: float) -> Array:
    """τ_k (N,) of one joint: valve `values` (T) or (f, ζ), delay d, command u (N,), velocity qd (N,)."""
    a, b_u, b_q = _chain(order, values, J, B, E)
    n = a.shape[0]
    m = int(math.floor(delay / ts + 1e-12))
    frac = delay - m * ts
    early, late = _pieces(a, b_u, b_q, frac), _pieces(a, b_u, b_q, ts - frac)
    N = u.shape[0]
    acting = lambda k: u[k] if k >= 0 else 0.0  # noqa: E731
    x = np.zeros(n)
    x[-1] = tau0
    out = np.empty(N)
    for k in range(N):
        out[k] = x[-1]
        if k == N - 1:
            break
        slope = (qd[k + 1] - qd[k]) / ts
        z = np.concatenate([x, [acting(k - m - 1), qd[k], slope]])
        z = early @ z
        z[n] = acting(k - m)
        z = late @ z
        x = z[:n]
    return out


def fit_valve_delay(t: Array, u: Array, qd: Array, tau: Array, J: Array, B: Array, E: Array,
                    order: int = 1) -> RigFit:
    """The valve (order 1 or 2) and delay that best explain a log: t (N,), u, qd, tau (N, n) and
    the joints' J, B, E (n,)."""
    if order not in (1, 2):
        raise IdentificationError(f"valve order must be 1 or 2 (got {order})")
    ts = float(np.median(np.diff(t)))
    u, qd, tau = (np.atleast_2d(np.asarray(v, dtype=float).T).T for v in (u, qd, tau))
    n = u.shape[1]
    scale = np.sqrt(np.mean(tau ** 2)) or 1.0

    def residual(p: Array) -> Array:
        values, delay = (p[:1], p[1]) if order == 1 else (p[:2], p[2])
        sim = [simulate_torque(order, values, delay, ts, u[:, j], qd[:, j], tau[0, j], J[j], B[j], E[j])
               for j in range(n)]
        return (np.stack(sim, axis=1) - tau).ravel() / scale

    if order == 1:
        starts = [np.array([2 * ts, 0.5 * ts]), np.array([20 * ts, 1.5 * ts])]
        lo, hi = np.array([ts / 100, 0.0]), np.array([1.0, 50 * ts])
    else:
        starts = [np.array([0.05 / ts, 0.7, 0.5 * ts]), np.array([0.01 / ts, 0.7, 1.5 * ts])]
        lo, hi = np.array([1e-3 / ts, 0.05, 0.0]), np.array([0.5 / ts, 5.0, 50 * ts])
    best = None
    for p0 in starts:
        sol = least_squares(residual, p0, bounds=(lo, hi), x_scale=np.maximum(np.abs(p0), ts), xtol=1e-12,
                            ftol=1e-12, gtol=1e-12)
        if best is None or sol.cost < best.cost:
            best = sol
    r = best.fun * scale
    rms = float(np.sqrt(np.mean(r ** 2)))
    p = best.x
    if order == 1:
        return RigFit(1, float(p[0]), None, None, float(p[1]), rms, rms / scale)
    return RigFit(2, None, float(p[0]), float(p[1]), float(p[2]), rms, rms / scale)
