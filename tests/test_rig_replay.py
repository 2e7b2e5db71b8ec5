"""smcgen replay with the rig (issue 21 item 5): a log made on a rig replays through the file's rig.

The log comes from the reference integrator on a rig (a 100 Hz ζ 0.7 valve, 1.5 samples of
delay, a 2^16-count encoder on the measured q); replayed open loop through the same rig it is
reproduced to the encoder's resolution, through the ideal plant (the rig left out) far worse.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from analysis_helpers import smcgen_cli
from robots import PNEUMATIC_LEG_IMPLICIT

from smcgen.analysis.replay.run import replay_log
from smcgen.analysis.simulate import resolve, run_closed_loop
from smcgen.analysis.simulate.outputs import write_trajectory
from smcgen.rig import RigEffects, effects_of, parse_rig

RIG = "valve.frequency=100,valve.damping=0.7,delay=0.0015,encoder.counts=65536"
COUNT = 2 * np.pi / 65536  # one encoder count [rad]


@pytest.fixture(scope="module")
def rig_log(tmp_path_factory, builds) -> tuple[object, Path]:
    """(model, log path): 0.5 s of A1's sine on the rig above, written as smcgen simulate writes it."""
    robot, ctl = builds.model("pneumatic_leg_implicit"), builds.controller("pneumatic_leg_implicit")
    run = resolve(robot.description, duration=0.5, reference="sine:0.1,3", rig=RIG)
    traj = run_closed_loop(robot, ctl, run)
    path = tmp_path_factory.mktemp("rig_replay") / "rig.csv"
    write_trajectory(traj, list(robot.joint_names), path, [s for s, _ in robot.plant.state], robot.plant.measured)
    return robot, path


def test_replay_with_the_rig_reproduces_a_rig_log(rig_log, record_property) -> None:
    robot, path = rig_log
    desc = robot.description
    with_rig = replay_log(robot, path, rig=effects_of(parse_rig(RIG, desc), desc))
    ideal = replay_log(robot, path, rig=RigEffects(robot.n))
    assert with_rig.sim.ended == pytest.approx(0.5) and ideal.sim.ended == pytest.approx(0.5)
    # the logged q is the encoder's: the same plant replays it to within one count
    record_property("figures", f"replay max |e| with the rig {with_rig.fit.max} rad, without {ideal.fit.max} rad "
                               f"(one count {COUNT:.3g} rad)")
    assert np.all(with_rig.fit.max <= COUNT), with_rig.fit
    assert np.all(ideal.fit.max > 20 * with_rig.fit.max), (ideal.fit, with_rig.fit)
    assert np.all(with_rig.fit.fit > 99.9)
    assert with_rig.rig.describe().startswith("valve 100 Hz ζ 0.7, delay 0.0015 s")


def test_replay_cli_takes_the_file_rig_and_the_option(rig_log, tmp_path) -> None:
    robot, path = rig_log
    text = PNEUMATIC_LEG_IMPLICIT.read_text()
    with_section = tmp_path / "leg_rig.yaml"  # the same rig as the file's section (replay's default)
    with_section.write_text(text + "\nrig:\n  valve: {frequency: 100, damping: 0.7}\n  delay: 0.0015\n"
                            "  encoder: {counts: 65536}\n")
    runs = {name: smcgen_cli("replay", str(f), str(path), "--json", *extra) for name, f, extra in (
        ("file", with_section, ()), ("none", with_section, ("--rig", "none")), ("option", PNEUMATIC_LEG_IMPLICIT,
         ("--rig", RIG)))}
    got = {}
    for name, proc in runs.items():
        assert proc.returncode == 0, proc.stderr
        got[name] = json.loads(proc.stdout)
    assert got["file"]["max_error"] == got["option"]["max_error"] and max(got["file"]["max_error"]) <= COUNT
    assert got["none"]["rig"] == "none" and min(got["none"]["max_error"]) > 20 * max(got["file"]["max_error"])
    bad = smcgen_cli("replay", str(PNEUMATIC_LEG_IMPLICIT), str(path), "--rig", "valve.frequency=100")
    assert bad.returncode == 2 and bad.stderr.strip() == (
        "error: --rig valve.damping: a second-order valve needs its damping ratio (with frequency)")
