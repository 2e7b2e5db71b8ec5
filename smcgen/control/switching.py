"""The switching part of the sliding-mode laws (docs/equations.md §3, §6), as CasADi expressions.

Every law's feedback is u_fb = -F s + (switching term) in the units of the law's right-hand side
(torque rate for relative degree 3, torque for relative degree 2):

- ``sat`` / ``sign``: -K sat(s/phi) or -K sgn(s), evaluated explicitly (§3.1).
- ``implicit`` (§6.1): (s~, v) solve the nominal one-step prediction
  M-hat (s~ - s) = T_s (-F s~ + v), v in -K Sgn(s~), and u_fb = -F s~ + v = M-hat (s~ - s) / T_s.
  A diagonal M-hat is solved exactly (one soft threshold per joint); a full one by a fixed number
  of coordinate-descent sweeps, unrolled, so the C has no data-dependent loop.
- ``super_twisting`` (§6.2): u_fb = -F s + M-hat nu, nu = -k1 |s|^1/2 sgn(s) + w, with the
  integral state w (n,) updated by explicit Euler or by the implicit closed form.

Comparisons (if_else) rather than fmin/fmax, as in :func:`sat_or_sign`: they inline in C, and a
NaN stays NaN so that the step reports it.
"""

from __future__ import annotations

import casadi as ca


def sat_or_sign(s: ca.SX, phi: ca.SX, kind: str) -> ca.SX:
    """sat(s/phi) (0.2.15) or sgn(s), element-wise (n,)."""
    if kind == "sign":
        return ca.sign(s)
    x = s / phi
    return ca.if_else(x > 1, 1, ca.if_else(x < -1, -1, x))


def soft_threshold(x: ca.SX, a: ca.SX) -> ca.SX:
    """S(x, a) = sgn(x) max(|x| - a, 0) for a >= 0, element-wise: (x - copysign(a, x)) [|x| > a].

    A comparison (0 or 1) times a difference, not if_else, which the C compiler turns into
    branches that the data decides (mispredicted in the sweeps); fabs, copysign and a comparison
    compile without one. A NaN x stays NaN.
    """
    return (x - ca.copysign(a, x)) * (ca.fabs(x) > a)


def reciprocal(y: ca.SX) -> ca.SX:
    """1/y, kept a reciprocal: CasADi rewrites x * (1/y) as x / y, but not x * (2/(2y)), the
    same number (scaling by 2 is exact). Each use is then a multiplication, not a division (a
    division's latency is several multiplications', and in the solve they sit on the chain)."""
    return 2 / (2 * y)


def _ldl_solve(m: ca.SX, b: ca.SX) -> ca.SX:
    """x with m x = b for a symmetric positive definite m (n, n), by LDL^T (no pivoting).

    One reciprocal per pivot (n divisions, not n(n+1)/2), and u_ij = L_ij d_j kept, so that each
    update term is one product L_ik u_jk.
    """
    n = m.shape[0]
    low = [[ca.SX(0)] * n for _ in range(n)]
    up = [[ca.SX(0)] * n for _ in range(n)]  # up[i][j] = low[i][j] * d[j]
    inv: list[ca.SX] = []
    for j in range(n):
        d = m[j, j] - sum((low[j][k] * up[j][k] for k in range(j)), ca.SX(0))
        inv.append(reciprocal(d))
        for i in range(j + 1, n):
            up[i][j] = m[i, j] - sum((low[i][k] * up[j][k] for k in range(j)), ca.SX(0))
            low[i][j] = up[i][j] * inv[j]
    z: list[ca.SX] = []
    for i in range(n):
        z.append(b[i] - sum((low[i][k] * z[k] for k in range(i)), ca.SX(0)))
    x: list[ca.SX] = [ca.SX(0)] * n
    for i in reversed(range(n)):
        x[i] = z[i] * inv[i] - sum((low[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0))
    return ca.vertcat(*x)


def implicit_surface(
    m_hat: ca.SX, s: ca.SX, F: ca.SX, K: ca.SX, Ts: float, sweeps: int, diagonal: bool
) -> ca.SX:
    """s~ (n,): the minimiser of 1/2 x' W x - x' M-hat s + T_s sum_j K_j |x_j|, W = M-hat + T_s F.

    m_hat: (n,) the diagonal when `diagonal`, else (n, n) symmetric positive definite.
    Diagonal: s~_j = S(m_j s_j, T_s K_j) / W_jj exactly. Full: `sweeps` Gauss-Seidel sweeps of
    x_j <- S(b_j - sum_{i != j} W_ji x_i, T_s K_j) / W_jj from x = 0 (b = M-hat s; they converge,
    W being SPD, and near the surface x = 0 is the answer), then one active-set step: with the
    signs sigma the sweeps found, the optimality conditions on the active set are linear,
    W_AA x_A = b_A - T_s K_A sigma_A, solved exactly (a masked LDL^T factorisation); the step
    is taken when it satisfies the optimality conditions (then it is the exact minimiser), so it
    is exact once the sweeps have the signs right, and the sweeps' result stands otherwise.
    Fixed cost: sweeps n^2 + n^3/6 + n^2 multiply-adds.
    """
    n = s.shape[0]
    if diagonal:
        return soft_threshold(m_hat * s, Ts * K) / (m_hat + Ts * F)
    W = m_hat + ca.diag(Ts * F)
    b = ca.mtimes(m_hat, s)
    # Row j divided by W_jj once (S(r, a) / w = S(r / w, a / w) for w > 0), so that a sweep
    # step has no scaling of its own: the steps are a serial chain, and it is their latency.
    inv = [reciprocal(W[j, j]) for j in range(n)]
    wn = [[W[j, i] * inv[j] for i in range(n)] for j in range(n)]
    bn, an = [b[j] * inv[j] for j in range(n)], [Ts * K[j] * inv[j] for j in range(n)]
    x = [ca.SX(0) for _ in range(n)]
    for _ in range(sweeps):
        for j in range(n):
            # The last sweep's values first, then this sweep's in order: the one just computed
            # enters last, so the chain from x_(j-1) to x_j is one product and one difference.
            r = bn[j]
            for i in (*range(j + 1, n), *range(j)):
                r = r - wn[j][i] * x[i]
            x[j] = soft_threshold(r, an[j])
    cd = ca.vertcat(*x)
    sigma = ca.sign(cd)
    active = sigma * sigma  # 1 on the active set, 0 off it
    # D W D + (I - D), D = diag(active): SPD, so LDL^T needs no pivoting (it reads the lower triangle).
    A = ca.SX(n, n)
    for i in range(n):
        A[i, i] = active[i] * W[i, i] + (1 - active[i])
        for j in range(i):
            A[i, j] = active[i] * active[j] * W[i, j]
    newton = _ldl_solve(A, active * (b - Ts * K * sigma))
    # Taken only when it satisfies the optimality conditions, i.e. is the exact minimiser: the
    # signs it was solved with on the active set, |b_j - (W s~)_j| <= T_s K_j off it. Off the
    # set sigma_j = 0, so sigma_j newton_j > 0 holds exactly on the set where it is right.
    # These tests stay if_else: taken once per step, their branches cost less than the
    # branch-free products (measured: 1.58x against 1.42x the leg's sat step, no gain on the UR5).
    r = b - ca.mtimes(W, newton)
    ok = ca.SX(1)
    for j in range(n):
        off_ok = ca.logic_and(sigma[j] == 0, ca.fabs(r[j]) <= Ts * K[j])
        ok = ca.logic_and(ok, ca.logic_or(newton[j] * sigma[j] > 0, off_ok))
    return ca.if_else(ok, newton, cd)


def implicit_rate(m_hat: ca.SX, s: ca.SX, F: ca.SX, K: ca.SX, Ts: float, sweeps: int, diagonal: bool) -> ca.SX:
    """(s~ - s) / T_s (n,), s~ from :func:`implicit_surface`: u_fb = M-hat (s~ - s) / T_s (= -F s~ + v).

    The law adds it to the acceleration it already multiplies by M-hat (qddd_r, or qdd_r for
    relative degree 2), so that u_fb costs no product of its own and is exactly the law's M-hat.
    """
    return (implicit_surface(m_hat, s, F, K, Ts, sweeps, diagonal) - s) * (1 / Ts)


def implicit_residual(m_hat, s, s_next, F, K, Ts: float):
    """How far (s~, v) is from the exact solution (NumPy): max_j dist(v_j, -K_j Sgn(s~_j)) / K_j.

    v = (W s~ - M-hat s) / T_s; 0 for the exact minimiser. m_hat (n, n), s, s_next, F, K (n,).
    """
    import numpy as np

    W = m_hat + np.diag(Ts * F)
    v = (W @ s_next - m_hat @ s) / Ts
    target = np.where(s_next != 0, -K * np.sign(s_next), np.clip(v, -K, K))
    return float(np.max(np.abs(v - target) / K))


def super_twisting(
    s: ca.SX, w: ca.SX, k1: ca.SX, k2: ca.SX, Ts: float, discretisation: str
) -> tuple[ca.SX, ca.SX]:
    """(nu (n,), w_next (n,)) of the super-twisting algorithm (§6.2), per joint.

    explicit: nu = -k1 |s|^1/2 sgn(s) + w, w_next = w - T_s k2 sgn(s).
    implicit (Brogliato-Polyakov-Efimov): a = s + T_s w; |a| <= T_s^2 k2 gives s+ = 0 and
    w_next = -s/T_s; otherwise x = (-T_s k1 + sqrt(T_s^2 k1^2 + 4(|a| - T_s^2 k2)))/2,
    s+ = sgn(a) x^2, w_next = w - T_s k2 sgn(a); nu = (s+ - s)/T_s.
    """
    if discretisation == "explicit":
        sg = ca.sign(s)
        return -k1 * ca.sqrt(ca.fabs(s)) * sg + w, w - Ts * k2 * sg
    a = s + Ts * w
    sa, mag = ca.sign(a), ca.fabs(a)
    inside = mag <= Ts * Ts * k2
    # Straight-line code evaluates both branches: the root's argument is clamped on the branch
    # that does not use it, so that branch stays finite too.
    disc = Ts * Ts * k1 * k1 + 4 * ca.if_else(inside, 0, mag - Ts * Ts * k2)
    x = (-Ts * k1 + ca.sqrt(disc)) / 2
    s_plus = ca.if_else(inside, 0, sa * x * x)
    w_next = ca.if_else(inside, -s / Ts, w - Ts * k2 * sa)
    return (s_plus - s) / Ts, w_next


def levant_gains(L: float) -> tuple[float, float]:
    """Levant's gains k1 = 1.5 sqrt(L), k2 = 1.1 L for |d/dt (M^-1 delta)| <= L (§6.2)."""
    return 1.5 * L**0.5, 1.1 * L
