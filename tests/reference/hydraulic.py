"""Independent NumPy reference for hydraulic joints (equations.md §2.2) and their law (§3.1, (0.3.13)).

Written from the specification only; it does not import smcgen. The rigid part is the closed form
of tests/reference/leg.py (the hydraulic arm is a planar 2-link chain like the leg). Derivatives of
the lever arm are taken by complex step (exact to rounding, no truncation error), not by the
hand-derived formula smcgen uses, so that the two can judge each other.

Restated from the format documentation (docs/robot-format.md, docs/hydraulic.md):
- the law's valve inverse floors the root's argument at VALVE_FLOOR P_s;
- 'median' nominal terms are evaluated at q_med, the midpoint of each joint's range;
- 'constant' gain is J_o k_o with J_o = max over the range of J_p, times sqrt(P_s).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from scipy.optimize import minimize_scalar

from . import leg as legref

VALVE_FLOOR = 1e-3
COMPLEX_STEP = 1e-30


@dataclass(frozen=True)
class Actuator:
    """The physical parameters of one hydraulic joint, as in the robot file (SI)."""

    Ps: float
    rho: float
    beta0: float
    Cd: float
    d1: float
    Ki: float
    kf: float
    Vt: float
    A2: float
    la: float
    lb: float
    theta0: float
    i_min: float
    i_max: float

    @classmethod
    def from_mapping(cls, a: Mapping[str, Any]) -> "Actuator":
        return cls(
            Ps=float(a["supply_pressure"]), rho=float(a["density"]), beta0=float(a["bulk_modulus"]),
            Cd=float(a["discharge_coefficient"]), d1=float(a["spool_diameter"]), Ki=float(a["valve_gain"]),
            kf=float(a["leakage"]), Vt=float(a["oil_volume"]), A2=float(a["piston_area"]),
            la=float(a["l_a"]), lb=float(a["l_b"]), theta0=float(a["theta0"]),
            i_min=float(a["input"]["min"]), i_max=float(a["input"]["max"]),
        )

    # geometry -------------------------------------------------------------------------
    def length(self, q: Any) -> Any:
        """Cylinder length; works on complex q (for the complex step)."""
        return np.sqrt(self.la**2 + self.lb**2 - 2 * self.la * self.lb * np.cos(q + self.theta0))

    def Jp(self, q: Any) -> Any:
        """Lever arm l_a l_b sin(theta) / length (0.5.1 with the offset)."""
        return self.la * self.lb * np.sin(q + self.theta0) / self.length(q)

    def dJp_dq(self, q: float) -> float:
        return float(np.imag(self.Jp(q + 1j * COMPLEX_STEP)) / COMPLEX_STEP)

    def dlength_dq(self, q: float) -> float:
        return float(np.imag(self.length(q + 1j * COMPLEX_STEP)) / COMPLEX_STEP)

    def Jp_max(self, lo: float, hi: float) -> float:
        """max J_p over [lo, hi], numerically (bounded scalar search, plus the ends)."""
        res = minimize_scalar(lambda q: -self.Jp(q), bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-13})
        return float(max(-res.fun, self.Jp(lo), self.Jp(hi)))

    # valve and oil ----------------------------------------------------------------------
    @property
    def Kv(self) -> float:
        return self.Cd * np.pi * self.d1 / np.sqrt(self.rho)

    def flow(self, P: float, i: float) -> float:
        """Orifice law, no flow where the supply cannot push oil in the commanded direction."""
        return self.Kv * self.Ki * i * np.sqrt(max(self.Ps - np.sign(i) * P, 0.0))

    def P_dot(self, q: float, qd: float, P: float, i: float) -> float:
        """Continuity: Q_s = A_2 J_p qd + k_f P + V_t/(4 beta0) P_dot."""
        return 4 * self.beta0 / self.Vt * (self.flow(P, i) - self.A2 * self.Jp(q) * qd - self.kf * P)

    def tau(self, q: float, P: float) -> float:
        return float(self.Jp(q) * self.A2 * P)

    def tau_dot_chain(self, q: float, qd: float, P: float, i: float) -> float:
        """d/dt (J_p A_2 P) along (qd, P_dot): the differentiated physical chain."""
        return self.dJp_dq(q) * qd * self.A2 * P + self.Jp(q) * self.A2 * self.P_dot(q, qd, P, i)

    # lumped constants of the torque form (0.5.6) ----------------------------------------
    def lumped(self) -> dict[str, float]:
        """k_o, B_leak (4 beta0 k_f/V_t), E0 (4 beta0 A_2^2/V_t), P_s, A_2."""
        c = 4 * self.beta0 / self.Vt
        return {"k_o": c * self.Kv * self.A2 * self.Ki, "B_leak": c * self.kf, "E0": c * self.A2**2,
                "P_s": self.Ps, "A_2": self.A2}


def B(act: Actuator, k: Mapping[str, float], q: float, qd: float) -> float:
    return k["B_leak"] - act.dJp_dq(q) * qd / act.Jp(q)


def E(act: Actuator, k: Mapping[str, float], q: float) -> float:
    return k["E0"] * act.Jp(q) ** 2


def valve_J(act: Actuator, k: Mapping[str, float], q: float, tau: float, sign: float, floor: bool) -> float:
    """J = J_p sqrt(P_s - sgn(i) tau / (A_2 J_p)); floored as the law does when `floor`."""
    jp = act.Jp(q)
    drop = k["P_s"] - sign * tau / (k["A_2"] * jp)
    return jp * np.sqrt(max(drop, VALVE_FLOOR * k["P_s"]) if floor else drop)


def torque_form(act: Actuator, q: float, qd: float, tau: float, i: float) -> float:
    """(0.5.6): tau_dot = J(q, tau, sgn i) k_o i - B tau - E qd, true constants, no floor."""
    k = act.lumped()
    return valve_J(act, k, q, tau, np.sign(i), floor=False) * k["k_o"] * i - B(act, k, q, qd) * tau - E(act, k, q) * qd


# --------------------------------------------------------------------------- the law


def actuators(data: Mapping[str, Any]) -> list[Actuator]:
    return [Actuator.from_mapping(j["actuator"]) for j in data["joints"]]


SCALE_OF = {"k_o": "k_o", "B_leak": "leakage", "E0": "E", "P_s": "supply_pressure", "A_2": "piston_area"}


def default_params(source: str | Path | Mapping[str, Any]) -> dict[str, np.ndarray]:
    """Gains and rigid nominal model from leg.default_params, hydraulic fields from the physics."""
    data = dict(legref.read_yaml(source))
    acts = actuators(data)
    # leg.default_params reads the command range under 'current'/'torque' and takes the kind from
    # the file: present the hydraulic arm to it as a torque robot with the valve input as range.
    shim = {**data, "joints": [{**j, "actuator": {"type": "torque", "torque": j["actuator"]["input"]}}
                               for j in data["joints"]]}
    ctl = dict(data["controller"])
    shim["controller"] = {**ctl, "lambda": ctl["lambda1"]}  # read and dropped below
    out = legref.default_params(shim)
    del out["lambda"]
    n = len(acts)
    out["lambda1"] = legref._per_joint(ctl["lambda1"], n)
    out["lambda2"] = legref._per_joint(ctl["lambda2"], n)
    scale = ((ctl.get("nominal") or {}).get("scale") or {})
    for field, key in SCALE_OF.items():
        factor = legref._per_joint(scale.get(key, 1.0), n)
        out[field] = np.array([a.lumped()[field] for a in acts]) * factor
    return out


class HydraulicReferenceLaw:
    """Law (0.3.13) of a hydraulic planar-arm file, on the closed form, at given (or default) params."""

    def __init__(self, source: str | Path | Mapping[str, Any], params: Mapping[str, np.ndarray] | None = None) -> None:
        self.data = legref.read_yaml(source)
        self.acts = actuators(self.data)
        self.params = {k: np.array(v, dtype=float) for k, v in (params or default_params(self.data)).items()}
        self.model = legref.Leg(legref.params_from_controller(self.params, self.data))
        ctl = self.data["controller"]
        nom = ctl.get("nominal") or {}
        self.H, self.C, self.M = nom.get("H", "full"), nom.get("C", "full"), nom.get("M", "full")
        self.gain = nom.get("gain", "full")
        self.switching = ctl.get("switching", "sat")
        lim = [j["limits"]["position"] for j in self.data["joints"]]
        self.q_med = np.array([0.5 * (float(a) + float(b)) for a, b in lim])
        self.limits = [(float(a), float(b)) for a, b in lim]

    def _k(self, j: int) -> dict[str, float]:
        return {f: float(self.params[f][j]) for f in SCALE_OF}

    def nominal_terms(self, q, qd, qdd):
        m = self.model
        Mh, Mdh = (m.M(self.q_med), np.zeros((2, 2))) if self.M == "median" else (m.M(q), m.Mdot(q, qd))
        if self.C == "median":
            Ch, Cdh = m.C(self.q_med, qd), m.C(self.q_med, qdd)
        elif self.C == "zero":
            Ch, Cdh = np.zeros((2, 2)), np.zeros((2, 2))
        else:
            Ch, Cdh = m.C(q, qd), m.Cdot(q, qd, qdd)
        return Mh, Mdh, Ch, Cdh

    def __call__(self, y: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p, m = self.params, self.model
        q, qd, qdd = y[:2], y[2:4], y[4:6]
        q_d, qd_d, qdd_d, qddd_d = (ref[2 * k : 2 * k + 2] for k in range(4))
        e, ed, edd = q - q_d, qd - qd_d, qdd - qdd_d
        qdd_r = qdd_d - p["lambda1"] * ed - p["lambda2"] * e
        qddd_r = qddd_d - p["lambda1"] * edd - p["lambda2"] * ed
        s = edd + p["lambda1"] * ed + p["lambda2"] * e
        Mh, Mdh, Ch, Cdh = self.nominal_terms(q, qd, qdd)
        if self.H == "zero":
            H = np.zeros(2)
        else:
            Bh = np.diag([B(a, self._k(j), q[j], qd[j]) for j, a in enumerate(self.acts)])
            Eh = np.diag([E(a, self._k(j), q[j]) for j, a in enumerate(self.acts)])
            H = ((Mdh + Bh @ Mh) @ qdd + (Cdh + Bh @ Ch + Eh) @ qd + m.Gdot(q, qd) + m.Fvdot(qd, qdd)
                 + Bh @ m.G(q) + Bh @ m.Fv(qd))
        sw = np.sign(s) if self.switching == "sign" else np.clip(s / p["phi"], -1, 1)
        rhs = Mh @ qddd_r + Ch @ qdd_r + H - p["F"] * s - p["K"] * sw
        if self.gain == "constant":
            gain = np.array([self._k(j)["k_o"] * a.Jp_max(*self.limits[j]) * np.sqrt(self._k(j)["P_s"])
                             for j, a in enumerate(self.acts)])
        else:
            tau_hat = m.M(q) @ qdd + m.C(q, qd) @ qd + m.G(q) + m.Fv(qd)  # full nominal inverse dynamics
            gain = np.array([self._k(j)["k_o"] * valve_J(a, self._k(j), q[j], tau_hat[j], np.sign(rhs[j]), True)
                             for j, a in enumerate(self.acts)])
        return rhs / gain, s
