"""The input ranges a robot file declares, for the EVA harness (<robot>_eva.c, docs/verification.md).

Per joint: q in limits.position, |qd| <= limits.velocity, |qdd| <= limits.acceleration, and a
measured torque (measured: [q, tau]) within what the actuator can apply (ActuatorKind.torque_bound).
Where the file declares no bound the harness needs one all the same; these are the stand-ins, each
said in the harness and in docs/verification.md:
- a continuous joint (no position range): |q| <= CONTINUOUS_RANGE, where the sincos kernel's
  reduction is the fast one (beyond it libm is called, which EVA also handles);
- no acceleration bound: |qdd| <= velocity / sample_time (the velocity bound reached in a sample);
- the reference's third derivative, which no file bounds: |qddd_d| <= acceleration / sample_time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..actuators import kind_of
from ..control.disturbance import declared_acceleration

ESTIMATE_MARGIN = 0.1  # of a joint's range, on each side: the observer's clamp (estimate_bounds)
CONTINUOUS_RANGE = 4096.0  # rad: the sincos kernel's fast range (templates/trig.j2)


@dataclass(frozen=True)
class InputRanges:
    """Bounds per signal, in the order of y and ref: lo (ny,), hi (ny,); ref_lo (nref,), ref_hi
    (nref,); xhat_lo, xhat_hi (nx,): the observer estimate (q, qd, qdd), the estimator's (q, qd, qdd, d)."""

    y_lo: tuple[float, ...]
    y_hi: tuple[float, ...]
    ref_lo: tuple[float, ...]
    ref_hi: tuple[float, ...]
    xhat_lo: tuple[float, ...]
    xhat_hi: tuple[float, ...]
    xhat_min: tuple[float, ...] = ()  # (nx,) the observer's clamp (estimate_bounds, and d-hat's); inf: none
    xhat_max: tuple[float, ...] = ()


def input_ranges(joints: list, sample_time: float, measured: tuple[str, ...], ref_blocks: int,
                 disturbance: tuple[float, ...] = ()) -> InputRanges:
    """joints: the description's moving joints in the order of q (each with .limits and .actuator);
    measured: y's blocks ("q", "qd", "qdd", "tau"); ref_blocks: 3 or 4 in ref (q_d, qd_d, ...);
    disturbance (n,): the estimator's bound on |d-hat| (control/disturbance.py), appended to the
    estimate's ranges and box as a fourth block; empty without an estimator."""
    pos, vel, acc, jerk, torque = [], [], [], [], []
    for j in joints:
        lim = j.limits
        pos.append(tuple(lim.position) if lim.position is not None else (-CONTINUOUS_RANGE, CONTINUOUS_RANGE))
        vel.append(float(lim.velocity))
        a = declared_acceleration(j, sample_time)
        acc.append(a)
        jerk.append(a / sample_time)
        torque.append(float(kind_of(j).torque_bound(j)) if "tau" in measured else math.inf)
    blocks = {
        "q": ([p[0] for p in pos], [p[1] for p in pos]),
        "qd": ([-v for v in vel], vel),
        "qdd": ([-a for a in acc], acc),
        "qddd": ([-k for k in jerk], jerk),
        "tau": ([-t for t in torque], torque),
        "d": ([-d for d in disturbance], list(disturbance)),
    }

    def stack(names) -> tuple[tuple[float, ...], tuple[float, ...]]:
        lo = tuple(float(v) for b in names for v in blocks[b][0])
        hi = tuple(float(v) for b in names for v in blocks[b][1])
        return lo, hi

    y_lo, y_hi = stack(measured)
    r_lo, r_hi = stack(("q", "qd", "qdd", "qddd")[:ref_blocks])
    estimate = ("q", "qd", "qdd", "d") if disturbance else ("q", "qd", "qdd")
    x_lo, x_hi = stack(estimate)
    continuous = [j.limits.position is None for j in joints]
    x_min, x_max = estimate_bounds(pos, vel, acc, continuous)
    if disturbance:
        x_min, x_max = (*x_min, *blocks["d"][0]), (*x_max, *blocks["d"][1])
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
