"""`smcgen tune ROBOT.yaml --out TUNED.yaml`: the command line (registered by smcgen.cli).

Exit codes: 0 the tuned gains meet the target on the validation campaign (TUNED.yaml written);
1 no candidate in the box met it (the best found is printed, nothing written); 2 bad input;
130 interrupted (nothing written unless --save-partial).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Callable

import click

from ..analysis.commands import ROBOT, OneLineCommand, fail, guarded

if TYPE_CHECKING:
    from .search import Progress


def default_work(name: str) -> Path:
    """smcgen-tune/<name> in the system's temporary folder: a run from a checkout leaves nothing in it."""
    import tempfile

    return Path(tempfile.gettempdir()) / "smcgen-tune" / name


def _progress_line() -> Callable[[Progress], None]:
    """A callback printing one self-overwriting progress line on stderr."""
    def show(p: Progress) -> None:
        b = p.best
        click.echo(f"\rtune: {p.evaluations} evaluations ({p.rejected} rejected), best {b.value:.4g} "
                   f"(success {100 * b.success_rate:.1f} %, worst error {b.worst:.3g} of the bound), "
                   f"{p.elapsed:.0f} s   ", err=True, nl=False)

    return show


def _validation_line(total: int) -> Callable[[int], None]:
    done = [0]

    def show(k: int) -> None:
        done[0] += k
        click.echo(f"\rvalidation: {done[0]} of {total} runs (before and after)   ", err=True, nl=False)

    return show


@click.command(cls=OneLineCommand)
@click.argument("robot_file", type=ROBOT)
@click.option("--out", "out", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="The tuned robot file: ROBOT_FILE with the new gains in place (comments and layout kept).")
@click.option("--samples", type=click.IntRange(min=1), default=200, show_default=True,
              help="Monte-Carlo runs per evaluation (the same plants for every candidate).")
@click.option("--budget", default="120", show_default=True,
              help="Search budget: SECONDS (120, 120s) or EVALUATIONS (300e).")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed of the search's plants and of CMA-ES; the validation uses seed + 1.")
@click.option("--validate", "validation", type=click.IntRange(min=1), default=1000, show_default=True,
              help="Runs of the fresh validation campaign (before and after).")
@click.option("--target", type=click.FloatRange(0, 1, min_open=True), default=1.0, show_default=True,
              help="Success rate the gains must reach (search and validation).")
@click.option("--vertices", "vertex_share", type=click.FloatRange(0, 1), default=0.25, show_default=True,
              help="Share of the search's plants at random vertices of the uncertainty box (the rest uniform).")
@click.option("--switching", default=None, help="Tune this switching law instead of the file's (written too).")
@click.option("--range", "factor", type=click.FloatRange(min=1, min_open=True), default=10.0, show_default=True,
              help="Each gain stays within x/÷ this factor of the file's value.")
@click.option("--radius-margin", type=click.FloatRange(0, 1, max_open=True), default=0.25, show_default=True,
              help="The §3.3 sampled-loop radius must stay below (1 - margin) x 2 (with the rig's valve and "
                   "delay: x their critical gain; for the sat law the whole loop on the rig must be stable "
                   "with F, K / (1 - margin), docs/rig.md).")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Run the campaigns on this Dask distributed scheduler (e.g. tcp://127.0.0.1:8786).")
@click.option("--connect-timeout", type=click.FloatRange(min=0, min_open=True), default=10.0, show_default=True,
              help="Seconds to wait for the Dask scheduler.")
@click.option("--workers", type=click.IntRange(min=1), default=None, help="Local worker processes (vector runner).")
@click.option("--controller", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Use this generated folder (must come from ROBOT_FILE) instead of building one.")
@click.option("--duration", type=click.FloatRange(min=0, min_open=True), default=None,
              help="Shorten (or lengthen) the scenario's run [s].")
@click.option("--after", type=click.FloatRange(min=0), default=None,
              help="Start of the error window [s] (default: the requirements' 'after').")
@click.option("--work", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Folder for the controller build, tune.json and tune.png "
                   "(default: smcgen-tune/<name> in the system's temporary folder).")
@click.option("--save-partial", is_flag=True, help="On Ctrl-C, write the best gains found so far.")
@click.option("--no-plots", is_flag=True, help="Skip the before/after figure.")
@click.option("--json", "as_json", is_flag=True, help="Print the report as JSON.")
def tune(robot_file: Path, out: Path, samples: int, budget: str, seed: int, validation: int, target: float,
         vertex_share: float, switching: str | None, factor: float, radius_margin: float, scheduler: str | None,
         connect_timeout: float, workers: int | None, controller: Path | None, duration: float | None,
         after: float | None, work: Path | None, save_partial: bool, no_plots: bool, as_json: bool) -> None:
    """Design ROBOT_FILE's gains for its requirements over its uncertainty (CMA-ES on Monte-Carlo runs).

    Every evaluation is a seeded campaign of --samples runs (the same plants for every candidate)
    on the compiled batch simulator, the gains set at run time; the result is checked on a fresh
    campaign of --validate runs (seed + 1) before OUT is written.
    """
    import numpy as np

    from ..description import load_description
    from ..description.roundtrip import update_yaml
    from ..analysis.robustness.executors import connect
    from .report import figure, text_report
    from .run import check_inputs
    from .run import tune as run_tune
    from .search import Budget

    parsed = guarded(lambda: Budget.parse(budget))
    desc = guarded(lambda: load_description(robot_file))
    guarded(lambda: check_inputs(desc, robot_file, switching))
    if scheduler:
        guarded(lambda: connect(scheduler, timeout=connect_timeout).close())
    work = work or default_work(desc.name)
    work.mkdir(parents=True, exist_ok=True)
    click.echo(f"building into {work}", err=True)
    start = time.perf_counter()
    try:
        outcome = guarded(lambda: run_tune(
            robot_file, work, samples, parsed, seed, scheduler, workers, switching, validation,
            float(np.log(factor)), radius_margin, target, progress=_progress_line(),
            validation_progress=_validation_line(2 * validation), controller=controller, duration=duration,
            after=after, vertex_share=vertex_share))
    except KeyboardInterrupt:  # before the search started (the build): nothing to save
        click.echo("\ninterrupted before the search: nothing written", err=True)
        sys.exit(130)
    click.echo("", err=True)
    found = outcome.search
    gains = "; ".join(f"{k[-1]} {v}" for k, v in outcome.changes.items())
    if found.interrupted:
        if save_partial:
            guarded(lambda: update_yaml(robot_file, out, outcome.changes))
            click.echo(f"interrupted: wrote the best gains found so far to {out} (not validated): {gains}", err=True)
        else:
            click.echo("interrupted: nothing written (--save-partial writes the best found so far)", err=True)
        sys.exit(130)
    rep = outcome.report
    if rep is None:
        fail(f"{robot_file}: requirements: no candidate in the search box meets them on {samples} samples; best "
             f"found: success {100 * found.best.success_rate:.1f} %, worst error {found.best.worst:.3g} of the bound "
             f"(failing: {found.best.why or 'none'}) with {gains}; nothing written", code=1)
    body = rep.to_dict()
    if outcome.met:
        guarded(lambda: update_yaml(robot_file, out, outcome.changes))
        body["written"] = str(out)
    body["total_s"] = time.perf_counter() - start
    (work / "tune.json").write_text(json.dumps(body, indent=2) + "\n", encoding="utf-8")
    if not no_plots:
        figure(rep, work / "tune.png")
    click.echo(json.dumps(body, indent=2) if as_json else text_report(rep))
    if not outcome.met:
        fail(f"{robot_file}: requirements: the best gains reach {100 * rep.after.campaign.success_rate:.1f} % "
             f"on the validation campaign, below the target {100 * target:g} %; nothing written", code=1)
    click.echo(f"wrote {out}; report {work / 'tune.json'}", err=True)
