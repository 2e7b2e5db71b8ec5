"""What the templates print, computed from an EmitPlan: typed, frozen and ready-made.

Every name, size, literal and flag is decided here; the templates only lay it out. A template
sees the fields of CoreContext as its variables, plus `observer` (an ObserverContext, or None
without an observer) and `plant` (a PlantContext, or None when there is no plant).
"""

from __future__ import annotations

import math
import shlex

from dataclasses import dataclass, fields
from typing import Any, Callable

import casadi as ca
import numpy as np

from .. import naming, status
from ..model.layout import ParamLayout
from ..errors import BuildError
from ..verify import eva, fuzz, wp
from ..version import __version__
from .cexpr import DOUBLE, CFunction
from .plan import EmitPlan, ModelFunction, ModelPlan, Signal
from .select import Select

LIMIT_FIELDS = ("u_min", "u_max")  # may be infinite; every other parameter must be finite
PRECISION_DOCS = {
    "double": "IEEE double precision",
    "float": "single precision: smcgen build --precision float",
}
METHOD_DOCS = {"euler": "explicit Euler", "rk4": "classical Runge-Kutta (RK4)"}


@dataclass(frozen=True)
class Field:
    """One field of a run-time parameter vector: reals [offset, offset + size)."""

    name: str
    offset: int
    size: int
    unit: str
    doc: str
    macro: str = ""  # the C macro of its offset, where one is printed

    @property
    def end(self) -> int:
        """The last index of the field."""
        return self.offset + self.size - 1


@dataclass(frozen=True)
class StatusRow:
    """A status macro of the header: value, the gap that aligns its comment, the comment lines."""

    name: str
    value: int
    gap: str
    doc: tuple[str, ...]


@dataclass(frozen=True)
class Timing:
    """The example loop's timing: period in ns, ticks in one second, the rate in words."""

    period_ns: int
    default_ticks: int
    rate: str


@dataclass(frozen=True)
class CoreContext:
    """The controller's files: header, source, binding, build files and example loop."""

    robot: str
    NAME: str  # the macro prefix
    files: naming.Files
    module: str  # the Python extension module
    real: str  # the C real type of the controller
    real_t: str  # its typedef
    precision_doc: str
    zero: str  # 0 as a literal of the real type
    one: str  # 1 as a literal of the real type
    fmin: str  # the math functions of the real type
    fmax: str
    real_max: str  # the largest finite real, a <float.h> macro
    # real_max as an expression of the real type, for the step's comparisons: Frama-C's <float.h>
    # spells FLT_MAX as a double literal (gcc's is a float), and a float compared with it puts
    # float-to-double conversions into WP's goal that Z3 does not finish (docs/verification.md).
    real_max_typed: str
    smcgen_version: str
    casadi_version: str
    input_hash: str
    sample_time: str
    timing: Timing
    joint_list: str
    relative_degree: str  # '3', or per group of joints when the orders mix
    switching: str
    law_state: int  # super-twisting's w[N] in the ctl struct when > 0
    pivot_guard: bool  # the law gives pivot_ok (control/pivots.py): the step checks it
    n: int
    ny: int
    nref: int
    np: int
    y: tuple[Signal, ...]
    ref: tuple[Signal, ...]
    u: tuple[Signal, ...]
    params: tuple[Field, ...]
    finite_params: tuple[Field, ...]  # the parameters that must be finite (not the limits)
    defaults: tuple[str, ...]  # literals of the default parameter vector
    status: tuple[StatusRow, ...]
    model: tuple[ModelFunction, ...]
    law: str
    law_locals: int
    trig: str  # the sincos kernel the law and the observer call ("" for none): printed once
    selects: tuple[Select, ...]  # the compare-select fmin/fmax the law and the observer call: printed once
    cflags: str
    misra_suppressions: str  # the deviations' file (emit/misra.py), for `make misra`
    example: bool  # the folder has the example loop (a controller's)
    library_doc: str  # what the static library is, for the build files
    library_sources: tuple[str, ...]  # its C files: the controller's, then one per model function
    headers: tuple[str, ...]  # the headers every C file of the library may include
    checks: bool  # the folder has the fuzz target and the EVA harness (make fuzz, make verify)
    fuzz_cc: str
    fuzz_flags: str
    frama_c: str
    eva_runs: tuple[str, ...]  # frama-c's arguments, one scenario each but (c') (verify/eva.py)
    why3: str
    z3: str
    wp_prover: str  # the why3.conf entry's shortcut (verify/wp.py)
    wp_prover_entry: str  # its lines, shell-quoted words for printf; Z3's version from $(Z3) -version
    wp_run: str  # frama-c's arguments of the (c') session with WP (verify/wp.py)


@dataclass(frozen=True)
class ModelContext:
    """A model-only folder's files (no controller): header, source, binding and build files."""

    robot: str
    NAME: str
    files: naming.Files
    module: str
    real: str
    real_t: str
    precision_doc: str
    smcgen_version: str
    casadi_version: str
    input_hash: str
    joint_list: str
    n: int
    model: tuple[ModelFunction, ...]
    cflags: str
    misra_suppressions: str  # the deviations' file (emit/misra.py), for `make misra`
    example: bool
    library_doc: str
    library_sources: tuple[str, ...]  # its C file (the model functions stay in one file here)
    headers: tuple[str, ...]  # its header (the model functions are declared there)
    checks: bool  # False: the checks of docs/verification.md are of a controller
    trig: str  # the sincos kernel the model functions call ("" for none): printed once
    selects: tuple[Select, ...]  # the compare-select fmin/fmax the model functions call: printed once


@dataclass(frozen=True)
class ObserverContext:
    """The observer's share of the header, source and binding (docs/equations.md §4)."""

    nx: int
    substeps: int
    method_doc: str
    h: str  # the sub-step, as Python prints it
    substep: str  # the sub-step function's C
    substep_name: str
    substep_locals: int
    f4: str  # "sample": the model part once per sample; "substep": f4-hat in every sub-step
    model: str  # the model part's C ("" with f4 "substep")
    model_name: str
    model_locals: int
    nheld: int  # reals the model part holds over the sample
    jump: str = ""  # mixed orders: the jump of qdd-hat at a torque command's change ("" otherwise)
    kind: str = "observer"  # or "estimator" (measured [q, tau], docs/estimator.md)
    xhat_min: tuple[str, ...] = ()  # (nx,) the box the estimate is kept in (emit/ranges.estimate_bounds)
    xhat_max: tuple[str, ...] = ()
    pivot_guard: bool = False  # the model part gives pivot_ok (control/pivots.py): checked once a sample
    accel: str = ""  # the estimator: qdd-hat set at the estimate after the sub-steps ("" otherwise)
    accel_name: str = ""
    accel_locals: int = 0

    @property
    def estimate_doc(self) -> str:
        """What xhat holds, blockwise."""
        return "(q, qd, qdd, d)-hat" if self.kind == "estimator" else "(q, qd, qdd)-hat"

    @property
    def size_doc(self) -> str:
        """xhat's size in joints."""
        return "4n" if self.kind == "estimator" else "3n"


@dataclass(frozen=True)
class PlantContext:
    """The plant and batch files: sizes, parameter layout, the plant's three C functions."""

    nx: int
    ny: int
    np: int
    state: tuple[Signal, ...]
    params: tuple[Field, ...]
    defaults: tuple[str, ...]  # double literals of the default parameter vector
    measured: str
    measured_blocks: tuple[str, ...]  # the blocks of y in order, e.g. ("q", "qd", "qdd")
    doc: str
    rest_doc: str
    rhs: CFunction
    y: CFunction
    rest: CFunction
    u_min: str  # the macros of the command limits' offsets
    u_max: str
    purpose: str  # what the plant is for in this folder (the header's comment)
    trig: str  # the sincos kernel its functions call ("" for none)
    selects: tuple[Select, ...]  # the compare-select fmin/fmax its functions call


@dataclass(frozen=True)
class EvaContext:
    """The EVA harness's bounds (templates/eva.c.j2): literals of the real type, per signal entry."""

    y_lo: tuple[str, ...]  # (ny,) the declared input ranges (emit/ranges.py)
    y_hi: tuple[str, ...]
    ref_lo: tuple[str, ...]  # (nref,)
    ref_hi: tuple[str, ...]
    xhat_lo: tuple[str, ...]  # (nx,) the observer's start
    xhat_hi: tuple[str, ...]
    u_min: tuple[str, ...]  # (n,) the file's limits: the range to prove
    u_max: tuple[str, ...]
    suffix: str  # of the math functions of the real type ("" or "f")
    trig_margin: str  # an ACSL literal above the libm's sin/cos error (a few ulps)
    trig: dict  # "sin", "cos" -> the contracts' behaviours (verify/eva.trig_contracts)
    # (a): the pieces of the angles (verify/eva.splits), each a dict: index, pieces, cuts (pieces + 1,),
    # state (of the estimate c.xhat, else of y), prefix (of the C names pieceI, cutsI: "y" for y's
    # pieces beside the estimate's)
    splits: tuple
    # The estimator's loop-head merge (templates/eva.c.j2): widening hints at the faces of the
    # estimate's box, each a dict: index, lo, hi (ACSL literals of the build's values); () for no merge
    loop_hints: tuple = ()
    # with them, super-twisting's w starts anywhere in +- this (an ACSL literal; "" for no seed)
    law_state_seed: str = ""
    trig_k: int = eva.TRIG_K
    trig_reach: float = eva.TRIG_REACH
    trig_slope: float = eva.TRIG_SLOPE


@dataclass(frozen=True)
class Context:
    core: CoreContext | ModelContext
    observer: ObserverContext | None
    plant: PlantContext | None
    eva: EvaContext | None = None

    def variables(self) -> dict[str, Any]:
        """The templates' variables: the core's fields, `observer`, `plant` and `eva`."""
        out = {f.name: getattr(self.core, f.name) for f in fields(self.core)}
        return {**out, "observer": self.observer, "plant": self.plant, "eva": self.eva}


CORE_CFLAGS = "-std=c99 -O2 -ffp-contract=fast -Wall -Wextra -pedantic"  # FMAs: docs/generated-c.md


def _fields(layout: ParamLayout, macro: Callable[[str], str] | None = None) -> tuple[Field, ...]:
    """The layout's fields with their offsets (and, given `macro`, the macro of each offset)."""
    offsets = layout.offsets()
    return tuple(
        Field(f.name, offsets[f.name][0], f.size, f.unit, f.doc, macro(f.name) if macro else "") for f in layout.fields
    )


def _defaults(plan: EmitPlan) -> tuple[str, ...]:
    values = []
    for f in plan.params.fields:
        for v in f.default:
            try:
                values.append(plan.precision.literal(v))
            except BuildError as err:
                raise BuildError(f"parameter {f.name}: {err}") from None
    return tuple(values)


def _status_rows(observed: bool) -> tuple[StatusRow, ...]:
    """The header's status macros (the observer-only bits with an observer), their comments
    aligned one column after the longest."""
    bits = [b for b in status.BITS if observed or not b.observer_only]
    head = {b.name: f"_STATUS_{b.name} {b.value}" for b in bits}
    width = max(len(head[b.name]) for b in bits if b.doc) + 1
    return tuple(StatusRow(b.name, b.value, " " * (width - len(head[b.name])), b.doc) for b in bits)


def _timing(sample_time: float) -> Timing:
    hz = 1.0 / sample_time
    rate = f"{hz / 1000:g} kHz" if hz >= 1000 else f"{hz:g} Hz"
    return Timing(int(round(sample_time * 1e9)), max(1, int(round(hz))), rate)


def _trig(*functions: CFunction | None) -> str:
    """The sincos kernel some of a file's functions call, "" when none does (then not printed)."""
    return next((f.trig for f in functions if f is not None and f.trig), "")


def _core_functions(plan: EmitPlan) -> tuple[CFunction | None, ...]:
    """The functions of the controller's source file: the law and the observer's parts."""
    obs = plan.observer
    return (plan.law, *((obs.substep, obs.model, obs.jump, obs.accel) if obs is not None else ()))


def _selects(*functions: CFunction | None) -> tuple[Select, ...]:
    """The compare-selects a file's functions call, each once, in name order."""
    return tuple(sorted({s for f in functions if f is not None for s in f.selects}))


def _shared(plan: EmitPlan | ModelPlan) -> dict[str, Any]:
    """The fields a controller's and a model-only folder's contexts have alike."""
    return dict(
        robot=plan.robot,
        NAME=naming.macro_prefix(plan.robot),
        files=naming.files(plan.robot),
        module=naming.extension_module(plan.robot),
        real=plan.precision.ctype,
        real_t=naming.symbol(plan.robot, "real_t"),
        precision_doc=PRECISION_DOCS[plan.precision.ctype],
        smcgen_version=__version__,
        casadi_version=ca.__version__,
        input_hash=plan.input_hash,
        joint_list=", ".join(plan.joint_names),
        n=plan.n,
        model=plan.model,
        cflags=CORE_CFLAGS,
        misra_suppressions=naming.MISRA_SUPPRESSIONS,
    )


def core_context(plan: EmitPlan) -> CoreContext:
    names = plan.precision.names()
    params = _fields(plan.params)
    return CoreContext(
        **_shared(plan),
        zero=names["zero"],
        one=names["one"],
        fmin=names["fmin"],
        fmax=names["fmax"],
        real_max="FLT_MAX" if plan.precision.ctype == "float" else "DBL_MAX",
        real_max_typed="(float)FLT_MAX" if plan.precision.ctype == "float" else "DBL_MAX",
        sample_time=repr(plan.sample_time),
        timing=_timing(plan.sample_time),
        relative_degree=plan.relative_degree_doc,
        switching=plan.switching,
        law_state=plan.law_state,
        pivot_guard=plan.pivot_guard,
        ny=plan.ny,
        nref=plan.nref,
        np=plan.params.size,
        y=plan.y,
        ref=plan.ref,
        u=plan.u,
        params=params,
        finite_params=tuple(f for f in params if f.name not in LIMIT_FIELDS),
        defaults=_defaults(plan),
        status=_status_rows(plan.observer is not None),
        law=plan.law.text,
        law_locals=plan.law.locals,
        trig=_trig(*_core_functions(plan)),
        selects=_selects(*_core_functions(plan)),
        example=True,
        library_doc="The real-time core",
        library_sources=naming.files(plan.robot).core_sources,
        headers=(naming.files(plan.robot).header, naming.files(plan.robot).model_header),
        checks=True,
        fuzz_cc=fuzz.CC,
        fuzz_flags=" ".join(fuzz.FLAGS),
        frama_c=eva.FRAMA_C,
        # (c') is the first part of the WP session (wp_run), not run twice
        eva_runs=tuple(" ".join(eva.command(plan.robot, plan.n, s)) for s in eva.SCENARIOS if s is not wp.SCENARIO),
        why3=wp.WHY3,
        z3=wp.Z3,
        wp_prover=wp.PROVER,
        wp_prover_entry=_prover_entry(),
        wp_run=" ".join(wp.command(plan.robot, plan.n)),
    )


def _prover_entry() -> str:
    """The Makefile's printf words of why3.conf's Z3 entry: run as $(Z3), its version read from it
    when the entry is written."""
    words = " ".join(shlex.quote(line) for line in wp.prover_entry("VERSION", "$(Z3)"))
    return words.replace("VERSION", "'\"$$($(Z3) -version | cut -d ' ' -f 3)\"'")


def model_context(plan: ModelPlan) -> ModelContext:
    files = naming.files(plan.robot)
    return ModelContext(**_shared(plan), example=False, library_doc="The model", library_sources=(files.source,),
                        headers=(files.header,), checks=False, trig=_trig(*(f.c for f in plan.model)),
                        selects=_selects(*(f.c for f in plan.model)))


def observer_context(plan: EmitPlan) -> ObserverContext | None:
    obs = plan.observer
    if obs is None:
        return None
    model = obs.model
    big = "FLT_MAX" if plan.precision.ctype == "float" else "DBL_MAX"

    def box(values: tuple[float, ...], pad: float) -> tuple[str, ...]:
        """(nx,) literals; no bound (a continuous joint's angle; d-hat of an unbounded actuator): +-REAL_MAX."""
        padded = (*values, *(pad,) * (obs.nx - len(values)))
        return tuple((big if v > 0 else f"-{big}") if math.isinf(v) else plan.precision.literal(v) for v in padded)

    r = plan.ranges
    return ObserverContext(obs.nx, obs.substeps, METHOD_DOCS[obs.method], repr(obs.h), obs.substep.text,
                           obs.substep.name, obs.substep.locals, obs.f4, model.text if model else "",
                           model.name if model else "", model.locals if model else 0, obs.nheld,
                           obs.jump.text if obs.jump else "", obs.kind,
                           box(r.xhat_min, -math.inf) if r is not None else (),
                           box(r.xhat_max, math.inf) if r is not None else (), obs.pivot_guard,
                           obs.accel.text if obs.accel else "", obs.accel.name if obs.accel else "",
                           obs.accel.locals if obs.accel else 0)


def plant_context(plan: EmitPlan | ModelPlan) -> PlantContext | None:
    pl = plan.plant
    if pl is None:
        return None
    files = naming.files(plan.robot)
    if isinstance(plan, ModelPlan):
        purpose = ("The robot's model with its actuators, for a simulator of your own: this folder has no\n"
                   " * controller (the robot file has no controller section).")
    else:
        purpose = (f"Not part of the real-time controller (the static library is {files.source} alone): the\n"
                   f" * batch simulator ({files.batch_source}) integrates this model around the controller.")
    return PlantContext(
        nx=pl.nx,
        ny=pl.ny,
        np=pl.params.size,
        state=tuple(Signal(name, unit) for name, unit in pl.state),
        params=_fields(pl.params, lambda name: naming.macro(plan.robot, f"plant_{name}")),
        defaults=tuple(DOUBLE.literal(v) for v in pl.params.default_vector()),
        measured=", ".join(pl.measured),
        measured_blocks=tuple(pl.measured),
        doc=pl.doc,
        rest_doc=pl.rest_doc,
        rhs=pl.rhs,
        y=pl.y,
        rest=pl.rest,
        u_min=naming.macro(plan.robot, "plant_u_min"),
        u_max=naming.macro(plan.robot, "plant_u_max"),
        purpose=purpose,
        trig=_trig(pl.rhs, pl.y, pl.rest),
        selects=_selects(pl.rhs, pl.y, pl.rest),
    )


def _limit_literal(plan: EmitPlan, v: float) -> str:
    """A limit may be open (infinite): INFINITY then, which <math.h> defines."""
    if v in (float("inf"), float("-inf")):
        return "INFINITY" if v > 0 else "-INFINITY"
    return plan.precision.literal(v)


def eva_context(plan: EmitPlan) -> EvaContext | None:
    r = plan.ranges
    if r is None:
        return None

    def lits(values: tuple[float, ...]) -> tuple[str, ...]:
        return tuple(plan.precision.literal(v) for v in values)

    limits = {f.name: f for f in plan.params.fields}
    n = len(limits["u_min"].default)
    observed = plan.observer is not None
    # 2^-40 is 2^10 ulps of 8.0 in double, 2^-16 is 2^4 ulps of 8.0 in float
    margin = "0x1p-16" if plan.precision.ctype == "float" else "0x1p-40"
    hints = _loop_hints(plan)
    return EvaContext(
        lits(r.y_lo), lits(r.y_hi), lits(r.ref_lo), lits(r.ref_hi), lits(r.xhat_lo), lits(r.xhat_hi),
        tuple(_limit_literal(plan, v) for v in limits["u_min"].default),
        tuple(_limit_literal(plan, v) for v in limits["u_max"].default),
        plan.precision.math_suffix,
        margin,
        eva.trig_contracts(margin),
        tuple(dict(index=sp.index, pieces=sp.pieces, cuts=lits(tuple(sp.cut(k) for k in range(sp.pieces + 1))),
                   state=state, prefix=prefix)
              for state, prefix, pieces in _eva_splits(plan) for sp in pieces),
        hints,
        plan.precision.literal(eva.LAW_STATE_SEED[plan.precision.ctype]) if hints and plan.law_state else "",
    )


def _loop_hints(plan: EmitPlan) -> tuple[dict, ...]:
    """The estimator's widening hints (EvaContext.loop_hints): each finite face of its box, as the
    build's real rounds it (a float build's 1.8f, not the decimal 1.8); () for every other build."""
    obs, r = plan.observer, plan.ranges
    if obs is None or obs.kind != "estimator" or r is None:
        return ()
    as_built = (lambda v: float(np.float32(v))) if plan.precision.ctype == "float" else float
    return tuple(dict(index=i, lo=repr(as_built(lo)), hi=repr(as_built(hi)))
                 for i, (lo, hi) in enumerate(zip(r.xhat_min, r.xhat_max)) if math.isfinite(lo) and math.isfinite(hi))


def _eva_splits(plan: EmitPlan) -> tuple[tuple[bool, str, tuple[eva.Split, ...]], ...]:
    """(a)'s case splits (verify/eva.py): (of the estimate?, name prefix, pieces). The observer's
    estimate's angles; the estimator's finer, and y's too, coarser (eva.ESTIMATOR_SPLIT_WIDTH,
    eva.Y_SPLIT_WIDTH); the implicit law's y's; none otherwise."""
    r, n = plan.ranges, plan.n
    if plan.observer is None:
        return ((False, "", eva.splits(r.y_lo, r.y_hi, n)),) if plan.switching == "implicit" else ()
    if plan.observer.kind != "estimator":
        return ((True, "", eva.splits(r.xhat_min, r.xhat_max, n)),)
    return ((True, "", eva.splits(r.xhat_min, r.xhat_max, n, eva.ESTIMATOR_SPLIT_WIDTH)),
            (False, "y", eva.splits(r.y_lo, r.y_hi, n, eva.Y_SPLIT_WIDTH)))


def context(plan: EmitPlan | ModelPlan) -> Context:
    if isinstance(plan, ModelPlan):
        return Context(model_context(plan), None, plant_context(plan))
    return Context(core_context(plan), observer_context(plan), plant_context(plan), eva_context(plan))
