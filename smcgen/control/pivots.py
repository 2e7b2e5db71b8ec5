"""Floors under M-hat's LDL^T pivots, bounds on its factor, and the solve that checks both
(docs/generated-c.md, "Pivot floors").

The mixed law (M-hat_PP^-1, docs/mixed.md) and the observer's model part (M-hat^-1, docs/observer.md)
solve with M-hat(q) = L D L^T, symmetric positive definite (L unit lower triangular, D = diag(d)).

- Pivot j is d_j = 1 / [(M_1..j)^-1]_jj >= lambda_min(M_1..j), the smallest eigenvalue of the
  leading j x j block (whose inverse's largest eigenvalue bounds its diagonal), and by Cauchy
  interlacing lambda_min(M_1..j) >= lambda_min(M).
- Row i of M's diagonal is M_ii = d_i + sum_k L_ik^2 d_k >= L_ij^2 d_j, so |L_ij| <= sqrt(M_ii / d_j).

Floor j is FLOOR_SHARE of the smallest lambda_min(M-hat_1..j) found at FLOOR_SAMPLES seeded positions
of each joint's range widened by RANGE_MARGIN on each side (the observer's box; continuous joints a
full turn), at the file's parameters, rounded down to two significant digits (so that the literal
in the C does not depend on the last bits of the eigenvalue solver). The bound of L_ij is
sqrt(max M_ii / floor_j), the largest M_ii of the same sample, rounded up: while pivot j is above
its floor and M_ii at most its sampled maximum, |L_ij| stays below it. The sample estimates the
extremes, it does not bound them: the share leaves a factor 1 / FLOOR_SHARE (sqrt of it on L) for
what the sample misses and for parameter writes (a uniform scale of M-hat leaves L unchanged).

The guarded solve divides by max(d_j, floor_j), uses L_ij clamped into its bound, and gives, beside
x, ok = 1 when every pivot is at or above its floor and every |L_ij| within its bound (0 otherwise,
or on a NaN). The C step sets NUMERIC and holds the command when ok is 0, as for a non-finite law,
so a nearly singular M-hat (a wrong parameter written, a model error) stops the law instead of
being amplified by it; with ok = 1 the clamps change nothing. They are also what lets Frama-C EVA
bound the solve (docs/verification.md): without them its intervals of L grow with every column.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import casadi as ca
import numpy as np

from ..actuators import joint_range
from ..description import Robot
from ..errors import BuildError
from ..model.massmatrix import positions
from ..model.plant import ldl_pivots, ldl_substitute
from .literal import round_down, round_up
from .params import ParamLayout


FLOOR_SHARE = 0.1
FLOOR_SAMPLES = 2048
FLOOR_SEED = 20261225
# Each joint's range widened by this share of its width on each side: the observer's box
# (smcgen/emit/ranges.py ESTIMATE_MARGIN, the same value: tests/test_pivots.py).
RANGE_MARGIN = 0.1


class GuardedSolve:
    """Solves with one M-hat (k, k): pivot j floored at floors[j], L_ij clamped into +-bounds[i][j],
    once; `ok` (1,) is 1 when no pivot fell below its floor and no L entry left its bound (a NaN
    fails the tests too: a comparison with NaN is false)."""

    def __init__(self, m: ca.SX, floors: Sequence[float], bounds: Sequence[Sequence[float]]) -> None:
        self.floors = tuple(float(f) for f in floors)
        self.bounds = tuple(tuple(float(b) for b in row) for row in bounds)
        self.low, raw, self.used, raw_low = ldl_pivots(m, self.floors, self.bounds)
        k = len(self.floors)
        ok = ca.SX(1)
        for d, f in zip(raw, self.floors):
            ok = ok * ca.le(f, d)
        below = [(i, j) for j in range(k) for i in range(j + 1, k)]  # ldl_pivots' order
        for (i, j), entry in zip(below, raw_low):
            ok = ok * ca.le(ca.fabs(entry), self.bounds[i][j])
        self.ok = ok

    def __call__(self, b: ca.SX) -> ca.SX:
        """x (k,) with M-hat x = b (k,), with the floored pivots and the clamped L."""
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


def guarded_solve(robot: Robot, layout: ParamLayout, q: ca.SX, fields: dict[str, ca.SX], m: ca.SX) -> GuardedSolve:
    """The guarded solve of m (k, k), an SX of q (n,) and the parameter fields, with its floors and
    bounds (module docstring) from m at the file's values over sample_positions."""
    qs = sample_positions(robot)
    names = [f.name for f in layout.fields]
    fn = ca.Function("pivot_mass", [q, *(fields[k] for k in names)], [m]).map(len(qs))
    values = [np.tile(np.asarray(f.default, dtype=float).reshape(-1, 1), (1, len(qs))) for f in layout.fields]
    k = m.shape[0]
    out = np.asarray(fn(qs.T, *values))  # (k, N k): the (k, k) results side by side
    masses = out.reshape(k, len(qs), k).transpose(1, 0, 2)
    lowest = leading_eigenvalues(masses)
    if not np.all(lowest > 0.0):  # the file's M is checked positive definite at fewer positions (model/massmatrix.py)
        raise BuildError(f"robot {robot.name!r}: the controller's M-hat is not positive definite at a position of "
                         f"its joint ranges (smallest eigenvalue of its leading blocks {float(lowest.min()):.3g}): "
                         "no floor for its pivots (docs/generated-c.md#pivot-floors); an armature or inertia removes it")
    floors = [round_down(FLOOR_SHARE * float(v)) for v in lowest]
    diagonal = np.max(np.diagonal(masses, axis1=1, axis2=2), axis=0)  # (k,) the largest M_ii sampled
    bounds = [[round_up(math.sqrt(float(diagonal[i]) / floors[j])) if i > j else 0.0 for j in range(k)]
              for i in range(k)]
    return GuardedSolve(m, floors, bounds)
