"""The valve between the controller's command i and the actuator's input i_v (docs/rig.md).

First order ``T i̇_v = i − i_v``, or second order ``ï_v = ω² (i − i_v) − 2ζω i̇_v`` (ω = 2π f),
each joint its own valve with the same constants, starting at rest (i_v = i̇_v = 0). With a
``rate_limit`` R the output's rate is clipped to [−R, R]. The valve is extra states of the
plant: v = (i_v (n,)) for the first order, (i_v (n,), i̇_v (n,)) for the second.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca


@dataclass(frozen=True)
class Valve:
    """order 1 (time_constant T [s]) or 2 (omega [rad/s], damping ζ); rate_limit [unit/s] or inf."""

    order: int
    time_constant: float = 0.0
    omega: float = 0.0
    damping: float = 0.0
    rate_limit: float = math.inf

    @classmethod
    def from_section(cls, section: Any) -> "Valve":
        """From the robot file's rig.valve (smcgen.description.rig.Valve)."""
        rate = math.inf if section.rate_limit is None else float(section.rate_limit)
        if section.time_constant is not None:
            return cls(1, time_constant=float(section.time_constant), rate_limit=rate)
        return cls(2, omega=2.0 * math.pi * float(section.frequency), damping=float(section.damping), rate_limit=rate)

    def scaled(self, factor: float, damping: float = 1.0) -> "Valve":
        """The same valve with its time constant (first order) or frequency (second) × factor, ζ × damping."""
        if self.order == 1:
            return Valve(1, time_constant=self.time_constant * factor, rate_limit=self.rate_limit)
        return Valve(2, omega=self.omega * factor, damping=self.damping * damping, rate_limit=self.rate_limit)

    def states(self, n: int) -> int:
        """How many states the valves of n joints add to the plant."""
        return self.order * n

    def rate(self, v: Any, i: Any, n: int) -> Any:
        """v̇ for the valves' state v (order·n,) and the command i (n,) (CasADi SX/MX)."""
        iv = v[:n]
        clip = (lambda r: r) if math.isinf(self.rate_limit) else (
            lambda r: ca.fmin(ca.fmax(r, -self.rate_limit), self.rate_limit))
        if self.order == 1:
            return clip((i - iv) / self.time_constant)
        ivd = v[n : 2 * n]
        w, z = self.omega, self.damping
        return ca.vertcat(clip(ivd), w * w * (i - iv) - 2.0 * z * w * ivd)

    def as_row(self) -> tuple[float, float, float, float, float]:
        """(order, T, ω, ζ, rate limit or 0 for none): the C batch simulator's valve row."""
        return (float(self.order), self.time_constant, self.omega, self.damping,
                0.0 if math.isinf(self.rate_limit) else self.rate_limit)
