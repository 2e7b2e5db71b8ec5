"""Straight-line C from a CasADi SX function.

CasADi's own code generator emits a runtime (checkout, sparsity tables, unused
parameters) that does not meet the project's warning flags; an SX function is just a list
of scalar instructions, so this module prints them as one static C function with scalar
locals: no work arrays, no globals, deterministic text.
"""

from __future__ import annotations

import re

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import BuildError
from .select import COMPARE, Select, helper

_BINARY = {
    ca.OP_ADD: "({a} + {b})",
    ca.OP_SUB: "({a} - {b})",
    ca.OP_MUL: "({a} * {b})",
    ca.OP_DIV: "({a} / {b})",
    ca.OP_POW: "{pow}({a}, {b})",
    ca.OP_CONSTPOW: "{pow}({a}, {b})",
    ca.OP_FMIN: "{fmin}({a}, {b})",
    ca.OP_FMAX: "{fmax}({a}, {b})",
    ca.OP_ATAN2: "{atan2}({a}, {b})",
    ca.OP_HYPOT: "{hypot}({a}, {b})",
    ca.OP_COPYSIGN: "{copysign}({a}, {b})",
    ca.OP_FMOD: "{fmod}({a}, {b})",
    ca.OP_LT: "(({a} < {b}) ? {one} : {zero})",
    ca.OP_LE: "(({a} <= {b}) ? {one} : {zero})",
    ca.OP_EQ: "(({a} == {b}) ? {one} : {zero})",
    ca.OP_NE: "(({a} != {b}) ? {one} : {zero})",
    ca.OP_AND: "((({a} != {zero}) && ({b} != {zero})) ? {one} : {zero})",
    ca.OP_OR: "((({a} != {zero}) || ({b} != {zero})) ? {one} : {zero})",
    ca.OP_IF_ELSE_ZERO: "(({a} != {zero}) ? {b} : {zero})",
}
_SELECT_OPS = {ca.OP_FMIN: "fmin", ca.OP_FMAX: "fmax"}
_UNARY = {
    ca.OP_ASSIGN: "{a}",
    ca.OP_NEG: "(-{a})",
    ca.OP_SQ: "({a} * {a})",
    ca.OP_TWICE: "({a} + {a})",
    ca.OP_INV: "({one} / {a})",
    ca.OP_FABS: "{fabs}({a})",
    # sign(0) = 0 and sign(NaN) = NaN, as CasADi defines it.
    ca.OP_SIGN: "(({a} > {zero}) ? {one} : (({a} < {zero}) ? -{one} : {a}))",
    ca.OP_NOT: "(({a} == {zero}) ? {one} : {zero})",
}
_MATH = ("sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "sqrt", "exp", "log",
         "floor", "ceil", "erf", "expm1", "log1p", "asinh", "acosh", "atanh")
for _name in _MATH:
    _UNARY[getattr(ca, "OP_" + _name.upper())] = "{%s}({a})" % _name


@dataclass(frozen=True)
class Precision:
    """How reals are spelled in C: the type, literal suffix and math-function suffix."""

    ctype: str = "double"
    literal_suffix: str = ""
    math_suffix: str = ""
    # sin and cos of the inputs by the emitted kernel (templates/trig.j2), double only; float
    # builds keep libm's sinf and cosf.
    trig_kernel: bool = False

    def names(self) -> dict[str, str]:
        fns = _MATH + ("pow", "fmin", "fmax", "atan2", "hypot", "copysign", "fmod", "fabs")
        out = {f: f + self.math_suffix for f in fns}
        out["one"], out["zero"] = self.literal(1.0), self.literal(0.0)
        return out

    def literal(self, value: float) -> str:
        text = repr(float(value))
        if text in ("inf", "-inf", "nan"):
            raise BuildError(f"non-finite constant {text} in a generated expression")
        if self.ctype == "float":
            if abs(float(value)) > FLT_MAX:
                raise BuildError(f"constant {text} is outside the range of float")
            # The shortest text that reads back as the float nearest to the value (what a
            # cast would give), e.g. 1.95f rather than 1.9500000000000002f.
            text = str(np.float32(value))
        if "e" not in text and "." not in text:
            text += ".0"
        return text + self.literal_suffix


FLT_MAX = 3.4028234663852886e38

DOUBLE = Precision(trig_kernel=True)
FLOAT = Precision("float", "f", "f")
# Build option name -> how reals are spelled (smcgen build --precision).
PRECISIONS: dict[str, Precision] = {"double": DOUBLE, "float": FLOAT}


@dataclass(frozen=True)
class CFunction:
    """A C function printed from an SX function: its text and its size."""

    name: str
    text: str
    operations: int  # arithmetic instructions, inputs/outputs/constants excluded
    locals: int = 0  # scalar temporaries (w0, w1, ...) on the stack: the function's whole work space
    trig: str = ""  # the sincos kernel it calls (a static function of its file), "" for none
    selects: tuple[Select, ...] = ()  # the compare-select fmin/fmax it calls (static functions of its file)

    @property
    def prototype(self) -> str:
        """The function's head line, e.g. `void leg_M(const double q[], double M[])`."""
        return self.text.split("\n", 1)[0]


_SLOT = re.compile(r"^  w(\d+) = ")
_TRIG = (ca.OP_SIN, ca.OP_COS)
TRIG_LANES = 4  # the kernel's block: angles are padded to a multiple of it
# Fewer distinct angles stay libm's: one or two sincos calls cost less than the kernel's block, whose
# dependency chain (about 80 cycles) heads the function (measured: the 2-joint legs' steps 3-30 %
# slower with it, the UR5's functions of 3 to 5 angles 7-30 % faster; docs/generated-c.md).
TRIG_MIN_ANGLES = 3
# The kernel's arrays (locals of the function); no input or output may be named so.
TRIG_ARRAYS = ("trig_x", "trig_s", "trig_c")


def _angle(op: int, a: str | None, b: str | None, ca_: str | None, cb: str | None) -> str | None:
    """The C text of an input angle: `in[k]` plus or minus a constant, None for anything else.

    a, b: the input texts held by the operands' slots (None: not an input); ca_, cb: their
    constants' literals (None: not a constant).
    """
    if op == ca.OP_ADD and a and cb:
        return f"({a} + {cb})"
    if op == ca.OP_ADD and b and ca_:
        return f"({b} + {ca_})"
    if op == ca.OP_SUB and a and cb:
        return f"({a} - {cb})"
    return None


def _trig_angles(fn: ca.Function, in_names: list[str], prec: Precision) -> dict[int, str]:
    """Instruction k of each sin or cos whose argument is an input angle -> that angle's C text.

    A slot's content is followed through the instructions (CasADi reuses slots), so an angle
    is recognised exactly when the argument still holds `in[k]` or `in[k] +- constant`.
    """
    inputs: dict[int, str] = {}  # slot -> the input entry it holds
    consts: dict[int, str] = {}  # slot -> the constant's literal
    angles: dict[int, str] = {}  # slot -> the input angle it holds
    out: dict[int, str] = {}
    for k in range(fn.n_instructions()):
        op = fn.instruction_id(k)
        if op == ca.OP_OUTPUT:
            continue
        (o,) = fn.instruction_output(k)
        args = fn.instruction_input(k)
        if op in _TRIG and args[0] in angles:
            out[k] = angles[args[0]]
        angle = None  # what slot o holds after instruction k (read before o is overwritten)
        if op == ca.OP_INPUT:
            angle = f"{in_names[args[0]]}[{args[1]}]"
        elif op in (ca.OP_ADD, ca.OP_SUB):
            a, b = args
            angle = _angle(op, inputs.get(a), inputs.get(b), consts.get(a), consts.get(b))
        for table in (inputs, consts, angles):
            table.pop(o, None)
        if op == ca.OP_INPUT:
            inputs[o] = angle
        elif op == ca.OP_CONST:
            consts[o] = prec.literal(fn.instruction_constant(k))
        if angle is not None:
            angles[o] = angle
    return out


def _dead(fn: ca.Function, replaced: set[int]) -> set[int]:
    """Instructions whose result is never read once the `replaced` ones (sin and cos taken from
    the kernel) read nothing: the angle inputs and sums only they used. CasADi's own code has
    none, so this is empty when nothing is replaced."""
    if not replaced:
        return set()
    live: set[int] = set()
    dead: set[int] = set()
    for k in reversed(range(fn.n_instructions())):
        op = fn.instruction_id(k)
        if op == ca.OP_OUTPUT:
            live.add(fn.instruction_input(k)[0])
            continue
        (o,) = fn.instruction_output(k)
        if o not in live:
            dead.add(k)
            continue
        live.discard(o)
        if k not in replaced and op not in (ca.OP_INPUT, ca.OP_CONST):
            n_args = 2 if op in _BINARY else 1
            live.update(fn.instruction_input(k)[:n_args])
    return dead


def _trig_head(angles: list[str], real: str, kernel: str, zero: str) -> list[str]:
    """The lines that fill the angle array (padded to whole blocks of TRIG_LANES) and call the kernel."""
    size = -(-len(angles) // TRIG_LANES) * TRIG_LANES
    x, s, c = TRIG_ARRAYS
    lines = [f"  {real} {a}[{size}];" for a in (x, s, c)]  # one declaration a line (MISRA C:2012 12.3)
    lines += [f"  {x}[{j}] = {a};" for j, a in enumerate(angles)]
    lines += [f"  {x}[{j}] = {zero};" for j in range(len(angles), size)]
    return [*lines, f"  {kernel}({x}, {s}, {c}, {size});"]


def emit_function(
    fn: ca.Function, c_name: str, in_names: list[str], out_names: list[str], prec: Precision = DOUBLE,
    static: bool = True, real: str | None = None, trig: str = "", select: str = "",
) -> CFunction:
    """One C function `void c_name(const real in0[], ..., real out0[], ...)`.

    Inputs and outputs are dense; output j is written in CasADi's column-major order, so a
    caller wanting row-major passes the transpose. Every output entry is written.
    `real` spells the scalar type (e.g. a typedef of prec.ctype); default prec.ctype.
    `trig`: with prec.trig_kernel, the name of the sincos kernel (templates/trig.j2, printed
    beside the function by its template): the sin and cos of every input angle are then taken
    once, at the top, by one call of the kernel (when there are TRIG_MIN_ANGLES or more); other sin
    and cos stay libm's.
    `select`: the owner of the function's file (naming.select): CasADi's fmin and fmax then call
    that file's compare-select forms (emit/select.py, printed beside the function by its template),
    which the compiler inlines; "" keeps libm's fmin and fmax.
    """
    assert fn.is_a("SXFunction"), "emit_function needs an SX function"
    assert all(fn.sparsity_out(j).is_dense() for j in range(fn.n_out())), f"{fn.name()}: densify the outputs first"
    names = prec.names()
    selects = {op: helper(select, op) for op in COMPARE} if select else {}
    names.update({op: h.name for op, h in selects.items()})
    used_selects: set[Select] = set()
    real = real or prec.ctype
    body: list[str] = []
    used_inputs: set[int] = set()
    ops = 0
    trig_of = _trig_angles(fn, in_names, prec) if trig and prec.trig_kernel else {}
    angles = sorted(set(trig_of.values()), key=list(trig_of.values()).index)  # first use first
    if len(angles) < TRIG_MIN_ANGLES:
        trig_of, angles = {}, []
    if angles:
        assert not set(TRIG_ARRAYS) & {*in_names, *out_names}, f"{c_name}: an argument is named like a trig array"
    dead = _dead(fn, set(trig_of))
    for k in range(fn.n_instructions()):
        op = fn.instruction_id(k)
        if op == ca.OP_INPUT:
            used_inputs.add(fn.instruction_input(k)[0])  # (an angle's input is read by the kernel's array)
        if k in dead:
            continue
        if k in trig_of:
            (o,) = fn.instruction_output(k)
            body.append(f"  w{o} = {TRIG_ARRAYS[1 if op == ca.OP_SIN else 2]}[{angles.index(trig_of[k])}];")
            ops += 1
            continue
        if op == ca.OP_OUTPUT:
            (w,) = fn.instruction_input(k)
            j, nz = fn.instruction_output(k)
            body.append(f"  {out_names[j]}[{nz}] = w{w};")
            continue
        (o,) = fn.instruction_output(k)
        if op == ca.OP_INPUT:
            i, nz = fn.instruction_input(k)
            rhs = f"{in_names[i]}[{nz}]"
        elif op == ca.OP_CONST:
            rhs = prec.literal(fn.instruction_constant(k))
        elif op in _BINARY:
            a, b = fn.instruction_input(k)
            rhs = _BINARY[op].format(a=f"w{a}", b=f"w{b}", **names)
            ops += 1
            if op in _SELECT_OPS and selects:
                used_selects.add(selects[_SELECT_OPS[op]])
        elif op in _UNARY:
            (a,) = fn.instruction_input(k)[:1]
            rhs = _UNARY[op].format(a=f"w{a}", **names)
            ops += 1
        else:
            raise BuildError(f"CasADi operation {op} in {fn.name()} has no C form here")
        body.append(f"  w{o} = {rhs};")
    # Declare exactly the slots written, so no local is unused.
    # (An argument may start with w too, e.g. super-twisting's w_next: match the slots exactly.)
    written = sorted({int(m.group(1)) for m in (_SLOT.match(line) for line in body) if m})
    decl = [f"  {real} w{w};" for w in written]  # one a line: no comma operator (MISRA C:2012 12.3)
    unused = [f"  (void){in_names[i]};" for i in range(fn.n_in()) if i not in used_inputs]
    decl += _trig_head(angles, real, trig, names["zero"]) if angles else []
    params = [f"const {real} {in_names[i]}[]" for i in range(fn.n_in())]
    params += [f"{real} {out_names[j]}[]" for j in range(fn.n_out())]
    head = f"{'static ' if static else ''}void {c_name}({', '.join(params)})"
    text = "\n".join([head, "{", *decl, *unused, *body, "}"]) + "\n"
    return CFunction(c_name, text, ops, len(written), trig if angles else "", tuple(sorted(used_selects)))
