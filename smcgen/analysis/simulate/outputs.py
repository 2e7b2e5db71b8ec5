"""Trajectory files of a run: CSV (one row per sample) or NPZ (one array per signal)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

SIGNALS = ("q", "q_d", "e", "qd", "qd_d", "qdd", "tau", "u", "u_raw", "s")


def columns(traj, names: list[str], state: Sequence[str] = ()) -> dict[str, np.ndarray]:
    """name -> (N,) column: t, then SIGNALS per joint (signal[joint]), then status, then the plant's
    actuator states not already there (state: the plant's state names, e.g. P[shoulder], the
    hydraulic chamber pressure in Pa; the pneumatic state tau[j] is the tau column)."""
    out = {"t": traj.t}
    for sig in SIGNALS:
        arr = getattr(traj, sig)
        if arr is None:
            continue
        for j, name in enumerate(names):
            out[f"{sig}[{name}]"] = arr[:, j]
    if traj.status is not None:
        out["status"] = traj.status.astype(float)
    x_hat = traj.xhat  # the observer's estimate (N, 3n) or the estimator's (N, 4n)
    if x_hat is not None:
        n = len(names)
        for k in range(x_hat.shape[1]):
            # (q, qd, qdd)-hat, and the estimator's disturbance d-hat (docs/estimator.md) after them
            out[f"{('q', 'qd', 'qdd', 'd')[k // n]}_hat[{names[k % n]}]"] = x_hat[:, k]
    for k, name in enumerate(state):
        if k >= 2 * len(names) and name not in out:
            out[name] = traj.x[:, k]
    return out


def write_trajectory(traj, names: list[str], path: Path, state: Sequence[str] = ()) -> Path:
    """CSV when path ends in .csv, NPZ when .npz; state: the plant's state names (see columns)."""
    cols = columns(traj, names, state)
    if path.suffix == ".npz":
        arrays = {sig: getattr(traj, sig) for sig in ("t", *SIGNALS, "status", "xhat") if getattr(traj, sig) is not None}
        np.savez_compressed(path, joint_names=np.array(names), **arrays)
    else:
        data = np.column_stack(list(cols.values()))
        np.savetxt(path, data, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")
    return path
