"""Encoders: quantised positions, velocity and acceleration by backward differences (docs/rig.md).

q_m = round(q/Δ) Δ with Δ = 2π/N on revolute joints and 1/N on prismatic ones (N counts per
revolution or per metre); measured q̇_k = (q_m,k − q_m,k−1)/T_s and q̈_k = (q̇_k − q̇_k−1)/T_s, both
zero at the first sample (T_s the nominal sample time: the controller does not see jitter).
A joint whose step Δ is 0 has no encoder: its q, q̇, q̈ are measured exactly.
"""

from __future__ import annotations

import numpy as np

Array = np.ndarray


def count_steps(counts: Array, prismatic: Array) -> Array:
    """Δ (n,) from the counts N (n,) per revolution (per metre where prismatic)."""
    counts = np.asarray(counts, dtype=float)
    return np.where(prismatic, 1.0, 2.0 * np.pi) / counts


def quantise(q: Array, step: Array) -> Array:
    """round(q/Δ) Δ (NumPy's round: halves to even); q itself where Δ = 0."""
    coded = step > 0
    return np.where(coded, np.round(q / np.where(coded, step, 1.0)) * step, q)


class Readout:
    """One run's encoder read-out: call it with the true q at each sample, in order."""

    def __init__(self, step: Array, sample_time: float) -> None:
        self.step, self.sample_time = np.asarray(step, dtype=float), float(sample_time)
        self._q: Array | None = None
        self._qd: Array | None = None

    def __call__(self, q: Array, qd: Array | None = None, qdd: Array | None = None) -> dict[str, Array]:
        """{"q", "qd", "qdd"} (n,) each, as measured; qd, qdd (n,): the true ones, which joints
        without an encoder measure."""
        out = self._read(q)
        exact = self.step <= 0
        if np.any(exact):
            for key, true in (("qd", qd), ("qdd", qdd)):
                if true is not None:
                    out[key] = np.where(exact, true, out[key])
        return out

    def _read(self, q: Array) -> dict[str, Array]:
        qm = quantise(q, self.step)
        if self._q is None:
            qd = np.zeros_like(qm)
            qdd = np.zeros_like(qm)
        else:
            qd = (qm - self._q) / self.sample_time
            qdd = (qd - self._qd) / self.sample_time
        self._q, self._qd = qm, qd
        return {"q": qm, "qd": qd, "qdd": qdd}
