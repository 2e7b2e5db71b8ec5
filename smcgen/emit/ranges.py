"""The input ranges a robot file declares, for the EVA harness (<robot>_eva.c, docs/verification.md).

Per joint: q in limits.position, |qd| <= limits.velocity, |qdd| <= limits.acceleration. Where the
file declares no bound the harness needs one all the same; these are the stand-ins, each said in
the harness and in docs/verification.md:
- a continuous joint (no position range): |q| <= CONTINUOUS_RANGE, where the sincos kernel's
  reduction is the fast one (beyond it libm is called, which EVA also handles);
- no acceleration bound: |qdd| <= velocity / sample_time (the velocity bound reached in a sample);
- the reference's third derivative, which no file bounds: |qddd_d| <= acceleration / sample_time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

ESTIMATE_MARGIN = 0.1  # of a joint's range, on each side: the observer's clamp (estimate_bounds)
CONTINUOUS_RANGE = 4096.0  # rad: the sincos kernel's fast range (templates/trig.j2)


@dataclass(frozen=True)
class InputRanges:
    """Bounds per signal, in the order of y and ref: lo (ny,), hi (ny,); ref_lo (nref,), ref_hi
    (nref,); xhat_lo, xhat_hi (3n,): the observer estimate (q, qd, qdd)."""

    y_lo: tuple[float, ...]
    y_hi: tuple[float, ...]
    ref_lo: tuple[float, ...]
    ref_hi: tuple[float, ...]
    xhat_lo: tuple[float, ...]
    xhat_hi: tuple[float, ...]
    xhat_min: tuple[float, ...] = ()  # (3n,) the observer's clamp (estimate_bounds); inf: none
    xhat_max: tuple[float, ...] = ()


def input_ranges(joints: list, sample_time: float, measured_blocks: int, ref_blocks: int) -> InputRanges:
    """joints: the description's moving joints in the order of q (each with .limits);
    measured_blocks: 1 (q), 2 (q, qd) or 3 (q, qd, qdd) in y; ref_blocks: 3 or 4 in ref."""
    pos, vel, acc, jerk = [], [], [], []
    for j in joints:
        lim = j.limits
        pos.append(tuple(lim.position) if lim.position is not None else (-CONTINUOUS_RANGE, CONTINUOUS_RANGE))
        vel.append(float(lim.velocity))
        a = float(lim.acceleration) if lim.acceleration is not None else float(lim.velocity) / sample_time
        acc.append(a)
        jerk.append(a / sample_time)
    blocks = [
        ([p[0] for p in pos], [p[1] for p in pos]),
        ([-v for v in vel], vel),
        ([-a for a in acc], acc),
        ([-k for k in jerk], jerk),
    ]

    def stack(k: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
        lo = tuple(float(v) for b in blocks[:k] for v in b[0])
        hi = tuple(float(v) for b in blocks[:k] for v in b[1])
        return lo, hi

    y_lo, y_hi = stack(measured_blocks)
    r_lo, r_hi = stack(ref_blocks)
    x_lo, x_hi = stack(3)
    continuous = [j.limits.position is None for j in joints]
    x_min, x_max = estimate_bounds(pos, vel, acc, continuous)
    return InputRanges(y_lo, y_hi, r_lo, r_hi, x_lo, x_hi, x_min, x_max)


def estimate_bounds(pos: list, vel: list[float], acc: list[float],
                    continuous: list[bool]) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The box the observer keeps its estimate (q, qd, qdd)-hat in, (3n,) each: the joint's range
    widened by ESTIMATE_MARGIN of its width on each side, |qd| <= 2 velocity, |qdd| <= 2
    acceleration (the stand-in above when none is declared). The true state cannot leave the
    declared limits; the margin leaves room for the estimate's transient error. A continuous
    joint's angle is not bounded (inf): it may wind without limit."""
    q_lo = [-math.inf if c else p[0] - ESTIMATE_MARGIN * (p[1] - p[0]) for p, c in zip(pos, continuous)]
    q_hi = [math.inf if c else p[1] + ESTIMATE_MARGIN * (p[1] - p[0]) for p, c in zip(pos, continuous)]
    lo = (*q_lo, *(-2.0 * v for v in vel), *(-2.0 * a for a in acc))
    hi = (*q_hi, *(2.0 * v for v in vel), *(2.0 * a for a in acc))
    return tuple(float(v) for v in lo), tuple(float(v) for v in hi)
