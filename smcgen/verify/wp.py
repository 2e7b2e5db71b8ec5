"""Frama-C WP on the step's clip (the relation of scenario (c'), docs/verification.md), composed with
EVA in one Frama-C session.

EVA's domains are non-relational: with the limits written arbitrarily between steps (scenario
(c'), `eva_limits`) it proves u finite but cannot relate u[i] to u_min[i] and u_max[i], which are
themselves run-time values. The step carries that relation as an ACSL `check` (templates/source.c.j2,
a comment to the compiler), after each joint's command is written:

    check u_in_written_limits: limits_valid(u_min[i], u_max[i])
        ==> u_min[i] <= u[i] <= u_max[i]         (IEEE comparisons, \\le_double)

where limits_valid is params_check's rule for one joint (the command the step clips is made finite
first, so the relation needs no premise on it). WP proves it from the step's code in the IEEE float model (its
default `+float` model: Why3's ieee_float theory, NaN and infinities included; not reals), with
Z3 (Debian `z3`; Debian's CVC4 is built without floating point and Alt-Ergo is not packaged).
Float builds too: their goal stays in float32 because the step compares with (float)FLT_MAX
(Frama-C's <float.h> spells FLT_MAX as a double; docs/verification.md, "Float builds").
It is a `check`, not an `assert`, so EVA does not take it as a hypothesis. WP's proof assumes the
step's one precondition, that u is separate from the controller struct; EVA, run first in the
same session on the harness's `eva_limits` entry point, checks that precondition at every call.
The report (`-report-csv`) gives each property's consolidated status: "Valid" only when WP proved
it and every hypothesis it rests on is valid.
"""

from __future__ import annotations

import csv
import os
import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from .. import naming
from ..errors import BuildError
from . import eva

WHY3 = "why3"
Z3 = "z3"  # Debian package z3 (4.8.12 here), found on PATH
# WP's prover: Z3 through why3, as why3 config detect sets it up but with Z3's automatic
# configuration off. With it on, Z3's time on the same goal varied tenfold with irrelevant integer
# constants of the goal (the base addresses WP numbers globals with): the leg's goal took 10 s of
# CPU as parsed from the source alone and over 98 s (then timed out) with the harness parsed
# beside it, and the session was "Failed" under load. Off: 6-10 s, 65 MB, whatever the seed or the
# constants. Only Z3's search heuristics change; an unsat answer is as sound either way.
PROVER = "z3-smcgen"  # the shortcut of the why3.conf entry below
Z3_OPTIONS = "sat.random_seed=42 nlsat.randomize=false smt.random_seed=42 auto_config=false"
Z3_DRIVER = "z3_471"  # Why3 1.5's driver of Z3 >= 4.7.1
CHECK = eva.WP_CHECKS[0]  # the ACSL check's name in templates/source.c.j2
# What WP proves: the check, and the clip loop's invariant and assigns clause it is proven with
# (a check's status is Valid only when those it used are).
PROPS = f"{CHECK},@invariant,@assigns"
SCENARIO = next(s for s in eva.SCENARIOS if s.entry == "eva_limits")
TIMEOUT = 600  # seconds per goal, a ceiling: with the loop's frame every shipped goal takes Z3 2.5-6.2 s
REPORT = "wp_report.csv"  # under the folder's build/


@dataclass(frozen=True)
class WpResult:
    """The check's status: WP's own verdict, the consolidated one, and EVA's alarms of the same run."""

    wp: str  # WP's goal: "Valid", "Unknown", "Timeout", "Failed", ... (its log line)
    status: str  # the report's consolidated status of the check, e.g. "Valid"
    alarms: int  # EVA's alarms in eva_limits, the same session
    precondition: str  # consolidated status of the step's precondition at the harness's call
    seconds: float
    log: str

    @property
    def proven(self) -> bool:
        return self.status == "Valid" and self.precondition == "Valid" and self.alarms == 0


def missing() -> str | None:
    """The first tool the proof needs that is not installed, or None."""
    for exe, package in ((eva.FRAMA_C, "frama-c-base"), (WHY3, "why3"), (Z3, "z3")):
        if shutil.which(exe) is None:
            return f"{exe} (Debian package {package})"
    return None


def prover_entry(version: str, exe: str = Z3) -> tuple[str, ...]:
    """The lines of why3.conf's entry of PROVER (Z3 `version`, run as `exe`), appended after why3
    config detect's."""
    command = f"{exe} -smt2 -T:%t {Z3_OPTIONS} -st %f"
    steps = f"{exe} -smt2 {Z3_OPTIONS} -st rlimit=%S %f"
    return ("", "[prover]", 'alternative = "smcgen"', f'command = "{command}"', f'command_steps = "{steps}"',
            f'driver = "{Z3_DRIVER}"', "in_place = false", "interactive = false", 'name = "Z3"',
            f'shortcut = "{PROVER}"', f'version = "{version}"')


def z3_version() -> str:
    """Z3's version, as `z3 -version` prints it ("Z3 version 4.8.12 - 64 bit"): the entry's label."""
    out = subprocess.run([Z3, "-version"], capture_output=True, text=True).stdout.split()
    return out[2] if len(out) > 2 else "unknown"


def why3_config(build: Path) -> Path:
    """A why3 configuration of the provers installed here and of PROVER, written once under `build`:
    why3 reads ~/.why3.conf otherwise, which may not exist or list Z3."""
    conf = build / "why3.conf"
    if not conf.exists() or f'shortcut = "{PROVER}"' not in conf.read_text(encoding="utf-8"):
        build.mkdir(parents=True, exist_ok=True)
        conf.unlink(missing_ok=True)
        proc = subprocess.run([WHY3, "-C", str(conf), "config", "detect"], capture_output=True, text=True)
        if proc.returncode != 0 or not conf.exists():
            raise BuildError(f"{conf}: why3 config detect failed: {(proc.stdout + proc.stderr)[-500:]}")
        with conf.open("a", encoding="utf-8") as f:
            f.write("\n".join(prover_entry(z3_version())) + "\n")
    return conf


def command(robot: str, n: int, folder: Path | None = None, report: str = f"build/{REPORT}",
            goal_timeout: int = TIMEOUT) -> list[str]:
    """frama-c's arguments (without the executable): EVA on eva_limits, then WP on the step's check,
    then the consolidated report. Paths as in eva.command."""
    step = naming.symbol(robot, "step")
    return [*eva.command(robot, n, SCENARIO, folder), "-then", "-wp", "-wp-fct", step, "-wp-prop", PROPS,
            "-wp-prover", PROVER, "-wp-timeout", str(goal_timeout), "-wp-par", "1", "-then", "-report-csv", report]


def _statuses(report: Path, robot: str) -> tuple[str, str]:
    """The check's consolidated status and that of the step's precondition at the harness's call
    (the worst over its rows), from the CSV report."""
    check, pre = "absent", "absent"
    step = naming.symbol(robot, "step")
    with report.open(encoding="utf-8") as f:
        for row in csv.DictReader(f, delimiter="\t"):
            kind = row.get("property kind", "")
            if row.get("function") == step and kind == "user check":
                check = row["status"]
            elif kind == f"precondition of {step}" and pre in ("absent", "Valid"):
                pre = row["status"]
    return check, pre


def run(folder: Path, robot: str, n: int, timeout: float = 3600, goal_timeout: int = TIMEOUT) -> WpResult:
    """Run EVA (c') and WP on `folder` in one session; raises BuildError when a tool is missing or
    frama-c fails."""
    if (what := missing()) is not None:
        raise BuildError(f"{what}: not installed")
    folder = Path(folder).resolve()
    build = folder / "build"
    env = {**os.environ, "WHY3CONFIG": str(why3_config(build))}
    report = build / REPORT
    report.unlink(missing_ok=True)
    start = time.monotonic()
    args = command(robot, n, folder, str(report), goal_timeout)
    proc = subprocess.run([shutil.which(eva.FRAMA_C) or eva.FRAMA_C, *args], cwd=folder, capture_output=True, text=True,
                          timeout=timeout, env=env)
    log = proc.stdout + proc.stderr
    if proc.returncode != 0 or not report.exists():
        raise BuildError(f"{folder / naming.files(robot).source}: frama-c -wp failed: {log[-1500:]}")
    alarms = eva.alarms_of(log)
    wp = "absent"
    for line in log.splitlines():
        if line.startswith("[wp] [") and f"check_{CHECK}" in line:
            wp = line.split(" : ", 1)[1].split(" ")[0] if " : " in line else line
    check, pre = _statuses(report, robot)
    return WpResult(wp, check, alarms, pre, time.monotonic() - start, log)
