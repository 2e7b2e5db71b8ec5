"""smcgen identify: robot file and logs in, identified values, their uncertainty and a report out.

The stages: read (description stage: the robot file, the logs), prepare (filter.py, data.py),
fit (fit.py), per-body values (consistent.py), the robot-file changes (output.py); the CLI writes
the file (smcgen.description.roundtrip) and prints the report (report.py).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import actuators
from ..description.log import read_log
from ..errors import IdentificationError
from ..model.robot import RobotModel
from .consistent import project
from .data import Prepared, accepted, prepare
from .filter import DEFAULT_CUTOFF
from .outputerror import DEFAULT_BUDGET, OutputError, refine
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
    budget: float = DEFAULT_BUDGET  # s: wall-clock bound of the output-error refinement
    known_uncertainty: float | None = None  # relative half-width of --known values (None: fit.known_half_width)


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
    notes: list[str] = field(default_factory=list)  # what the logs gave that was not used, and why
    timings: dict[str, float] = field(default_factory=dict)  # s per stage: prepare, equation-error, output-error

    @property
    def estimates(self) -> list[Estimate]:
        return self.fit.estimates


def state_signals(robot) -> list[str]:
    """The kinds' actuator-state column names (P for hydraulic, P_p and P_n for pneumatic cylinders), which a log may hold."""
    return sorted({s.name for k in actuators.kinds_of(robot) for s in k.states})


def unused_columns(log, robot) -> list[str]:
    """One line per signal column of the log for a joint whose kind does not take it, saying what it takes."""
    import re

    kinds = actuators.kinds_of(robot)
    by_name = {j.name: (j, k) for j, k in zip(robot.joints, kinds)}
    out = []
    for column in log.header:
        m = re.fullmatch(r"(\w+)\[(.+)\]", column)
        if not m or m.group(2) not in by_name or column in log.columns:
            continue
        joint, kind = by_name[m.group(2)]
        out.append(f"{log.path}: column {column!r} not used: joint {joint.name!r} is {kind.name}, whose logs take "
                   f"{accepted(kind, joint.name)}")
    return out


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
             validate: str | Path | None = None, progress: Callable[[str], None] | None = None) -> Identified:
    """Identify `model`'s parameters from the logs (docs/equations.md §7); progress: gets a line per
    stage and every few seconds of a long one (the CLI prints them on stderr)."""
    say = progress or (lambda line: None)
    check_options(model, options)
    robot = model.description
    names = [j.name for j in robot.joints]
    reg = Regressor(model.kinematics, np.array(robot.gravity, dtype=float), names)
    started = time.monotonic()
    logs = [read_log(p, names, state_signals(robot)) for p in log_paths]
    notes = [line for log in logs for line in unused_columns(log, robot)]
    data = [prepare(log, robot, reg, options.cutoff, options.base_frequency) for log in logs]
    timings = {"prepare": time.monotonic() - started}
    say(f"prepared {len(logs)} log(s), {sum(d.q.shape[0] for d in data)} samples, in {timings['prepare']:.1f} s")
    pi0 = prior_vector(robot)
    started = time.monotonic()
    result = fit(robot, reg, data, pi0, set(options.groups), set(options.known), random_stack(reg, robot), options.cutoff,
                 options.known_uncertainty, progress)
    timings["equation_error"] = time.monotonic() - started
    say(f"equation-error fit done in {timings['equation_error']:.1f} s")
    rows = np.zeros((0, result.free.size))
    beta = np.zeros(0)
    if result.base is not None:
        ok = np.array([e.identifiable for e in result.estimates[: result.base.rank]])
        rows = result.base.matrix(result.free.size)[ok]
        beta = result.beta[ok]
    pi = project(pi0, result.free, rows, beta, len(names))
    out = Identified(model, reg, result, pi0, pi, options, data=data, notes=notes, timings=timings)
    if options.output_error and only_q_and_u(logs, data, robot):
        started = time.monotonic()
        out.output_error = refine(out, logs, options.cutoff, options.budget, say)
        timings["output_error"] = time.monotonic() - started
        say(f"output-error refinement: {out.output_error.kept} estimate kept ({out.output_error.reason}), "
            f"{timings['output_error']:.1f} s")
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
