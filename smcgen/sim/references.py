"""Reference trajectories q_d(t) with the derivatives the laws need (to the third).

A reference is a callable t -> (q_d, qd_d, qdd_d, qddd_d), each (n,): what the reference
simulator, the batch simulator and the vector runner sample at t_k. One definition each of

- :class:`MultiSine`: offset + Σ_i a_i sin(ω_i t + φ_i) per joint (:class:`Sine`: one term);
- :class:`FadeIn`: a multi-sine whose waves grow from zero along a septic ramp;
- :class:`Step`: a jump from the start position to a target (derivatives zero);
- :class:`PointToPoint`: a smooth septic move (velocity, acceleration, jerk zero at both ends);
- :class:`FromFile`: a CSV table, linearly interpolated (see :func:`read_csv`).

:func:`from_section` makes one from the robot file's scenario.reference.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..description.csvtable import check_increasing, numbers, read_rows
from ..description.types import expand
from ..errors import AnalysisError, ReferenceFileError, SimulationError

Reference = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]
SIGNALS = ("q_d", "qd_d", "qdd_d", "qddd_d")  # what a reference gives, in order

# s(τ) = 35τ⁴ - 84τ⁵ + 70τ⁶ - 20τ⁷: s(0)=0, s(1)=1, first three derivatives zero at both ends.
_SEPTIC = np.array([0, 0, 0, 0, 35, -84, 70, -20], dtype=float)



def _array(v: Any) -> np.ndarray:
    return np.atleast_1d(np.asarray(v, dtype=float))


@dataclass(frozen=True)
class MultiSine:
    """q_d = offset + Σ_i amplitude_i sin(omega_i t + phase_i): rows i are the terms, columns the joints.

    amplitude, omega, phase (m, n) or (m,) (one value for every joint), offset (n,) or scalar.
    """

    amplitude: np.ndarray
    omega: np.ndarray
    phase: np.ndarray
    offset: np.ndarray

    def __post_init__(self) -> None:
        for name in ("amplitude", "omega", "phase"):
            value = np.asarray(getattr(self, name), dtype=float)
            object.__setattr__(self, name, value.reshape(value.shape[0], -1) if value.ndim else value.reshape(1, 1))
        object.__setattr__(self, "offset", _array(self.offset))

    def derivative(self, t: float, order: int) -> np.ndarray:
        """d^order q_d / dt^order at t (order 0..4)."""
        if not 0 <= order <= 4:
            raise SimulationError(f"order {order} is not in 0..4")
        # d^k/dt^k sin(w t + p) = w^k sin(w t + p + k pi/2)
        terms = self.amplitude * self.omega**order * np.sin(self.omega * t + self.phase + order * np.pi / 2)
        return terms.sum(axis=0) + (self.offset if order == 0 else 0.0)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return tuple(self.derivative(t, k) for k in range(4))  # type: ignore[return-value]


@dataclass(frozen=True)
class FadeIn:
    """offset + w(t) (sines(t) - offset): the sines grow from nothing to full amplitude over
    [0, time] along the septic w = s(t/time) (w and its first three derivatives continuous, zero
    at t = 0), so a start at rest at the offset meets the reference with no jump in any
    derivative the laws use. sines: a MultiSine (or Sine)."""

    sines: MultiSine
    time: float

    def derivative(self, t: float, order: int) -> np.ndarray:
        """d^order q_d / dt^order at t (order 0..3), by Leibniz's rule on w (sines - offset)."""
        tau = min(max(t / self.time, 0.0), 1.0)
        inside = 0.0 < t / self.time < 1.0
        out = self.sines.offset * 1.0 if order == 0 else 0.0
        coef = _SEPTIC.copy()
        for j in range(order + 1):
            w = np.polynomial.polynomial.polyval(tau, coef) / self.time**j if (j == 0 or inside) else 0.0
            wave = self.sines.derivative(t, order - j) - (self.sines.offset if order == j else 0.0)
            out = out + math.comb(order, j) * w * wave
            coef = np.polynomial.polynomial.polyder(coef)
        return np.asarray(out, dtype=float)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return tuple(self.derivative(t, k) for k in range(4))  # type: ignore[return-value]


class Sine(MultiSine):
    """q_d = offset + amplitude sin(omega t + phase), per joint: a multi-sine of one term.

    Each argument is a scalar (every joint) or (n,).
    """

    def __init__(self, amplitude: Any, omega: Any, offset: Any = 0.0, phase: Any = 0.0) -> None:
        super().__init__(_array(amplitude)[None], _array(omega)[None], _array(phase)[None], _array(offset))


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


@dataclass(frozen=True)
class FromFile:
    """A tabulated reference: rows t_i (T,) and values (T, 4, n) of q_d, qd_d, qdd_d, qddd_d.

    Between rows every column is interpolated linearly in t; before the first row the first row
    holds, after the last row the last row holds (a table of one row is a constant reference).
    """

    t: np.ndarray
    values: np.ndarray
    path: str = field(default="")

    def __call__(self, t: float):
        i = int(np.searchsorted(self.t, t, side="right")) - 1
        if i < 0:
            row = self.values[0]
        elif i >= len(self.t) - 1:
            row = self.values[-1]
        else:
            w = (t - self.t[i]) / (self.t[i + 1] - self.t[i])
            row = (1.0 - w) * self.values[i] + w * self.values[i + 1]
        return tuple(row[k].copy() for k in range(4))


def read_csv(path: str | Path, joint_names: Sequence[str]) -> FromFile:
    """A reference from a CSV file with a header row naming its columns.

    Columns: ``t`` [s], then for every joint j ``q_d[j]``, ``qd_d[j]``, ``qdd_d[j]``, ``qddd_d[j]``
    (any order; other columns are ignored). t must increase strictly from row to row; every
    value must be a finite number. Errors name the file, the row (1 = the header) and the column.
    """
    file = str(path)
    header, data = read_rows(path, ReferenceFileError, "the reference file", "t, q_d[joint], ...")
    wanted = ["t"] + [f"{s}[{j}]" for s in SIGNALS for j in joint_names]
    missing = [c for c in wanted if c not in header]
    if missing:
        raise ReferenceFileError(file, "row 1", f"no column {missing[0]!r} (the header needs {', '.join(wanted)})")
    if not data:
        raise ReferenceFileError(file, "", "no data rows after the header")
    table = numbers(file, header, data, wanted, ReferenceFileError)
    t = table[:, 0]
    check_increasing(file, t, ReferenceFileError)
    n = len(joint_names)
    return FromFile(t, table[:, 1:].reshape(len(t), 4, n), file)


def from_section(ref: Any, n: int, q0: np.ndarray, joint_names: Sequence[str] = ()) -> Reference:
    """A reference from the robot file's scenario.reference (see docs/robot-format.md)."""
    v = lambda x: np.array(expand(x, n), dtype=float)  # noqa: E731
    if ref.type in ("sine", "multisine"):
        if ref.type == "sine":
            sines: MultiSine = Sine(v(ref.amplitude), v(ref.omega), v(ref.offset), v(ref.phase))
        else:
            sines = MultiSine(np.array([v(s.amplitude) for s in ref.terms]), np.array([v(s.omega) for s in ref.terms]),
                              np.array([v(s.phase) for s in ref.terms]), v(ref.offset))
        return FadeIn(sines, float(ref.fade_in)) if ref.fade_in > 0 else sines
    if ref.type == "step":
        return Step(q0.copy(), v(ref.target), float(ref.at))
    if ref.type == "point_to_point":
        return PointToPoint(q0.copy(), v(ref.target), float(ref.start), float(ref.time))
    if ref.type == "file":
        return read_csv(ref.path, joint_names)
    raise AnalysisError(f"unknown reference type {ref.type!r}")


def sample(reference: Reference, t: np.ndarray, n: int) -> np.ndarray:
    """The reference at times t (N,) as rows (N, 4n): (q_d, qd_d, qdd_d, qddd_d) stacked."""
    return np.array([np.concatenate(at(reference, float(tk), n)) for tk in t])


def _parts(r: Any, n: int) -> list[Any]:
    """A reference's value as its four parts: (q_d, ...) or one (4n,) array."""
    if isinstance(r, np.ndarray) and r.ndim == 1 and r.shape[0] == 4 * n:
        return [r[k * n : (k + 1) * n] for k in range(4)]
    parts = list(r)
    if len(parts) != 4:
        raise SimulationError("reference(t) must give (q_d, qd_d, qdd_d, qddd_d) or one (4n,) array")
    return parts


def at(reference: Reference, t: float, n: int) -> list[np.ndarray]:
    """The reference at t as four (n,) arrays (scalars broadcast to every joint)."""
    return [np.broadcast_to(np.asarray(p, dtype=float), (n,)).copy() for p in _parts(reference(t), n)]


def max_derivatives(reference: Reference, duration: float, dt: float = 1e-3) -> np.ndarray:
    """(4, n): max |d^k q_d/dt^k| over a grid of [0, duration] (k = 0..3)."""
    ts = np.arange(0.0, duration + 0.5 * dt, dt)
    vals = np.array([np.stack(reference(float(t))) for t in ts])  # (T, 4, n)
    return np.max(np.abs(vals), axis=0)
