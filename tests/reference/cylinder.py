"""An independent NumPy model of the first-principles pneumatic cylinder (type: pneumatic_cylinder).

Written from the specification (issue 20 item 5; docs/case-studies.md, A7), not
from smcgen/actuators/pneumatic_cylinder.py: the orifice law in the textbook two-branch form
with its own constants (choked: C1 P_up a / sqrt(T); unchoked: C2 P_up a / sqrt(T) x^(1/γ)
sqrt(1 - x^((γ-1)/γ))), the null point by SciPy's brentq, and the linearisation by central
finite differences. Everything is floats; one joint at a time.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
from scipy.optimize import brentq


@dataclass(frozen=True)
class Cylinder:
    """One joint's cylinder and valve (SI units, pressures absolute)."""

    D: float  # displacement S l [m^3/rad]
    V0: float  # chamber volume at q = 0 [m^3]
    Ps: float
    Pe: float
    au: float  # underlap area [m^2]
    k: float  # area per ampere [m^2/A]
    i_max: float
    gamma: float = 1.405
    r: float = 286.0
    T: float = 293.15

    @classmethod
    def of(cls, actuator: Mapping[str, Any]) -> "Cylinder":
        """From a robot file's actuator section (a dict)."""
        cur = actuator["current"]
        return cls(D=float(actuator["displacement"]), V0=float(actuator["chamber_volume"]),
                   Ps=float(actuator["supply_pressure"]), Pe=float(actuator["exhaust_pressure"]),
                   au=float(actuator["underlap_area"]), k=float(actuator["valve_area_gain"]),
                   i_max=max(abs(float(cur["min"])), abs(float(cur["max"]))),
                   gamma=float(actuator.get("gamma", 1.405)), r=float(actuator.get("gas_constant", 286.0)),
                   T=float(actuator.get("temperature", 293.15)))

    # ------------------------------------------------------------------ the orifice (two branches)

    @property
    def critical(self) -> float:
        g = self.gamma
        return (2.0 / (g + 1.0)) ** (g / (g - 1.0))

    def choked(self, area: float, p_up: float) -> float:
        """Sonic flow: a P_up C1 / sqrt(T), C1 = sqrt(γ/r (2/(γ+1))^((γ+1)/(γ-1)))."""
        g = self.gamma
        c1 = np.sqrt(g / self.r * (2.0 / (g + 1.0)) ** ((g + 1.0) / (g - 1.0)))
        return area * p_up * c1 / np.sqrt(self.T)

    def subsonic(self, area: float, p_up: float, p_down: float) -> float:
        """a P_up C2 / sqrt(T) x^(1/γ) sqrt(1 - x^((γ-1)/γ)), C2 = sqrt(2γ/(r(γ-1))), x = P_down/P_up."""
        g = self.gamma
        x = p_down / p_up
        c2 = np.sqrt(2.0 * g / (self.r * (g - 1.0)))
        return area * p_up * c2 / np.sqrt(self.T) * x ** (1.0 / g) * np.sqrt(max(1.0 - x ** ((g - 1.0) / g), 0.0))

    def flow(self, area: float, p1: float, p2: float) -> float:
        """Mass flow from node 1 to node 2 (negative when p2 > p1)."""
        if p1 == p2:
            return 0.0
        up, down, sign = (p1, p2, 1.0) if p1 > p2 else (p2, p1, -1.0)
        if down / up <= self.critical:
            return sign * self.choked(area, up)
        return sign * self.subsonic(area, up, down)

    # ------------------------------------------------------------------ the valve and the chambers

    def areas(self, i: float) -> tuple[float, float]:
        top = self.au + self.k * self.i_max
        return (min(max(self.au + self.k * i, 0.0), top), min(max(self.au - self.k * i, 0.0), top))

    def mass_flows(self, i: float, pp: float, pn: float) -> tuple[float, float]:
        """(into P, into N) [kg/s]: supply -> P and N -> exhaust widen with i > 0."""
        wide, narrow = self.areas(i)
        into_p = self.flow(wide, self.Ps, pp) - self.flow(narrow, pp, self.Pe)
        into_n = self.flow(narrow, self.Ps, pn) - self.flow(wide, pn, self.Pe)
        return into_p, into_n

    def pressure_rates(self, q: float, qd: float, pp: float, pn: float, i: float) -> tuple[float, float]:
        mp, mn = self.mass_flows(i, pp, pn)
        vp, vn = self.V0 + self.D * q, self.V0 - self.D * q
        g, rt = self.gamma, self.r * self.T
        return g * (rt * mp - pp * self.D * qd) / vp, g * (rt * mn + pn * self.D * qd) / vn

    def torque_rate(self, q: float, qd: float, pp: float, pn: float, i: float) -> float:
        a, b = self.pressure_rates(q, qd, pp, pn, i)
        return self.D * (a - b)

    # ------------------------------------------------------------------ null point, linearisation

    def null_pressure(self) -> float:
        return brentq(lambda p: self.flow(self.au, self.Ps, p) - self.flow(self.au, p, self.Pe),
                      self.Pe * (1 + 1e-12), self.Ps * (1 - 1e-12), xtol=1e-9, rtol=1e-15)

    def linearised(self, q: float = 0.0) -> dict[str, float]:
        """P0, and J, B, E by central differences of the torque rate at (q, qd = 0, P0, P0, i = 0)."""
        p0 = self.null_pressure()
        di, dv, dp = 1e-7, 1e-5, 20.0
        f = self.torque_rate
        J = (f(q, 0.0, p0, p0, di) - f(q, 0.0, p0, p0, -di)) / (2 * di)
        E = -(f(q, dv, p0, p0, 0.0) - f(q, -dv, p0, p0, 0.0)) / (2 * dv)
        # Differential mode: P_p = P0 + dp, P_n = P0 - dp changes tau by 2 D dp.
        B = -(f(q, 0.0, p0 + dp, p0 - dp, 0.0) - f(q, 0.0, p0 - dp, p0 + dp, 0.0)) / (4 * self.D * dp)
        return {"P0": p0, "J": J, "B": B, "E": E}
