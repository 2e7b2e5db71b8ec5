"""The figures of closed-loop runs, one vocabulary for one run and for a batch.

:func:`metrics` reads anything with the sampled signals t (N,), q, q_d, u (..., N, n), u_raw
(or None) and the actuator range u_min, u_max: a :class:`smcgen.sim.Trajectory` (one run) or
a :class:`smcgen.sim.BatchResult` (R runs, arrays (R, N, n)). Every figure is per joint, with
the run axes in front: (n,) for one run, (R, n) for a batch.

- max_error, rms_error: max and RMS of |q - q_d| over the window [after, until];
- settling_time: the first t_k after which |e| stays within `band` (inf if never);
- saturated_share: share of all samples whose command was clipped (u differs from u_raw, or
  without u_raw, u at a limit of the actuator range);
- chattering: mean |u_k - u_{k-1}| per sample, over pairs of samples both in the window;
- finite: the run's q stayed finite (a diverged run's other figures are not meaningful).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Sequence

import numpy as np

from ..errors import SimulationError

FIGURES = ("max_error", "rms_error", "settling_time", "saturated_share", "chattering")


def window_mask(t: np.ndarray, sample_time: float, t0: float = 0.0, t1: float | None = None) -> np.ndarray:
    """Boolean mask (N,) of the samples with t0 <= t_k <= t1 (to rounding)."""
    tol = 1e-9 * sample_time
    return (t >= t0 - tol) & (t <= (np.inf if t1 is None else t1 + tol))


@dataclass(frozen=True)
class Metrics:
    """Figures of one run (n,) each, or of R runs (R, n) each; see the module doc."""

    after: float
    until: float | None
    band: np.ndarray  # (n,)
    max_error: np.ndarray
    rms_error: np.ndarray
    settling_time: np.ndarray
    saturated_share: np.ndarray
    chattering: np.ndarray
    finite: np.ndarray  # () for one run, (R,) for a batch

    def to_dict(self) -> dict[str, Any]:
        return {k: (v.tolist() if isinstance(v, (np.ndarray, np.generic)) else v) for k, v in asdict(self).items()}

    def summary(self, amplitude: float | Sequence[float] | None = None, unit: str = "") -> str:
        """One line per figure (one run); with ``amplitude`` the errors also in % of it."""
        fmt = lambda a: "[" + ", ".join(f"{v:.4g}" for v in np.atleast_1d(a)) + "]"  # noqa: E731
        span = f"t in [{self.after:g}, {'end' if self.until is None else f'{self.until:g}'}]"
        lines = [f"max|e| {fmt(self.max_error)} rad, rms e {fmt(self.rms_error)} rad over {span}"]
        if amplitude is not None:
            lines.append(f"max|e| {fmt(100 * self.max_error / np.asarray(amplitude, dtype=float))} % of amplitude")
        lines.append(f"saturated {fmt(100 * self.saturated_share)} % of the samples")
        lines.append(f"chattering mean|du| {fmt(self.chattering)} {unit} over {span}".rstrip())
        return "\n".join(lines)


def default_band(q_d: np.ndarray) -> np.ndarray:
    """2 % of the reference's largest |q_d| per joint (1e-3 of the unit where the reference is 0)."""
    peak = np.max(np.abs(q_d.reshape(-1, q_d.shape[-1])), axis=0)
    return np.where(peak > 0, 0.02 * peak, 1e-3)


def saturated(run: Any) -> np.ndarray:
    """(..., N, n) True where the applied command was clipped."""
    u = np.asarray(run.u)
    if getattr(run, "u_raw", None) is not None:
        return np.abs(u - run.u_raw) > 1e-12 * np.maximum(1.0, np.abs(run.u_raw))
    lo, hi = np.asarray(run.u_min, dtype=float), np.asarray(run.u_max, dtype=float)
    if lo.ndim == u.ndim - 1:  # per run (R, n): against every sample of its run
        lo, hi = lo[..., None, :], hi[..., None, :]
    return (u <= lo) | (u >= hi)


def settling_times(t: np.ndarray, e: np.ndarray, band: np.ndarray) -> np.ndarray:
    """First t_k after which |e| <= band for every later sample: e (..., N, n) -> (..., n) (inf if never)."""
    outside = np.abs(e) > band
    n_samples = e.shape[-2]
    # index of the last sample outside the band (-1 when none is)
    last = np.where(outside.any(axis=-2), n_samples - 1 - np.argmax(outside[..., ::-1, :], axis=-2), -1)
    settled = last + 1
    out = np.full(settled.shape, np.inf)
    ok = settled < n_samples
    out[ok] = t[settled[ok]]
    return out


def metrics(run: Any, after: float = 0.0, until: float | None = None, band: Any = None) -> Metrics:
    """The figures of a run or a batch over the window [after, until] (see the module doc).

    band: the settling band on |e| per joint (n,) or scalar; default :func:`default_band`.
    """
    t = np.asarray(run.t)
    mask = window_mask(t, run.sample_time, after, until)
    if not mask.any():
        raise SimulationError(f"no sample in the window [{after:g}, {'end' if until is None else f'{until:g}'}] s")
    q, q_d, u = np.asarray(run.q), np.asarray(run.q_d), np.asarray(run.u)
    n = q.shape[-1]
    e = q - q_d
    band = default_band(q_d) if band is None else np.broadcast_to(np.asarray(band, dtype=float), (n,))
    pairs = mask[1:] & mask[:-1]
    du = np.abs(np.diff(u, axis=-2))[..., pairs, :]
    with np.errstate(invalid="ignore"):
        return Metrics(
            after=float(after),
            until=until,
            band=np.array(band, dtype=float),
            max_error=np.max(np.abs(e[..., mask, :]), axis=-2),
            rms_error=np.sqrt(np.mean(e[..., mask, :] ** 2, axis=-2)),
            settling_time=settling_times(t, e, band),
            saturated_share=saturated(run).mean(axis=-2),
            chattering=du.mean(axis=-2) if du.shape[-2] else np.zeros(u.shape[:-2] + (n,)),
            finite=np.asarray(np.all(np.isfinite(q.reshape(q.shape[:-2] + (-1,))), axis=-1)),
        )
