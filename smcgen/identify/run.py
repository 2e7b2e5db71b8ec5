"""smcgen identify: robot file and logs in, identified values, their uncertainty and a report out.

The stages: read (description stage: the robot file, the logs), prepare (filter.py, data.py),
fit (fit.py), per-body values (consistent.py), the robot-file changes (output.py); the CLI writes
the file (smcgen.description.roundtrip) and prints the report (report.py).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import actuators
from ..description.log import read_log
from ..errors import IdentificationError
from ..model.robot import RobotModel
from .consistent import project
from .data import Prepared, prepare
from .filter import DEFAULT_CUTOFF
from .outputerror import OutputError, refine
from . import GROUPS
from .fit import K_SIGMA, Estimate, Fit, fit
from .regressor import BASE_STATES, BASE_SEED, Regressor, prior_vector

DEFAULT_BASE_FREQUENCY = 0.1  # Hz: smcgen excite's default


@dataclass(frozen=True)
class Options:
    """What to identify and how: groups of GROUPS, --known parameters, filter cut-off [Hz], lowest excited frequency [Hz]."""

    groups: frozenset[str] = frozenset(GROUPS)
    known: frozenset[str] = frozenset()
    cutoff: float = DEFAULT_CUTOFF
    base_frequency: float = DEFAULT_BASE_FREQUENCY
    output_error: bool = True  # refine by the output error when only q and u are logged (outputerror.py)


@dataclass
class Identified:
    """The outcome: the fit, the per-body values pi (13 n,), prior pi0, validation error, the model's pieces."""

    model: RobotModel
    reg: Regressor
    fit: Fit
    pi0: np.ndarray
    pi: np.ndarray
    options: Options
    validation: dict[str, float] = field(default_factory=dict)
    data: list[Prepared] = field(default_factory=list)
    output_error: OutputError | None = None  # what the output-error refinement did, when it ran

    @property
    def estimates(self) -> list[Estimate]:
        return self.fit.estimates


def state_signals(robot) -> list[str]:
    """The kinds' actuator-state column names (P for hydraulic), which a log may hold."""
    return sorted({k.state.name for k in actuators.kinds_of(robot) if k.state is not None})


def random_stack(reg: Regressor, robot) -> np.ndarray:
    """The regressor over seeded random states within the limits (rows, P), for the base parameters."""
    rng = np.random.default_rng(BASE_SEED)
    count = BASE_STATES * reg.n
    lo, hi = np.array([actuators.joint_range(j) for j in robot.joints]).T
    vmax = np.array([j.limits.velocity for j in robot.joints])
    amax = np.array([j.limits.acceleration for j in robot.joints])
    q = rng.uniform(lo, hi, (count, reg.n))
    qd = rng.uniform(-vmax, vmax, (count, reg.n))
    qdd = rng.uniform(-amax, amax, (count, reg.n))
    return reg.evaluate(q, qd, qdd).reshape(-1, reg.size)


def check_options(model: RobotModel, options: Options) -> None:
    """Unknown groups or --known names are errors naming what exists."""
    bad = sorted(set(options.groups) - set(GROUPS))
    if bad:
        raise IdentificationError(f"unknown group {bad[0]!r} (groups: {', '.join(GROUPS)})")
    names = {t for k in actuators.kinds_of(model.description) for t in (*k.ident_theta, *k.ident_physical_names)}
    bad = sorted(set(options.known) - names)
    if bad:
        what = ", ".join(sorted(names)) or "none: no joint has actuator parameters to identify"
        raise IdentificationError(f"--known {bad[0]}: not an actuator parameter of this robot (these are: {what})")


def only_q_and_u(logs, data: list[Prepared], robot) -> bool:
    """Whether no log gives tau, an actuator state (P) or qd, nor the command the torque (direct-torque
    joints): then the output error refines the equation-error estimate."""
    names = [j.name for j in robot.joints]
    signals = ["tau", "qd", *state_signals(robot)]
    logged = any(f"{s}[{j}]" in log.columns for log in logs for s in signals for j in names)
    return not logged and not any(d.torque_known(j) for d in data for j in range(len(names)))


def identify(model: RobotModel, log_paths: Sequence[str | Path], options: Options = Options(),
             validate: str | Path | None = None) -> Identified:
    """Identify `model`'s parameters from the logs (docs/equations.md §7)."""
    check_options(model, options)
    robot = model.description
    names = [j.name for j in robot.joints]
    reg = Regressor(model.kinematics, np.array(robot.gravity, dtype=float), names)
    logs = [read_log(p, names, state_signals(robot)) for p in log_paths]
    data = [prepare(log, robot, reg, options.cutoff, options.base_frequency) for log in logs]
    pi0 = prior_vector(robot)
    result = fit(robot, reg, data, pi0, set(options.groups), set(options.known), random_stack(reg, robot), options.cutoff)
    rows = np.zeros((0, result.free.size))
    beta = np.zeros(0)
    if result.base is not None:
        ok = np.array([e.identifiable for e in result.estimates[: result.base.rank]])
        rows = result.base.matrix(result.free.size)[ok]
        beta = result.beta[ok]
    pi = project(pi0, result.free, rows, beta, len(names))
    out = Identified(model, reg, result, pi0, pi, options, data=data)
    if options.output_error and only_q_and_u(logs, data, robot):
        out.output_error = refine(out, logs, options.cutoff)
    if validate is not None:
        log = read_log(validate, names, state_signals(robot))
        out.validation = validation_error(out, prepare(log, robot, reg, options.cutoff, options.base_frequency))
    return out


def validation_error(ident: Identified, d: Prepared) -> dict[str, float]:
    """Relative RMS prediction error on a validation log: torque where it gives one, else the actuator equation."""
    robot = ident.model.description
    kinds = actuators.kinds_of(robot)
    y = d.Y @ ident.pi  # (N, n) predicted torque
    out = {}
    for j, joint in enumerate(robot.joints):
        if d.torque_known(j):
            out[f"tau[{joint.name}]"] = float(np.linalg.norm(y[:, j] - d.tau[:, j]) / np.linalg.norm(d.tau[:, j]))
        elif j in ident.fit.theta:
            kind = kinds[j]
            a = kind.ident_state(joint, d.q[:, j], y[:, j])
            from .filter import derivative
            a_dot = derivative(a, d.dt)
            pred = kind.ident_rows(joint, d.q[:, j], d.qd[:, j], a, d.u[:, j]) @ ident.fit.theta[j]
            out[f"{kind.state.name}_dot[{joint.name}]"] = float(np.linalg.norm(pred - a_dot) / np.linalg.norm(a_dot))
    return out
