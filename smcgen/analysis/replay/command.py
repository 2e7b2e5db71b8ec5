"""smcgen replay ROBOT LOG: the command line of :mod:`smcgen.analysis.replay`."""

from __future__ import annotations

import json
from pathlib import Path

import click

from ..commands import ROBOT, OneLineCommand, guarded


@click.command(cls=OneLineCommand)
@click.argument("robot_file", type=ROBOT)
@click.argument("log", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Folder for replay.json, replay.csv (t, q[j] logged, q_replay[j]) and replay.png.")
@click.option("--duration", type=click.FloatRange(min=0, min_open=True), default=None,
              help="Replay only the log's first seconds (open loop, the error grows with time).")
@click.option("--rig", "rig", default=None,
              help="The rig between command and plant: the rig section's keys (valve.time_constant=0.003,"
                   "delay=0.001, ...), replacing the file's; 'none' for the ideal plant. Default: the file's rig.")
@click.option("--json", "as_json", is_flag=True, help="Print the fit as JSON instead of a table.")
def replay(robot_file: Path, log: Path, out: Path | None, duration: float | None, rig: str | None,
           as_json: bool) -> None:
    """Feed LOG's commands u[j] open-loop through ROBOT_FILE's model; compare with the logged q[j].

    Runs on model-only files too: validating the model needs no controller. The command goes
    through the file's rig (delay, valve, friction) unless --rig says otherwise.
    """
    import numpy as np

    from ...pipeline import load
    from .run import figure, replay_log

    from ...rig import effects_of, parse_rig, rig_of

    robot = guarded(lambda: load(robot_file))
    desc = robot.description
    effects = rig_of(desc) if rig is None else guarded(lambda: effects_of(parse_rig(rig, desc), desc))
    rep = guarded(lambda: replay_log(robot, log, duration, effects))
    result = {"robot": desc.name, "log": str(log), "rig": effects.describe(), "duration": float(rep.t[-1]),
              "replayed_until": rep.sim.ended, "joint_names": rep.names, **rep.fit.to_dict()}
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        header = ["t", *(f"q[{j}]" for j in rep.names), *(f"q_replay[{j}]" for j in rep.names)]
        np.savetxt(out / "replay.csv", np.column_stack([rep.t, rep.q_logged, rep.sim.q]), delimiter=",",
                   header=",".join(header), comments="", fmt="%.10g")
        figure(rep, out / "replay.png")
        (out / "replay.json").write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    if as_json:
        click.echo(json.dumps(result, indent=2))
        return
    click.echo(f"rig: {effects.describe()}")
    click.echo(f"{'joint':<16}{'rms |e|':>12}{'max |e|':>12}{'fit %':>9}")
    for j, name in enumerate(rep.names):
        click.echo(f"{name:<16}{rep.fit.rms[j]:>12.4g}{rep.fit.max[j]:>12.4g}{rep.fit.fit[j]:>9.1f}")
    if rep.sim.ended < rep.t[-1]:
        click.echo(f"the open-loop plant diverged at t = {rep.sim.ended:.4g} s; the fit covers [0, {rep.sim.ended:.4g}] s")
    if out is not None:
        click.echo(f"wrote replay.json, replay.csv, replay.png under {out}")
