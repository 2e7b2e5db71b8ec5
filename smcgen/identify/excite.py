"""The excitation trajectory: a periodic Fourier series per joint, optimised for identification (§7).

    q_j(t) = q0_j + Σ_{l=1..L} a_jl/(l ω) sin(l ω t) − b_jl/(l ω) cos(l ω t),   ω = 2π f_base

(Swevers et al. 1997), q0_j the middle of joint j's range. The coefficients minimise the condition
number of the base regressor stacked over one period (GRID samples per period of the highest
harmonic), its columns scaled by the parameters' magnitudes (consistent.scales: the regressor of
relative parameter changes, so that units do not decide). Feasibility by construction: each
joint's coefficients are scaled so that the trajectory uses at most MARGIN of its position
half-range (about q0), velocity and acceleration limits. The optimiser is SciPy's L-BFGS-B on
log(cond) from a seeded random start, with its exact gradient: d log(s_max/s_min) = u_1ᵀ dY v_1 /
s_max - u_rᵀ dY v_r / s_min, one reverse CasADi sweep through the regressor, then the chain rule
through the per-joint scaling.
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
MAX_ITER = 50  # L-BFGS-B iterations: on the UR5 cond 3.7e4 (100: 3.6e4, 30: 4.1e4) in half the time of 100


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


def _basis(t: np.ndarray, w: float, harmonics: int) -> np.ndarray:
    """(3, N, 2L): rows r with q - q0, qd, qdd = r · (a_j, b_j) for one joint's coefficients."""
    lw = w * np.arange(1, harmonics + 1)
    arg = t[:, None] * lw[None, :]
    s, c = np.sin(arg), np.cos(arg)
    return np.stack([np.hstack([s / lw, -c / lw]), np.hstack([c, s]), np.hstack([-s * lw, c * lw])])


class _Scaling:
    """x -> c: each joint's coefficients (a_j, b_j) divided by r_j(x) = the largest share of a
    limit it uses on a fine grid over MARGIN, so that c is within the limits (with its derivative,
    from the active grid point: r_j is a maximum of |linear functions| of x_j)."""

    def __init__(self, basis: np.ndarray, half, vmax, amax) -> None:
        self.basis = basis  # (3, N, 2L)
        self.limits = np.stack([half, vmax, amax]) * MARGIN  # (3, n)

    def __call__(self, x: np.ndarray, n: int) -> tuple[np.ndarray, list[tuple[float, np.ndarray]]]:
        harmonics = x.size // (2 * n)
        c, parts = np.empty_like(x), []
        for j in range(n):
            idx = np.r_[j * harmonics : (j + 1) * harmonics, n * harmonics + j * harmonics : n * harmonics + (j + 1) * harmonics]
            xj = x[idx]
            vals = self.basis @ xj / self.limits[:, j : j + 1]  # (3, N)
            k, i = np.unravel_index(np.argmax(np.abs(vals)), vals.shape)
            r = max(abs(vals[k, i]), 1e-300)
            g = np.sign(vals[k, i]) * self.basis[k, i] / self.limits[k, j]
            c[idx] = xj / r
            parts.append((r, g))
        return c, parts

    @staticmethod
    def back(x_c: np.ndarray, grad_c: np.ndarray, parts, n: int) -> np.ndarray:
        """d f/d x from d f/d c (chain rule through the scaling)."""
        harmonics = x_c.size // (2 * n)
        out = np.empty_like(grad_c)
        for j, (r, g) in enumerate(parts):
            idx = np.r_[j * harmonics : (j + 1) * harmonics, n * harmonics + j * harmonics : n * harmonics + (j + 1) * harmonics]
            gc, cj = grad_c[idx], x_c[idx]
            out[idx] = (gc - g * (cj @ gc)) / r
        return out


def _regressor_of_coefficients(reg: Regressor, t: np.ndarray, q0: np.ndarray, w: float, harmonics: int):
    """CasADi (c) -> Y over the grid (n, N P), and (c, W) -> d sum(W ⊙ Y)/d c (one reverse sweep)."""
    import casadi as ca

    n, samples = reg.n, t.size
    b = _basis(t, w, harmonics)
    c = ca.MX.sym("c", 2 * n * harmonics)
    a_m = ca.reshape(c[: n * harmonics], harmonics, n)  # column j: joint j's a (numpy: c[:nL].reshape(n, L).T)
    b_m = ca.reshape(c[n * harmonics :], harmonics, n)
    signals = [ca.mtimes(ca.DM(b[k][:, :harmonics]), a_m) + ca.mtimes(ca.DM(b[k][:, harmonics:]), b_m) for k in range(3)]
    q = signals[0] + ca.repmat(ca.DM(q0).T, samples, 1)
    y = reg.function.map(samples)(q.T, signals[1].T, signals[2].T)  # (n, N P)
    weights = ca.MX.sym("W", y.shape[0], y.shape[1])
    value = ca.Function("Y", [c], [y])
    grad = ca.Function("dY", [c, weights], [ca.gradient(ca.sum1(ca.sum2(weights * y)), c)])
    return value.expand(), grad.expand()  # SX: the MX virtual machine costs 10x more per call


def optimise(model, harmonics: int = 5, base_frequency: float = 0.2, seed: int = 0) -> Excitation:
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

    cols = base_of(random_stack(reg, robot)).independent
    scaling = _Scaling(_basis(fine, w, harmonics), half, vmax, amax)
    value, grad = _regressor_of_coefficients(reg, t, q0, w, harmonics)
    samples = t.size

    def objective(x: np.ndarray) -> tuple[float, np.ndarray]:
        c, parts = scaling(x, n)
        y = value(c).full().reshape(n, samples, reg.size).transpose(1, 0, 2).reshape(-1, reg.size)
        yb = y[:, cols] * s[cols]
        # Singular values and vectors from the small Gram matrix (r x r): an SVD of the tall matrix
        # costs far more on a loaded machine, and the extremes are all that is needed.
        lam, vec = np.linalg.eigh(yb.T @ yb)
        lam = np.maximum(lam, 1e-300)
        s_max, s_min = np.sqrt(lam[-1]), np.sqrt(lam[0])
        f = float(np.log(s_max / s_min))
        # d log(s_max / s_min) / d Y = u_1 v_1ᵀ / s_max - u_r v_rᵀ / s_min, u = Y v / s (on the selected, scaled columns)
        dyb = np.outer(yb @ vec[:, -1], vec[:, -1]) / lam[-1] - np.outer(yb @ vec[:, 0], vec[:, 0]) / lam[0]
        dy = np.zeros_like(y)
        dy[:, cols] = dyb * s[cols]
        weights = dy.reshape(samples, n, reg.size).transpose(1, 0, 2).reshape(n, samples * reg.size)
        g = grad(c, weights).full().ravel()
        return f, _Scaling.back(c, g, parts, n)

    rng = np.random.default_rng(seed)
    x0 = rng.normal(0.0, 1.0, 2 * n * harmonics)
    sol = minimize(objective, x0, jac=True, method="L-BFGS-B", options={"maxiter": MAX_ITER})
    x = sol.x if sol.fun <= objective(x0)[0] else x0
    c, _ = scaling(x, n)
    a, b = c[: n * harmonics].reshape(n, harmonics), c[n * harmonics :].reshape(n, harmonics)
    return Excitation(a, b, q0, base_frequency, float(np.exp(objective(x)[0])))


def table(exc: Excitation, duration: float, sample_time: float, joints: list[str]) -> tuple[list[str], np.ndarray]:
    """The CSV's header and rows: t, then q_d[j], qd_d[j], qdd_d[j], qddd_d[j] (smcgen simulate --reference file:)."""
    t = np.arange(0.0, duration + 0.5 * sample_time, sample_time)
    d = exc.derivatives(t)
    header = ["t"] + [f"{sig}[{j}]" for sig in ("q_d", "qd_d", "qdd_d", "qddd_d") for j in joints]
    return header, np.column_stack([t, *(d[k] for k in range(4))])
