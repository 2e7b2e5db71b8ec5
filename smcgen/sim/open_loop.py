"""Open loop: logged commands fed through the plant, how a model is validated before closing the loop.

The command u_k of each logged sample is held on [t_k, t_{k+1}) (zero-order hold, as the
controller applied it) and the plant (:mod:`smcgen.model.plant`, the robot file's parameters or
any p) is integrated between samples by SciPy ``solve_ivp`` (DOP853), from the logged start:
at rest at the first logged q with the actuators balancing gravity, then the first logged
``qd`` and actuator states (``tau[j]``, ``P[j]``) where the log has them.

With a rig (smcgen.rig.RigEffects) the command goes through the rig's delay and valve as the
closed-loop simulators apply them (docs/rig.md): u_k acts from t_k + d, 0 before the first
arrival, the valves start at rest and are integrated with the plant, the solver stops at every
arrival; the rig's friction is the plant's. Its encoder and sensors are not applied: the
replayed q is the plant's, compared with the logged (measured) q.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import SimulationError
from ..model.plant import Plant
from ..rig.delay import DelayLine
from ..rig.effects import RigEffects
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
           rtol: float = 1e-9, atol: float = 1e-11, rig: RigEffects | None = None) -> OpenLoop:
    """The plant from x0 (nx,) under u (N, n) held on each interval of t (N,); p: default the file's;
    rig: the delay, valve and friction between the logged command and the plant (default none).

    Stops early (``ended`` < t[-1], the rest of q NaN) when the integration fails or leaves the
    finite numbers: an open-loop plant may diverge, which is a result, not an error.
    Raises SimulationError only for a non-finite command.
    """
    p = plant.defaults if p is None else np.asarray(p, dtype=float)
    if not np.all(np.isfinite(u)):
        row = int(np.flatnonzero(~np.all(np.isfinite(u), axis=1))[0])
        raise SimulationError(f"non-finite command at t = {t[row]:.6g} s (sample {row})")
    fx = rig if rig is not None and not rig.ideal else None
    if fx is not None and fx.plant_values():
        p = p.copy()
        offsets = plant.layout.offsets()
        for name, value in fx.plant_values().items():
            a, size = offsets[name]
            p[a : a + size] = value
    valve = fx.valve if fx is not None else None
    nv = valve.states(plant.n) if valve is not None else 0
    line = DelayLine(fx.delay, plant.n) if fx is not None and fx.delayed else None
    bound = _Bound(plant, p, valve)
    xs = np.full((len(t), plant.nx), np.nan)
    xs[0] = x0
    z, ended = np.concatenate([np.asarray(x0, dtype=float), np.zeros(nv)]), float(t[-1])  # valves at rest
    atol_z = atol * np.concatenate([plant.atol_scale, np.ones(nv)])
    for k in range(len(t) - 1):
        if line is not None:
            line.push(float(t[k]), u[k])
        pieces = line.segments(float(t[k]), float(t[k + 1])) if line is not None else [(t[k], t[k + 1], u[k])]
        for a, b, held in pieces:
            if b <= a:
                continue
            sol = solve_ivp(lambda _t, w, h=held: bound.rhs(w, h), (0.0, b - a), z, method="DOP853",
                            rtol=rtol, atol=atol_z)
            if not sol.success or not np.all(np.isfinite(sol.y[:, -1])):
                break
            z = sol.y[:, -1]
        else:
            xs[k + 1] = z[: plant.nx]
            continue
        ended = float(t[k])
        break
    n = plant.n
    return OpenLoop(t, xs[:, :n], xs[:, n : 2 * n], xs, ended)
