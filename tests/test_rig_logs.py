"""Logs a rig would give (issue 21 item 5): simulate's measured and true columns, --q0 file:, smcgen replay.

The measured columns are checked against the truth and the noise asked for; replay is checked
against the closed loop that wrote the log (the same plant: the replay must reproduce q to the
integrators' accuracy) and against a plant the model does not know (a 30 % heavier leg, which the
replay must show).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from analysis_helpers import smcgen_cli
from robots import PNEUMATIC_LEG, TORQUE_LEG

from smcgen.analysis.replay.run import replay_log
from smcgen.analysis.simulate import resolve, run_closed_loop
from smcgen.analysis.simulate.outputs import write_trajectory
from smcgen.errors import LogError
from smcgen.sim import ReferenceFileError


def _log(robot, ctl, path: Path, **options) -> tuple[dict[str, np.ndarray], object]:
    """Run the closed loop and write its trajectory CSV; its columns by name and the trajectory."""
    run = resolve(robot.description, **options)
    traj = run_closed_loop(robot, ctl, run)
    write_trajectory(traj, list(robot.joint_names), path, [s for s, _ in robot.plant.state], robot.plant.measured)
    with open(path) as fh:
        rows = list(csv.reader(fh))
    return {h: np.array([float(r[k]) for r in rows[1:]]) for k, h in enumerate(rows[0])}, traj


def test_log_holds_what_the_controller_measured(tmp_path, torque_leg_model, torque_leg_ctl) -> None:
    robot = torque_leg_model  # measured: q, qd
    cols, traj = _log(robot, torque_leg_ctl, tmp_path / "t.csv", duration=0.6, reference="sine:0.1,3",
                      noise="q=1e-3")
    assert not any(h.startswith(("tau[", "qdd[", "P[")) for h in cols)  # not measured: not log signals
    for j in robot.joint_names:
        noise = cols[f"q[{j}]"] - cols[f"q_true[{j}]"]
        assert abs(np.std(noise) / 1e-3 - 1) < 0.15 and abs(np.mean(noise)) < 3e-4  # 601 draws
        assert np.array_equal(cols[f"qd[{j}]"], cols[f"qd_true[{j}]"])  # measured without noise
        assert np.allclose(cols[f"e[{j}]"], cols[f"q[{j}]"] - cols[f"q_d[{j}]"], atol=1e-9)
        assert np.allclose(cols[f"e_true[{j}]"], cols[f"q_true[{j}]"] - cols[f"q_d[{j}]"], atol=1e-9)
        assert f"tau_true[{j}]" in cols and f"qdd_true[{j}]" in cols
    # the controller got the noisy q: the log's q is traj.y's, not the plant's
    assert np.allclose(cols[f"q[{robot.joint_names[0]}]"], traj.y[:, 0], atol=1e-9)
    assert not np.allclose(traj.y[:, 0], traj.q[:, 0], atol=1e-4)


def test_q0_from_a_reference_file(tmp_path, torque_leg_model) -> None:
    desc = torque_leg_model.description
    ref = tmp_path / "excitation.csv"
    head = ["t"] + [f"{s}[{j}]" for s in ("q_d", "qd_d", "qdd_d", "qddd_d") for j in desc.joint_names]
    ref.write_text(",".join(head) + "\n0,0.3,-0.2,0,0,0,0,0,0\n1,0.4,-0.1,0,0,0,0,0,0\n")
    run = resolve(desc, duration=0.1, reference=f"file:{ref}", q0=f"file:{ref}")
    assert np.array_equal(run.q0, [0.3, -0.2])
    with pytest.raises(ReferenceFileError, match="cannot read the reference file"):
        resolve(desc, duration=0.1, reference=f"file:{ref}", q0=f"file:{tmp_path / 'none.csv'}")


@pytest.mark.parametrize("name", ["torque_leg", "pneumatic_leg"])
def test_replay_reproduces_the_plant_that_wrote_the_log(tmp_path, builds, name: str) -> None:
    robot, ctl = builds.model(name), builds.controller(name)
    _log(robot, ctl, tmp_path / "same.csv", duration=0.5, reference="sine:0.1,3")
    same = replay_log(robot, tmp_path / "same.csv")
    assert same.sim.ended == pytest.approx(0.5) and np.all(same.fit.max < 1e-6), same.fit
    assert np.all(same.fit.fit > 99.99)
    _log(robot, ctl, tmp_path / "heavy.csv", duration=0.5, reference="sine:0.1,3", error="mass=1.3")
    heavy = replay_log(robot, tmp_path / "heavy.csv")
    assert np.max(heavy.fit.max) > 1e3 * np.max(same.fit.max) and np.max(heavy.fit.max) > 1e-4, heavy.fit
    short = replay_log(robot, tmp_path / "heavy.csv", duration=0.2)
    assert short.t[-1] == pytest.approx(0.2) and np.max(short.fit.max) < np.max(heavy.fit.max)


def test_replay_cli(tmp_path, torque_leg_model, torque_leg_ctl) -> None:
    _log(torque_leg_model, torque_leg_ctl, tmp_path / "log.csv", duration=0.3, reference="sine:0.1,3")
    proc = smcgen_cli("replay", str(TORQUE_LEG), str(tmp_path / "log.csv"), "--out", str(tmp_path / "r"), "--json")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert result["joint_names"] == ["hip", "knee"] and max(result["max_error"]) < 1e-6
    assert (tmp_path / "r" / "replay.png").stat().st_size > 10_000
    assert (tmp_path / "r" / "replay.csv").read_text().splitlines()[0] == "t,q[hip],q[knee],q_replay[hip],q_replay[knee]"
    (tmp_path / "bad.csv").write_text("t,q[hip],q[knee]\n0,0,0\n")
    proc = smcgen_cli("replay", str(PNEUMATIC_LEG), str(tmp_path / "bad.csv"))
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and "no column 'u[hip]'" in lines[0], proc.stderr


def test_replay_needs_q_and_u(tmp_path, torque_leg_model) -> None:
    (tmp_path / "bad.csv").write_text("t,q[hip],q[knee]\n0,0,0\n")
    with pytest.raises(LogError, match="no column 'u\\[hip\\]'"):
        replay_log(torque_leg_model, tmp_path / "bad.csv")
