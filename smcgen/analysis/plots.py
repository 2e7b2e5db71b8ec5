"""Figures of a run, like the chapter's (Figs 0.3.2-0.3.5, 0.4.1-0.4.3), as PNG files.

matplotlib with the Agg backend (no display needed); one figure per quantity, one panel per joint.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")  # files only, never a window; also safe in worker processes
    import matplotlib.pyplot as plt

    return plt


def _panels(traj, names: list[str], title: str, draw: Callable[[Any, int], None], path: Path, xlabel: str = "t [s]") -> Path:
    plt = _pyplot()
    n = len(names)
    fig, axes = plt.subplots(n, 1, figsize=(8, 2.6 * n), sharex=True, squeeze=False)
    for j, ax in enumerate(axes[:, 0]):
        draw(ax, j)
        ax.set_title(f"{names[j]}", fontsize=9, loc="left")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    axes[-1, 0].set_xlabel(xlabel)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _per_joint(unit_u: str | Sequence[str], u_scale: float | Sequence[float], n: int) -> tuple[list[str], np.ndarray]:
    """The command's display unit and scale of each of n joints (one for all, or one per joint:
    a robot whose actuator kinds mix has currents and torques side by side)."""
    units = [unit_u] * n if isinstance(unit_u, str) else list(unit_u)
    return units, np.broadcast_to(np.asarray(u_scale, dtype=float), (n,))


def run_figures(traj, names: list[str], out: Path, unit_u: str | Sequence[str], u_scale: float | Sequence[float] = 1.0,
                requirement: np.ndarray | None = None, after: float = 0.0) -> list[Path]:
    """positions, errors, commands, sliding, phase (and observer when the trajectory has one).

    unit_u, u_scale: the command's display unit and factor, one for all joints or one per joint.
    requirement: the requirements' max_error per joint (n,), drawn as ±bound on the errors from
    ``after`` on (the window it applies to); None without requirements.
    """
    out.mkdir(parents=True, exist_ok=True)
    units, scales = _per_joint(unit_u, u_scale, traj.u.shape[1])
    t = traj.t
    files = []

    def positions(ax, j):
        ax.plot(t, traj.q[:, j], label="q")
        ax.plot(t, traj.q_d[:, j], "--", label="q_d")
        ax.set_ylabel("rad")

    def errors(ax, j):
        ax.plot(t, traj.e[:, j], label="e = q - q_d")
        ax.plot(t, traj.ed[:, j] / 10, label="de/dt / 10", alpha=0.7)
        if requirement is not None:
            bound = float(requirement[j])
            ax.hlines([-bound, bound], after, t[-1], colors="tab:red", linestyles="--", lw=0.8,
                      label=f"requirement |e| <= {bound:.3g}, t >= {after:g} s")
        ax.set_ylabel("rad, rad/s")

    def commands(ax, j):
        ax.plot(t, traj.u[:, j] * scales[j], label="u (applied)")
        if traj.u_raw is not None:
            ax.plot(t, np.clip(traj.u_raw[:, j], traj.u_min[j], traj.u_max[j]) * scales[j], ":", label="u (controller)")
        ax.axhline(traj.u_max[j] * scales[j], color="grey", lw=0.6)
        ax.axhline(traj.u_min[j] * scales[j], color="grey", lw=0.6)
        ax.set_ylabel(units[j])

    files.append(_panels(traj, names, "positions and references", positions, out / "positions.png"))
    files.append(_panels(traj, names, "tracking errors", errors, out / "errors.png"))
    files.append(_panels(traj, names, "commands", commands, out / "commands.png"))
    if traj.s is not None:
        files.append(_panels(traj, names, "sliding variables s", lambda ax, j: ax.plot(t, traj.s[:, j], label="s"),
                             out / "sliding.png"))

    files.append(chattering_figure(traj, names, out / "chattering.png", unit_u, u_scale))

    def phase(ax, j):
        ax.plot(traj.e[:, j], traj.ed[:, j], lw=0.8, label="(e, de/dt)")
        ax.plot(traj.e[0, j], traj.ed[0, j], "o", label="start")
        ax.set_ylabel("de/dt [rad/s]")

    files.append(_panels(traj, names, "phase plane of the error", phase, out / "phase.png", xlabel="e [rad]"))
    x_hat = traj.xhat  # the observer's estimate (N, 3n), for position-only controllers
    if x_hat is not None:
        n = traj.q.shape[1]
        true = np.hstack([traj.q, traj.qd, traj.qdd])

        def observer(ax, j):
            for k, label in enumerate(("q", "qd", "qdd")):
                ax.plot(t, x_hat[:, k * n + j] - true[:, k * n + j], label=f"{label} estimate error")

        files.append(_panels(traj, names, "observer errors", observer, out / "observer.png"))
    return files


CHATTER_WINDOW = 100  # samples: the last 0.1 s at 1 ms, where a flip every sample is plain to see


def chattering_figure(traj, names: list[str], path: Path, unit_u: str | Sequence[str],
                      u_scale: float | Sequence[float] = 1.0) -> Path:
    """The command u and s sample by sample (held, as applied) over the last CHATTER_WINDOW samples,
    with the mean |u_k - u_(k-1)| there: chattering at the sampling rate is visible at once."""
    k0 = max(0, len(traj.t) - CHATTER_WINDOW)
    t = traj.t[k0:]
    units, scales = _per_joint(unit_u, u_scale, traj.u.shape[1])

    def draw(ax, j):
        u = traj.u[k0:, j] * scales[j]
        du = float(np.mean(np.abs(np.diff(u)))) if len(u) > 1 else 0.0
        ax.step(t, u, where="post", label=f"u (mean |du| {du:.3g} {units[j]})")
        ax.set_ylabel(units[j])
        if traj.s is not None:
            right = ax.twinx()
            right.step(t, traj.s[k0:, j], where="post", color="tab:orange", lw=0.8, label="s (right axis)")
            right.set_ylabel("s")
            right.legend(fontsize=8, loc="lower right")

    return _panels(traj, names, f"command and s, last {len(t)} samples (held values)", draw, path)


CAMPAIGN_COLUMNS = 3  # panels per row: 7 joints make a 3 x 3 grid, not one 3465 px wide row


def campaign_figure(errors: np.ndarray, bound: np.ndarray | None, names: list[str], path: Path) -> Path:
    """Histogram of the per-run max |e| per joint (errors (runs, n)), with the requirement."""
    plt = _pyplot()
    n = errors.shape[1]
    cols = min(n, CAMPAIGN_COLUMNS)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.5 * cols, 3.4 * rows), squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    for ax in axes[:, 0]:
        ax.set_ylabel("runs")
    for j, ax in enumerate(axes.flat[:n]):
        finite = 1e3 * errors[np.isfinite(errors[:, j]), j]  # mrad: readable tick labels
        ax.hist(finite, bins=40, color="tab:blue", alpha=0.8)
        if bound is not None:
            ax.axvline(1e3 * bound[j], color="tab:red", label="requirement")
            ax.legend(fontsize=8)
        ax.set_title(names[j], fontsize=9, loc="left")
        ax.set_xlabel("max |e| after the transient [mrad]")
        ax.locator_params(axis="x", nbins=6)
    fig.suptitle(f"robustness: {errors.shape[0]} runs")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
