"""The valves between the controller's command i and the actuator's input i_v (docs/rig.md).

Per joint j: first order ``T_j i̇_v = i − i_v``, second order ``ï_v = ω_j² (i − i_v) − 2ζ_j ω_j i̇_v``
(ω = 2π f), or none (the command acts directly: an electric joint, say), starting at rest
(i_v = i̇_v = 0). With a ``rate_limit`` R_j the output's rate is clipped to [−R_j, R_j]. The valves
are extra states of the plant: v = (i_v (n,)) when no valve is of second order, else
(i_v (n,), i̇_v (n,)); the entries of joints without a valve (and i̇_v of first-order ones) stay 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

# A joint's valve order: none, first, second.
NONE, FIRST, SECOND = 0, 1, 2


@dataclass(frozen=True)
class Valve:
    """Per joint (n,) each: order 0/1/2, time_constant T [s], omega [rad/s], damping ζ,
    rate_limit [unit/s] (inf: none); entries a joint's order does not use are 0."""

    order: tuple[int, ...]
    time_constant: tuple[float, ...]
    omega: tuple[float, ...]
    damping: tuple[float, ...]
    rate_limit: tuple[float, ...]

    @classmethod
    def uniform(cls, n: int, order: int, time_constant: float = 0.0, omega: float = 0.0, damping: float = 0.0,
                rate_limit: float = math.inf) -> "Valve":
        """The same valve on each of n joints."""
        return cls((order,) * n, (time_constant,) * n, (omega,) * n, (damping,) * n, (rate_limit,) * n)

    @classmethod
    def from_section(cls, section: Any, n: int) -> "Valve | None":
        """From the robot file's rig.valve (smcgen.description.rig.Valve, checked); None when no
        joint has a valve."""
        per = section.per_joint(n)
        T, f, z, r = per["time_constant"], per["frequency"], per["damping"], per["rate_limit"]
        order = tuple(FIRST if T[j] is not None else SECOND if f[j] is not None else NONE for j in range(n))
        if not any(order):
            return None
        return cls(order, tuple(T[j] or 0.0 for j in range(n)),
                   tuple(2.0 * math.pi * f[j] if f[j] is not None else 0.0 for j in range(n)),
                   tuple(z[j] or 0.0 for j in range(n)),
                   tuple(math.inf if r[j] is None else r[j] for j in range(n)))

    @property
    def n(self) -> int:
        return len(self.order)

    @property
    def valved(self) -> np.ndarray:
        """(n,) True where the joint has a valve."""
        return np.array(self.order) > NONE

    @property
    def max_order(self) -> int:
        return max(self.order)

    def scaled(self, factor: Any, damping: Any = 1.0) -> "Valve":
        """The same valves with each time constant (first order) or frequency (second) × factor,
        ζ × damping (scalars, or (n,) per joint)."""
        f = np.broadcast_to(np.asarray(factor, dtype=float), (self.n,))
        d = np.broadcast_to(np.asarray(damping, dtype=float), (self.n,))
        return Valve(self.order, tuple(float(t * a) for t, a in zip(self.time_constant, f)),
                     tuple(float(w * a) for w, a in zip(self.omega, f)),
                     tuple(float(z * a) for z, a in zip(self.damping, d)), self.rate_limit)

    def joint(self, j: int) -> "Valve | None":
        """Joint j's valve alone (n = 1), or None."""
        if self.order[j] == NONE:
            return None
        return Valve((self.order[j],), (self.time_constant[j],), (self.omega[j],), (self.damping[j],),
                     (self.rate_limit[j],))

    def states(self, n: int) -> int:
        """How many states the valves of n joints add to the plant."""
        return self.max_order * n

    def output(self, v: Any, i: Any, n: int) -> Any:
        """What reaches each actuator: i_v where the joint has a valve, else the command i (n,)."""
        if all(o != NONE for o in self.order):
            return v[:n]
        return ca.vertcat(*[v[j] if self.order[j] != NONE else i[j] for j in range(n)])

    def rate(self, v: Any, i: Any, n: int) -> Any:
        """v̇ for the valves' state v (states(n),) and the command i (n,) (CasADi SX/MX)."""
        iv = v[:n]
        rows, accel = [], []
        for j in range(n):
            o, R = self.order[j], self.rate_limit[j]
            clip = (lambda r: r) if math.isinf(R) else (lambda r, R=R: ca.fmin(ca.fmax(r, -R), R))
            if o == FIRST:
                rows.append(clip((i[j] - iv[j]) / self.time_constant[j]))
                accel.append(0.0)
            elif o == SECOND:
                w, z, ivd = self.omega[j], self.damping[j], v[n + j]
                rows.append(clip(ivd))
                accel.append(w * w * (i[j] - iv[j]) - 2.0 * z * w * ivd)
            else:
                rows.append(0.0)
                accel.append(0.0)
        return ca.vertcat(*rows, *(accel if self.max_order == SECOND else []))

    def as_rows(self) -> np.ndarray:
        """(n, 5): per joint (order, T, ω, ζ, rate limit or 0 for none), the C simulators' valve row."""
        return np.array([(float(o), t, w, z, 0.0 if math.isinf(r) else r) for o, t, w, z, r in
                         zip(self.order, self.time_constant, self.omega, self.damping, self.rate_limit)])

    def describe(self, names: Any = None) -> str:
        """'valve T = 0.003 s' when uniform, else per joint ('none' where a joint has none)."""
        def one(j: int) -> str:
            if self.order[j] == FIRST:
                return f"T = {self.time_constant[j]:g} s"
            if self.order[j] == SECOND:
                return f"{self.omega[j] / (2 * math.pi):g} Hz ζ {self.damping[j]:g}"
            return "none"
        parts = [one(j) for j in range(self.n)]
        return "valve " + (parts[0] if len(set(parts)) == 1 else "/".join(parts))
