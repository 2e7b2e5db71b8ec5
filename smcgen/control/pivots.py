"""Floors under M-hat's LDL^T pivots, and the solve that checks them (docs/generated-c.md, "Pivot floors").

The mixed law (M-hat_PP^-1, docs/mixed.md) and the observer's model part (M-hat^-1, docs/observer.md)
divide by the pivots d_j of an LDL^T factorisation of a symmetric positive definite M-hat(q). Pivot j
is d_j = 1 / [(M_1..j)^-1]_jj >= lambda_min(M_1..j), the smallest eigenvalue of the leading j x j
block (whose inverse's largest eigenvalue bounds its diagonal), and by Cauchy interlacing
lambda_min(M_1..j) >= lambda_min(M).

Floor j is FLOOR_SHARE of the smallest lambda_min(M-hat_1..j) found at FLOOR_SAMPLES seeded positions
of each joint's range widened by RANGE_MARGIN on each side (the observer's box; continuous joints a
full turn), at the file's parameters, rounded down to two significant digits (so that the literal
in the C does not depend on the last bits of the eigenvalue solver). The sample estimates the
minimum, it does not bound it: the share leaves a factor 1 / FLOOR_SHARE for what the sample
misses and for parameter writes that make M-hat lighter.

The guarded solve divides by max(d_j, floor_j) and gives, beside x, ok = 1 when every pivot is at
or above its floor (0 when one is below it or NaN). The C step sets NUMERIC and holds the command
when ok is 0, as for a non-finite law, so a nearly singular M-hat (a wrong parameter written, a
model error) stops the law instead of being amplified by it; with ok = 1 the clamp changes
nothing. The clamp is also what lets Frama-C EVA bound the divisions (docs/verification.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import casadi as ca
import numpy as np

from ..actuators import joint_range
from ..description import Robot
from ..model.massmatrix import positions
from ..model.plant import ldl_pivots, ldl_substitute
from .params import ParamLayout

FLOOR_SHARE = 0.1
FLOOR_SAMPLES = 2048
FLOOR_SEED = 20261225
# Each joint's range widened by this share of its width on each side: the observer's box
# (smcgen/emit/ranges.py ESTIMATE_MARGIN, the same value: tests/test_pivots.py).
RANGE_MARGIN = 0.1


class GuardedSolve:
    """Solves with one M-hat (k, k), pivot j floored at floors[j] once; `ok` (1,) is 1 when no pivot
    fell below its floor (a NaN pivot fails the test too: floor <= NaN is false)."""

    def __init__(self, m: ca.SX, floors: Sequence[float]) -> None:
        self.floors = tuple(float(f) for f in floors)
        self.low, raw, self.used = ldl_pivots(m, self.floors)
        ok = ca.SX(1)
        for d, f in zip(raw, self.floors):
            ok = ok * ca.le(f, d)
        self.ok = ok

    def __call__(self, b: ca.SX) -> ca.SX:
        """x (k,) with M-hat x = b (k,), divided by the floored pivots."""
        return ldl_substitute(self.low, self.used, b)


def sample_positions(robot: Robot) -> np.ndarray:
    """(FLOOR_SAMPLES, n) seeded positions: each joint's range widened by RANGE_MARGIN of its width
    on each side (a continuous joint: a full turn, M being 2 pi-periodic in it)."""
    ranges = []
    for j in (j for j in robot.joints if j.type != "fixed"):
        lo, hi = joint_range(j)
        wide = 0.0 if j.limits.position is None else RANGE_MARGIN * (hi - lo)
        ranges.append((lo - wide, hi + wide))
    return positions(ranges, FLOOR_SAMPLES, FLOOR_SEED)


def leading_eigenvalues(masses: np.ndarray) -> np.ndarray:
    """(k,): the smallest eigenvalue of each leading block M_1..j over the matrices (N, k, k)."""
    k = masses.shape[1]
    sym = 0.5 * (masses + masses.transpose(0, 2, 1))
    return np.array([np.linalg.eigvalsh(sym[:, : j + 1, : j + 1])[:, 0].min() for j in range(k)])


def pivot_floors(robot: Robot, layout: ParamLayout, q: ca.SX, fields: dict[str, ca.SX], m: ca.SX) -> tuple[float, ...]:
    """The floors of m's pivots (module docstring), (k,): m (k, k) an SX of q (n,) and the parameter
    fields, evaluated at the file's values over sample_positions."""
    qs = sample_positions(robot)
    names = [f.name for f in layout.fields]
    fn = ca.Function("pivot_mass", [q, *(fields[k] for k in names)], [m]).map(len(qs))
    values = [np.tile(np.asarray(f.default, dtype=float).reshape(-1, 1), (1, len(qs))) for f in layout.fields]
    k = m.shape[0]
    out = np.asarray(fn(qs.T, *values))  # (k, N k): the (k, k) results side by side
    lowest = leading_eigenvalues(out.reshape(k, len(qs), k).transpose(1, 0, 2))
    if not np.all(lowest > 0.0):
        raise ValueError(f"robot {robot.name!r}: M-hat is not positive definite at a sampled position "
                         f"(smallest eigenvalues of its leading blocks {lowest})")
    return tuple(round_down(FLOOR_SHARE * float(v)) for v in lowest)


def round_down(x: float, digits: int = 2) -> float:
    """x > 0 rounded down to `digits` significant digits, as the decimal literal."""
    e = math.floor(math.log10(x)) - digits + 1
    return float(f"{math.floor(x / 10.0**e)}e{e}")
