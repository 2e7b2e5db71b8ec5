"""The variables of the two FMUs: names, value references, causality, units, descriptions.

Everything the modelDescription.xml and the wrapper C print about a variable is decided here, from
the emit plan (the same signal and parameter layouts manifest.json lists). Names follow FMI's
structured convention, 1-based: ``y[1]`` is C's ``y[0]``; a parameter keeps its C name (``K[1]``
is ``ctl.params.K[0]``). Value reference 0 is the independent variable ``time``; the others are
numbered in the order below, block by block, so the C reaches a variable by one range test.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from .. import status
from ..emit.plan import EmitPlan, Signal
from ..model.layout import ParamField, ParamLayout

# Component names of the per-body blocks of a parameter field, by block length.
_COMPONENTS = {3: ("x", "y", "z"), 6: ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}


@dataclass(frozen=True)
class Variable:
    """One scalar FMI variable. type: "Float64" or "Int32" (FMI 2: Real, Integer)."""

    name: str
    vr: int
    type: str
    causality: str  # independent, input, output, parameter
    variability: str  # continuous, discrete, tunable, fixed
    initial: str  # "" (the standard's default), exact or calculated
    start: str  # the start value as printed ("" when none)
    unit: str
    description: str

    @property
    def fmi2_type(self) -> str:
        return {"Float64": "Real", "Int32": "Integer"}[self.type]


@dataclass(frozen=True)
class Block:
    """A run of variables that is one C array: value references [vr, vr + size) are
    `array[0 .. size)`. settable: "no" (an output), "always" (inputs, tunable parameters) or
    "init" (fixed parameters: before the end of initialisation only)."""

    name: str
    vr: int
    size: int
    array: str  # the C lvalue of the array, e.g. "m->ctl.params.K"
    type: str  # "Float64" or "Int32"
    settable: str
    computed: bool = False  # read through the model's output function (the plant's y), not the array
    scalar: bool = False  # `array` is a scalar lvalue (status, the plant's step)

    @property
    def end(self) -> int:
        return self.vr + self.size

    @property
    def lvalue(self) -> str:
        """The C of the variable whose value reference is `vr` (known to be in the block)."""
        return self.array if self.scalar else f"{self.array}[vr - {self.vr}u]"


def unit_of(unit: str) -> str:
    """The unit attribute of a variable: smcgen's "-" (dimensionless) is no unit."""
    return "" if unit in ("", "-") else unit


def signal_description(signal: Signal, what: str = "") -> str:
    """'q[hip]' -> 'q hip' (the manifest's signal name in words), with `what` in front."""
    base, _, rest = signal.name.partition("[")
    words = f"{base} {rest.rstrip(']')}" if rest else base
    return f"{what} {words}" if what else words


def element_labels(field: ParamField, joint_names: tuple[str, ...], known: dict[str, tuple[int, ...]]) -> list[str]:
    """What each entry of a parameter field is: its joint (body) and component, where known.

    The plant's layout names the joint of every block (ParamField.joints); the controller's
    nominal fields take those of the plant's field of the same name and size (`known`: name ->
    joints), and its gains, one entry per joint, the joints in order.
    """
    joints = list(field.joints or known.get(field.name, ()))
    if not joints and field.size == len(joint_names):
        joints = list(range(len(joint_names)))
    if not joints or field.size % len(joints):
        return [""] * field.size
    block = field.size // len(joints)
    comps = _COMPONENTS.get(block, tuple(str(k + 1) for k in range(block))) if block > 1 else ("",)
    return [f"{joint_names[j]} {c}".strip() for j in joints for c in comps]


def status_description() -> str:
    """The status output's description: the step's bits (smcgen/status.py), e.g. '1 SATURATED'."""
    bits = ", ".join(f"{b.value} {b.name}" for b in status.BITS if b.value)
    return f"status bits of the last step ({bits}; 0 all well)"


def _number(value: float) -> str:
    """A real as the XML prints it: Python's shortest round-trip repr (inf as INF, the xs:double way)."""
    if value != value:
        return "NaN"
    if value in (float("inf"), float("-inf")):
        return "INF" if value > 0 else "-INF"
    return repr(float(value))


class _Numbering:
    """Hands out value references and collects the variables and blocks."""

    def __init__(self) -> None:
        self.variables: list[Variable] = [
            Variable("time", 0, "Float64", "independent", "continuous", "", "", "s", "simulation time")
        ]
        self.blocks: list[Block] = []
        self.next = 1

    def block(self, name: str, array: str, type_: str, settable: str, entries: list[dict[str, str]],
              computed: bool = False) -> Block:
        """entries: per element, the Variable's causality, variability, initial, start, unit, description."""
        b = Block(name, self.next, len(entries), array, type_, settable, computed)
        for k, e in enumerate(entries):
            self.variables.append(Variable(f"{name}[{k + 1}]", self.next + k, type_, **e))
        self.blocks.append(b)
        self.next += len(entries)
        return b

    def scalar(self, name: str, array: str, type_: str, settable: str, entry: dict[str, str]) -> Block:
        """A scalar variable named without an index (status, the plant's step)."""
        b = Block(name, self.next, 1, array, type_, settable, scalar=True)
        self.variables.append(Variable(name, self.next, type_, **entry))
        self.blocks.append(b)
        self.next += 1
        return b


def _io(causality: str, variability: str, signal: Signal, what: str = "", start: str = "") -> dict[str, str]:
    # Inputs start at 0; outputs are calculated (the controller's reset command, the plant's rest state).
    initial = "" if causality == "input" else "calculated"
    return {"causality": causality, "variability": variability, "initial": initial,
            "start": start if causality == "input" else "", "unit": unit_of(signal.unit),
            "description": signal_description(signal, what)}


def _parameters(num: _Numbering, layout: ParamLayout, prefix: str, joint_names: tuple[str, ...],
                variability: str, index: bool, known: dict[str, tuple[int, ...]],
                start: Mapping[str, Sequence[float]] | None = None) -> None:
    """One block per field of a parameter layout; prefix: the C of the struct or vector, e.g.
    "m->ctl.params." (fields by name) or "m->p + " with index=True (offsets into one vector).
    start: field -> start values replacing its defaults (the plant FMU's rig friction)."""
    offsets = layout.offsets()
    for f in layout.fields:
        values = (start or {}).get(f.name, f.default)
        labels = element_labels(f, joint_names, known)
        entries = [{"causality": "parameter", "variability": variability, "initial": "exact",
                    "start": _number(v), "unit": unit_of(f.unit),
                    "description": f"{f.doc} ({label})" if label else f.doc}
                   for v, label in zip(values, labels)]
        array = f"({prefix}{offsets[f.name][0]})" if index else f"{prefix}{f.name}"
        num.block(f.name, array, "Float64", "always", entries)


@dataclass(frozen=True)
class Interface:
    """The variables of one FMU and the C blocks that hold them."""

    variables: tuple[Variable, ...]
    blocks: tuple[Block, ...]
    outputs: tuple[Variable, ...]  # in value-reference order
    feedthrough: tuple[int, ...]  # value references of the inputs the outputs depend on directly

    @property
    def units(self) -> tuple[str, ...]:
        """Every unit a variable names, sorted (the UnitDefinitions)."""
        return tuple(sorted({v.unit for v in self.variables if v.unit}))

    def index(self, vr: int) -> int:
        """FMI 2's 1-based index of a variable in ModelVariables."""
        return next(k for k, v in enumerate(self.variables) if v.vr == vr) + 1


def controller_interface(plan: EmitPlan) -> Interface:
    """Inputs y, ref; outputs u, s, status (and xhat with the observer); the params struct tunable.

    The outputs change only in doStep (no direct feedthrough), so a master may close the loop
    with a plant whose measurement depends on its input without an algebraic loop.
    """
    num = _Numbering()
    num.block("y", "m->y", "Float64", "always", [_io("input", "continuous", s, "measured", "0.0") for s in plan.y])
    num.block("ref", "m->ref", "Float64", "always", [_io("input", "continuous", s, "reference", "0.0")
                                                      for s in plan.ref])
    num.block("u", "m->ctl.u", "Float64", "no", [_io("output", "discrete", s, "command") for s in plan.u])
    surface = [Signal(f"s[{j}]", "") for j in plan.joint_names]
    num.block("s", "m->ctl.s", "Float64", "no", [_io("output", "discrete", s, "sliding variable") for s in surface])
    if plan.observer is not None:
        blocks = ("q", "qd", "qdd")
        units = {"q": "rad", "qd": "rad/s", "qdd": "rad/s^2"}
        est = [Signal(f"{b}[{j}]", units[b]) for b in blocks for j in plan.joint_names]
        num.block("xhat", "m->ctl.xhat", "Float64", "no", [_io("output", "discrete", s, "estimate") for s in est])
    num.scalar("status", "m->ctl.status", "Int32", "no", {
        "causality": "output", "variability": "discrete", "initial": "calculated", "start": "", "unit": "",
        "description": status_description()})
    # The nominal model's fields name their joints as the plant's fields of the same name and size.
    sizes = {f.name: f.size for f in plan.params.fields}
    plant = plan.plant.params.fields if plan.plant is not None else ()
    known = {f.name: f.joints for f in plant if f.joints and sizes.get(f.name) == f.size}
    _parameters(num, plan.params, "m->ctl.params.", plan.joint_names, "tunable", index=False, known=known)
    outputs = tuple(v for v in num.variables if v.causality == "output")
    return Interface(tuple(num.variables), tuple(num.blocks), outputs, ())


def plant_interface(plan: EmitPlan, feedthrough: bool, step: float,
                    start: Mapping[str, Sequence[float]] | None = None) -> Interface:
    """Input u; outputs y (the controller's measurement) and the state x; parameters p by field
    name (tunable), the initial joint positions q0 and the integrator's step (fixed).

    feedthrough: y depends on u directly (a torque joint's measured acceleration). start: start
    values of plant parameters by field name (the rig's friction), else the file's values.
    """
    pl = plan.plant
    assert pl is not None
    num = _Numbering()
    u = num.block("u", "m->u", "Float64", "always", [_io("input", "continuous", s, "command", "0.0") for s in plan.u])
    num.block("y", "m->y", "Float64", "no", [_io("output", "continuous", s, "measured") for s in plan.y],
              computed=True)
    state = [Signal(name, unit) for name, unit in pl.state]
    num.block("x", "m->x", "Float64", "no", [_io("output", "continuous", s, "state") for s in state])
    _parameters(num, pl.params, "m->p + ", plan.joint_names, "tunable", index=True, known={}, start=start)
    num.block("q0", "m->q0", "Float64", "init", [
        {"causality": "parameter", "variability": "fixed", "initial": "exact", "start": "0.0", "unit": "rad",
         "description": f"initial position, at rest ({j})"} for j in plan.joint_names])
    num.scalar("step", "m->step", "Float64", "init", {
        "causality": "parameter", "variability": "fixed", "initial": "exact", "start": _number(step), "unit": "s",
        "description": "largest step of the internal RK4 integrator"})
    outputs = tuple(v for v in num.variables if v.causality == "output")
    return Interface(tuple(num.variables), tuple(num.blocks), outputs,
                     tuple(range(u.vr, u.end)) if feedthrough else ())
