"""Reference trajectories q_d(t) with the derivatives the laws need (to the third).

Each is a callable t -> (q_d, q̇_d, q̈_d, q⃛_d), each (n,): the protocol of smcgen.simulate.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ..description.checks import expand
from ..errors import AnalysisError

Reference = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]

# s(τ) = 35τ⁴ - 84τ⁵ + 70τ⁶ - 20τ⁷: s(0)=0, s(1)=1, first three derivatives zero at both ends.
_SEPTIC = np.array([0, 0, 0, 0, 35, -84, 70, -20], dtype=float)


@dataclass(frozen=True)
class Sine:
    """offset + amplitude sin(omega t + phase), per joint (n,) each."""

    amplitude: np.ndarray
    omega: np.ndarray
    offset: np.ndarray
    phase: np.ndarray

    def __call__(self, t: float):
        arg = self.omega * t + self.phase
        d = [self.amplitude * self.omega**k * np.sin(arg + k * np.pi / 2) for k in range(4)]
        d[0] = d[0] + self.offset
        return tuple(d)


@dataclass(frozen=True)
class Step:
    """start until `at`, then target; derivatives zero (the law sees the jump in e)."""

    start: np.ndarray
    target: np.ndarray
    at: float

    def __call__(self, t: float):
        z = np.zeros_like(self.start)
        return (self.target.copy() if t >= self.at else self.start.copy(), z, z, z)


@dataclass(frozen=True)
class PointToPoint:
    """start -> target along the septic s(τ), τ = (t - t0)/T clipped to [0, 1]."""

    start: np.ndarray
    target: np.ndarray
    t0: float
    time: float

    def __call__(self, t: float):
        tau = min(max((t - self.t0) / self.time, 0.0), 1.0)
        inside = 0.0 < (t - self.t0) / self.time < 1.0
        out = []
        for k in range(4):
            if k > 0 and not inside:
                out.append(np.zeros_like(self.start))
                continue
            coef = _SEPTIC.copy()
            for _ in range(k):
                coef = np.polynomial.polynomial.polyder(coef)
            s = np.polynomial.polynomial.polyval(tau, coef) / self.time**k
            out.append((self.start if k == 0 else 0.0) + (self.target - self.start) * s)
        return tuple(out)


def from_section(ref: Any, n: int, q0: np.ndarray) -> Reference:
    """A reference from the robot file's scenario.reference (see docs/robot-format.md)."""
    v = lambda x: np.array(expand(x, n), dtype=float)  # noqa: E731
    if ref.type == "sine":
        return Sine(v(ref.amplitude), v(ref.omega), v(ref.offset), v(ref.phase))
    if ref.type == "step":
        return Step(q0.copy(), v(ref.target), float(ref.at))
    if ref.type == "point_to_point":
        return PointToPoint(q0.copy(), v(ref.target), float(ref.start), float(ref.time))
    raise AnalysisError(f"unknown reference type {ref.type!r}")


def max_derivatives(reference: Reference, duration: float, dt: float = 1e-3) -> np.ndarray:
    """(4, n): max |d^k q_d/dt^k| over a grid of [0, duration] (k = 0..3)."""
    ts = np.arange(0.0, duration + 0.5 * dt, dt)
    vals = np.array([np.stack(reference(float(t))) for t in ts])  # (T, 4, n)
    return np.max(np.abs(vals), axis=0)


