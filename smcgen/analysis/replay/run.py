"""Replay a log through the model and measure how well the model predicts it.

The log is the trajectory layout (``t``, ``q[j]``, ``u[j]``; ``qd[j]`` and the actuator states
``tau[j]``/``P[j]`` start the plant where present), read by :func:`smcgen.description.log.read_log`.
The command reaches the plant through the file's rig (its delay, valve and friction; another
with ``rig``, none with ``smcgen.rig.RigEffects(n)``), as it reached the rig that wrote the log.
Open loop, a model's error grows with time (an unstable plant's diverges): the fit is measured
on the window replayed, which ``duration`` shortens.

Fit per joint, on the samples the replay reached: RMS and largest |q_replayed - q_logged| and
the normalised fit ``100 (1 - ||q_r - q_l|| / ||q_l - mean(q_l)||)`` % (100: exact, 0: no better
than the logged mean; MATLAB's ``compare``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...description.log import read_log
from ...errors import AnalysisError
from ...rig import RigEffects, rig_of
from ...sim.open_loop import OpenLoop, replay, start_state


@dataclass(frozen=True)
class Fit:
    """Per joint (n,): rms and max |q_replayed - q_logged| [rad or m], fit [%]; over t <= ended."""

    rms: np.ndarray
    max: np.ndarray
    fit: np.ndarray

    def to_dict(self) -> dict[str, list[float]]:
        return {"rms_error": self.rms.tolist(), "max_error": self.max.tolist(), "fit_percent": self.fit.tolist()}


@dataclass(frozen=True)
class Replay:
    """The log's t (N,), logged q and u (N, n), the open loop, its fit, the joints' names, the rig replayed on."""

    t: np.ndarray
    q_logged: np.ndarray
    u: np.ndarray
    sim: OpenLoop
    fit: Fit
    names: list[str]
    rig: RigEffects | None = None


def fit(q_replayed: np.ndarray, q_logged: np.ndarray) -> Fit:
    """The fit of replayed to logged positions (N, n) each, on the rows where the replay is finite."""
    ok = np.all(np.isfinite(q_replayed), axis=1)
    r, ell = q_replayed[ok], q_logged[ok]
    err = r - ell
    spread = np.linalg.norm(ell - ell.mean(axis=0), axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        nrmse = np.where(spread > 0, np.linalg.norm(err, axis=0) / spread, np.where(np.abs(err).max(axis=0) > 0, np.inf, 0.0))
    return Fit(np.sqrt(np.mean(err**2, axis=0)), np.abs(err).max(axis=0), 100.0 * (1.0 - nrmse))


def replay_log(robot, path: str | Path, duration: float | None = None, rig: RigEffects | None = None) -> Replay:
    """Replay the log at path (its first ``duration`` seconds) through robot's plant, the file's
    parameters, on ``rig`` (default the file's rig section).

    Raises LogError (the log) or AnalysisError (a duration shorter than two samples).
    """
    names = list(robot.joint_names)
    states = sorted({name.split("[", 1)[0] for name, _ in robot.plant.state[2 * robot.n :]})
    log = read_log(path, names, states)
    keep = np.ones(len(log.t), bool) if duration is None else log.t - log.t[0] <= duration + 1e-9 * log.sample_time
    if keep.sum() < 2:
        raise AnalysisError(f"--duration {duration:g}: shorter than the log's sample time ({log.sample_time:.4g} s)")
    t = log.t[keep] - log.t[0]
    q, u = log.get("q", names)[keep], log.get("u", names)[keep]
    first = {name: float(col[0]) for name, col in log.columns.items()}
    plant = robot.plant
    p = plant.defaults
    x0 = start_state(plant, p, first, names)
    if log.has("qd", names):
        x0[robot.n : 2 * robot.n] = log.get("qd", names)[0]
    rig = rig_of(robot.description) if rig is None else rig
    sim = replay(plant, t, u, x0, p, rig=rig)
    return Replay(t, q, u, sim, fit(sim.q, q), names, rig)


def figure(rep: Replay, path: Path, unit: str = "rad") -> Path:
    """Logged against replayed q, one panel per joint (a grid of up to 3 columns)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(rep.names)
    cols = min(3, n)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.6 * rows), sharex=True, squeeze=False)
    for j, ax in enumerate(axes.flat):
        if j >= n:
            ax.set_visible(False)
            continue
        ax.plot(rep.t, rep.q_logged[:, j], label="q logged")
        ax.plot(rep.t, rep.sim.q[:, j], "--", label="q replayed (model, open loop)")
        ax.set_title(f"{rep.names[j]}: fit {rep.fit.fit[j]:.1f} %", fontsize=9, loc="left")
        ax.set_ylabel(unit)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    on_rig = rep.rig is not None and not rep.rig.ideal
    fig.suptitle("logged commands through the model" + (f" on the rig ({rep.rig.describe()})" if on_rig else ""))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
