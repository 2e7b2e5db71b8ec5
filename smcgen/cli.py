"""Command line: the only place errors become messages and exit codes."""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path
from typing import Any

import click

from .errors import DescriptionWarning, SmcgenError
from .version import __version__

_show_warning = warnings.showwarning


def _warning_line(message: Any, category: type[Warning], *args: Any, **kwargs: Any) -> None:
    """smcgen's own warnings as one line on stderr; any other as Python shows it."""
    if issubclass(category, DescriptionWarning):
        click.echo(f"warning: {message}", err=True)
    else:
        _show_warning(message, category, *args, **kwargs)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(version=__version__, prog_name="smcgen")
def main() -> None:
    """smcgen: robot description to verified, real-time sliding-mode controller."""
    warnings.showwarning = _warning_line


@main.command()
@click.argument("robot_file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Output folder (default: generated/<name>/). Replaced only when the build succeeds.")
@click.option("--no-python", is_flag=True, help="Emit and check the C core only; no Python extension.")
@click.option("--precision", type=click.Choice(["double", "float"]), default="double", show_default=True,
              help="Real type of the generated controller: float for targets with a single-precision FPU.")
def build(robot_file: Path, out: Path | None, no_python: bool, precision: str) -> None:
    """Generate the C controller of ROBOT_FILE, check it and compile its Python binding."""
    from .pipeline import build as do_build

    start = time.perf_counter()
    try:
        folder = do_build(robot_file, out, python=not no_python, precision=precision)
    except SmcgenError as err:
        click.echo(f"error: {err}", err=True)
        sys.exit(2)
    note = ""
    if _model_only(folder):
        note = " (model only: the file has no controller section, so the folder has the model, plant and binding, no step)"
    click.echo(f"built {folder} in {time.perf_counter() - start:.1f} s{note}")


@main.command()
@click.argument("robot_file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), required=True,
              help="Folder for <robot>_controller.fmu and <robot>_plant.fmu (both replaced only when both built).")
@click.option("--fmi", type=click.Choice(["2", "3"]), default="3", show_default=True, help="FMI version.")
@click.option("--precision", type=click.Choice(["double", "float"]), default="double", show_default=True,
              help="Real type of the controller inside the controller FMU (its variables are Float64 either way).")
@click.option("--plant-step", type=float, default=None,
              help="Largest RK4 step of the plant FMU [s] (default T_s/2; also the plant FMU's parameter 'step').")
def fmu(robot_file: Path, out: Path, fmi: str, precision: str, plant_step: float | None) -> None:
    """Export the controller and the plant of ROBOT_FILE as co-simulation FMUs (docs/fmu.md)."""
    from .fmu import export

    start = time.perf_counter()
    try:
        done = export(robot_file, out, fmi=int(fmi), precision=precision, plant_step=plant_step)
    except SmcgenError as err:
        click.echo(f"error: {err}", err=True)
        sys.exit(2)
    click.echo(f"wrote {done.controller} and {done.plant} (FMI {fmi}.0 co-simulation, plant RK4 steps of at most "
               f"{done.plant_step:g} s) in {time.perf_counter() - start:.1f} s")


def _model_only(folder: Path) -> bool:
    """Whether a built folder is model only (its manifest's controller is null)."""
    import json

    from . import naming

    manifest = json.loads((Path(folder) / naming.MANIFEST).read_text(encoding="utf-8"))
    return "controller" in manifest and manifest["controller"] is None


def _register_analysis() -> None:
    """check, simulate, robustness, equations (smcgen/analysis/commands.py); replay
    (smcgen/analysis/replay/command.py); tune (smcgen/tune/command.py)."""
    from .analysis.commands import COMMANDS
    from .analysis.replay.command import replay
    from .tune.command import tune

    for command in (*COMMANDS, replay, tune):
        main.add_command(command)


def _register_identify() -> None:
    """identify, excite (smcgen/identify/commands.py)."""
    from .identify.commands import COMMANDS

    for command in COMMANDS:
        main.add_command(command)


def _register_verify() -> None:
    """verify (smcgen/verify/command.py)."""
    from .verify.command import verify

    main.add_command(verify)


_register_analysis()
_register_identify()
_register_verify()


if __name__ == "__main__":  # pragma: no cover
    main()
