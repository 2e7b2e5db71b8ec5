"""Conditions on the loop and its gains: sampled surface loop (§3.3), SPR (§3.2).

The observer polynomial (§4) uses smcgen.description.perjoint.hurwitz_cubic, and the actuators'
lever arms their kinds' own functions (smcgen.actuators), so each condition has one definition.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ... import actuators
from ...description.types import expand

# The discrete surface dynamics s_{k+1} ≈ (I - A) s_k oscillate (then diverge) past this radius.
RADIUS_LIMIT = 2.0


def actuator_gain_ratio(description: Any) -> np.ndarray:
    """Φ (n,) = J k_o / (Ĵ k̂_o) from the file's nominal scale, joint by joint.

    1 / the factor on the kind's input gain (pneumatic J, hydraulic k_o: the state-dependent
    J_p sqrt(.) part is taken as modelled exactly); 1 for a kind without one (direct torque).
    """
    n = len(description.joints)
    scale = description.controller.nominal.scale
    out = np.ones(n)
    for k, kind in enumerate(actuators.kinds_of(description)):
        if kind.gain_scale is not None:
            out[k] = 1.0 / expand(getattr(scale, kind.gain_scale), n)[k]
    return out


def effective_feedback(description: Any) -> np.ndarray:
    """F_eff (n,): F + K/φ inside the boundary layer (sat law); F alone for the sign law and for
    super-twisting (its k1 |s|^1/2 term has no finite linear gain). The implicit law has none (§6.1)."""
    ctl, n = description.controller, len(description.joints)
    F = np.array(expand(ctl.F, n))
    if ctl.switching != "sat":
        return F
    return feedback_of(ctl.switching, F, np.array(expand(ctl.K, n)), np.array(expand(ctl.phi, n)))


def feedback_of(switching: str, F: np.ndarray, K: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """F_eff (n,) of given gains (n,) each: F + K/φ for the sat law, F for the others
    (also what smcgen tune constrains)."""
    return F + K / phi if switching == "sat" else F


def loop_masses(masses: np.ndarray, orders: tuple[int, ...]) -> np.ndarray:
    """The masses (count, n, n) of the surface loops for M(q) (count, n, n): M itself when every
    joint has the same order; with mixed orders (docs/mixed.md) block-diagonal, M_PP for the
    third-order rows and the Schur complement M_TT - M_TP M_PP^-1 M_PT = ((M^-1)_TT)^-1 for the
    torque rows, each loop being M_loop ṡ = -Φ F_eff s + ... on its own."""
    if len(set(orders)) <= 1:
        return masses
    p = [k for k, o in enumerate(orders) if o == 3]
    t = [k for k, o in enumerate(orders) if o == 2]
    out = np.zeros_like(masses)
    m_pp, m_pt, m_tt = masses[:, p][:, :, p], masses[:, p][:, :, t], masses[:, t][:, :, t]
    out[np.ix_(range(masses.shape[0]), p, p)] = m_pp
    out[np.ix_(range(masses.shape[0]), t, t)] = m_tt - np.swapaxes(m_pt, 1, 2) @ np.linalg.solve(m_pp, m_pt)
    return out


def sampled_loop_radius(M: np.ndarray, sample_time: float, gain_ratio: np.ndarray, f_eff: np.ndarray) -> float:
    """ρ(T_s M⁻¹ Φ F_eff) for one mass matrix M (n, n); Φ, F_eff diagonals (n,)."""
    a = sample_time * np.linalg.solve(M, np.diag(gain_ratio * f_eff))
    return float(np.max(np.abs(np.linalg.eigvals(a))))


def spr_margin(lam: float, mass_max: float, damping: float, stiffness_min: float) -> tuple[bool, float]:
    """(p + λ)/(m p² + f p + k) is SPR iff all coefficients are positive and λ < f/m:
    Re H(jω) ∝ λ k + (f - λ m) ω². Returns (holds, f/m - λ) for the worst m and k."""
    holds = lam > 0 and mass_max > 0 and damping > 0 and stiffness_min >= 0 and lam < damping / mass_max
    return holds, damping / mass_max - lam
