"""Figures of one run: tracking after the transient, settling, saturation, chattering.

All per joint (n,), from a smcgen.simulate.Trajectory (N samples).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..description.checks import expand
from ..errors import AnalysisError


@dataclass(frozen=True)
class RunMetrics:
    """max_error, rms_error: |q - q_d| over t >= after; settling_time: first t after which
    |e| stays within `band` (inf if never); saturated_share: share of all samples whose command
    was clipped; chattering: mean |u_k - u_{k-1}| over t >= after (per sample)."""

    after: float
    band: np.ndarray
    max_error: np.ndarray
    rms_error: np.ndarray
    settling_time: np.ndarray
    saturated_share: np.ndarray
    chattering: np.ndarray
    finite: bool

    def to_dict(self) -> dict[str, Any]:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in asdict(self).items()}


def saturated(traj) -> np.ndarray:
    """(N, n) True where the applied command differs from the unsaturated one (or sits at a limit)."""
    if traj.u_raw is not None:
        return np.abs(traj.u - traj.u_raw) > 1e-12 * np.maximum(1.0, np.abs(traj.u_raw))
    return (traj.u <= traj.u_min) | (traj.u >= traj.u_max)


def settling_times(t: np.ndarray, e: np.ndarray, band: np.ndarray) -> np.ndarray:
    """First t_k after which |e| <= band for every later sample, per joint (inf if never)."""
    out = np.full(e.shape[1], np.inf)
    for j in range(e.shape[1]):
        outside = np.nonzero(np.abs(e[:, j]) > band[j])[0]
        if outside.size == 0:
            out[j] = t[0]
        elif outside[-1] < t.size - 1:
            out[j] = t[outside[-1] + 1]
    return out


def default_band(robot, traj) -> np.ndarray:
    """The requirement's max_error if any, else 2 % of the reference's largest |q_d|
    (1e-3 of the unit when the reference is zero)."""
    n = traj.q.shape[1]
    req = robot.description.requirements
    if req is not None:
        return np.array(expand(req.max_error, n))
    peak = np.max(np.abs(traj.q_d), axis=0)
    return np.where(peak > 0, 0.02 * peak, 1e-3)


def run_metrics(traj, after: float, band: np.ndarray) -> RunMetrics:
    mask = traj.window(after)
    if not mask.any():
        raise AnalysisError(f"no sample at t >= {after:g} s")
    e = traj.e
    pairs = mask[1:] & mask[:-1]
    du = np.abs(np.diff(traj.u, axis=0))[pairs]
    n = e.shape[1]
    return RunMetrics(
        after=after,
        band=np.asarray(band, dtype=float),
        max_error=np.max(np.abs(e[mask]), axis=0),
        rms_error=np.sqrt(np.mean(e[mask] ** 2, axis=0)),
        settling_time=settling_times(traj.t, e, np.asarray(band, dtype=float)),
        saturated_share=saturated(traj).mean(axis=0),
        chattering=du.mean(axis=0) if len(du) else np.zeros(n),
        finite=bool(np.all(np.isfinite(traj.q))),
    )


def meets(robot, m: RunMetrics) -> tuple[bool, list[str]]:
    """Whether the run meets the robot file's requirements (and the reasons it does not)."""
    req = robot.description.requirements
    if req is None:
        return True, []
    n = m.max_error.size
    why = []
    if not m.finite:
        why.append("the run diverged")
    bound = np.array(expand(req.max_error, n))
    if np.any(m.max_error > bound):
        why.append(f"max error {_v(m.max_error)} > {_v(bound)}")
    if req.rms_error is not None:
        rb = np.array(expand(req.rms_error, n))
        if np.any(m.rms_error > rb):
            why.append(f"rms error {_v(m.rms_error)} > {_v(rb)}")
    if req.max_saturated_share is not None and np.any(m.saturated_share > req.max_saturated_share):
        why.append(f"saturated share {_v(m.saturated_share)} > {req.max_saturated_share:g}")
    return not why, why


def _v(a: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:.4g}" for x in np.atleast_1d(a)) + "]"


def table(m: RunMetrics, joint_names: list[str], unit_u: str) -> str:
    """The metrics as a plain-text table, one column per joint."""
    rows = [
        (f"max |e|, t >= {m.after:g} s", m.max_error, "rad", "{:.4g}"),
        (f"rms e, t >= {m.after:g} s", m.rms_error, "rad", "{:.4g}"),
        ("settling time (band)", m.settling_time, "s", "{:.4g}"),
        ("  band", m.band, "rad", "{:.4g}"),
        ("saturated samples", 100 * m.saturated_share, "%", "{:.3g}"),
        (f"chattering mean |du|, t >= {m.after:g} s", m.chattering, unit_u, "{:.4g}"),
    ]
    w = max(len(r[0]) for r in rows)
    head = f"{'':<{w}}  " + "  ".join(f"{name:>12}" for name in joint_names) + "  unit"
    lines = [head]
    for label, vals, unit, f in rows:
        lines.append(f"{label:<{w}}  " + "  ".join(f"{f.format(v):>12}" for v in vals) + f"  {unit}")
    return "\n".join(lines)
