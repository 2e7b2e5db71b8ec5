"""What `smcgen check` proposes when the sampled loop fails (§3.3): the joints that limit it, and
per-joint gains that pass, rechecked.

With Φ and the effective feedback d = F_eff diagonal and positive, T_s M⁻¹ Φ D is similar to the
symmetric S = T_s (ΦD)^½ M⁻¹ (ΦD)^½, so ρ is S's largest eigenvalue λ with unit eigenvector w,
and ∂λ/∂ln d_j = λ w_j²: the share w_j² says how much joint j sets the radius. The proposal
lowers, at the worst sampled configuration, the feedback of the joints holding at least half
the largest share by the factor that brings λ to the target, and repeats until every sampled
configuration is below it: joints that do not limit the loop keep their gains.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TARGET = 0.9  # of the radius limit: a proposal keeps a 10 % margin
ROUNDS = 60


def radii(masses: np.ndarray, sample_time: float, ratio: np.ndarray, d: np.ndarray) -> np.ndarray:
    """ρ(T_s M⁻¹ Φ D) (count,) for masses (count, n, n); ratio Φ, d (n,)."""
    root = np.sqrt(ratio * d)
    s = sample_time * root[None, :, None] * np.linalg.inv(masses) * root[None, None, :]
    return np.linalg.eigvalsh(s)[:, -1]


def shares(mass: np.ndarray, sample_time: float, ratio: np.ndarray, d: np.ndarray) -> np.ndarray:
    """w_j² (n,) of the dominant mode at one mass matrix (n, n): each joint's share of ρ (sums to 1)."""
    root = np.sqrt(ratio * d)
    s = sample_time * root[:, None] * np.linalg.inv(mass) * root[None, :]
    _, vectors = np.linalg.eigh(s)
    return vectors[:, -1] ** 2


@dataclass(frozen=True)
class LoopAdvice:
    """factor (n,) on each joint's effective feedback (1 where unchanged); radius: max ρ after it
    over the samples; limiting: the joints' shares at the worst configuration before it."""

    factor: np.ndarray
    radius: float
    limiting: np.ndarray


def limit_feedback(masses: np.ndarray, sample_time: float, ratio: np.ndarray, d: np.ndarray,
                   target: float) -> LoopAdvice:
    """Per-joint factors (n,) <= 1 on d with max over masses of ρ below target (see the module doc)."""
    r = radii(masses, sample_time, ratio, d)
    limiting = shares(masses[int(np.argmax(r))], sample_time, ratio, d)
    factor = np.ones_like(d)
    for _ in range(ROUNDS):
        r = radii(masses, sample_time, ratio, d * factor)
        worst = int(np.argmax(r))
        if r[worst] < target:
            break
        w2 = shares(masses[worst], sample_time, ratio, d * factor)
        # a hair below the target, so that the loop ends and rounding cannot sit on it
        factor[w2 >= 0.5 * w2.max()] *= 0.999 * target / r[worst]
    return LoopAdvice(factor, float(radii(masses, sample_time, ratio, d * factor).max()), limiting)


def named_shares(names: list[str], share: np.ndarray, least: float = 0.1) -> str:
    """"hip (62 %), knee (31 %)": the joints holding at least `least` of the radius, largest first."""
    order = [k for k in np.argsort(-share) if share[k] >= least]
    return ", ".join(f"{names[k]} ({100 * share[k]:.0f} %)" for k in order)
