"""The whole sampled loop on the rig, linearised: plant, law, valves and delays (docs/rig.md).

The scalar surface loop of rigloop.py assumes that the command moves ṡ directly and that the
equivalent control cancels the plant's own dynamics at once. Through a valve it does not: the
law's feedback of the measured q̇, q̈ (the surface's λ terms, the B τ and E q̇ compensation) runs
through the lag too, and a 10 ms first-order valve that leaves the scalar loop stable (margin
1.44 on A1) makes this one unstable, as the rig's limit cycle shows. So this module linearises
the one-sample map of the real sampled loop

    Z_k = (x_k, v_k, u_{k−1}, ..., u_{k−M−1})  ->  Z_{k+1}

(x the true plant's state, v the valves', the past commands the delay lines still hold, M the
longest whole-sample delay) at rest at q0 (the law inside its boundary layer), the interval split
at every joint's fractional delay and integrated by RK4 steps (each piece its held commands), by
CasADi's exact derivatives. Its spectral radius below 1 is stability of the loop on the rig; the
gain margin is the factor c on the law's F and K (F_eff = F + K/phi) at which it reaches 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ...model.plant import SIGNALS
from ...rig import RigEffects

# RK4 steps per sample piece: the map's Jacobian then agrees with the exact discretisation to
# far below the margins reported (a 100 Hz valve is 0.6 rad per 1 ms sample).
SUBSTEPS = 8
# The largest gain factor searched: a stable range reaching it is reported as ending there.
C_MAX = 8.0
GAIN_FIELDS = ("F", "K")


@dataclass(frozen=True)
class LoopMap:
    """The linearised one-sample map at the rest point Z0: J(c) = J0 + c J1 over the used states.

    Affine in c exactly: at rest s = 0, so the law's F s + K sat(s/phi) term contributes only its
    slope (c F + c K/phi) ∂s/∂Z, and the plant's and valves' derivatives at (Z0, u0) do not depend
    on c. Two Jacobian evaluations then give every c."""

    j0: np.ndarray  # (m, m) at c = 0
    j1: np.ndarray  # (m, m) the part ∝ c
    z0: np.ndarray  # (nz,) the rest point (every state, used or not)

    def matrix(self, c: float = 1.0) -> np.ndarray:
        """J(c) (m, m)."""
        return self.j0 + c * self.j1

    def radius(self, c: float = 1.0) -> float:
        """Spectral radius of the map with the law's F, K × c (< 1: the loop is stable)."""
        return float(np.max(np.abs(np.linalg.eigvals(self.matrix(c)))))

    def stable_range(self) -> tuple[float, float]:
        """[lo, hi]: the factors c on F and K with a stable loop around c = 1, to 1e-3 relative
        (the radius need not be monotone in c: a lag may destabilise low gains and not high ones).
        When c = 1 is unstable, the stable interval nearest below 1 (else above); (nan, nan) when
        none of the searched factors 2^(k/4) in [1/16, 8] is stable. lo is 0 when the loop is stable
        down to 1/16, hi C_MAX when up to it."""
        grid = 2.0 ** (np.arange(-16, 13) / 4.0)
        stable = np.array([self.radius(c) < 1.0 for c in grid])
        if not stable.any():
            return float("nan"), float("nan")
        one = int(np.argmin(np.abs(grid - 1.0)))
        below = np.flatnonzero(stable[: one + 1])
        k = one if stable[one] else (int(below[-1]) if below.size else int(np.flatnonzero(stable)[0]))
        lo_k, hi_k = k, k
        while lo_k > 0 and stable[lo_k - 1]:
            lo_k -= 1
        while hi_k < grid.size - 1 and stable[hi_k + 1]:
            hi_k += 1
        lo = 0.0 if lo_k == 0 else self._crossing(grid[lo_k - 1], grid[lo_k])
        hi = C_MAX if hi_k == grid.size - 1 else self._crossing(grid[hi_k + 1], grid[hi_k])
        return float(lo), float(hi)

    def _crossing(self, bad: float, good: float, tol: float = 1e-3) -> float:
        """The stable end of [bad, good] (in either order) where the radius crosses 1."""
        while abs(good - bad) > tol * good:
            mid = 0.5 * (good + bad)
            good, bad = (mid, bad) if self.radius(mid) < 1.0 else (good, mid)
        return good


def loop_map(robot: Any, law: Any, rig: RigEffects, q0: np.ndarray, substeps: int = SUBSTEPS
             ) -> tuple[LoopMap, ca.Function]:
    """The map of robot (a RobotModel: its true plant at the file's values) under the sat law
    (a Law without state) on the rig, linearised at rest at q0 (n,); and the Jacobian itself,
    (Z (nz,), c) -> (nz, nz) over every state, for a test of the affinity."""
    parts = _sampled_map(robot, law, rig, q0, substeps)
    c = ca.MX.sym("c")
    fields = [value * c if fld.name in GAIN_FIELDS else value
              for fld, value in zip(law.layout.fields, fields_of(law))]
    nxt = ca.substitute([parts.next], [parts.u], [parts.law(parts.Z, *fields)])[0]
    jac = ca.Function("jacobian", [parts.Z, c], [ca.jacobian(nxt, parts.Z)])
    sub = np.ix_(parts.used, parts.used)
    j0, j_one = jac(parts.z0, 0.0).full()[sub], jac(parts.z0, 1.0).full()[sub]
    return LoopMap(j0, j_one - j0, parts.z0), jac


@dataclass(frozen=True)
class GainLoop:
    """The linearised map for any gains of the law: J = G_Z + G_u ∂u/∂Z, the plant's, valves' and
    delay lines' part (G_Z (m, m), G_u (m, n) over the used states) taken once, the law's Jacobian
    ∂u/∂Z (n, m) per set of gains. At rest s = 0 and the command is the equivalent control of the
    rest point, which no gain changes, so Z0 and G do not depend on them (smcgen tune's whole-loop
    limit: one CasADi call and one eigenvalue problem per candidate)."""

    g_z: np.ndarray  # (m, m)
    g_u: np.ndarray  # (m, n)
    law_jacobian: ca.Function  # (Z (nz,), *fields) -> ∂u/∂Z (n, nz)
    z0: np.ndarray  # (nz,)
    used: np.ndarray  # (nz,) bool
    defaults: tuple[np.ndarray, ...]  # the law's fields at the file's values, layout order
    names: tuple[str, ...]  # the fields' names

    def matrix(self, values: dict[str, np.ndarray] | None = None, c: float = 1.0) -> np.ndarray:
        """J (m, m) with the gains `values` (name -> (size,); others the file's), F and K then × c."""
        values = values or {}
        fields = []
        for name, default in zip(self.names, self.defaults):
            v = np.asarray(values.get(name, default), dtype=float)
            fields.append(ca.DM(v * c if name in GAIN_FIELDS else v))
        du = self.law_jacobian(self.z0, *fields).full()[:, self.used]
        return self.g_z + self.g_u @ du

    def radius(self, values: dict[str, np.ndarray] | None = None, c: float = 1.0) -> float:
        """Spectral radius of the loop with these gains (F, K × c); < 1: stable."""
        return float(np.max(np.abs(np.linalg.eigvals(self.matrix(values, c)))))


def gain_loop(robot: Any, law: Any, rig: RigEffects, q0: np.ndarray, substeps: int = SUBSTEPS) -> GainLoop:
    """The map of :func:`loop_map` with the law's gains left free (:class:`GainLoop`)."""
    parts = _sampled_map(robot, law, rig, q0, substeps)
    g = ca.Function("g", [parts.Z, parts.u], [ca.jacobian(parts.next, parts.Z), ca.jacobian(parts.next, parts.u)])
    u0 = parts.z0[parts.cmd_at : parts.cmd_at + robot.n]  # the rest command (u_{k-1} = u_k at rest)
    g_z, g_u = (m.full()[parts.used] for m in g(parts.z0, u0))
    syms = [ca.MX.sym(f.name, *np.atleast_1d(np.asarray(f.default, dtype=float)).reshape(-1, 1).shape)
            for f in law.layout.fields]
    du = ca.Function("du", [parts.Z, *syms], [ca.jacobian(parts.law(parts.Z, *syms), parts.Z)])
    return GainLoop(g_z[:, parts.used], g_u, du, parts.z0, parts.used,
                    tuple(np.asarray(f.default, dtype=float) for f in law.layout.fields),
                    tuple(f.name for f in law.layout.fields))


@dataclass(frozen=True)
class _Parts:
    """The sampled map with the command left a symbol: next(Z, u) and u = law(Z, *fields)."""

    Z: ca.MX  # (nz,) the state of the map
    u: ca.MX  # (n,) the command computed at t_k
    next: ca.MX  # (nz,) Z_{k+1}
    law: ca.Function  # (Z, *fields) -> u
    z0: np.ndarray  # (nz,) the rest point
    used: np.ndarray  # (nz,) bool: the states a joint has
    cmd_at: int  # index of u_{k-1} in Z


def _sampled_map(robot: Any, law: Any, rig: RigEffects, q0: np.ndarray, substeps: int) -> _Parts:
    """The one-sample map of the module doc, the command a free symbol (see _Parts)."""
    plant, n, nx = robot.plant, robot.n, robot.plant.nx
    ts = float(robot.description.controller.sample_time)
    p = ca.DM(plant.defaults)
    valve = rig.valve
    nv = valve.states(n) if valve is not None else 0
    whole = [int(math.floor(d / ts + 1e-12)) for d in rig.delay]
    frac = [float(d) - m * ts for d, m in zip(rig.delay, whole)]
    nu = max(whole) + 1  # u_{k−1} .. u_{k−M−1}

    zs, us = ca.SX.sym("z", nx + nv), ca.SX.sym("u", n)
    x_, v_ = zs[:nx], zs[nx:]
    rhs = plant.rhs(x_, us, p) if valve is None else ca.vertcat(plant.rhs(x_, valve.output(v_, us, n), p),
                                                                 valve.rate(v_, us, n))
    f_rhs = ca.Function("rhs", [zs, us], [rhs])
    reach = ca.Function("reach", [zs, us], [us if valve is None else valve.output(v_, us, n)])
    xs, ub = ca.SX.sym("x", nx), ca.SX.sym("ub", n)
    sig = dict(zip(SIGNALS, plant.signals(xs, ub, p)))
    f_y = ca.Function("y", [xs, ub], [ca.vertcat(*[sig[b] for b in plant.measured])])

    Z, u = ca.MX.sym("Z", nx + nv + n * nu), ca.MX.sym("u", n)
    z = Z[: nx + nv]
    past = [Z[nx + nv + n * j : nx + nv + n * (j + 1)] for j in range(nu)]  # past[j] = u_{k−1−j}
    ref = ca.DM(np.concatenate([q0, np.zeros(3 * n)]))
    syms = [ca.MX.sym(f.name, *np.atleast_1d(np.asarray(f.default, dtype=float)).reshape(-1, 1).shape)
            for f in law.layout.fields]
    before = ca.vertcat(*[past[whole[j]][j] for j in range(n)])  # what acts just before t_k
    f_law = ca.Function("law", [Z, *syms], [law.function(f_y(z[:nx], reach(z, before)), ref, *syms)[0]])
    cmds = [u, *past]  # cmds[j] = u_{k−j}
    cuts = sorted({0.0, *(f for f in frac if f > 0.0)}) + [ts]
    for a, b in zip(cuts, cuts[1:]):
        acting = ca.vertcat(*[cmds[whole[j] + (1 if a < frac[j] else 0)][j] for j in range(n)])
        h = (b - a) / substeps
        for _ in range(substeps):
            k1 = f_rhs(z, acting)
            k2 = f_rhs(z + 0.5 * h * k1, acting)
            k3 = f_rhs(z + 0.5 * h * k2, acting)
            k4 = f_rhs(z + h * k3, acting)
            z = z + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
    nxt = ca.vertcat(z, *cmds[:nu])
    # Valve states a joint does not have stay 0 (an eigenvalue 1 of nothing): left out.
    used = np.ones(nx + nv + n * nu, dtype=bool)
    if valve is not None:
        order = np.array(valve.order)
        used[nx : nx + n] = order > 0
        if valve.max_order == 2:
            used[nx + n : nx + 2 * n] = order == 2
    z0 = _rest(plant, law, f_y, valve, n, nu, q0, ref, fields_of(law))
    return _Parts(Z, u, nxt, f_law, z0, used, nx + nv)


def fields_of(law: Any) -> list[ca.DM]:
    """The law's parameter fields at their defaults."""
    return [ca.DM(np.asarray(f.default, dtype=float)) for f in law.layout.fields]


def _rest(plant: Any, law: Any, f_y: ca.Function, valve: Any, n: int, nu: int, q0: np.ndarray, ref: ca.DM,
          fields: list[ca.DM]) -> np.ndarray:
    """Z0: at rest at q0, every command (and valve output) the law's there; a few fixed-point
    passes where the measurement depends on the command (torque joints' q̈)."""
    x0 = plant.rest(q0, plant.defaults).full()[:, 0]
    u0 = np.zeros(n)
    for _ in range(3):
        u0 = law.function(f_y(x0, u0), ref, *fields)[0].full()[:, 0]
    parts = [x0]
    if valve is not None:
        parts.append(np.where(valve.valved, u0, 0.0))
        if valve.max_order == 2:
            parts.append(np.zeros(n))
    parts.extend([u0] * nu)
    return np.concatenate(parts)
