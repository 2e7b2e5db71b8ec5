"""Trajectory files of a run: CSV (one row per sample) or NPZ (one array per signal).

The file is the log a rig would give, and the truth apart. Its signals are what the controller
measured (``traj.y``: the measured blocks with the run's noise, named ``q[j]``, ``qd[j]``,
``qdd[j]`` as in any log), the reference, the error the controller saw (``e = q - q_d`` from the
measured ``q``) and the commands; what only the simulation knows (the true ``q``, ``qd``,
``qdd``, the actuator torque, the actuator states, the true error) has columns of its own whose
signal name ends in ``_true`` (``q_true[j]``, ``tau_true[j]``, ``P_true[j]``), which no log reader
takes for a measurement (smcgen identify reads ``q[j]``, ``tau[j]``, ``P[j]``).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

REFERENCE = ("q_d", "qd_d")
COMMANDS = ("u", "u_raw", "s")
TRUE = ("q", "qd", "qdd", "tau", "e")  # traj attributes written as NAME_true[joint]
_STATE = re.compile(r"^([A-Za-z_]\w*)\[(.*)\]$")


def measured_blocks(traj, measured: Sequence[str], n: int) -> dict[str, np.ndarray]:
    """Measured signal -> (N, n) as the controller got it: traj.y's blocks (the true signals when
    the run recorded no y)."""
    y = getattr(traj, "y", None)
    if y is None:
        return {name: getattr(traj, name) for name in measured}
    return {name: y[:, k * n : (k + 1) * n] for k, name in enumerate(measured)}


def true_name(column: str) -> str:
    """The true-state column of a state name: P[j] -> P_true[j]."""
    m = _STATE.match(column)
    return f"{m.group(1)}_true[{m.group(2)}]" if m else f"{column}_true"


def columns(traj, names: list[str], state: Sequence[str] = (), measured: Sequence[str] = ("q",)) -> dict[str, np.ndarray]:
    """name -> (N,) column: t; the measured signals (signal[joint]); q_d, qd_d; e (measured q - q_d);
    u, u_raw, s; status; the observer's estimate (q_hat[j], ...); then the truth: q_true, qd_true,
    qdd_true, tau_true, e_true per joint and the plant's actuator states not among them (state:
    the plant's state names, e.g. P[shoulder] -> P_true[shoulder]; the pneumatic state tau[j] is
    tau_true)."""
    n = len(names)
    out: dict[str, np.ndarray] = {"t": traj.t}

    def add(sig: str, arr: np.ndarray | None) -> None:
        if arr is not None:
            for j, name in enumerate(names):
                out[f"{sig}[{name}]"] = arr[:, j]

    logged = measured_blocks(traj, measured, n)
    for sig, arr in logged.items():
        add(sig, arr)
    add("tau", getattr(traj, "tau_m", None))  # the rig's pressure/torque sensor (docs/rig.md), as a log has it
    for sig in REFERENCE:
        add(sig, getattr(traj, sig))
    add("e", logged["q"] - traj.q_d if "q" in logged else None)
    for sig in COMMANDS:
        add(sig, getattr(traj, sig))
    if traj.status is not None:
        out["status"] = traj.status.astype(float)
    x_hat = traj.xhat  # the observer's estimate (N, 3n) or the estimator's (N, 4n)
    if x_hat is not None:
        for k in range(x_hat.shape[1]):
            # (q, qd, qdd)-hat, and the estimator's disturbance d-hat (docs/estimator.md) after them
            out[f"{('q', 'qd', 'qdd', 'd')[k // n]}_hat[{names[k % n]}]"] = x_hat[:, k]
    for sig in TRUE:
        add(f"{sig}_true", getattr(traj, sig))
    for k, name in enumerate(state):
        if k >= 2 * n and true_name(name) not in out:
            out[true_name(name)] = traj.x[:, k]
    return out


def write_trajectory(
    traj, names: list[str], path: Path, state: Sequence[str] = (), measured: Sequence[str] = ("q",)
) -> Path:
    """CSV when path ends in .csv, NPZ when .npz (arrays named as the CSV's signals: q the measured,
    q_true the true q, x_true the plant state); state, measured: see columns."""
    if path.suffix == ".npz":
        n = len(names)
        logged = measured_blocks(traj, measured, n)
        arrays = {**logged, **{sig: getattr(traj, sig) for sig in ("t", *REFERENCE, *COMMANDS, "status", "xhat")}}
        if "q" in logged:
            arrays["e"] = logged["q"] - traj.q_d
        arrays.update({f"{sig}_true": getattr(traj, sig) for sig in TRUE})
        arrays["x_true"] = traj.x
        np.savez_compressed(path, joint_names=np.array(names), **{k: v for k, v in arrays.items() if v is not None})
    else:
        cols = columns(traj, names, state, measured)
        data = np.column_stack(list(cols.values()))
        np.savetxt(path, data, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")
    return path
