"""What a run must achieve (the robot file's `requirements`), judged on its figures (smcgen.sim.metrics).

One rule for smcgen simulate (its exit code and reasons), smcgen robustness (each sample's
success) and smcgen tune (its success rate): max and RMS error bounds per joint, a bound on the
saturated share, on the chattering index per joint, a finite run.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..description.types import expand


@dataclass(frozen=True)
class Bounds:
    """The requirement's bounds, per joint (n,) (None where the file sets none); picklable."""

    max_error: tuple[float, ...]
    rms_error: tuple[float, ...] | None
    max_saturated_share: float | None
    after: float
    max_chattering: tuple[float, ...] | None = None

    @classmethod
    def of(cls, requirements: Any, n: int) -> "Bounds | None":
        if requirements is None:
            return None
        rms, chat = requirements.rms_error, requirements.max_chattering
        return cls(expand(requirements.max_error, n), None if rms is None else expand(rms, n),
                   requirements.max_saturated_share, float(requirements.after),
                   None if chat is None else expand(chat, n))


def _v(a: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:.4g}" for x in np.atleast_1d(a)) + "]"


def shortfalls(bounds: Bounds | None, max_error: np.ndarray, rms_error: np.ndarray, saturated_share: np.ndarray,
               finite: bool, chattering: np.ndarray | None = None) -> list[tuple[str, str]]:
    """(what, detail) for every bound a run's figures (n,) miss; [] when it meets them all.

    chattering (n,): the run's chattering index, judged when the bounds have max_chattering."""
    if not finite:
        return [("diverged", "the run diverged")]
    if bounds is None:
        return []
    out = []
    bound = np.array(bounds.max_error)
    if np.any(max_error > bound):
        out.append(("max error", f"max error {_v(max_error)} > {_v(bound)}"))
    if bounds.rms_error is not None:
        rb = np.array(bounds.rms_error)
        if np.any(rms_error > rb):
            out.append(("rms error", f"rms error {_v(rms_error)} > {_v(rb)}"))
    share = bounds.max_saturated_share
    if share is not None and np.any(saturated_share > share):
        out.append(("saturation", f"saturated share {_v(saturated_share)} > {share:g}"))
    if bounds.max_chattering is not None and chattering is not None:
        cb = np.array(bounds.max_chattering)
        if np.any(chattering > cb):
            out.append(("chattering", f"chattering {_v(chattering)} > {_v(cb)}"))
    return out
