"""The identification commands of the command line: smcgen identify, smcgen excite.

As everywhere in the CLI, errors become one line and exit code 2; nothing is written then.
"""

from __future__ import annotations

from pathlib import Path

import click

from ..analysis.commands import ROBOT, OneLineCommand, fail, guarded, load_robot
from .fit import GROUPS


def _names(text: str | None) -> frozenset[str]:
    return frozenset(s.strip() for s in (text or "").split(",") if s.strip())


@click.command(cls=OneLineCommand)
@click.argument("robot_file", type=ROBOT)
@click.argument("logs", nargs=-1, required=True, type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Identified robot file: the input with the identified values and uncertainty written in place.")
@click.option("--validate", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="A log not used in the fit: report the relative RMS prediction error on it.")
@click.option("--groups", default=",".join(GROUPS), show_default=True,
              help="What to identify, comma-separated: rigid (inertial parameters, armature), friction, actuators.")
@click.option("--known", default="", help="Actuator parameters held at the file's values, comma-separated (e.g. J).")
@click.option("--cutoff", type=float, default=None, help="Zero-phase filter cut-off [Hz] (default 8).")
@click.option("--base-frequency", type=float, default=None,
              help="Lowest excited frequency [Hz] (default 0.1, smcgen excite's): a log must be a period long.")
@click.option("--json", "as_json", is_flag=True, help="The report as JSON.")
@click.option("--plots", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Folder for measured against predicted torque and residual figures.")
def identify(robot_file: Path, logs: tuple[Path, ...], out: Path | None, validate: Path | None, groups: str,
             known: str, cutoff: float | None, base_frequency: float | None, as_json: bool, plots: Path | None) -> None:
    """Identify ROBOT_FILE's parameters from LOGS (CSV, smcgen simulate's trajectory layout)."""
    from ..description import load_description
    from . import report
    from .output import changes
    from .run import DEFAULT_BASE_FREQUENCY, Options
    from .run import identify as run
    from .filter import DEFAULT_CUTOFF

    for value, name in ((cutoff, "--cutoff"), (base_frequency, "--base-frequency")):
        if value is not None and not value > 0:
            fail(f"{name} {value:g}: must be positive")
    model = load_robot(robot_file)
    options = Options(_names(groups), _names(known), cutoff or DEFAULT_CUTOFF, base_frequency or DEFAULT_BASE_FREQUENCY)
    ident = guarded(lambda: run(model, logs, options, validate))
    if out is not None:
        from ..description.roundtrip import update_yaml

        raw = guarded(lambda: load_description(robot_file))
        guarded(lambda: update_yaml(robot_file, out, changes(ident, raw)))
    if plots is not None:
        report.plots(ident, ident.data, plots)
    click.echo(report.as_json(ident) if as_json else report.table(ident))
    if out is not None:
        click.echo(f"wrote {out}", err=True)


COMMANDS = [identify]
