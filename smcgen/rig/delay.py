"""The command's transport delay: joint j's command computed at t_k acts from t_k + d_j (docs/rig.md).

A delay line per joint holds the commands not yet acting; before the first one arrives the
actuator sees 0 (the rig at rest). Any d ≥ 0, not only whole samples, one per joint: the
reference integrator stops at every arrival of any joint (an event), so the plant is integrated
exactly between them.
"""

from __future__ import annotations

from collections import deque

import numpy as np

Array = np.ndarray


class DelayLine:
    """Per joint, the commands (arrival time, u_j) in the order they were computed."""

    def __init__(self, delay: float | Array, n: int) -> None:
        self.delay = np.broadcast_to(np.asarray(delay, dtype=float), (n,)).copy()
        self._pending: list[deque[tuple[float, float]]] = [deque() for _ in range(n)]
        self._active = np.zeros(n)

    def push(self, t: float, u: Array) -> None:
        """The command u (n,) computed at t; joint j's entry acts from t + delay_j."""
        for j, line in enumerate(self._pending):
            line.append((t + float(self.delay[j]), float(u[j])))
        self._arrive(t)

    def _arrive(self, t: float) -> None:
        for j, line in enumerate(self._pending):
            while line and line[0][0] <= t:
                self._active[j] = line.popleft()[1]

    def active(self) -> Array:
        """The command acting now (after the last push or segment)."""
        return self._active

    def _next(self, t1: float) -> float | None:
        heads = [line[0][0] for line in self._pending if line and line[0][0] < t1]
        return min(heads) if heads else None

    def segments(self, t0: float, t1: float) -> list[tuple[float, float, Array]]:
        """Pieces (start, end, u (n,)) covering [t0, t1): the command held on each, arrivals in between."""
        out, start = [], t0
        while (at := self._next(t1)) is not None:
            if at > start:
                out.append((start, at, self._active.copy()))
                start = at
            self._arrive(at)
        out.append((start, t1, self._active.copy()))
        return out
