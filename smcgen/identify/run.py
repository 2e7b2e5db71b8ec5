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
from .bias import propagate_processing, widen
from .consistent import project
from .data import Prepared, prepare
from .filter import DEFAULT_CUTOFF
from .outputerror import OutputError, refine
from . import GROUPS
from .fit import Estimate, Fit, fit, values
from .regressor import BASE_STATES, BASE_SEED, Regressor, prior_vector

DEFAULT_BASE_FREQUENCY = 0.1  # Hz: smcgen excite's default
DEFAULT_KNOWN_UNCERTAINTY = 0.1  # relative error of a --known value that declares none (a data sheet's ±10 %)


@dataclass(frozen=True)
class Options:
    """What to identify and how: groups of GROUPS, --known parameters, filter cut-off [Hz], lowest excited frequency [Hz]."""

    groups: frozenset[str] = frozenset(GROUPS)
    known: frozenset[str] = frozenset()
    known_uncertainty: tuple[tuple[str, float], ...] = ()  # (name, relative error) given as --known NAME=U
    cutoff: float = DEFAULT_CUTOFF
    base_frequency: float = DEFAULT_BASE_FREQUENCY
    output_error: bool = True  # refine by the output error when only q and u are logged (outputerror.py)
    output_error_budget: float = 60.0  # s of wall time for the refinement (Ipopt's max_wall_time)
    processing_bias: bool = True  # widen the intervals by the fit's sensitivity to its filter (bias.py)
    progress: Callable[[str], None] | None = field(default=None, compare=False)  # one line per stage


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
    notes: list[str] = field(default_factory=list)  # what the report must say besides the table

    @property
    def estimates(self) -> list[Estimate]:
        return self.fit.estimates


def state_signals(robot) -> list[str]:
    """The kinds' actuator-state column names (P for hydraulic, P_p and P_n for pneumatic cylinders), which a log may hold."""
    return sorted({s.name for k in actuators.kinds_of(robot) for s in k.log_signals})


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
    say = options.progress or (lambda _text: None)
    started = time.monotonic()
    robot = model.description
    names = [j.name for j in robot.joints]
    reg = Regressor(model.kinematics, np.array(robot.gravity, dtype=float), names)
    logs = [read_log(p, names, [*state_signals(robot), "P"]) for p in log_paths]  # P: checked below
    for log in logs:
        check_state_columns(log, robot)
    say(f"read {len(logs)} log(s); fitting the equation error")
    data = [prepare(log, robot, reg, options.cutoff, options.base_frequency) for log in logs]
    pi0 = prior_vector(robot)
    result = fit(robot, reg, data, pi0, set(options.groups), set(options.known), random_stack(reg, robot), options.cutoff,
                 progress=options.progress)
    rows = np.zeros((0, result.free.size))
    beta = np.zeros(0)
    if result.base is not None:
        ok = np.array([e.identifiable for e in result.estimates[: result.base.rank]])
        rows = result.base.matrix(result.free.size)[ok]
        beta = result.beta[ok]
    pi = project(pi0, result.free, rows, beta, len(names))
    out = Identified(model, reg, result, pi0, pi, options, data=data)
    say(f"equation-error fit done ({time.monotonic() - started:.1f} s)")
    if options.output_error and only_q_and_u(logs, data, robot):
        say(f"output-error refinement (at most {options.output_error_budget:g} s; --no-output-error skips it)")
        out.output_error = refine(out, logs, options.cutoff, options.output_error_budget, options.progress)
        say(f"output-error refinement: {out.output_error.kept} estimate kept ({out.output_error.reason}; "
            f"{time.monotonic() - started:.1f} s)")
    if options.known:
        out.notes += propagate_known(out, data, options)
    if options.processing_bias:
        say("refitting at other filter cut-offs (the processing's bias)")
        out.notes += propagate_processing(out, logs, options)
    reproject(out)
    if validate is not None:
        log = read_log(validate, names, state_signals(robot))
        out.validation = validation_error(out, prepare(log, robot, reg, options.cutoff, options.base_frequency))
    return out


def reproject(ident: Identified) -> None:
    """ident.pi from the base parameters still identifiable after the intervals were widened (in place):
    one that became unidentifiable no longer moves the per-body values."""
    fit = ident.fit
    if fit.base is None:
        return
    rows = fit.base.matrix(fit.free.size)
    ok = np.array([e.identifiable for e in fit.estimates[: fit.base.rank]], dtype=bool)
    beta = rows @ ident.pi[fit.free]
    ident.pi = project(ident.pi0, fit.free, rows[ok], beta[ok], len(ident.model.description.joints))


def check_state_columns(log, robot) -> None:
    """A column of an actuator state the joint's kind does not have (P[j] of a pneumatic joint) is
    an error saying what that kind takes: silently ignoring it would identify from less than logged."""
    kinds = actuators.kinds_of(robot)
    states = ({k.state.name for k in kinds if k.state is not None} | {"P"}) - {"tau"}  # tau: any joint's torque
    for kind, joint in zip(kinds, robot.joints):
        own = kind.state.name if kind.state is not None else None
        present = {st.name for st in kind.log_signals if f"{st.name}[{joint.name}]" in log.columns}
        problem = kind.ident_columns_problem(joint, present)
        if problem:
            raise IdentificationError(f"{log.path}: joint {joint.name!r}: {problem}")
        for name in sorted(states - {own} - {st.name for st in kind.log_signals}):
            if f"{name}[{joint.name}]" in log.columns:
                takes = (f"its {kind.name} actuator's state is {own}[{joint.name}]"
                         + (f" (the actuator torque), or its chamber pressures P_p[{joint.name}] and "
                            f"P_n[{joint.name}] with actuator.displacement D (tau = D (P_p - P_n))"
                            if kind.log_states else "")) if own else \
                    f"its {kind.name} actuator has no state: tau[{joint.name}] or u[{joint.name}] give the torque"
                raise IdentificationError(f"{log.path}: column {name}[{joint.name}]: joint {joint.name!r} has no "
                                          f"{name}; {takes}")


def known_width(robot, name: str, options: Options) -> tuple[np.ndarray, str]:
    """The relative error u (n,) assumed for what --known NAME holds, and where it comes from: the
    option's own (--known NAME=U), else the file's uncertainty.NAME, else DEFAULT_KNOWN_UNCERTAINTY."""
    from ..analysis.uncertainty import half_widths

    n = len(robot.joints)
    given = dict(options.known_uncertainty)
    if name in given:
        return np.full(n, float(given[name])), f"--known {name}={100 * given[name]:g}%"
    declared = half_widths(robot).get(name)
    if declared is not None and np.any(declared > 0):
        return np.asarray(declared, dtype=float), f"the file's uncertainty.{name}"
    return np.full(n, DEFAULT_KNOWN_UNCERTAINTY), (f"the default for a value without a declared uncertainty "
                                                   f"(neither --known {name}=U nor uncertainty.{name})")


def propagate_known(ident: Identified, data: list[Prepared], options: Options) -> list[str]:
    """Widen the estimates' sigma by the error of what --known held (ident in place); the notes.

    Each known actuator parameter is held at the file's value, itself uncertain by a relative
    half-width u per joint (known_width). The equation-error fit is repeated with the held value
    times (1 + u) and (1 - u), per joint and on all joints together, the larger change of each
    estimate taken (over ±10 % the effect is far from linear, and far from additive over the
    joints: one joint's J off leaves the joints' scales inconsistent, the fit compromises, while
    all off together scale everything). The half-width Δ added to an estimate's interval, on
    either side, is the larger of the per-joint changes summed and the all-together change,
    added to the noise's K_SIGMA sigma (bias.widen), identifiability re-evaluated. u = 0
    (--known NAME=0) holds it as exact.
    """
    robot = ident.model.description
    notes = []
    if ident.fit.problem is None:
        return notes
    before = values(ident.fit)
    rank = ident.fit.base.rank if ident.fit.base is not None else 0
    keys = [f"beta{i}" for i in range(rank)] + [e.name for e in ident.fit.estimates[rank:]]
    for name in sorted(options.known):
        u, source = known_width(robot, name, options)
        if not np.any(u > 0):
            notes.append(f"--known {name}=0: held at the file's value as exact (its error is not in the written "
                         "uncertainty)")
            continue
        moving = [k for k, joint in enumerate(robot.joints) if hasattr(joint.actuator, name) and u[k] > 0]

        def shift(which: list[int]) -> np.ndarray:
            """The larger change of every estimate with the held value x (1 ± u) on the joints `which`."""
            worst = np.zeros(len(keys))
            for sign in (1.0, -1.0):
                joints = [j.model_copy(update={"actuator": j.actuator.model_copy(
                    update={name: getattr(j.actuator, name) * (1.0 + sign * u[i])})}) if i in which else j
                    for i, j in enumerate(robot.joints)]
                moved = values(fit(robot.model_copy(update={"joints": joints}), ident.reg, data, ident.pi0,
                                   set(options.groups), set(options.known), None, options.cutoff, base=ident.fit.base))
                worst = np.maximum(worst, [abs(moved[key] - before[key]) if key in moved else 0.0 for key in keys])
            return worst

        # joint by joint, summed; and all together (one data sheet's gains: the scale of everything)
        spread = sum((shift([k]) for k in moving), np.zeros(len(keys)))
        if len(moving) > 1:
            spread = np.maximum(spread, shift(moving))
        widen(ident, spread)
        notes.append(f"--known {name}: held at the file's value, assumed within ±{fmt_fraction(u)} "
                     f"({source}); that error is propagated into every estimate's interval")
    return notes


def fmt_fraction(u: np.ndarray) -> str:
    texts = sorted({f"{100 * float(v):.3g} %" for v in u})
    return texts[0] if len(texts) == 1 else "/".join(texts)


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
