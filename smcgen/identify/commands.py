"""The identification commands of the command line: smcgen identify, smcgen excite.

As everywhere in the CLI, errors become one line and exit code 2; nothing is written then.
"""

from __future__ import annotations

from pathlib import Path

import click

from ..analysis.commands import ROBOT, OneLineCommand, fail, guarded, load_robot
from . import GROUPS


def _names(text: str | None) -> frozenset[str]:
    return frozenset(s.strip() for s in (text or "").split(",") if s.strip())


def _known(text: str) -> tuple[frozenset[str], tuple[tuple[str, float], ...]]:
    """--known J,B=5%: the held names and the relative errors given with them (J=10% or J=0.1)."""
    names, widths = set(), {}
    for item in _names(text):
        name, eq, value = (part.strip() for part in item.partition("="))
        names.add(name)
        if not eq:
            continue
        try:
            u = float(value[:-1]) / 100 if value.endswith("%") else float(value)
        except ValueError:
            u = float("nan")
        if not 0 <= u < 1:
            fail(f"--known {item}: the assumed error must be a fraction in [0, 1) or a percentage (e.g. {name}=10%)")
        widths[name] = u
    return frozenset(names), tuple(sorted(widths.items()))


@click.command(cls=OneLineCommand)
@click.argument("robot_file", type=ROBOT)
@click.argument("logs", nargs=-1, required=True, type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Identified robot file: the input with the identified values and uncertainty written in place.")
@click.option("--validate", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="A log not used in the fit: report the relative RMS prediction error on it.")
@click.option("--groups", default=",".join(GROUPS), show_default=True,
              help="What to identify, comma-separated: rigid (inertial parameters, armature), friction, actuators.")
@click.option("--known", default="",
              help="Actuator parameters held at the file's values, comma-separated, each optionally with its assumed "
                   "relative error (J=5%; default: the file's uncertainty, else 10 %; J=0: exact).")
@click.option("--cutoff", type=float, default=None, help="Zero-phase filter cut-off [Hz] (default 8).")
@click.option("--base-frequency", type=float, default=None,
              help="Lowest excited frequency [Hz] (default 0.1, smcgen excite's): a log must be a period long.")
@click.option("--no-output-error", "no_output_error", is_flag=True,
              help="Skip the output-error refinement (run by default when only q and u are logged).")
@click.option("--output-error-budget", "budget", type=click.FloatRange(min=0, min_open=True), default=60.0,
              show_default=True, help="Wall-time budget of the output-error refinement [s].")
@click.option("--rig", "rig", default=None,
              help="Also fit the rig's valve and/or delay (valve,delay) from the pneumatic joints' logged torque "
                   "(tau, or P_p and P_n); written into the file's rig section (docs/rig.md).")
@click.option("--valve-order", type=click.IntRange(1, 2), default=None,
              help="The valve fitted by --rig: 1 (time constant) or 2 (frequency, damping); default the file's rig "
                   "valve's form, else 1.")
@click.option("--json", "as_json", is_flag=True, help="The report as JSON.")
@click.option("--plots", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Folder for measured against predicted torque and residual figures.")
def identify(robot_file: Path, logs: tuple[Path, ...], out: Path | None, validate: Path | None, groups: str,
             known: str, cutoff: float | None, base_frequency: float | None, no_output_error: bool, budget: float,
             rig: str | None, valve_order: int | None, as_json: bool, plots: Path | None) -> None:
    """Identify ROBOT_FILE's parameters from LOGS (CSV, smcgen simulate's trajectory layout)."""
    from ..description import load_description
    from . import report
    from .output import changes, not_written
    from .run import DEFAULT_BASE_FREQUENCY, Options
    from .run import identify as run
    from .filter import DEFAULT_CUTOFF

    for value, name in ((cutoff, "--cutoff"), (base_frequency, "--base-frequency")):
        if value is not None and not value > 0:
            fail(f"{name} {value:g}: must be positive")
    model = load_robot(robot_file)
    held, widths = _known(known)
    options = Options(_names(groups), held, cutoff=cutoff or DEFAULT_CUTOFF,
                      base_frequency=base_frequency or DEFAULT_BASE_FREQUENCY,
                      known_uncertainty=widths, output_error=not no_output_error, output_error_budget=budget,
                      progress=lambda text: click.echo(f"identify: {text}", err=True))
    rig_items = None
    if rig is not None:  # its signals checked before the main fit: a log without them fails at once
        from .rigident import identify_rig, parse_items, read_series, rig_changes

        rig_items = guarded(lambda: parse_items(rig))
        rig_joints, rig_series = guarded(lambda: read_series(model.description, logs, options.cutoff))
    ident = guarded(lambda: run(model, logs, options, validate))
    found = None if rig_items is None else guarded(
        lambda: identify_rig(ident, rig_joints, rig_series, rig_items, valve_order))
    raw = guarded(lambda: load_description(robot_file))
    ident.notes += not_written(ident, raw)
    if out is not None:
        from ..description.roundtrip import update_yaml

        written = {**changes(ident, raw), **({} if found is None else rig_changes(ident, found))}
        guarded(lambda: update_yaml(robot_file, out, written))
    if plots is not None:
        report.plots(ident, ident.data, plots)
    click.echo(report.as_json(ident) if as_json else report.table(ident))
    if out is not None:
        click.echo(f"wrote {out}", err=True)



@click.command(cls=OneLineCommand)
@click.argument("robot_file", type=ROBOT)
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="CSV of t, q_d[j], qd_d[j], qdd_d[j], qddd_d[j] (smcgen simulate --reference file:PATH).")
@click.option("--periods", type=int, default=None, help="Length in periods of the base frequency (default 4).")
@click.option("--duration", type=float, default=None, help="Length [s] instead of --periods.")
@click.option("--harmonics", type=int, default=5, show_default=True, help="Harmonics per joint.")
@click.option("--base-frequency", type=float, default=0.2, show_default=True, help="Base frequency [Hz].")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the optimiser's start.")
def excite(robot_file: Path, out: Path, periods: int | None, duration: float | None, harmonics: int,
           base_frequency: float, seed: int) -> None:
    """Write an excitation trajectory for ROBOT_FILE: Fourier series optimised for identification."""
    import numpy as np

    from .excite import optimise, table

    if periods is not None and duration is not None:
        fail("give --periods or --duration, not both")
    for value, name in ((base_frequency, "--base-frequency"), (duration, "--duration")):
        if value is not None and not value > 0:
            fail(f"{name} {value:g}: must be positive")
    if harmonics < 1 or (periods is not None and periods < 1):
        fail("--harmonics and --periods must be at least 1")
    model = load_robot(robot_file)
    exc = guarded(lambda: optimise(model, harmonics, base_frequency, seed))
    length = duration if duration is not None else (periods or 4) / base_frequency
    header, rows = table(exc, length, model.description.controller.sample_time, list(model.joint_names))
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    np.savetxt(tmp, rows, delimiter=",", header=",".join(header), comments="", fmt="%.17g")
    tmp.replace(out)  # whole or not at all
    click.echo(f"wrote {out}: {length:g} s, {harmonics} harmonics of {base_frequency:g} Hz, "
               f"condition number {exc.condition:.4g} (base regressor, parameter-scaled columns); "
               f"start at q0 = [{', '.join(f'{v:.4g}' for v in rows[0, 1 : 1 + model.n])}] "
               f"(smcgen simulate {robot_file} --reference file:{out} --q0 file:{out})")


COMMANDS = [identify, excite]
