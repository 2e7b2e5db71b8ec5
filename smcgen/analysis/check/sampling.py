"""Seeded samples of joint configurations and motion states inside the declared limits."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...description import Robot


@dataclass(frozen=True)
class Box:
    """Per-joint bounds of the motion (n,) each: position range, |qd|, |qdd| limits (NaN: none given)."""

    q_lo: np.ndarray
    q_hi: np.ndarray
    qd_max: np.ndarray
    qdd_max: np.ndarray

    @classmethod
    def of(cls, robot: Robot) -> "Box":
        lim = [j.limits for j in robot.joints]
        return cls(
            q_lo=np.array([l.position[0] for l in lim], dtype=float),
            q_hi=np.array([l.position[1] for l in lim], dtype=float),
            qd_max=np.array([l.velocity for l in lim], dtype=float),
            # NaN where a joint gives no |qdd| bound: only the gain bound needs it (it says so).
            qdd_max=np.array([np.nan if l.acceleration is None else l.acceleration for l in lim], dtype=float),
        )


def rng_of(seed: int) -> np.random.Generator:
    return np.random.default_rng(seed)


def configurations(box: Box, count: int, rng: np.random.Generator) -> np.ndarray:
    """(count, n) positions uniform in the joint range; the first row is q = 0 clipped to the
    range (the rest position the case studies start from), so a single sample is meaningful."""
    q = rng.uniform(box.q_lo, box.q_hi, size=(count, box.q_lo.size))
    q[0] = np.clip(0.0, box.q_lo, box.q_hi)
    return q


def symmetric(bound: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """(count, n) uniform in [-bound, bound] per joint."""
    return rng.uniform(-bound, bound, size=(count, bound.size))


def unit_directions(n: int, count: int, rng: np.random.Generator) -> np.ndarray:
    """(count, n) random unit vectors (for ‖C(q, z)‖ / ‖z‖)."""
    z = rng.normal(size=(count, n))
    return z / np.linalg.norm(z, axis=1, keepdims=True)
