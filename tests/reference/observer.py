"""Independent NumPy sliding-mode observer (equations.md §4) on the closed-form leg.

Written from §4 alone, like tests/reference/leg.py (whose closed form and nominal options it
uses): it does not import smcgen, and reads the observer section of a robot file as plain YAML
with the format's defaults restated.

    x1~ = x1^ - y,  sw = sat(x1~/phi) or sgn(x1~),  w = Lambda2 sw
    dx1^ = -G1 x1~ + x2^ - Lambda1 sw
    dx2^ = -G2 x1~ + x3^ - w
    dx3^ = -G3 x1~ + f4^(x^, u) - Lambda3 sw + v,       v = -beta02 w / |w|  (0 when w = 0)
    f4^  = M^-1 (J u - C x3 - H(x))                     (nominal model, estimated states only)
    Lambda3 sw = Lambda3 sw (constant) or (Q - M^-1 Mdot - M^-1 C - M^-1 B M) w (formula)

f4 "sample" (the format's default): f4^ and the formula's matrix M^-1 (Mdot + C + B M) are taken
at the estimate a sample period starts from and held over its sub-steps; "substep": at each one.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import leg as ref

OBSERVER_GAINS = ("Gamma1", "Gamma2", "Gamma3", "obs_lambda1", "obs_lambda2", "obs_phi", "beta02")


@dataclass(frozen=True)
class ObserverOptions:
    """Build-time choices: switching, method, sub-steps and the nominal structure of f4^."""

    switching: str
    method: str
    substeps: int
    formula: bool  # Lambda3 by the formula of §4 (obs_Q) rather than a constant
    f4: str  # "sample": f4^ held over a sample period; "substep": evaluated at each sub-step
    nominal: ref.Options  # H, C, M, M_at of f4^ (the controller's, overridden by the observer's)
    sample_time: float

    @classmethod
    def from_file(cls, source: str | Path | Mapping[str, Any]) -> "ObserverOptions":
        data = ref.read_yaml(source)
        ctl = data["controller"]
        obs = ctl["observer"]
        base = ref.Options.from_file(data)
        over = obs.get("nominal", {}) or {}
        nominal = replace(
            base,
            H=over.get("H", base.H),
            C=over.get("C", base.C),
            M=over.get("M", base.M),
            M_at=tuple(over["M_at"]) if over.get("M_at") is not None else (None if over.get("M") == "full" else base.M_at),
        )
        return cls(
            switching=obs.get("switching", "sat"),
            method=obs.get("method", "euler"),
            substeps=int(obs.get("substeps", 10)),
            formula=isinstance(obs["lambda3"], Mapping),
            f4=obs.get("f4", "sample"),
            nominal=nominal,
            sample_time=float(ctl["sample_time"]),
        )


class ReferenceObserver:
    """The observer a robot file describes, at given run-time parameters (the ctl.params dict)."""

    def __init__(self, source: str | Path | Mapping[str, Any], params: Mapping[str, np.ndarray]) -> None:
        self.data = ref.read_yaml(source)
        self.opt = ObserverOptions.from_file(self.data)
        self.p = {k: np.array(v, dtype=float) for k, v in params.items()}
        self.model = ref.Leg(ref.params_from_controller(self.p, self.data))
        self.nom = ref.NominalTerms(self.model, self.opt.nominal, ref.N)

    def model_part(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """f4^(x, u) (n,) and the formula's matrix M^-1 (Mdot + C + B M) (n, n) (zeros without it)."""
        n, p, nom, model = ref.N, self.p, self.nom, self.model
        q, qd, qdd = x[:n], x[n : 2 * n], x[2 * n :]
        Mh, Ch = nom.M(q), nom.C(q, qd)
        Bh, Eh = np.diag(p["B"]), np.diag(p["E"])
        if self.opt.nominal.H == "zero":
            H = np.zeros(n)
        else:
            H = (
                (nom.Mdot(q, qd) + Bh @ Mh) @ qdd
                + (nom.Cdot(q, qd, qdd) + Bh @ Ch + Eh) @ qd
                + model.Gdot(q, qd) + model.Fvdot(qd, qdd) + Bh @ model.G(q) + Bh @ model.Fv(qd)
            )
        rhs = p["J"] * u - Ch @ qdd - H
        mat = np.linalg.solve(Mh, nom.Mdot(q, qd) + Ch + Bh @ Mh) if self.opt.formula else np.zeros((n, n))
        return np.linalg.solve(Mh, rhs), mat

    def rhs(self, x: np.ndarray, y: np.ndarray, u: np.ndarray,
            held: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """dx^/dt (3n,) with y (n,) and u (n,) held; f4^ from `held` (model_part's) or at x."""
        n, p = ref.N, self.p
        x1t = x[:n] - y
        sw = np.sign(x1t) if self.opt.switching == "sign" else np.clip(x1t / p["obs_phi"], -1.0, 1.0)
        w = p["obs_lambda2"] * sw
        lam3 = p["obs_Q"] * w if self.opt.formula else p["obs_lambda3"] * sw
        norm = np.linalg.norm(w)
        v = -p["beta02"][0] * w / norm if norm > 0 else np.zeros(n)
        f4, mat = held if held is not None else self.model_part(x, u)
        return np.concatenate([
            -p["Gamma1"] * x1t + x[n : 2 * n] - p["obs_lambda1"] * sw,
            -p["Gamma2"] * x1t + x[2 * n :] - w,
            -p["Gamma3"] * x1t + f4 + mat @ w - lam3 + v,
        ])

    def advance(self, x: np.ndarray, y: np.ndarray, u: np.ndarray) -> np.ndarray:
        """x^ one sample period later: `substeps` Euler or RK4 steps with y and u held."""
        h = self.opt.sample_time / self.opt.substeps
        held = self.model_part(x, u) if self.opt.f4 == "sample" else None
        for _ in range(self.opt.substeps):
            k1 = self.rhs(x, y, u, held)
            if self.opt.method == "euler":
                x = x + h * k1
                continue
            k2 = self.rhs(x + 0.5 * h * k1, y, u, held)
            k3 = self.rhs(x + 0.5 * h * k2, y, u, held)
            k4 = self.rhs(x + h * k3, y, u, held)
            x = x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        return x

    def law(self, xhat: np.ndarray, reference: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The controller's law (§3.1) on the estimate: (u_raw, s)."""
        return ref.law_rd3(self.model, self.p, ref.Options.from_file(self.data), xhat, reference)
