"""The analysis commands of the command line: check, simulate, robustness, equations.

Registered on the main group by smcgen.cli. Like the rest of the CLI, this is the only place
where errors become one-line messages and exit codes: 0 success, 1 a check or requirement
failed, 2 bad input (robot file, options) or a failure to build or run.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Callable, NoReturn

import click

from ..errors import SmcgenError

ROBOT = click.Path(dir_okay=False, path_type=Path)


def fail(message: str, code: int = 2) -> NoReturn:
    click.echo(f"error: {message}", err=True)
    sys.exit(code)


def guarded(fn: Callable[[], Any]) -> Any:
    """Run fn, turning smcgen's typed errors into one line and exit code 2."""
    try:
        return fn()
    except SmcgenError as err:
        fail(str(err))


def load_robot(path: Path):
    from ..pipeline import load

    return guarded(lambda: load(path))


def emit(text: str, out: Path | None) -> None:
    """Print text, or write it to `out` (a file) when given."""
    if out is None:
        click.echo(text)
    else:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text + "\n", encoding="utf-8")
        click.echo(f"wrote {out}", err=True)


class OneLineCommand(click.Command):
    """A command whose option errors are one line (click's default adds usage lines)."""

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        try:
            return super().parse_args(ctx, args)
        except click.UsageError as err:
            fail(f"{ctx.command_path}: {err.format_message()}")


# --------------------------------------------------------------------------- check


@click.command(cls=OneLineCommand)
@click.argument("robot_file", type=ROBOT)
@click.option("--samples", type=click.IntRange(min=1), default=1000, show_default=True,
              help="Number of sampled configurations and motion states.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Seed of the samples.")
@click.option("--motion", type=click.Choice(["limits", "reference"]), default="limits", show_default=True,
              help="States for the K bound: the joint/velocity/acceleration limits, or the scenario's reference.")
@click.option("--jerk", type=float, default=None,
              help="Bound on |q⃛_r| for the K bound with --motion limits (default: the scenario reference's).")
@click.option("--strict", is_flag=True, help="Warnings (K below its suggested bound) count as failures.")
@click.option("--json", "as_json", is_flag=True, help="Print the report as JSON.")
def check(robot_file: Path, samples: int, seed: int, motion: str, jerk: float | None, strict: bool,
          as_json: bool) -> None:
    """Numerical checks of ROBOT_FILE's model and controller over the joint range.

    Bounds alpha0..alpha5 of M, C, G, F_v; skew symmetry of Mdot - 2C; the sampled surface loop
    rho(Ts M^-1 Phi F_eff) < 2; SPR (relative degree 2); observer Hurwitz; hydraulic lever arm;
    a suggested lower bound for K from the declared uncertainty (Lemmas 5-6). Exit code 0 when
    every check passes (warnings allowed unless --strict), 1 when one fails, 2 on bad input.
    """
    import numpy as np

    from .checks import run_checks

    robot = load_robot(robot_file)
    jerk_v = None if jerk is None else np.full(robot.n, abs(jerk))
    report = guarded(lambda: run_checks(robot, samples=samples, seed=seed, jerk=jerk_v, motion=motion))
    click.echo(report.to_json() if as_json else report.to_text())
    sys.exit(report.exit_code(strict))


# --------------------------------------------------------------------------- equations


@click.command(cls=OneLineCommand)
@click.argument("robot_file", type=ROBOT)
@click.option("--format", "fmt", type=click.Choice(["markdown", "latex"]), default="markdown", show_default=True,
              help="Markdown (with $$ math blocks and a parameter table) or a LaTeX fragment.")
@click.option("--numeric", is_flag=True, help="Put the file's parameter values in instead of symbols.")
@click.option("--time-budget", type=click.FloatRange(min=0), default=30.0, show_default=True,
              help="Seconds for simplification in all; entries not done are given unsimplified (and listed).")
@click.option("--out", "out", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Write to this file instead of standard output.")
def equations(robot_file: Path, fmt: str, numeric: bool, time_budget: float, out: Path | None) -> None:
    """M(q), C(q, qd), G(q) of ROBOT_FILE in closed form (SymPy; up to 3 joints).

    Kinematics are exact rationals from the file, inertial parameters symbols (m_k, c_kz, I_kyy, g, ...)
    unless --numeric. Simplification is bounded by --time-budget.
    """
    from ..description import load_description
    from .symbolic import derive, simplified, to_latex, to_markdown

    desc = guarded(lambda: load_description(robot_file))
    raw = guarded(lambda: derive(desc, numeric=numeric))
    with click.progressbar(length=1, label=f"simplifying (at most {time_budget:g} s)", file=sys.stderr) as bar:
        eq = simplified(raw, time_budget)
        bar.update(1)
    if not eq.simplified:
        click.echo(f"note: not simplified within {time_budget:g} s: {', '.join(eq.unsimplified)} "
                   "(given as derived)", err=True)
    emit(to_latex(eq) if fmt == "latex" else to_markdown(eq), out)


COMMANDS = [check, equations]
