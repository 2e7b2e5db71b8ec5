"""What smcgen simulate reports of a run: its figures (smcgen.sim.metrics) against the requirements."""

from __future__ import annotations

from typing import Any

import numpy as np

from ...description.types import expand
from ...sim.metrics import Metrics, default_band
from ..requirements import Bounds, shortfalls


def band_of(robot: Any, traj: Any) -> np.ndarray:
    """The settling band: the requirement's max_error if any, else 2 % of the reference's largest
    |q_d| (1e-3 of the unit where the reference is zero)."""
    req = robot.description.requirements
    if req is not None:
        return np.array(expand(req.max_error, robot.n))
    return default_band(traj.q_d)


def meets(robot: Any, m: Metrics) -> tuple[bool, list[str]]:
    """Whether the run meets the robot file's requirements (and the reasons it does not)."""
    bounds = Bounds.of(robot.description.requirements, robot.n)
    if bounds is None:
        return True, []
    why = [detail for _, detail in shortfalls(bounds, m.max_error, m.rms_error, m.saturated_share, bool(m.finite),
                                                   m.chattering)]
    return not why, why


def table(m: Metrics, joint_names: list[str], unit_u: str) -> str:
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
        shown = [_settling(v) if vals is m.settling_time else f.format(v) for v in vals]
        lines.append(f"{label:<{w}}  " + "  ".join(f"{v:>12}" for v in shown) + f"  {unit}")
    if np.any(m.settling_time == 0):
        lines.append("settling time 'never out': |e| never left the band, from the first sample on "
                     "(the run started on its reference: no transient to settle)")
    return "\n".join(lines)


def _settling(value: float) -> str:
    """A settling time for the table: 0 means the error was never outside the band (see metrics)."""
    return "never out" if value == 0 else "never" if np.isinf(value) else f"{value:.4g}"
