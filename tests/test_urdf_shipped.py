"""URDFs as other packages ship them (issue 21 item 7), each compared with Pinocchio where it loads them.

(a) undeclared namespace prefixes (Drake's ``drake:acceleration``, ``<drake:collision_filter_group>``)
are not errors; (b) a model-only file needs no limits or effort the model never uses (values are
assumed, with one warning per joint), and a file with a controller gets every missing key in one
line; (c) an ``<inertial>`` without ``<inertia>`` is a point mass (zero tensor), as urdfdom reads it.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from pin_support import pin_q, rel

from smcgen.description import load_description
from smcgen.errors import DescriptionError, DescriptionWarning
from smcgen.model.robot import RobotModel

pin = pytest.importorskip("pinocchio")

TENSOR = '<inertia ixx="0.03" iyy="0.03" izz="0.02" ixy="0.001" ixz="0" iyz="0.002"/>'


def _link(name: str, mass: float = 1.0, tensor: str = TENSOR) -> str:
    return f'<link name="{name}"><inertial><origin xyz="0.05 0 0.1"/><mass value="{mass}"/>{tensor}</inertial></link>'


def _joint(name: str, parent: str, child: str, kind: str = "revolute", limit: str = "", extra: str = "") -> str:
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0 0.1 0.2" rpy="0.1 0 0.3"/><axis xyz="0 1 0"/>{limit}{extra}</joint>'
    )


LIMIT = '<limit lower="-2" upper="2" velocity="3" effort="30"{attr}/>'


def _arm(attr: str = "", extra: str = "", head: str = '<robot name="r">') -> str:
    return (
        f"{head}{_link('base')}{_link('a')}{_link('b')}{_link('c')}"
        + _joint("j1", "base", "a", limit=LIMIT.format(attr=attr))
        + _joint("j2", "a", "b", limit=LIMIT.format(attr=attr))
        + _joint("j3", "b", "c", kind="continuous", limit='<limit velocity="3" effort="30"/>')
        + extra + "</robot>"
    )


def _files(tmp_path: Path, text: str, controller: bool = False) -> Path:
    tmp_path.mkdir(parents=True, exist_ok=True)
    (tmp_path / "r.urdf").write_text(text)
    data = {"version": 1, "name": "r", "urdf": "r.urdf"}
    if controller:
        data["controller"] = {"lambda": 10, "F": 1, "K": 1, "sample_time": 0.001, "measured": ["q", "qd"]}
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _load(path: Path) -> tuple[RobotModel, list[str]]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = RobotModel(load_description(path))
    return robot, [str(w.message) for w in caught if w.category is DescriptionWarning]


def _against_pinocchio(robot: RobotModel, urdf: Path) -> float:
    """Worst relative difference of M, C, G from Pinocchio's reading of the same file, 30 seeded states."""
    model = pin.buildModelFromUrdf(str(urdf))
    ids = [model.getJointId(name) for name in robot.joint_names]
    assert model.nv == robot.n
    v = np.array([model.joints[j].idx_v for j in ids])
    data, rng, worst = model.createData(), np.random.default_rng(20261225), 0.0
    for _ in range(30):
        q, qd = rng.uniform(-2, 2, robot.n), rng.uniform(-2, 2, robot.n)
        pq, pqd = pin_q(model, ids, q), np.zeros(model.nv)
        pqd[v] = qd
        m = pin.crba(model, data, pq)
        m = np.triu(m) + np.triu(m, 1).T
        sel = np.ix_(v, v)
        worst = max(
            worst, rel(robot.M(q), m[sel]), rel(robot.C(q, qd), pin.computeCoriolisMatrix(model, data, pq, pqd)[sel]),
            rel(robot.G(q), pin.computeGeneralizedGravity(model, data, pq)[v]),
        )
    return worst


# --------------------------------------------------------------------------- (a) namespaces


DRAKE = (
    '<drake:collision_filter_group name="arm"><drake:member link="a"/><drake:member link="b"/>'
    '<drake:ignored_collision_filter_group name="arm"/></drake:collision_filter_group>'
)


def test_undeclared_namespace_prefixes_are_not_read(tmp_path: Path) -> None:
    plain, _ = _load(_files(tmp_path / "plain", _arm()))
    text = _arm(attr=' drake:acceleration="20"', extra=DRAKE)
    path = _files(tmp_path / "drake", text)
    drake, notes = _load(path)
    assert drake.description.model_dump() == plain.description.model_dump() and notes == []
    assert _against_pinocchio(drake, tmp_path / "drake" / "r.urdf") < 1e-9


def test_malformed_xml_is_still_an_error(tmp_path: Path) -> None:
    """Recovery is used for namespaces only: a real syntax error next to a prefix is still reported."""
    for text in (_arm(extra="<link name='x'>"), _arm(attr=' drake:acceleration="20"', extra="<drake:x></drake:y>")):
        with pytest.raises(DescriptionError) as info:
            load_description(_files(tmp_path, text))
        assert info.value.file == str(tmp_path / "r.urdf") and "malformed XML" in info.value.reason


# --------------------------------------------------------------------------- (b) limits only where needed


def _needy(urdfdom: bool = False) -> str:
    """j1: no range (lower = upper = 0), no effort; j2: no <limit> at all; j3: a continuous wheel without <limit>.

    urdfdom (so Pinocchio) wants an effort in every <limit> and a <limit> on a revolute joint:
    its variant has effort 0 and a <limit> without attributes but effort and velocity 0.
    """
    zero = ' effort="0"' if urdfdom else ""
    return (
        f'<robot name="r">{_link("base")}{_link("a")}{_link("b")}{_link("c")}'
        + _joint("j1", "base", "a", limit=f'<limit lower="0" upper="0" velocity="3"{zero}/>')
        + _joint("j2", "a", "b", limit='<limit effort="0" velocity="0"/>' if urdfdom else "")
        + _joint("j3", "b", "c", kind="continuous")
        + "</robot>"
    )


def test_model_only_file_assumes_and_warns(tmp_path: Path) -> None:
    robot, notes = _load(_files(tmp_path, _needy()))
    assert robot.joint_names == ("j1", "j2", "j3")
    assert len(notes) == 3, notes
    j1, j2, j3 = notes
    assert "joint 'j1' (line 1): gives no range (<limit> lower = upper = 0): position [-3.14159, 3.14159] rad " in j1
    assert "gives no effort limit for the default torque actuator" in j1 and "torque range ±1e+06 N m assumed" in j1
    assert "has no <limit>: position [-3.14159, 3.14159] rad, velocity 6.28319 rad/s assumed" in j2
    assert "has no <limit>: velocity 6.28319 rad/s assumed; gives no effort" in j3 and "position [" not in j3
    ranges = [j.limits.position for j in robot.description.joints]
    assert ranges == [(-np.pi, np.pi), (-np.pi, np.pi), None]
    loadable, notes = _load(_files(tmp_path / "urdfdom", _needy(urdfdom=True)))
    assert len(notes) == 3 and loadable.description.model_dump() == robot.description.model_dump()
    assert _against_pinocchio(loadable, tmp_path / "urdfdom" / "r.urdf") < 1e-9


def test_controller_file_gets_every_missing_key_at_once(tmp_path: Path) -> None:
    with pytest.raises(DescriptionError) as info:
        load_description(_files(tmp_path, _needy(), controller=True))
    err = info.value
    assert "\n" not in str(err) and err.file == str(tmp_path / "robot.yaml") and err.key == "joints.j1.limits.position"
    for key in ("joints.j1.actuator", "joints.j2.limits.position", "joints.j2.limits.velocity", "joints.j2.actuator",
                "joints.j3.limits.velocity", "joints.j3.actuator"):
        assert f"also {key}: required:" in err.reason, (key, err.reason)
    assert "joints.j3.limits.position" not in err.reason  # a continuous joint has no range


# --------------------------------------------------------------------------- (c) <inertial> without <inertia>


def test_inertial_without_inertia_is_a_point_mass(tmp_path: Path) -> None:
    no_tensor = _arm().replace(_link("base"), _link("base", tensor="")).replace(_link("b"), _link("b", 2.0, tensor=""))
    robot, notes = _load(_files(tmp_path, no_tensor))
    point = '<inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/>'
    explicit = _arm().replace(_link("b"), _link("b", 2.0, tensor=point))
    same, _ = _load(_files(tmp_path / "explicit", explicit))
    assert robot.description.model_dump() == same.description.model_dump()
    # the fixed root's inertial is discarded: only the moving link warns
    assert len(notes) == 1 and "link 'b' (line 1): <inertial> without <inertia>: a zero tensor assumed" in notes[0]
    assert _against_pinocchio(robot, tmp_path / "r.urdf") < 1e-9
