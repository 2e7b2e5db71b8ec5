"""What every check returns (report.py, rigcheck.py) and the helpers they share."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class Check:
    """One line of the report; `values` holds the figures (JSON-friendly)."""

    name: str
    status: str
    summary: str
    values: dict[str, Any] = field(default_factory=dict)



def fmt(v: Any) -> str:
    arr = np.atleast_1d(np.asarray(v, dtype=float))
    body = ", ".join(f"{x:.4g}" for x in arr)
    return body if arr.size == 1 else f"[{body}]"


def _mapped(fn: ca.Function, *cols: np.ndarray) -> np.ndarray:
    """Evaluate a model function at many points: inputs (count, n) -> output (count, rows, cols)."""
    count = cols[0].shape[0]
    out = np.asarray(fn.map(count)(*[c.T for c in cols]).full())
    rows, total = out.shape
    return out.reshape(rows, count, total // count).transpose(1, 0, 2)
