"""`smcgen verify ROBOT.yaml`: build the controller's C, run Frama-C EVA on its harness, one line
per scenario, and with (c') EVA and WP on the step's clip (its relation, verify/wp.py); see
docs/verification.md. Exit 0 when every scenario has no alarm and every assertion proven, 1 when
one has not, 2 on an error (frama-c, why3 or z3 missing, a bad robot file)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from .. import naming
from ..errors import BuildError, SmcgenError
from . import eva, wp


def _line(r, in_session: bool = False) -> str:  # r: eva.EvaResult
    kinds = ", ".join(f"{v} {k}" for k, v in r.kinds.items())
    ranges = ", ".join(f"[{u.lo:g}, {u.hi:g}]" + (" or NaN" if u.nan else "") for u in r.u)
    when = "in the WP session, below" if in_session else f"{r.seconds:.0f} s"
    return (f"{r.scenario.entry}: {r.alarms} alarms{' (' + kinds + ')' if kinds else ''}; assertions "
            f"{r.valid} valid, {r.unknown} unknown, {r.invalid} invalid; u in {ranges} ({when})")


def _wp_line(w) -> str:  # w: wp.WpResult
    return (f"eva_limits + wp: {wp.CHECK} (finite command, valid limits => u_min <= u <= u_max) "
            f"{w.status} (WP: {w.wp}; precondition at the call: {w.precondition}; {w.alarms} alarms) "
            f"({w.seconds:.0f} s)")


@click.command()
@click.argument("robot_file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Output folder of the build (default: generated/<name>/).")
@click.option("--precision", type=click.Choice(["double", "float"]), default="double", show_default=True)
@click.option("--scenario", "scenarios", multiple=True, type=click.Choice([s.entry for s in eva.SCENARIOS]),
              help="One scenario (repeatable; default: all four).")
@click.option("--wp/--no-wp", "with_wp", default=True, show_default=True,
              help="With eva_limits, also prove its relation u_min <= u <= u_max with WP (Z3).")
def verify(robot_file: Path, out: Path | None, precision: str, scenarios: tuple[str, ...], with_wp: bool) -> None:
    """Prove the step of ROBOT_FILE free of run-time errors with Frama-C EVA (docs/verification.md)."""
    from ..pipeline import build

    chosen = [s for s in eva.SCENARIOS if not scenarios or s.entry in scenarios]
    try:
        folder = build(robot_file, out, python=False, precision=precision)
        manifest = json.loads((folder / naming.MANIFEST).read_text(encoding="utf-8"))
        if manifest.get("controller", "") is None:
            raise BuildError(f"{robot_file}: the file has no controller section: nothing to verify")
        proven = True
        session = with_wp and any(s is wp.SCENARIO for s in chosen)
        for s in chosen:
            # With WP, (c')'s EVA run is the first part of WP's session (the same command line):
            # read from that session's log rather than run twice.
            if session and s is wp.SCENARIO:
                w = wp.run(folder, manifest["robot"], manifest["n"])
                r = eva.result_of(w.log, s, manifest["n"], w.seconds)
            else:
                r = eva.run(folder, manifest["robot"], manifest["n"], s)
            click.echo(_line(r, session and s is wp.SCENARIO))
            proven = proven and r.alarms == 0 and r.unknown == 0 and r.invalid == 0
        if session:
            click.echo(_wp_line(w))
            proven = proven and w.proven
    except SmcgenError as err:
        click.echo(f"error: {err}", err=True)
        sys.exit(2)
    click.echo("proven: no alarm, every assertion valid" if proven else "NOT proven: see the lines above")
    sys.exit(0 if proven else 1)
