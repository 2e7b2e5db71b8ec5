"""Conditions on the loop and its gains: sampled surface loop (§3.3), SPR (§3.2),
observer polynomial (§4), hydraulic lever arm (§2.2)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..description.checks import expand

# The discrete surface dynamics s_{k+1} ≈ (I - A) s_k oscillate (then diverge) past this radius.
RADIUS_LIMIT = 2.0


def actuator_gain_ratio(description: Any) -> np.ndarray:
    """Φ (n,) = J k_o / (Ĵ k̂_o) from the file's nominal scale, joint by joint.

    Pneumatic: Ĵ = J x scale.J; hydraulic: k̂_o = k_o x scale.k_o (the state-dependent J_p sqrt(.)
    part is taken as modelled exactly); direct torque: 1.
    """
    n = len(description.joints)
    scale = description.controller.nominal.scale
    out = np.ones(n)
    for key, kind in (("J", "pneumatic"), ("k_o", "hydraulic")):
        factor = getattr(scale, key, None)
        if factor is None:
            continue
        f = np.array(expand(factor, n))
        for k, j in enumerate(description.joints):
            if j.actuator.type == kind:
                out[k] = 1.0 / f[k]
    return out


def effective_feedback(description: Any) -> np.ndarray:
    """F_eff (n,): F + K/φ inside the boundary layer (sat law); F alone for the sign law."""
    ctl, n = description.controller, len(description.joints)
    F, K, phi = (np.array(expand(v, n)) for v in (ctl.F, ctl.K, ctl.phi))
    return F if ctl.switching == "sign" else F + K / phi


def sampled_loop_radius(M: np.ndarray, sample_time: float, gain_ratio: np.ndarray, f_eff: np.ndarray) -> float:
    """ρ(T_s M⁻¹ Φ F_eff) for one mass matrix M (n, n); Φ, F_eff diagonals (n,)."""
    a = sample_time * np.linalg.solve(M, np.diag(gain_ratio * f_eff))
    return float(np.max(np.abs(np.linalg.eigvals(a))))


def hurwitz3(g1: float, g2: float, g3: float) -> bool:
    """p³ + g1 p² + g2 p + g3 is Hurwitz iff all coefficients are positive and g1 g2 > g3 (Routh)."""
    return g1 > 0 and g2 > 0 and g3 > 0 and g1 * g2 > g3


def spr_margin(lam: float, mass_max: float, damping: float, stiffness_min: float) -> tuple[bool, float]:
    """(p + λ)/(m p² + f p + k) is SPR iff all coefficients are positive and λ < f/m:
    Re H(jω) ∝ λ k + (f - λ m) ω². Returns (holds, f/m - λ) for the worst m and k."""
    holds = lam > 0 and mass_max > 0 and damping > 0 and stiffness_min >= 0 and lam < damping / mass_max
    return holds, damping / mass_max - lam


def lever_arm(la: float, lb: float, theta0: float, q: np.ndarray) -> np.ndarray:
    """J_p(q) = l_a l_b sin(q + θ0) / ℓ(q), ℓ = sqrt(l_a² + l_b² - 2 l_a l_b cos(q + θ0)) (0.5.1)."""
    th = q + theta0
    length = np.sqrt(la**2 + lb**2 - 2 * la * lb * np.cos(th))
    return la * lb * np.sin(th) / length


def first_attr(obj: Any, names: tuple[str, ...]) -> Any:
    """The first attribute of `obj` among `names` that exists and is not None (else None).

    Parts of the format still in flux (observer, hydraulic) are read through this, so the
    checks apply as soon as a description has them, whatever the final key spelling.
    """
    for name in names:
        value = getattr(obj, name, None)
        if value is not None:
            return value
    return None
