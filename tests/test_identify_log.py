"""Bad logs for smcgen identify: one line naming the file and the column or row, exit 2, nothing written."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from identify_support import fourier, write_log
from robots import TORQUE_LEG

from smcgen.cli import main
from smcgen.description import load_description
from smcgen.pipeline import load

JOINTS = ["hip", "knee"]


@pytest.fixture(scope="module")
def good(tmp_path_factory) -> Path:
    """A noise-free torque-leg log: 4 s at 1 kHz of a 0.5 Hz periodic motion, u = tau."""
    robot = load(TORQUE_LEG)
    t = np.arange(0.0, 4.0, 1e-3)
    q, qd, qdd = fourier(t, 2, seed=7)
    tau = np.array([robot.tau(*s) for s in zip(q, qd, qdd)])
    return write_log(tmp_path_factory.mktemp("log") / "good.csv", t, JOINTS, q=q, u=tau)


def _run(*args: str):
    return CliRunner().invoke(main, [str(a) for a in args])


def _edit(good: Path, tmp: Path, edit) -> Path:
    lines = good.read_text().splitlines()
    path = tmp / "bad.csv"
    path.write_text("\n".join(edit(lines)) + "\n")
    return path


def _replace_cell(lines: list[str], row: int, col: int, value: str) -> list[str]:
    cells = lines[row].split(",")
    cells[col] = value
    lines[row] = ",".join(cells)
    return lines


def test_good_log_identifies(good: Path, tmp_path: Path) -> None:
    """A noise-free log of the file's own robot: the file comes back with its own values and
    comments, an uncertainty section at the floor, a JSON report and one figure per joint."""
    out = tmp_path / "id.yaml"
    result = _run("identify", TORQUE_LEG, good, "--out", out, "--base-frequency", "0.5", "--json",
                  "--plots", tmp_path / "plots", "--validate", good)
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    # q only: derivatives by the filter, so the file's values come back to 0.1 %; what is zero
    # in the file (mcx, Coulomb friction, the knee's armature) is "not identifiable", not invented
    for r in report["parameters"]:
        if r["prior"] == 0:
            assert not r["identifiable"], r
        else:
            assert r["identifiable"] and abs(r["change_percent"]) < 0.1, r
    assert max(report["validation_relative_rms"].values()) < 1e-3
    text = out.read_text()
    assert "# half of the 0.30 m link" in text  # comments kept
    robot = load_description(out)
    original = load_description(TORQUE_LEG)
    for a, b in zip(robot.joints, original.joints):
        assert abs(a.body.mass - b.body.mass) < 1e-4 * b.body.mass
    assert robot.uncertainty.mass == 0.01  # the floor: the data support better than 1 %
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == ["torque_hip.png", "torque_knee.png"]


CASES = {
    "missing_column": (lambda ls: [",".join(c for c in l.split(",")[:-1]) for l in ls], "no column 'u[knee]'"),
    "unknown_joint": (lambda ls: [ls[0].replace("q[knee]", "q[ankle]", 1)] + ls[1:], "column 'q[ankle]': joint 'ankle' is not in the robot file"),
    "non_increasing_t": (lambda ls: _replace_cell(ls, 101, 0, "0.0"), "row 102, column t: t = 0 does not increase"),
    "irregular_t": (lambda ls: _replace_cell(ls, 201, 0, "0.19995"), "row 202, column t: irregular sampling"),
    "nan_row": (lambda ls: _replace_cell(ls, 301, 1, "nan"), "row 302, column q[hip]: not a finite number"),
    "inf_row": (lambda ls: _replace_cell(ls, 302, 3, "inf"), "row 303, column u[hip]: not a finite number"),
    "too_few_rows": (lambda ls: ls[:20], "19 data rows: too short"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_log_gives_one_line(case: str, good: Path, tmp_path: Path) -> None:
    edit, expected = CASES[case]
    bad = _edit(good, tmp_path, edit)
    out = tmp_path / "id.yaml"
    result = _run("identify", TORQUE_LEG, bad, "--out", out, "--base-frequency", "0.5")
    lines = result.stderr.strip().splitlines()
    assert result.exit_code == 2 and len(lines) == 1, result.stderr
    assert str(bad) in lines[0] and expected in lines[0], lines[0]
    assert not out.exists()


def test_shorter_than_a_period(good: Path, tmp_path: Path) -> None:
    result = _run("identify", TORQUE_LEG, good, "--out", tmp_path / "id.yaml", "--base-frequency", "0.1")
    assert result.exit_code == 2
    assert "shorter than one period (10 s) of the lowest excited frequency 0.1 Hz" in result.stderr


def test_unexcited_joint_names_the_parameters(tmp_path: Path) -> None:
    """The knee held still: its parameters are not excited; the error names them."""
    robot = load(TORQUE_LEG)
    t = np.arange(0.0, 4.0, 1e-3)
    q, qd, qdd = fourier(t, 2, seed=7)
    q[:, 1] = qd[:, 1] = qdd[:, 1] = 0.0
    tau = np.array([robot.tau(*s) for s in zip(q, qd, qdd)])
    log = write_log(tmp_path / "still.csv", t, JOINTS, q=q, u=tau)
    result = _run("identify", TORQUE_LEG, log, "--out", tmp_path / "id.yaml", "--base-frequency", "0.5")
    assert result.exit_code == 2, result.output
    assert "the logs do not excite" in result.stderr and "knee" in result.stderr
    assert not (tmp_path / "id.yaml").exists()


def test_unknown_known_parameter(good: Path, tmp_path: Path) -> None:
    result = _run("identify", TORQUE_LEG, good, "--known", "J", "--base-frequency", "0.5")
    assert result.exit_code == 2 and "--known J: not an actuator parameter of this robot" in result.stderr
