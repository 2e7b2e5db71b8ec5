"""What to emit: a plain list of functions and layouts, computed from the model and law.

The plan never holds the robot file; everything the templates print is in here, ready-made.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .. import naming
from ..actuators import command_units
from ..control.law import Law
from ..control.observer import ObserverFunctions
from ..model.layout import ParamLayout
from ..model.robot import MODEL_FUNCTIONS, RobotModel
from .cexpr import DOUBLE, CFunction, Precision, emit_function
from .plant import PlantPlan, make_plant
from .ranges import InputRanges, input_ranges

_DOCS = {
    "M": "mass matrix M(q)",
    "C": "Coriolis matrix C(q, qd) (Christoffel symbols; Mdot - 2C is skew)",
    "G": "gravity torque G(q)",
    "Fv": "friction torque Fv(qd) = f_v qd + f_c tanh(qd/eps)",
    "Mdot": "time derivative of M along qd",
    "Cdot": "total time derivative of C along (qd, qdd)",
    "Gdot": "time derivative of G along qd",
    "Fvdot": "time derivative of Fv along qdd",
    "nle": "nonlinear effects C(q, qd) qd + G(q) + Fv(qd), by RNEA (Pinocchio's nle plus friction)",
    "tau": "inverse dynamics M(q) qdd + C(q, qd) qd + G(q) + Fv(qd), by RNEA (friction included)",
    "MCG": "M(q), C(q, qd) and G(q) at one state in one pass, equal to M, C and G (sin/cos of q, placements once)",
}


@dataclass(frozen=True)
class Signal:
    name: str
    unit: str


@dataclass(frozen=True)
class Output:
    """One output array of a model function: dense, row-major (rows, cols); `offset` its first real
    in the binding's one buffer of all outputs."""

    name: str
    rows: int
    cols: int
    offset: int

    @property
    def size(self) -> int:
        return self.rows * self.cols

    @property
    def out_cols(self) -> int:
        """The binding's array shape: (rows,) when 0, else (rows, cols)."""
        return self.cols if self.cols > 1 else 0

    @property
    def shape(self) -> str:
        """e.g. '6x6' (a vector is rows x 1)."""
        return f"{self.rows}x{self.cols}"


@dataclass(frozen=True)
class ModelFunction:
    """One emitted model function: its arguments (each (n,)) and its outputs, in the C's order."""

    quantity: str
    doc: str
    args: tuple[str, ...]
    outputs: tuple[Output, ...]
    c: CFunction

    @property
    def size(self) -> int:
        """Reals of all outputs together."""
        return sum(o.size for o in self.outputs)

    @property
    def shape_doc(self) -> str:
        """The header's shape note: '6x6' for one output, 'M 6x6, C 6x6, G 6x1' for several."""
        if len(self.outputs) == 1:
            return self.outputs[0].shape
        return ", ".join(f"{o.name} {o.shape}" for o in self.outputs)


@dataclass(frozen=True)
class EmitPlan:
    robot: str
    n: int
    ny: int
    nref: int
    relative_degree: int  # the highest of the joints' orders (the measured blocks without observer)
    joint_names: tuple[str, ...]
    sample_time: float
    switching: str
    law_state: int  # reals of controller state the law carries (super-twisting's w: n), else 0
    y: tuple[Signal, ...]
    ref: tuple[Signal, ...]
    u: tuple[Signal, ...]
    params: ParamLayout
    model: tuple[ModelFunction, ...]
    law: CFunction
    input_hash: str
    precision: Precision
    plant: PlantPlan | None = None  # the true plant for batch simulation, when the actuators have one
    observer: "ObserverPlan | None" = None  # position-only measurement (docs/equations.md §4)
    warnings: tuple[str, ...] = ()  # what the URDF load accepted although not physical (manifest)
    orders: tuple[int, ...] = ()  # each joint's surface order (n,), 3 or 2 (mixed: docs/mixed.md)
    pivot_guard: bool = False  # the law also gives pivot_ok (1,): M-hat's pivots above their floor

    @property
    def mixed(self) -> bool:
        """Whether the joints' orders differ (a fluid-power and a torque joint in one robot)."""
        return len(set(self.orders)) > 1

    @property
    def relative_degree_doc(self) -> str:
        """'3', or for mixed orders '3 (joints a, b), 2 (joints c)': for the header comment."""
        if not self.mixed:
            return str(self.relative_degree)
        parts = []
        for o in sorted(set(self.orders), reverse=True):
            names = [j for j, jo in zip(self.joint_names, self.orders) if jo == o]
            parts.append(f"{o} ({'joint' if len(names) == 1 else 'joints'} {', '.join(names)})")
        return ", ".join(parts)
    ranges: InputRanges | None = None  # the inputs' declared bounds (the EVA harness)


@dataclass(frozen=True)
class ModelPlan:
    """A model-only folder (the robot file has no controller): model functions, plant, binding."""

    robot: str
    n: int
    joint_names: tuple[str, ...]
    model: tuple[ModelFunction, ...]
    input_hash: str
    precision: Precision
    plant: PlantPlan | None
    warnings: tuple[str, ...] = ()


@dataclass(frozen=True)
class ObserverPlan:
    """The observer's part of the C: one sub-step function, looped `substeps` times per sample,
    after the model part once per sample when f4 is "sample"."""

    nx: int  # 3n: (q, qd, qdd)-hat
    substeps: int
    method: str
    h: float  # sub-step [s]
    substep: CFunction  # (xhat, y, u or held, *params) -> xhat_next
    lambda3: str  # "constant" or "formula"
    f4: str  # "sample" or "substep"
    model: CFunction | None  # f4 "sample": (xhat, u, *params) -> held[, pivot_ok]
    nheld: int  # reals of held (0 without a model part)
    jump: CFunction | None = None  # mixed orders: (xhat, u_old, u_new, *params) -> xhat (docs/mixed.md)
    kind: str = "observer"  # or "estimator": measured [q, tau], x-hat (q, qd, qdd, d)-hat (docs/estimator.md)
    pivot_guard: bool = False  # the model part also gives pivot_ok (1,): M-hat's pivots above their floor
    accel: CFunction | None = None  # the estimator: (xhat, y, *params) -> xhat_next, qdd-hat set after the sub-steps


def _observer_plan(robot: RobotModel, obs: ObserverFunctions, prec: Precision, kind: str) -> ObserverPlan:
    names = [f.name for f in obs.layout.fields]
    real = naming.symbol(robot.name, "real_t")
    held = "u" if obs.model is None else "held"
    trig = naming.symbol(robot.name, "sincos4")
    c = emit_function(obs.substep, naming.symbol(robot.name, "observer_substep"), ["xhat", "y", held, *names],
                      ["xhat_next"], prec, real=real, trig=trig, select=robot.name)
    model = None
    outs = [] if obs.model is None else [obs.model.name_out(j) for j in range(obs.model.n_out())]
    if obs.model is not None:
        model = emit_function(obs.model, naming.symbol(robot.name, "observer_model"), ["xhat", "u", *names],
                              outs, prec, real=real, trig=trig, select=robot.name)
    jump = None
    if obs.jump is not None:
        jump = emit_function(obs.jump, naming.symbol(robot.name, "observer_jump"), ["xhat", "u_old", "u_new", *names],
                             ["xhat_next"], prec, real=real, trig=trig, select=robot.name)
    accel = None
    if obs.accel is not None:
        accel = emit_function(obs.accel, naming.symbol(robot.name, "observer_accel"), ["xhat", "y", *names],
                              ["xhat_next"], prec, real=real, trig=trig, select=robot.name)
    return ObserverPlan(obs.substep.size1_in(0), obs.substeps, obs.method, obs.h, c,
                        "formula" if obs.lambda3_formula else "constant", obs.f4, model,
                        obs.nheld if model is not None else 0, jump, kind, "pivot_ok" in outs, accel)


def _signals(names: tuple[str, ...], blocks: list[tuple[str, str]]) -> tuple[Signal, ...]:
    return tuple(Signal(f"{b}[{j}]", unit) for b, unit in blocks for j in names)


def _model_function(robot: RobotModel, quantity: str, args: tuple[str, ...], prec: Precision,
                    own_file: bool = True) -> ModelFunction:
    """own_file: the function has a translation unit of its own (a controller's folder), and so its
    own sincos kernel and compare-selects, named after it: identifiers of internal linkage stay unique
    across the library (MISRA C:2012 5.9). A model-only folder's functions share their file's ones."""
    fn = robot.functions[quantity]
    syms = [fn.sx_in(i) for i in range(fn.n_in())]
    exprs = fn.call(syms)
    names = [fn.name_out(j) for j in range(fn.n_out())]
    # CasADi writes column-major; the transpose makes the C array row-major.
    dense = ca.Function(quantity, syms, [ca.densify(ca.vec(e.T)) for e in exprs])
    c = emit_function(
        dense, naming.symbol(robot.name, quantity), list(args), names, prec, static=False,
        real=naming.symbol(robot.name, "real_t"),
        trig=naming.symbol(robot.name, f"{quantity}_sincos4" if own_file else "sincos4"),
        select=naming.symbol(robot.name, quantity) if own_file else robot.name,
    )
    offsets = [sum(e.numel() for e in exprs[:j]) for j in range(len(exprs))]
    outputs = tuple(Output(nm, e.size1(), e.size2(), off) for nm, e, off in zip(names, exprs, offsets))
    return ModelFunction(quantity, _DOCS[quantity], args, outputs, c)


def make_plan(
    robot: RobotModel, law: Law, input_hash: str, prec: Precision = DOUBLE, observer: ObserverFunctions | None = None
) -> EmitPlan:
    """observer: given, the step takes the measured blocks only (q, or q and tau: NY = n or 2n) and runs
    the law on the estimate."""
    names = robot.joint_names
    rd = law.relative_degree
    ctl = robot.description.controller
    # With an observer or estimator the law's own y input is the estimate, not the measurement.
    blocks = list(ctl.measured)
    measured = len(blocks)
    units = {"q": "rad", "qd": "rad/s", "qdd": "rad/s^2", "tau": "N m"}
    ang = [("q", "rad"), ("qd", "rad/s"), ("qdd", "rad/s^2"), ("qddd", "rad/s^3")]
    u_units = command_units(robot.description)
    law_c = emit_function(
        law.function, naming.symbol(robot.name, "law"), law.in_names, law.out_names, prec,
        real=naming.symbol(robot.name, "real_t"), trig=naming.symbol(robot.name, "sincos4"), select=robot.name,
    )
    return EmitPlan(
        robot=robot.name,
        n=robot.n,
        ny=measured * robot.n,
        nref=law.nref,
        relative_degree=rd,
        joint_names=names,
        sample_time=robot.description.controller.sample_time,
        switching=robot.description.controller.switching,
        law_state=law.state,
        y=_signals(names, [(b, units[b]) for b in blocks]),
        ref=_signals(names, [(f"{b}_d", u) for b, u in ang]),
        u=tuple(Signal(f"u[{j}]", unit) for j, unit in zip(names, u_units)),
        params=law.layout,
        model=tuple(_model_function(robot, qn, args, prec) for qn, args, _ in MODEL_FUNCTIONS),
        law=law_c,
        input_hash=input_hash,
        precision=prec,
        plant=make_plant(robot, measured * robot.n),
        observer=(_observer_plan(robot, observer, prec, "estimator" if ctl.estimator is not None else "observer")
                  if observer is not None else None),
        warnings=robot.description.source.warnings if robot.description.source is not None else (),
        ranges=input_ranges([j for j in robot.description.joints if j.type != "fixed"],
                            robot.description.controller.sample_time, tuple(blocks), law.nref // robot.n,
                            observer.disturbance_bound if observer is not None else ()),
        orders=law.orders or (rd,) * robot.n,
        pivot_guard=law.pivot_guard,
    )


def make_model_plan(robot: RobotModel, input_hash: str, prec: Precision = DOUBLE) -> ModelPlan:
    """The plan of a robot file without a controller: its model functions and its plant (whose
    measurement is the full state of its relative degree)."""
    return ModelPlan(
        robot=robot.name,
        n=robot.n,
        joint_names=robot.joint_names,
        model=tuple(_model_function(robot, qn, args, prec, own_file=False) for qn, args, _ in MODEL_FUNCTIONS),
        input_hash=input_hash,
        precision=prec,
        plant=make_plant(robot, robot.plant.y.size1_out(0)),
        warnings=robot.description.source.warnings if robot.description.source is not None else (),
    )
