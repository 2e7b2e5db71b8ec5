"""Per-body parameters from the base parameters: physically consistent, closest to the file's (§7).

Minimise sum(((pi - pi0) / s)²) over the free columns of pi subject to B pi = beta-hat for the
identifiable base parameters, with every body physically consistent: its 4x4 pseudo-inertia
[[½ tr(I°) 1 - I°, m c], [m cᵀ, m]] positive semi-definite, friction and armature >= 0.

The weighted minimum-norm correction (closed form) is tried first; when it is not consistent, the
problem is solved by CasADi/Ipopt with each free body's pseudo-inertia written as U Uᵀ (U upper
triangular with a positive diagonal, the log-Cholesky parameterisation: any U is consistent).
s: per body 0.1 m0 (masses are usually weighed: MASS_WEIGHT), m0 L, m0 L² for masses, first and second moments (L: the body's size,
max(|c|, radius of gyration, 5 cm)); friction and armature: their own magnitude (at least 1e-3).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .regressor import body_values

MASS_WEIGHT = 0.1  # masses are usually weighed: a mass change costs as much as a 10 x larger moment change
PSD_TOL = 1e-9  # smallest eigenvalue of a pseudo-inertia allowed, relative to its largest


def pseudo_inertia(p: np.ndarray) -> np.ndarray:
    """4x4 pseudo-inertia of one body's 10 parameters (m, h, I°)."""
    io = np.array([[p[4], p[5], p[6]], [p[5], p[7], p[8]], [p[6], p[8], p[9]]])
    out = np.zeros((4, 4))
    out[:3, :3] = 0.5 * np.trace(io) * np.eye(3) - io
    out[:3, 3] = out[3, :3] = p[1:4]
    out[3, 3] = p[0]
    return out


def _params_of(j) -> list:
    """The 10 parameters (m, h, I°) of a pseudo-inertia (CasADi or numpy 4x4)."""
    sigma = j[:3, :3]
    tr = sigma[0, 0] + sigma[1, 1] + sigma[2, 2]
    io = [[tr - sigma[a, a] if a == b else -sigma[a, b] for b in range(3)] for a in range(3)]
    return [j[3, 3], j[0, 3], j[1, 3], j[2, 3], io[0][0], io[0][1], io[0][2], io[1][1], io[1][2], io[2][2]]


def scales(pi0: np.ndarray, n: int) -> np.ndarray:
    """s (13 n,) as in the module docstring."""
    s = np.empty_like(pi0)
    for k in range(n):
        m0 = max(pi0[10 * k], 1e-3)
        _, c, ic = body_values(np.where(np.arange(pi0.size) == 10 * k, m0, pi0), k)
        size = max(float(np.linalg.norm(c)), float(np.sqrt(max(np.trace(ic), 0.0) / m0)), 0.05)
        s[10 * k : 10 * k + 10] = [MASS_WEIGHT * m0] + [m0 * size] * 3 + [m0 * size**2] * 6
    s[10 * n :] = np.maximum(np.abs(pi0[10 * n :]), 1e-3)
    return s


def consistent(pi: np.ndarray, n: int, s: np.ndarray | None = None) -> bool:
    """Every body's pseudo-inertia PSD (to PSD_TOL) and friction, armature >= 0 (to PSD_TOL s, s their scales)."""
    for k in range(n):
        ev = np.linalg.eigvalsh(pseudo_inertia(pi[10 * k : 10 * k + 10]))
        if ev[0] < -PSD_TOL * max(abs(ev[-1]), 1e-300):
            return False
    floor = 0.0 if s is None else -PSD_TOL * s[10 * n :]
    return bool(np.all(pi[10 * n :] >= floor))


def project(pi0: np.ndarray, free: np.ndarray, rows: np.ndarray, beta: np.ndarray, n: int) -> np.ndarray:
    """pi (13 n,) closest to pi0 with rows @ pi[free] = beta (rows (k, len(free))) and consistent."""
    s = scales(pi0, n)[free]
    out = pi0.copy()
    if rows.shape[0] == 0:
        return out
    a = rows * s  # in scaled coordinates z = (pi - pi0) / s
    z = a.T @ np.linalg.solve(a @ a.T, beta - rows @ pi0[free])
    out[free] = pi0[free] + s * z
    if consistent(out, n, scales(pi0, n)):
        return out
    return _ipopt(pi0, free, rows, beta, n, out)


def _ipopt(pi0: np.ndarray, free: np.ndarray, rows: np.ndarray, beta: np.ndarray, n: int, start: np.ndarray) -> np.ndarray:
    """The constrained problem by Ipopt, log-Cholesky per body whose parameters are free."""
    s = scales(pi0, n)
    free_set = set(int(i) for i in free)
    bodies = [k for k in range(n) if any(10 * k + i in free_set for i in range(10))]
    xs, x0, lbx, ubx = [], [], [], []
    pis = [ca.MX(v) for v in pi0]
    for k in bodies:
        jm = pseudo_inertia(pi0[10 * k : 10 * k + 10])
        jm = jm + 1e-9 * max(np.trace(jm), 1e-12) * np.eye(4)
        u = _upper_cholesky(jm)
        v = ca.MX.sym(f"u{k}", 10)
        entries = [(a, b) for a in range(4) for b in range(a, 4)]
        mat = ca.MX.zeros(4, 4)
        for i, (a, b) in enumerate(entries):
            mat[a, b] = ca.exp(v[i]) if a == b else v[i]
            x0.append(np.log(u[a, b]) if a == b else u[a, b])
            # log-diagonal entries bounded so that exp stays finite at Ipopt's trial points
            lbx.append(np.log(u[a, b]) - 30.0 if a == b else -np.inf)
            ubx.append(np.log(u[a, b]) + 30.0 if a == b else np.inf)
        xs.append(v)
        for i, val in enumerate(_params_of(ca.mtimes(mat, mat.T))):
            if 10 * k + i in free_set:
                pis[10 * k + i] = val
    extra = [i for i in free if i >= 10 * n]
    if extra:
        w = ca.MX.sym("w", len(extra))
        xs.append(w)
        for i, idx in enumerate(extra):
            pis[idx] = w[i] * s[idx]
            x0.append(max(start[idx], 0.0) / s[idx])
            lbx.append(0.0)
            ubx.append(np.inf)
    x = ca.vertcat(*xs)
    pv = ca.vertcat(*pis)
    f = ca.sumsqr((pv - pi0) / s)
    g = ca.mtimes(ca.DM(rows), pv[list(free)]) - beta
    scale_g = np.maximum(np.abs(beta), 1e-9)
    solver = ca.nlpsol("consistent", "ipopt", {"x": x, "f": f, "g": g / scale_g},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.tol": 1e-12, "ipopt.max_iter": 500,
                        "ipopt.sb": "yes"})
    sol = solver(x0=x0, lbg=0, ubg=0, lbx=lbx, ubx=ubx)
    value = ca.Function("pi", [x], [pv])(sol["x"])
    return np.asarray(value).ravel()


def _upper_cholesky(m: np.ndarray) -> np.ndarray:
    """U upper triangular with U Uᵀ = m (m symmetric positive definite)."""
    p = np.eye(4)[::-1]
    low = np.linalg.cholesky(p @ m @ p)
    return p @ low @ p
