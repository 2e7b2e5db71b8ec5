"""Run Frama-C EVA on a generated folder's harness (<robot>_eva.c, templates/eva.c.j2) and read
its verdict: alarms by kind, the status of the harness's assertions, the proven range of u.

One run per entry point (the scenarios of docs/verification.md). The first keeps EVA's default
float checks (a NaN or an infinity is an alarm); the others take arbitrary inputs, NaN included,
and run with -warn-special-float none, so that every alarm left is undefined behaviour.
`make verify` in the folder runs the same command lines (COMMAND, spelt by command()).
"""

from __future__ import annotations

import math
import re
import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from .. import naming
from ..errors import BuildError

FRAMA_C = "frama-c"  # Debian package frama-c-base (version 25 here)


@dataclass(frozen=True)
class Scenario:
    """One entry point of the harness: its function, EVA's float checks, what it takes."""

    entry: str
    special_float: str  # -warn-special-float: "non-finite" (the default) or "none"
    doc: str
    limits_fixed: bool  # u_in_limits is asserted (the limits are the file's)


SCENARIOS: tuple[Scenario, ...] = (
    Scenario("eva_declared", "non-finite", "(a) inputs in the declared ranges, the file's parameters", True),
    Scenario("eva_inputs", "none", "(b) arbitrary inputs: any double, NaN, +-Inf", True),
    Scenario("eva_params", "none", "(c) and every parameter but the limits written arbitrarily between calls", True),
    Scenario("eva_limits", "none", "(c') the limits written arbitrarily too", False),
)
# ACSL checks in the step that WP proves (verify/wp.py, templates/source.c.j2): relations EVA's
# non-relational domains cannot show when the limits are run-time values.
WP_CHECKS = ("u_in_written_limits",)
# Small loops (the block sums, the joints) unrolled: without it EVA joins their iterations.
PRECISION = ("-eva-precision", "2")
# -eva-precision 2 unrolls loops of up to 32 iterations. The step's loops over the estimate, y and
# ref have NX, NY, NREF <= PER_JOINT n iterations; beyond 32 EVA would join their iterations, so
# that e.g. the observer's box (a write of c->xhat[i] per i) became a weak update that bounds
# nothing: HyQ's observer (NX = 36) then took over 16 min with thousands of alarms. Where
# PER_JOINT n exceeds 32 the automatic unrolling is raised to it.
AUTO_UNROLL = 32
PER_JOINT = 4


def unroll(n: int) -> tuple[str, ...]:
    """The -eva-auto-loop-unroll option for a robot of n joints, or none where EVA's default covers it."""
    return ("-eva-auto-loop-unroll", str(PER_JOINT * n)) if PER_JOINT * n > AUTO_UNROLL else ()
# EVA's sin/cos builtins bound an interval only inside [-pi/4, pi/4]; the harness's contracts
# (templates/eva.c.j2) replace them, and every other automatic builtin is named again.
_KEPT_BUILTINS = ("acos", "acosf", "asin", "asinf", "atan", "atan2", "atan2f", "atanf", "ceil", "ceilf",
                  "exp", "expf", "floor", "floorf", "fmod", "fmodf", "log", "log10", "log10f", "logf",
                  "memchr", "memcpy", "memmove", "memset", "pow", "powf", "round", "roundf", "sqrt",
                  "sqrtf", "strchr", "strlen", "trunc", "truncf")
BUILTINS = ("-eva-no-builtins-auto", "-eva-builtin", ",".join(f"{f}:Frama_C_{f}" for f in _KEPT_BUILTINS))


# The harness's sin/cos contracts (templates/eva.c.j2): Taylor bounds around c = k pi/2, |k| <= TRIG_K,
# on |x - c| <= TRIG_REACH; the behaviours overlap by 2 TRIG_REACH - pi/2.
TRIG_K = 4
TRIG_REACH = 1.3
TRIG_SLOPE = 0.011  # >= TRIG_REACH / 120: |t|^5/120 <= TRIG_SLOPE t^4 on |t| <= TRIG_REACH


@dataclass(frozen=True)
class TrigBehaviour:
    """One behaviour of the sin or cos contract: on lo <= x <= hi, lower <= result <= upper (ACSL)."""

    name: str
    lo: str
    hi: str
    lower: str
    upper: str


def trig_contracts(margin: str) -> dict[str, tuple[TrigBehaviour, ...]]:
    """The behaviours of sin and cos (ACSL text): with t = x - k pi/2, sin x and cos x are +-sin t or
    +-cos t by the quadrant k mod 4, and 1 - t^2/2 <= cos t <= 1 - t^2/2 + t^4/24,
    |sin t - t + t^3/6| <= TRIG_SLOPE t^4 on |t| <= TRIG_REACH; each bound widened by `margin`."""
    out: dict[str, list[TrigBehaviour]] = {"sin": [], "cos": []}
    for k in range(-TRIG_K, TRIG_K + 1):
        c = repr(k * math.pi / 2)
        t = f"(x - {c})" if k else "x"
        p2, p3, p4 = (f"{t}*{t}", f"{t}*{t}*{t}", f"{t}*{t}*{t}*{t}")
        sin_t = (f"({t} - {p3}/6. - {TRIG_SLOPE}*{p4})", f"({t} - {p3}/6. + {TRIG_SLOPE}*{p4})")
        cos_t = (f"(1. - {p2}/2.)", f"(1. - {p2}/2. + {p4}/24.)")
        neg = lambda b: (f"-{b[1]}", f"-{b[0]}")  # noqa: E731
        forms = {"sin": (sin_t, cos_t, neg(sin_t), neg(cos_t)), "cos": (cos_t, neg(sin_t), neg(cos_t), sin_t)}
        lo, hi = repr(k * math.pi / 2 - TRIG_REACH), repr(k * math.pi / 2 + TRIG_REACH)
        for f in out:
            lower, upper = forms[f][k % 4]
            name = f"{f}_near_{'minus_' if k < 0 else ''}{abs(k)}_half_pi"
            out[f].append(TrigBehaviour(name, lo, hi, f"{lower} - {margin}", f"{upper} + {margin}"))
    return {f: tuple(b) for f, b in out.items()}


# Scenario (a) cuts the angle ranges of the joints after the first into pieces no wider than
# SPLIT_WIDTH (rad), each a separate state of EVA (`//@ split`): the law and the observer divide
# by M(q)'s entries and pivots, whose intervals lose the correlation of their cos q_j terms over a
# whole range. M does not depend on the first joint's angle (turning the whole chain about the
# first axis changes no kinetic energy), so its range is not cut. The pieces multiply: only for
# robots of at most SPLIT_JOINTS joints, and only where the step divides by M-hat's pivots (the
# implicit law's sweep, the observer's M-hat^-1): elsewhere the pieces cost time and prove nothing
# more (the leg's super-twisting (a): 19 s whole, 445 s in pieces, 0 alarms both).
SPLIT_WIDTH = 0.4
SPLIT_JOINTS = 2
# The estimator (measured [q, tau]) evaluates M-hat(q-hat) in every sub-step, and over a sample q-hat
# moves toward the measured angle by Gamma1 T_s e: with y's angle anywhere in its range the interval
# of q-hat widens by about Gamma1 T_s times that range within one step (0.36 rad on A2's leg), enough
# for the pivot's interval to come near 0 by the last sub-step. y's angle is cut too, more coarsely.
# Those 24 x 2 pieces made the estimator's (a) slow, not imprecise: with -eva-slevel 20 the harness's
# loop kept up to 20 distinct states at its head, and each cost a whole analysis of the 48 pieces
# (not finished in 40 min). Its harness therefore keeps one state at the loop's head (slevel 0 in
# `run`, widening hints at the faces of the estimate's box: templates/eva.c.j2, context._loop_hints).
Y_SPLIT_WIDTH = 2.0
ESTIMATOR_SPLIT_WIDTH = 0.2  # the estimate's angle of the estimator, for the same reason
# Where that harness starts super-twisting's w (pneumatic_leg_rig): anywhere in +-LAW_STATE_SEED. EVA's
# widening thresholds for a real are its hints and 1, 10, 1e10, 3.40282e38 (FLT_MAX), DBL_MAX
# (measured on a loop of w += [-0.01, 0.3]); at FLT_MAX, w +- T k2 (k2 T < 3 here) rounds back to it, so
# w's widening would climb to there, one threshold per two iterations: the seed skips the climb.
# A float build starts at 1e10, the threshold below: w +- T k2 rounds back there too (a float's ulp
# at 1e10 is 1024), and at FLT_MAX the law's sum of the two joints' w terms overflowed, a
# non-finite alarm in (a) that no run from init reaches. Either seed contains w = 0, so the
# analysis covers every sequence of calls from init; the seed only decides where its fixpoint starts.
LAW_STATE_SEED = {"double": 3.4028234663852886e38, "float": 1e10}


@dataclass(frozen=True)
class Split:
    """Joint `index`'s angle range [lo, hi] in `pieces` pieces of equal width."""

    index: int
    lo: float
    hi: float
    pieces: int

    def cut(self, k: int) -> float:
        """The k-th boundary, k = 0 .. pieces (lo and hi exactly at the ends)."""
        return self.lo if k == 0 else self.hi if k == self.pieces else self.lo + (self.hi - self.lo) * k / self.pieces


def splits(lo: tuple[float, ...], hi: tuple[float, ...], n: int, width: float = SPLIT_WIDTH) -> tuple[Split, ...]:
    """The pieces, at most `width` wide, of the angles q = lo[:n] .. hi[:n] (rad) of joints 2 .. n;
    none beyond SPLIT_JOINTS joints or for an unbounded angle."""
    if n > SPLIT_JOINTS:
        return ()
    out = []
    for i in range(1, n):
        if math.isfinite(lo[i]) and math.isfinite(hi[i]) and hi[i] - lo[i] > width:
            out.append(Split(i, lo[i], hi[i], math.ceil((hi[i] - lo[i]) / width)))
    return tuple(out)


@dataclass(frozen=True)
class Range:
    """The values EVA proves u[i] can take: [lo, hi], and whether NaN is among them."""

    lo: float
    hi: float
    nan: bool


@dataclass(frozen=True)
class EvaResult:
    scenario: Scenario
    alarms: int
    kinds: dict[str, int]  # EVA's summary: kind of alarm -> count
    valid: int  # the harness's assertions (u_finite, u_in_limits) and the libc's preconditions
    unknown: int
    invalid: int
    u: tuple[Range, ...]  # (n,)
    seconds: float
    log: str


def command(robot: str, n: int, scenario: Scenario, folder: Path | None = None) -> list[str]:
    """The frama-c arguments of one scenario of a robot of n joints (without the executable): paths
    relative to the folder (the Makefile's), or absolute under `folder` (frama-c's script resolves
    relative paths against $PWD, which a subprocess's cwd does not set)."""
    files = naming.files(robot)
    at = "." if folder is None else str(folder)
    where = (lambda name: name) if folder is None else (lambda name: str(Path(folder) / name))
    return ["-eva", *PRECISION, *unroll(n), *BUILTINS, "-warn-special-float", scenario.special_float,
            "-main", scenario.entry, f"-cpp-extra-args=-I{at}", where(files.eva), where(files.source)]


def _number(text: str) -> float:
    return {"inf": math.inf, "-inf": -math.inf}.get(text, None) or float(text)


def _range(arg: str) -> Range:
    """One argument of a Frama_C_show_each line: '[-0.02 .. 0.02]', '{0}', '{-1.; 1.}', '... ∪ {NaN}'."""
    nums = [_number(t) for t in re.findall(r"-?inf|-?\d+(?:\.\d*)?(?:e[+-]?\d+)?", arg)]
    if "--" in arg:  # EVA's top value
        return Range(-math.inf, math.inf, True)
    return Range(min(nums) if nums else math.nan, max(nums) if nums else math.nan, "NaN" in arg)


def _u_ranges(log: str, n: int) -> tuple[Range, ...]:
    """The union of every Frama_C_show_each_u the analysis printed."""
    out: list[Range] | None = None
    for m in re.finditer(r"Frama_C_show_each_u:\s*(.*?)\n(?=\[|\S)", log + "\n[", re.S):
        args = [a.strip() for a in re.split(r",\s*(?![^\[]*\])", " ".join(m.group(1).split()))]
        ranges = [_range(a) for a in args[:n]]
        out = ranges if out is None else [Range(min(a.lo, b.lo), max(a.hi, b.hi), a.nan or b.nan)
                                           for a, b in zip(out, ranges)]
    return tuple(out or ())


def alarms_of(log: str) -> int:
    """The number of alarms in EVA's summary of `log`."""
    m = re.search(r"(\d+) alarms? generated by the analysis", log)
    return int(m.group(1)) if m else 0


def run(folder: Path, robot: str, n: int, scenario: Scenario, frama_c: str = FRAMA_C,
        timeout: float = 1800) -> EvaResult:
    """Analyse one scenario of `folder`; raises BuildError when frama-c is missing or fails."""
    exe = shutil.which(frama_c)
    if exe is None:
        raise BuildError(f"{frama_c}: not installed (Debian package frama-c-base)")
    start = time.monotonic()
    proc = subprocess.run([exe, *command(robot, n, scenario, Path(folder).resolve())], cwd=folder, capture_output=True, text=True,
                          timeout=timeout)
    log = proc.stdout + proc.stderr
    if proc.returncode != 0 or "====== ANALYSIS SUMMARY ======" not in log:
        raise BuildError(f"{folder / naming.files(robot).eva}: frama-c failed ({scenario.entry}): {log[-1500:]}")
    return result_of(log, scenario, n, time.monotonic() - start)


def result_of(log: str, scenario: Scenario, n: int, seconds: float) -> EvaResult:
    """EVA's verdict on `scenario` read from a frama-c log: of run(), or of a session that ran it
    first and then other plug-ins (verify/wp.py: its EVA part is this scenario's run). Raises
    BuildError when the log has no EVA summary (the analysis did not finish)."""
    if "====== ANALYSIS SUMMARY ======" not in log:
        raise BuildError(f"frama-c: EVA ({scenario.entry}) did not finish: {log[-1500:]}")
    m = re.search(r"(\d+) alarms? generated by the analysis", log)
    alarms = int(m.group(1)) if m else 0
    kinds: dict[str, int] = {}
    if m:
        for k in re.finditer(r"^\s+(\d+) ([a-z][^\n]*)$", log[m.end():].split("----")[0], re.M):
            kinds[k.group(2).strip()] = int(k.group(1))
    statuses = [tuple(int(x) for x in s) for s in
                re.findall(r"^\s+\w+\s+(\d+) valid\s+(\d+) unknown\s+(\d+) invalid", log, re.M)]
    valid, unknown, invalid = (sum(s[i] for s in statuses) for i in range(3))
    # The step's relational check is WP's to prove (verify/wp.py); EVA leaving it unknown is not an
    # open property of this scenario (an invalid status would still count).
    unknown -= len(re.findall(rf"check '(?:{'|'.join(WP_CHECKS)})' got status unknown", log))
    return EvaResult(scenario, alarms, kinds, valid, unknown, invalid, _u_ranges(log, n), seconds, log)
