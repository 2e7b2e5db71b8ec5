"""Locked joints (the robot file's ``locked``) against Pinocchio's buildReducedModel, and their errors.

M, C (computeCoriolisMatrix) and G of the reduced robot at 60 seeded random states per case, 1e-9
relative to the largest entry of Pinocchio's (the tolerance of test_pinocchio.py); the Panda's
fingers are locked through their ``<mimic>``; continuous, prismatic (non-unit axis) and oblique
axes are locked on the repository's test URDFs. Errors are one line naming the key.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from pin_support import example_robot_data, pin_q, rel, robot_file

from smcgen.description import load_description
from smcgen.description.load import parse_urdf_robot
from smcgen.errors import DescriptionError, DescriptionWarning
from smcgen.model.robot import RobotModel

pin = pytest.importorskip("pinocchio")

ROOT = Path(__file__).resolve().parents[1]
STATES = 60
TOL = 1e-9

# name -> (urdf factory, locked as written, every joint Pinocchio must lock (mimic followers included))
CASES = {
    "panda": (
        lambda: example_robot_data("panda_description/urdf/panda.urdf"),
        {"panda_finger_joint1": 0.025, "panda_joint4": -1.3},
        {"panda_finger_joint1": 0.025, "panda_finger_joint2": 0.025, "panda_joint4": -1.3},
    ),
    "tree": (
        lambda: ROOT / "tests" / "urdf" / "tree.urdf",
        {"l_wrist": 2.5, "r_wrist": 0.7, "l_shoulder": -0.4},
        {"l_wrist": 2.5, "r_wrist": 0.7, "l_shoulder": -0.4},
    ),
    "prismatic": (
        lambda: ROOT / "tests" / "urdf" / "prismatic.urdf",
        {"extend": 0.07, "lift": -0.15},
        {"extend": 0.07, "lift": -0.15},
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_matches_pinocchio_reduced_model(case: str) -> None:
    make, locked, every = CASES[case]
    urdf = make()
    robot = RobotModel(parse_urdf_robot(robot_file(urdf, locked=locked), str(ROOT / "robot.yaml")))
    full = pin.buildModelFromUrdf(str(urdf))
    ids = [full.getJointId(name) for name in every]
    q_full = pin.neutral(full)
    for jid, value in zip(ids, every.values()):
        joint = full.joints[jid]
        if joint.nq == 2:  # continuous: (cos, sin)
            q_full[joint.idx_q : joint.idx_q + 2] = np.cos(value), np.sin(value)
        else:
            q_full[joint.idx_q] = value
    model = pin.buildReducedModel(full, ids, q_full)
    # the same joints; Pinocchio's order may differ (a locked joint's subtree moves up), v maps it
    assert sorted(robot.joint_names) == sorted(model.names[1:]), (robot.joint_names, list(model.names))
    jids = [model.getJointId(name) for name in robot.joint_names]
    v = np.array([model.joints[j].idx_v for j in jids])
    data = model.createData()
    rng = np.random.default_rng(20261225)
    worst = {"M": 0.0, "C": 0.0, "G": 0.0}
    for _ in range(STATES):
        q, qd = rng.uniform(-2.0, 2.0, robot.n), rng.uniform(-2.0, 2.0, robot.n)
        pq, pqd = pin_q(model, jids, q), np.zeros(model.nv)
        pqd[v] = qd
        m_ref = pin.crba(model, data, pq)
        m_ref = np.triu(m_ref) + np.triu(m_ref, 1).T
        sel = np.ix_(v, v)
        worst["M"] = max(worst["M"], rel(robot.M(q), m_ref[sel]))
        worst["C"] = max(worst["C"], rel(robot.C(q, qd), pin.computeCoriolisMatrix(model, data, pq, pqd)[sel]))
        worst["G"] = max(worst["G"], rel(robot.G(q), pin.computeGeneralizedGravity(model, data, pq)[v]))
    assert max(worst.values()) < TOL, f"{case}: {worst}"


def test_locking_changes_the_model() -> None:
    """The locked position matters (a test that would pass with the joint locked at 0 could not fail)."""
    urdf = ROOT / "tests" / "urdf" / "tree.urdf"
    a, b = (
        RobotModel(parse_urdf_robot(robot_file(urdf, locked={"l_shoulder": x}), str(ROOT / "robot.yaml")))
        for x in (-0.4, 0.0)
    )
    q = np.full(a.n, 0.3)
    assert rel(a.G(q), b.G(q)) > 1e-3


# --------------------------------------------------------------------------- errors and mimic joints

LIMIT = '<limit lower="-1" upper="1" velocity="2" effort="10"/>'
INERTIAL = '<inertial><origin xyz="0.1 0 0.2"/><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>'


def _urdf(mimic: str = 'multiplier="2" offset="0.1"') -> str:
    links = "".join(f'<link name="{n}">{INERTIAL}</link>' for n in ("l1", "l2", "l3", "l4"))
    def joint(name: str, parent: str, child: str, extra: str = "") -> str:
        return (
            f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>{LIMIT}{extra}</joint>'
        )
    return (
        f'<robot name="r"><link name="base"/>{links}'
        f'<joint name="mount" type="fixed"><parent link="base"/><child link="l1"/></joint>'
        + joint("a", "l1", "l2") + joint("b", "l2", "l3", f'<mimic joint="a" {mimic}/>')
        + joint("c", "l3", "l4") + "</robot>"
    )


def _write(tmp_path: Path, urdf: str, **extra) -> Path:
    (tmp_path / "r.urdf").write_text(urdf)
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(robot_file(Path("r.urdf"), **extra)))
    return path


def _error(tmp_path: Path, **extra) -> DescriptionError:
    with pytest.raises(DescriptionError) as info:
        load_description(_write(tmp_path, _urdf(), **extra))
    assert "\n" not in str(info.value)
    return info.value


@pytest.mark.parametrize(
    "extra, key, reason",
    [
        ({"locked": {"aa": 0.1}}, "locked.aa", "has no joint 'aa'; did you mean 'a'?"),
        ({"locked": {"mount": 0.1}}, "locked.mount", "is a fixed joint in the URDF; only moving joints can be locked"),
        ({"locked": {"a": 1.5}}, "locked.a", "position 1.5 rad is outside the joint's URDF range [-1, 1] rad"),
        # b mimics a: 2 * 0.6 + 0.1 = 1.3, outside b's range
        ({"locked": {"a": 0.6}}, "locked.a", "joint 'b': it mimics joint 'a', locked: its position 1.3 rad is outside"),
        ({"locked": {"a": 0.1}, "joints": {"b": {"armature": 0.1}}}, "joints.b",
         "is locked (it mimics joint 'a', locked); a locked joint takes no settings"),
        ({"locked": {"a": 0.1, "b": 0.2}, "joints": {"a": {"armature": 0.1}}}, "joints.a",
         "is locked; a locked joint takes no settings"),
        ({"locked": {"a": 0.1, "c": 0.2}}, "locked", "locks every moving joint of the URDF; at least one must move"),
        ({"locked": {"a": "0.1"}}, "locked.a", "expected a number"),
    ],
)
def test_bad_locked_entries(tmp_path: Path, extra: dict, key: str, reason: str) -> None:
    err = _error(tmp_path, **extra)
    assert err.file == str(tmp_path / "robot.yaml") and err.key == key and reason in err.reason, str(err)


def _g(path: Path) -> tuple[np.ndarray, list[str], RobotModel]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = RobotModel(load_description(path))
    return robot.G(np.zeros(robot.n)), [str(w.message) for w in caught if w.category is DescriptionWarning], robot


def test_mimic_joint_follows_its_locked_leader(tmp_path: Path) -> None:
    """Locking a locks b at 2 a + 0.1: the same model as locking both there explicitly."""
    g_mimic, notes, robot = _g(_write(tmp_path, _urdf(), locked={"a": -0.3}))
    g_both, _, _ = _g(_write(tmp_path, _urdf(), locked={"a": -0.3, "b": -0.5}))
    g_wrong, _, _ = _g(_write(tmp_path, _urdf(), locked={"a": -0.3, "b": 0.0}))
    assert notes == [] and robot.joint_names == ("c",)
    assert np.array_equal(g_mimic, g_both) and rel(g_wrong, g_both) > 1e-3


def test_moving_mimic_joint_warns(tmp_path: Path) -> None:
    _, notes, robot = _g(_write(tmp_path, _urdf()))
    assert robot.n == 3
    assert len(notes) == 1 and "joint 'b' (line 1): mimics joint 'a' in the URDF; modelled as an independent joint" in notes[0]
