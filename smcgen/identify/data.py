"""One log made ready for the fit: filtered signals, the filtered regressor, torques and actuator states.

See filter.py for the filter. Per joint the torque comes from the log when it determines it
(a ``tau[j]`` column, or the kind's own: a direct-torque command, a hydraulic pressure, a
pneumatic joint's or cylinder's two chamber pressures), else it is
the rigid-body model's (unknown) Y pi; the actuator state likewise (ActuatorKind.ident_*).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .. import actuators
from ..description.log import Log
from ..errors import LogError
from .filter import derivative, edge, lowpass
from .regressor import Regressor

SAMPLES_PER_CUTOFF = 8  # samples kept per period of the filter's cut-off (data.decimation)


@dataclass(frozen=True)
class Prepared:
    """A log's signals after filtering, edges dropped (N samples, n joints, P parameters).

    q, qd, u (N, n); Y (N, n, P) the filtered regressor; tau (N, n) the filtered logged torque
    (NaN columns where the log does not give it); a, a_dot (N, n) the filtered actuator state and
    its rate (NaN where not logged); phi: per joint whose state is logged, its actuator rows
    (Phi (M, k), a_dot (M,)) on the M samples where the kind's equation holds, Phi computed on the raw samples and then filtered (the rows are nonlinear in the
    signals, e.g. the hydraulic valve's i sqrt(P_s - sgn(i) P): filtering the product, not its
    factors, keeps the equation); dt the sample time; band_limited: every signal went through the
    filter (False where logged qd, qdd are used as they are), so that the fit may decimate it.
    """

    path: str
    dt: float
    q: np.ndarray
    qd: np.ndarray
    u: np.ndarray
    Y: np.ndarray
    tau: np.ndarray
    a: np.ndarray
    a_dot: np.ndarray
    phi: dict[int, tuple[np.ndarray, np.ndarray]]
    band_limited: bool = True

    def torque_known(self, j: int) -> bool:
        return not np.isnan(self.tau[0, j])

    def state_known(self, j: int) -> bool:
        return not np.isnan(self.a[0, j])


def _mid(x: np.ndarray) -> np.ndarray:
    """Midpoints (N - 1,) of consecutive samples."""
    return 0.5 * (x[1:] + x[:-1])


def prepare(log: Log, robot, reg: Regressor, cutoff: float, base_frequency: float) -> Prepared:
    """Filter one log; raise LogError when it is shorter than a period of the lowest excited frequency."""
    names = [j.name for j in robot.joints]
    period = 1.0 / base_frequency
    if log.duration < period:
        raise LogError(log.path, "", f"{log.duration:.4g} s long: shorter than one period ({period:.4g} s) of the "
                       f"lowest excited frequency {base_frequency:g} Hz (--base-frequency)")
    dt = log.sample_time
    q_raw, u = log.get("q", names), log.get("u", names)
    as_logged = log.has("qd", names) and log.has("qdd", names)
    if as_logged:
        q, qd, qdd = q_raw, log.get("qd", names), log.get("qdd", names)  # consistent as logged: used as they are
    else:
        q = lowpass(q_raw, dt, cutoff)
        qd = lowpass(log.get("qd", names), dt, cutoff) if log.has("qd", names) else derivative(q, dt)
        qdd = derivative(qd, dt)
    y = lowpass(reg.evaluate(q, qd, qdd), dt, cutoff)
    n = len(names)
    nan = np.full(len(log.t), np.nan)
    tau, a = np.empty((len(log.t), n)), np.empty((len(log.t), n))
    for k, (kind, joint) in enumerate(zip(actuators.kinds_of(robot), robot.joints)):
        states = {s.name: log.columns[f"{s.name}[{joint.name}]"] for s in kind.log_signals
                  if f"{s.name}[{joint.name}]" in log.columns}
        state = states.get(kind.state.name) if kind.state is not None else None
        if f"tau[{joint.name}]" in log.columns:
            torque = log.columns[f"tau[{joint.name}]"]
        else:
            torque = kind.ident_torque_of(joint, q_raw[:, k], states, u[:, k])
        tau[:, k] = nan if torque is None else torque
        if state is None and torque is not None and kind.ident_theta:
            state = kind.ident_state(joint, q_raw[:, k], torque)  # a logged torque gives the state
        a[:, k] = nan if state is None else state
    raw_phi, valid = {}, {}
    for k, (kind, joint) in enumerate(zip(actuators.kinds_of(robot), robot.joints)):
        if kind.ident_theta and not np.isnan(a[0, k]):
            # The command is held on [t_k, t_k+1) (zero-order hold) while a fast actuator state moves
            # within the sample: the rows at the interval's midpoint with u_k against the forward
            # difference of the state are its equation over the interval (a central difference
            # would mix two commands).
            rows = kind.ident_rows(joint, _mid(q[:, k]), _mid(qd[:, k]), _mid(a[:, k]), u[:-1, k])
            raw_phi[k] = (lowpass(np.vstack([rows, rows[-1:]]), dt, cutoff),
                          lowpass(np.append(np.diff(a[:, k]) / dt, 0.0), dt, cutoff))
            # Where the kind's equation does not hold (a hydraulic relief valve open), and as far
            # around as the filter spreads it, the samples leave the actuator's equation.
            bad = ~kind.ident_valid(joint, a[:, k])
            valid[k] = np.convolve(bad, np.ones(2 * edge(dt, cutoff) + 1), mode="same") == 0
    tau = np.where(np.isnan(tau), np.nan, lowpass(np.nan_to_num(tau), dt, cutoff))
    a_f = np.where(np.isnan(a), np.nan, lowpass(np.nan_to_num(a), dt, cutoff))
    a_dot = derivative(a_f, dt)
    u_f = lowpass(u, dt, cutoff)
    cut = slice(edge(dt, cutoff), len(log.t) - edge(dt, cutoff))
    if cut.stop - cut.start < 10:
        raise LogError(log.path, "", f"{len(log.t)} samples: too short for the filter at {cutoff:g} Hz")
    phi = {k: (rows[cut][valid[k][cut]], rate[cut][valid[k][cut]]) for k, (rows, rate) in raw_phi.items()}
    return Prepared(log.path, dt, q[cut], qd[cut], u_f[cut], y[cut], tau[cut], a_f[cut], a_dot[cut], phi,
                    band_limited=not as_logged)


def decimation(data: list[Prepared], cutoff: float) -> int:
    """Every how many samples the fit keeps: SAMPLES_PER_CUTOFF per period of the cut-off when every
    log is band-limited by the filter, else all. The residuals' squares then have no content above
    2 f_c (up to the filter's roll-off), which the kept rate samples more than twice over, so that
    their sum over the kept samples is 1/step of the full one: the same estimate at a fraction of
    the rows (the covariance's correlation factor shrinks by the same step)."""
    if not data or not all(d.band_limited for d in data):
        return 1
    return max(1, int(1.0 / (SAMPLES_PER_CUTOFF * cutoff * max(d.dt for d in data))))


def decimated(d: Prepared, step: int) -> Prepared:
    """Every step-th sample of a prepared log (its rates already taken at the full rate)."""
    if step == 1:
        return d
    return replace(d, dt=d.dt * step, q=d.q[::step], qd=d.qd[::step], u=d.u[::step], Y=d.Y[::step],
                   tau=d.tau[::step], a=d.a[::step], a_dot=d.a_dot[::step],
                   phi={j: (rows[::step], rate[::step]) for j, (rows, rate) in d.phi.items()})
