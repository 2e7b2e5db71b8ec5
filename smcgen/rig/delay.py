"""The command's transport delay: the command computed at t_k acts from t_k + d (docs/rig.md).

A delay line holds the commands not yet acting; before the first one arrives the actuator sees
0 (the rig at rest). Any d ≥ 0, not only whole samples: the reference integrator stops at every
arrival (an event), so the plant is integrated exactly between them.
"""

from __future__ import annotations

from collections import deque

import numpy as np

Array = np.ndarray


class DelayLine:
    """Commands (arrival time, u (n,)) in the order they were computed."""

    def __init__(self, delay: float, n: int) -> None:
        self.delay = float(delay)
        self._pending: deque[tuple[float, Array]] = deque()
        self._active = np.zeros(n)

    def push(self, t: float, u: Array) -> None:
        """The command u computed at t; it acts from t + delay."""
        self._pending.append((t + self.delay, np.array(u, dtype=float)))
        self._arrive(t)

    def _arrive(self, t: float) -> None:
        while self._pending and self._pending[0][0] <= t:
            self._active = self._pending.popleft()[1]

    def active(self) -> Array:
        """The command acting now (after the last push or segment)."""
        return self._active

    def segments(self, t0: float, t1: float) -> list[tuple[float, float, Array]]:
        """Pieces (start, end, u) covering [t0, t1): the command held on each, arrivals in between."""
        out, start = [], t0
        while self._pending and self._pending[0][0] < t1:
            at, u = self._pending[0]
            if at > start:
                out.append((start, at, self._active))
                start = at
            self._active = self._pending.popleft()[1]
        out.append((start, t1, self._active))
        return out
