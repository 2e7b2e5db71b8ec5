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

    Z, c = ca.MX.sym("Z", nx + nv + n * nu), ca.MX.sym("c")
    z = Z[: nx + nv]
    past = [Z[nx + nv + n * j : nx + nv + n * (j + 1)] for j in range(nu)]  # past[j] = u_{k−1−j}
    ref = ca.DM(np.concatenate([q0, np.zeros(3 * n)]))
    fields = []
    for fld in law.layout.fields:
        value = ca.DM(np.asarray(fld.default, dtype=float))
        fields.append(value * c if fld.name in GAIN_FIELDS else value)
    before = ca.vertcat(*[past[whole[j]][j] for j in range(n)])  # what acts just before t_k
    u = law.function(f_y(z[:nx], reach(z, before)), ref, *fields)[0]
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
    jac = ca.Function("jacobian", [Z, c], [ca.jacobian(nxt, Z)])
    # Valve states a joint does not have stay 0 (an eigenvalue 1 of nothing): left out.
    used = np.ones(nx + nv + n * nu, dtype=bool)
    if valve is not None:
        order = np.array(valve.order)
        used[nx : nx + n] = order > 0
        if valve.max_order == 2:
            used[nx + n : nx + 2 * n] = order == 2
    z0 = _rest(plant, law, f_y, valve, n, nu, q0, ref, fields_of(law))
    sub = np.ix_(used, used)
    j0, j_one = jac(z0, 0.0).full()[sub], jac(z0, 1.0).full()[sub]
    return LoopMap(j0, j_one - j0, z0), jac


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
