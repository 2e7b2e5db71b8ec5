"""Independent NumPy reference for rotary hydraulic joints (equations.md §8).

Written from the specification only; it does not import smcgen. A vane or gear motor of
displacement D [m^3/rad] on the joint: tau = D P, continuity Q_s = D qd + k_f P + V_t/(4 beta0) P_dot,
the valve law of §2.2. The law's valve inverse floors the root's argument at VALVE_FLOOR P_s
(docs/robot-format.md), as for the cylinders.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

VALVE_FLOOR = 1e-3


@dataclass(frozen=True)
class Motor:
    """The physical parameters of one rotary hydraulic joint, as in the robot file (SI)."""

    Ps: float
    rho: float
    beta0: float
    Cd: float
    d1: float
    Ki: float
    kf: float
    Vt: float
    D: float

    @classmethod
    def from_mapping(cls, a: Mapping[str, Any]) -> "Motor":
        return cls(
            Ps=float(a["supply_pressure"]), rho=float(a["density"]), beta0=float(a["bulk_modulus"]),
            Cd=float(a["discharge_coefficient"]), d1=float(a["spool_diameter"]), Ki=float(a["valve_gain"]),
            kf=float(a["leakage"]), Vt=float(a["oil_volume"]), D=float(a["displacement"]),
        )

    def flow(self, P: float, i: float) -> float:
        """Orifice law Q_s = C_d pi d_1 / sqrt(rho) K_i i sqrt(P_s - sgn(i) P), no flow past the supply."""
        kv = self.Cd * np.pi * self.d1 / np.sqrt(self.rho)
        return kv * self.Ki * i * np.sqrt(max(self.Ps - np.sign(i) * P, 0.0))

    def P_dot(self, qd: float, P: float, i: float) -> float:
        """Continuity solved for P_dot."""
        return (self.flow(P, i) - self.D * qd - self.kf * P) * 4 * self.beta0 / self.Vt

    def tau(self, P: float) -> float:
        return self.D * P

    def tau_dot_chain(self, qd: float, P: float, i: float) -> float:
        """d/dt (D P): D constant."""
        return self.D * self.P_dot(qd, P, i)

    def lumped(self) -> dict[str, float]:
        """k_o, B (4 beta0 k_f/V_t), E (4 beta0 D^2/V_t), P_s, D of the torque form."""
        c = 4 * self.beta0 / self.Vt
        kv = self.Cd * np.pi * self.d1 / np.sqrt(self.rho)
        return {"k_o": c * kv * self.D * self.Ki, "B": c * self.kf, "E": c * self.D**2, "P_s": self.Ps, "D": self.D}


def valve_J(k: Mapping[str, float], tau: float, sign: float, floor: bool) -> float:
    """J = sqrt(P_s - sgn(i) tau / D); floored as the law does when `floor`."""
    drop = k["P_s"] - sign * tau / k["D"]
    return float(np.sqrt(max(drop, VALVE_FLOOR * k["P_s"]) if floor else drop))


def torque_form(m: Motor, qd: float, tau: float, i: float) -> float:
    """tau_dot = J(tau, sgn i) k_o i - B tau - E qd, true constants, no floor."""
    k = m.lumped()
    return valve_J(k, tau, np.sign(i), floor=False) * k["k_o"] * i - k["B"] * tau - k["E"] * qd
