"""Open loop: logged commands fed through the plant, how a model is validated before closing the loop.

The command u_k of each logged sample is held on [t_k, t_{k+1}) (zero-order hold, as the
controller applied it) and the plant (:mod:`smcgen.model.plant`, the robot file's parameters or
any p) is integrated between samples by SciPy ``solve_ivp`` (DOP853), from the logged start:
at rest at the first logged q with the actuators balancing gravity, then the first logged
``qd`` and actuator states (``tau[j]``, ``P[j]``) where the log has them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import SimulationError
from ..model.plant import Plant
from .closed_loop import _Bound


@dataclass(frozen=True)
class OpenLoop:
    """The plant driven by a logged command: t (N,), q, qd (N, n), x (N, nx); ended (float): the
    time the integration stopped (t[-1] unless the plant left the finite numbers: diverged)."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    x: np.ndarray
    ended: float


def start_state(plant: Plant, p: np.ndarray, first: Mapping[str, float], names: list[str]) -> np.ndarray:
    """x0 (nx,): at rest at the logged q, then every state entry the log's first row gives by name."""
    n = plant.n
    x = plant.rest(np.array([first[f"q[{j}]"] for j in names]), p).full()[:, 0]
    for k, (name, _) in enumerate(plant.state):
        if k >= n and name in first:
            x[k] = first[name]
    return x


def replay(plant: Plant, t: np.ndarray, u: np.ndarray, x0: np.ndarray, p: np.ndarray | None = None,
           rtol: float = 1e-9, atol: float = 1e-11) -> OpenLoop:
    """The plant from x0 (nx,) under u (N, n) held on each interval of t (N,); p: default the file's.

    Stops early (``ended`` < t[-1], the rest of q NaN) when the integration fails or leaves the
    finite numbers: an open-loop plant may diverge, which is a result, not an error.
    Raises SimulationError only for a non-finite command.
    """
    p = plant.defaults if p is None else np.asarray(p, dtype=float)
    if not np.all(np.isfinite(u)):
        row = int(np.flatnonzero(~np.all(np.isfinite(u), axis=1))[0])
        raise SimulationError(f"non-finite command at t = {t[row]:.6g} s (sample {row})")
    bound = _Bound(plant, p)
    xs = np.full((len(t), plant.nx), np.nan)
    xs[0] = x0
    x, ended = np.asarray(x0, dtype=float), float(t[-1])
    atol_x = atol * plant.atol_scale
    for k in range(len(t) - 1):
        sol = solve_ivp(lambda _t, z, uk=u[k]: bound.rhs(z, uk), (0.0, t[k + 1] - t[k]), x, method="DOP853",
                        rtol=rtol, atol=atol_x)
        if not sol.success or not np.all(np.isfinite(sol.y[:, -1])):
            ended = float(t[k])
            break
        x = sol.y[:, -1]
        xs[k + 1] = x
    n = plant.n
    return OpenLoop(t, xs[:, :n], xs[:, n : 2 * n], xs, ended)
