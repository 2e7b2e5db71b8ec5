"""The excitation trajectory: a periodic Fourier series per joint, optimised for identification (§7).

    q_j(t) = q0_j + Σ_{l=1..L} a_jl/(l ω) sin(l ω t) − b_jl/(l ω) cos(l ω t),   ω = 2π f_base

(Swevers et al. 1997), q0_j the middle of joint j's range. The coefficients minimise the condition
number of the base regressor stacked over one period (GRID samples per period of the highest
harmonic), its columns scaled by the parameters' magnitudes (consistent.scales: the regressor of
relative parameter changes, so that units do not decide). Feasibility by construction: each
joint's coefficients are scaled so that the trajectory uses at most MARGIN of its position
half-range (about q0), velocity and acceleration limits. The optimiser is SciPy's L-BFGS-B on
log(cond) from a seeded random start, with finite-difference gradients.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from .. import actuators
from .consistent import scales
from .regressor import Regressor, base_of, prior_vector

MARGIN = 0.9  # share of each limit the excitation may use
GRID = 12  # samples per period of the highest harmonic for the optimisation
MAX_ITER = 40


@dataclass(frozen=True)
class Excitation:
    """Fourier coefficients a, b (n, L), offset q0 (n,), base frequency [Hz]; cond: the optimised condition number."""

    a: np.ndarray
    b: np.ndarray
    q0: np.ndarray
    base_frequency: float
    condition: float

    def derivatives(self, t: np.ndarray) -> np.ndarray:
        """(4, N, n): q_d, qd_d, qdd_d, qddd_d at times t (N,)."""
        return _series(self.a, self.b, self.q0, 2 * np.pi * self.base_frequency, t)


def _series(a: np.ndarray, b: np.ndarray, q0: np.ndarray, w: float, t: np.ndarray) -> np.ndarray:
    """q and its first three derivatives (4, N, n) of the Fourier series."""
    n, harmonics = a.shape
    lw = w * np.arange(1, harmonics + 1)  # (L,)
    arg = t[:, None] * lw[None, :]  # (N, L)
    s, c = np.sin(arg), np.cos(arg)
    out = np.empty((4, t.size, n))
    # d^k/dt^k of a/(lw) sin - b/(lw) cos
    out[0] = (s / lw) @ a.T - (c / lw) @ b.T + q0
    out[1] = c @ a.T + s @ b.T
    out[2] = (-s * lw) @ a.T + (c * lw) @ b.T
    out[3] = (-c * lw**2) @ a.T - (s * lw**2) @ b.T
    return out


def _limits(robot) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    lo, hi = np.array([actuators.joint_range(j) for j in robot.joints]).T
    vmax = np.array([j.limits.velocity for j in robot.joints], dtype=float)
    amax = np.array([j.limits.acceleration for j in robot.joints], dtype=float)
    return 0.5 * (lo + hi), 0.5 * (hi - lo), vmax, amax


def _feasible(a: np.ndarray, b: np.ndarray, q0, half, vmax, amax, w: float, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(a, b) scaled per joint so that |q - q0|, |qd|, |qdd| stay within MARGIN of the limits on t."""
    d = _series(a, b, q0, w, t)
    ratio = np.max(np.stack([np.abs(d[0] - q0) / half, np.abs(d[1]) / vmax, np.abs(d[2]) / amax]), axis=(0, 1)) / MARGIN
    f = 1.0 / np.maximum(ratio, 1e-300)
    return a * f[:, None], b * f[:, None]


def optimise(model, harmonics: int = 5, base_frequency: float = 0.1, seed: int = 0) -> Excitation:
    """The excitation of `model` (a RobotModel) minimising the scaled base regressor's condition number."""
    robot = model.description
    n = len(robot.joints)
    reg = Regressor(model.kinematics, np.array(robot.gravity, dtype=float), [j.name for j in robot.joints])
    q0, half, vmax, amax = _limits(robot)
    w = 2 * np.pi * base_frequency
    t = np.arange(GRID * harmonics) / (GRID * harmonics * base_frequency)  # one period
    fine = np.linspace(0.0, 1.0 / base_frequency, 8 * GRID * harmonics, endpoint=False)  # for the limits
    s = scales(prior_vector(robot), n)
    from .run import random_stack

    base = base_of(random_stack(reg, robot))
    cols = base.independent

    def unpack(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a, b = x[: n * harmonics].reshape(n, harmonics), x[n * harmonics :].reshape(n, harmonics)
        return _feasible(a, b, q0, half, vmax, amax, w, fine)

    def cond(x: np.ndarray) -> float:
        a, b = unpack(x)
        d = _series(a, b, q0, w, t)
        y = reg.evaluate(d[0], d[1], d[2]).reshape(-1, reg.size)[:, cols] * s[cols]
        sv = np.linalg.svd(y, compute_uv=False)
        return float(np.log(sv[0] / max(sv[-1], 1e-300)))

    rng = np.random.default_rng(seed)
    x0 = rng.normal(0.0, 1.0, 2 * n * harmonics)
    sol = minimize(cond, x0, method="L-BFGS-B", options={"maxiter": MAX_ITER, "eps": 1e-6})
    x = sol.x if sol.fun <= cond(x0) else x0
    a, b = unpack(x)
    return Excitation(a, b, q0, base_frequency, float(np.exp(cond(x))))


def table(exc: Excitation, duration: float, sample_time: float, joints: list[str]) -> tuple[list[str], np.ndarray]:
    """The CSV's header and rows: t, then q_d[j], qd_d[j], qdd_d[j], qddd_d[j] (smcgen simulate --reference file:)."""
    t = np.arange(0.0, duration + 0.5 * sample_time, sample_time)
    d = exc.derivatives(t)
    header = ["t"] + [f"{sig}[{j}]" for sig in ("q_d", "qd_d", "qdd_d", "qddd_d") for j in joints]
    return header, np.column_stack([t, *(d[k] for k in range(4))])
