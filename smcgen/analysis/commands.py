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
    """The robot of a file that has a controller (the analyses all run one)."""
    from ..pipeline import load

    robot = guarded(lambda: load(path))
    if robot.model_only:
        fail(f"{path}: controller: the file has no controller section (model only); this command runs "
             "the controller, add one (docs/robot-format.md#controller)")
    return robot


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

    from .check import run_checks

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
    from .equations import derive, simplified, to_latex, to_markdown

    desc = guarded(lambda: load_description(robot_file))
    raw = guarded(lambda: derive(desc, numeric=numeric))
    with click.progressbar(length=1, label=f"simplifying (at most {time_budget:g} s)", file=sys.stderr) as bar:
        eq = simplified(raw, time_budget)
        bar.update(1)
    if not eq.simplified:
        click.echo(f"note: not simplified within {time_budget:g} s: {', '.join(eq.unsimplified)} "
                   "(given as derived)", err=True)
    emit(to_latex(eq) if fmt == "latex" else to_markdown(eq), out)


# --------------------------------------------------------------------------- simulate

SCENARIO_HELP = {
    "duration": "Simulated time [s] (default: the file's scenario).",
    "reference": "Reference instead of the file's: sine:A,OMEGA | step:TARGET[,AT] | p2p:TARGET,TIME[,START] | "
                 "multisine:A,OMEGA[,PHASE]+A,OMEGA[,PHASE]... | file:PATH (CSV: t, q_d[joint], qd_d[joint], "
                 "qdd_d[joint], qddd_d[joint]); per-joint values separated by '/', e.g. sine:0.2/0.1,3.1416.",
    "q0": "Start position (at rest), e.g. 0.1/-0.2, or file:PATH (the first q_d row of a reference CSV, e.g. "
          "smcgen excite's) (default: the scenario's, else 0).",
    "noise": "Measurement noise standard deviations, e.g. q=1e-4,qd=1e-3 (replaces the scenario's).",
    "error": "Plant parameter factors, e.g. mass=1.1,J=0.9/0.8 (replaces the scenario's parameter_error).",
    "rig": "Rig effects instead of the file's rig section, e.g. valve.frequency=100,valve.damping=0.7,delay=0.001,"
           "encoder.counts=16384,friction.coulomb=0.019/0.0064 (docs/rig.md); 'none' for the ideal plant.",
    "controller": "Use this generated folder (must come from ROBOT_FILE) instead of building one.",
}


def scenario_options(fn):
    for name in ("controller", "rig", "error", "noise", "q0", "reference", "duration"):
        kind = float if name == "duration" else None
        path = click.Path(file_okay=False, path_type=Path) if name == "controller" else None
        fn = click.option(f"--{name}", name, type=path or kind, default=None, help=SCENARIO_HELP[name])(fn)
    return fn


@click.command(cls=OneLineCommand)
@click.argument("robot_file", type=ROBOT)
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), required=True,
              help="Folder for the trajectory, figures, metrics (and the controller built for the run).")
@scenario_options
@click.option("--after", type=click.FloatRange(min=0), default=None,
              help="Start of the metrics window [s] (default: the requirements' 'after', else 0).")
@click.option("--band", type=click.FloatRange(min=0, min_open=True), default=None,
              help="Settling band on |e| [rad] (default: the requirements' max_error, else 2 % of max |q_d|).")
@click.option("--format", "fmt", type=click.Choice(["csv", "npz"]), default="csv", show_default=True,
              help="Trajectory file format.")
@click.option("--no-plots", is_flag=True, help="Skip the figures.")
@click.option("--json", "as_json", is_flag=True, help="Print the metrics as JSON instead of a table.")
def simulate(robot_file: Path, out: Path, duration: float | None, reference: str | None, q0: str | None,
             noise: str | None, error: str | None, rig: str | None, controller: Path | None, after: float | None,
             band: float | None, fmt: str, no_plots: bool, as_json: bool) -> None:
    """Closed loop of ROBOT_FILE's generated controller with the reference simulator.

    Writes OUT/trajectory.csv (or .npz), OUT/metrics.json and figures (positions, errors,
    commands, sliding, phase, observer when present). Exit code 0, or 1 when the file's
    requirements are not met, 2 on bad input.
    """
    import json as _json

    import numpy as np

    from ..actuators import command_unit_label, kind_of
    from ..sim import metrics
    from .controllers import controller_for
    from .simulate import resolve, run_closed_loop
    from .simulate.outputs import write_trajectory
    from ..description.types import expand
    from .simulate.report import band_of, meets, table

    robot = load_robot(robot_file)
    desc = robot.description
    run = guarded(lambda: resolve(desc, duration, reference, noise, error, q0, rig))
    start = after if after is not None else (desc.requirements.after if desc.requirements else 0.0)
    if start > run.duration:
        fail(f"the metrics window starts at {start:g} s, past the end of the run ({run.duration:g} s); give --after")
    out.mkdir(parents=True, exist_ok=True)
    if controller is None:
        click.echo(f"building the controller into {out / 'controller'}", err=True)
    ctl = guarded(lambda: controller_for(robot_file, robot, controller, out / "controller"))
    with click.progressbar(length=1000, label=f"simulating {run.duration:g} s", file=sys.stderr) as bar:
        done = [0]

        def progress(f: float) -> None:
            k = int(1000 * f)
            bar.update(k - done[0])
            done[0] = k

        traj = guarded(lambda: run_closed_loop(robot, ctl, run, progress))
    names = list(robot.joint_names)
    bands = np.full(robot.n, band) if band is not None else band_of(robot, traj)
    m = metrics(traj, after=start, band=bands)
    ok, why = meets(robot, m)
    commands = [kind_of(j).command for j in desc.joints]  # per joint: kinds may mix (docs/mixed.md)
    unit_u, scale = [c.display_unit for c in commands], [c.display_scale for c in commands]
    unit_si = command_unit_label(desc)
    state = [name for name, _ in robot.plant.state]
    files = [write_trajectory(traj, names, out / f"trajectory.{fmt}", state, robot.plant.measured)]
    if not no_plots:
        from .plots import run_figures

        req = desc.requirements
        bound = None if req is None else np.array(expand(req.max_error, robot.n), dtype=float)
        files += run_figures(traj, names, out, unit_u, scale, bound, start)
    result = {"robot": desc.name, "reference": run.reference_text, "duration": run.duration,
              "rig": run.rig.describe() if run.rig is not None else "none",
              "metrics": m.to_dict(), "chattering_unit": unit_si,
              "requirements_met": ok, "reasons": why, "files": [str(f) for f in files]}
    (out / "metrics.json").write_text(_json.dumps(result, indent=2) + "\n", encoding="utf-8")
    if as_json:
        click.echo(_json.dumps(result, indent=2))
    else:
        click.echo(table(m, names, unit_si))
        verdict = "requirements met" if ok else "requirements NOT met: " + "; ".join(why)
        click.echo(verdict if desc.requirements is not None else "no requirements in the robot file")
        click.echo(f"wrote {len(files) + 1} files under {out}")
    sys.exit(0 if ok else 1)


# --------------------------------------------------------------------------- robustness


@click.command(cls=OneLineCommand)
@click.argument("robot_file", type=ROBOT)
@click.option("--samples", type=click.IntRange(min=1), default=100, show_default=True,
              help="Number of Monte-Carlo runs.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Seed of the parameter draws.")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Run on this Dask distributed scheduler (e.g. tcp://127.0.0.1:8786) instead of local cores.")
@click.option("--connect-timeout", type=click.FloatRange(min=0, min_open=True), default=10.0, show_default=True,
              help="Seconds to wait for the Dask scheduler.")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Local worker processes for the vector and python runners (default: all cores; the batch runner threads in C on all cores).")
@click.option("--runner", type=click.Choice(["auto", "batch", "vector", "python"]), default="auto", show_default=True,
              help="batch: the generated C batch simulator; vector: the controller binding around compiled "
                   "plants advanced together (RK4); python: the reference integrator (slow); "
                   "auto: batch when available, else vector.")
@click.option("--duration", type=click.FloatRange(min=0, min_open=True), default=None,
              help="Shorten (or lengthen) the scenario's run [s].")
@click.option("--after", type=click.FloatRange(min=0), default=None,
              help="Start of the error window [s] (default: the requirements' 'after').")
@click.option("--controller", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Use this generated folder (must come from ROBOT_FILE) instead of building one.")
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Folder for robustness.json, the histogram and the built controller "
                   "(default: smcgen-robustness/<name> in the system's temporary folder, printed).")
@click.option("--rig", "rig", default=None, help=SCENARIO_HELP["rig"])
@click.option("--worst", type=click.IntRange(min=0), default=5, show_default=True, help="How many worst samples to list.")
@click.option("--min-success", type=click.FloatRange(0, 1), default=None,
              help="Exit with 1 when the success rate is below this fraction.")
@click.option("--no-plots", is_flag=True, help="Skip the histogram.")
@click.option("--json", "as_json", is_flag=True, help="Print the report as JSON.")
def robustness(robot_file: Path, samples: int, seed: int, scheduler: str | None, connect_timeout: float, workers: int | None, runner: str,
               duration: float | None, after: float | None, controller: Path | None, out: Path | None,
               rig: str | None, worst: int, min_success: float | None, no_plots: bool, as_json: bool) -> None:
    """Monte-Carlo over ROBOT_FILE's declared uncertainty: each sample a closed-loop run.

    Plants are drawn uniformly within the 'uncertainty' bounds (seeded); every run is the file's
    scenario with the generated controller; success is the file's 'requirements'. Reports the
    success rate, the error distribution and the worst samples. Runs are on the file's rig (or
    --rig), its values drawn within 'uncertainty.rig'. Writes OUT/robustness.json and
    OUT/robustness.png. Local cores by default, a Dask cluster with --scheduler.
    """
    import json as _json

    from .controllers import controller_for
    from .robustness import batch_available, make_spec, run_campaign, text_report
    from .robustness.executors import connect as campaign_connect

    robot = load_robot(robot_file)
    if scheduler:  # fail fast, before the build, when the cluster is not there
        guarded(lambda: campaign_connect(scheduler, timeout=connect_timeout).close())
    if out is None:  # not the working folder: a campaign run from a checkout must not litter it
        out = default_robustness_out(robot.name)
        click.echo(f"writing into {out}", err=True)
    out.mkdir(parents=True, exist_ok=True)
    if controller is None:
        click.echo(f"building the controller into {out / 'controller'}", err=True)
    ctl = guarded(lambda: controller_for(robot_file, robot, controller, out / "controller"))
    folder = str(Path(ctl.folder).resolve())
    have_batch = batch_available(folder)
    if runner == "batch" and not have_batch:
        fail("--runner batch: the C batch simulator (smcgen.sim.batch) is not available for this folder")
    chosen = runner if runner != "auto" else ("batch" if have_batch else "vector")
    from ..rig import effects_of, parse_rig

    effects = None if rig is None else guarded(lambda: effects_of(parse_rig(rig, robot.description), robot.description))
    spec = guarded(lambda: make_spec(robot, str(Path(robot_file).resolve()), folder, chosen, duration, after,
                                     rig=effects))
    with click.progressbar(length=samples, label=f"{samples} runs ({chosen})", file=sys.stderr) as bar:
        res = guarded(lambda: run_campaign(robot, spec, samples, seed, scheduler, workers, bar.update))
    report = res.to_dict(worst)
    (out / "robustness.json").write_text(_json.dumps(report, indent=2) + "\n", encoding="utf-8")
    if not no_plots:
        from .plots import campaign_figure

        campaign_figure(res.max_errors, res.max_error_bound, list(robot.joint_names), out / "robustness.png")
    click.echo(_json.dumps(report, indent=2) if as_json else text_report(res, worst))
    if min_success is not None and res.success_rate < min_success:
        sys.exit(1)


def default_robustness_out(name: str) -> Path:
    """smcgen-robustness/<name> in the system's temporary folder (tempfile.gettempdir())."""
    import tempfile

    return Path(tempfile.gettempdir()) / "smcgen-robustness" / name


COMMANDS = [check, equations, simulate, robustness]
