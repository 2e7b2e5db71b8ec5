"""The sampled surface loop with the rig's valve and delay in it (docs/rig.md, docs/analysis.md).

Inside the boundary layer each mode of the sampled surface loop (§3.3) is a scalar loop: the
controller's command −(a/T_s) s_k, held over the sample, reaches an integrator ṡ = v through the
rig's valve V(p) and delay e^{−pd}, a an eigenvalue of T_s M⁻¹ Φ F_eff. Without valve or delay,
s_{k+1} = (1 − a) s_k: stable iff a < 2, the radius limit of smcgen check. With them the loop is
discretised exactly (zero-order hold, the delay d = m T_s + δ split into whole samples and a
fraction: the modified z-transform) and its critical gain a_c found by bisection; the design's
margin is a_c / max a. A loop past it does not diverge with the sat law (the command saturates)
but limit-cycles: the command chatters between its limits, as case study A7 measured.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from ...rig import RigEffects
from ...rig.valve import Valve

# The critical gain is searched in (0, A_MAX]: past 2 the loop is unstable even without a rig.
A_MAX = 2.0
# Below this damping ratio of its slowest pole a stable loop is lightly damped: with the sat law
# its overshoot saturates the command, which may then limit-cycle (A1 with a 10 ms valve, ζ 0.04).
LIGHT_DAMPING = 0.1


def joint_critical_gains(sample_time: float, rig: RigEffects) -> np.ndarray:
    """a_c (n,): each joint's valve and delay alone (its own mode's limit; 2 where it has neither)."""
    valve = rig.valve
    return np.array([critical_gain(sample_time, None if valve is None else valve.joint(j), float(rig.delay[j]))
                     for j in range(rig.n)])


def _valve_state_space(valve: Valve | None, ts: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of integrator ∘ valve (one joint's, n = 1) in real time: input the command, output s; the integrator
    ṡ = i_v / T_s, so that a command held one sample moves s by itself (the loop gain is then a)."""
    if valve is None:
        return np.zeros((1, 1)), np.full((1, 1), 1.0 / ts), np.ones((1, 1))
    if valve.order[0] == 1:  # x = (s, i_v)
        T = valve.time_constant[0]
        return np.array([[0.0, 1.0 / ts], [0.0, -1.0 / T]]), np.array([[0.0], [1.0 / T]]), np.array([[1.0, 0.0]])
    w, z = valve.omega[0], valve.damping[0]  # x = (s, i_v, di_v/dt)
    A = np.array([[0.0, 1.0 / ts, 0.0], [0.0, 0.0, 1.0], [0.0, -w * w, -2.0 * z * w]])
    return A, np.array([[0.0], [0.0], [w * w]]), np.array([[1.0, 0.0, 0.0]])


def _held(A: np.ndarray, B: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """(e^{At}, ∫_0^t e^{Aσ} dσ B) by one matrix exponential of the augmented matrix."""
    n = A.shape[0]
    big = np.zeros((n + 1, n + 1))
    big[:n, :n], big[:n, n:] = A * t, B[:, :1] * t
    e = expm(big)
    return e[:n, :n], e[:n, n:]


def closed_loop_matrix(a: float, sample_time: float, valve: Valve | None, delay: float) -> np.ndarray:
    """The sampled loop's state matrix for gain a: states (x_k, u_{k−1}, ..., u_{k−m−1})."""
    ts = sample_time
    A, B, C = _valve_state_space(valve, ts)
    m = int(math.floor(delay / ts + 1e-12))
    frac = delay - m * ts
    phi, gamma_late = _held(A, B, ts - frac)  # u_{k−m} acts on the last Ts − δ of the sample
    phi_early, gamma_early = _held(A, B, frac)  # u_{k−m−1} on its first δ
    full = phi @ phi_early
    g_old = phi @ gamma_early
    g_new = gamma_late
    nx, nu = A.shape[0], m + 1  # past commands u_{k−1} .. u_{k−m−1}
    M = np.zeros((nx + nu, nx + nu))
    M[:nx, :nx] = full
    law = -a * C  # u_k = −a s_k
    # u_{k−m}: the command just computed when m = 0, else a stored one.
    if m == 0:
        M[:nx, :nx] += g_new @ law
    else:
        M[:nx, nx + m - 1 : nx + m] += g_new
    M[:nx, nx + m : nx + m + 1] += g_old
    M[nx : nx + 1, :nx] = law  # shift the stored commands: u_{k} becomes u_{k−1}
    for j in range(1, nu):
        M[nx + j, nx + j - 1] = 1.0
    return M


def radius(a: float, sample_time: float, valve: Valve | None, delay: float) -> float:
    """Spectral radius of the sampled loop at gain a (< 1: stable)."""
    return float(np.max(np.abs(np.linalg.eigvals(closed_loop_matrix(a, sample_time, valve, delay)))))


def critical_gain(sample_time: float, valve: Valve | None, delay: float, tol: float = 1e-6) -> float:
    """a_c: the largest loop gain a (of T_s M⁻¹ Φ F_eff) with a stable sampled loop (2 without a rig).

    The loop is stable for small a > 0 and loses stability once as a grows (one crossing, as for
    every lag-delay loop of this form), which the bisection finds to `tol`.
    """
    lo, hi = 0.0, A_MAX
    if radius(hi, sample_time, valve, delay) < 1.0 - 1e-12:
        return hi
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if radius(mid, sample_time, valve, delay) < 1.0:
            lo = mid
        else:
            hi = mid
    return lo


def damping(a: float, sample_time: float, valve: Valve | None, delay: float) -> float:
    """Damping ratio of the loop's slowest-decaying pole at gain a (its p = e^{s T_s}; 1 for a
    real pole, 0 on the unit circle, negative when unstable)."""
    eig = np.linalg.eigvals(closed_loop_matrix(a, sample_time, valve, delay))
    p = eig[np.argmax(np.abs(eig))]
    if abs(p) == 0.0:
        return 1.0
    s = np.log(complex(p)) / sample_time
    return float(-s.real / abs(s)) if abs(s) > 0 else 0.0
