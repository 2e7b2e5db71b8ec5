"""Trees, joint types, fixed-joint merging and URDF input: structure and error messages."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

import smcgen
from smcgen.description import parse
from smcgen.description.load import load_description, parse_urdf_robot
from smcgen.errors import DescriptionError
from smcgen.model.robot import RobotModel

ROOT = Path(__file__).resolve().parents[1]
URDF_DIR = ROOT / "tests" / "urdf"
LEG = yaml.safe_load((ROOT / "examples" / "pneumatic_leg.yaml").read_text())


def _urdf_file(urdf: str | Path, **extra) -> dict:
    return {
        "version": 1, "name": "t", "urdf": str(urdf),
        "default_limits": {"velocity": 5.0, "acceleration": 50.0},
        "controller": {"lambda": 10, "F": 1, "K": 1, "sample_time": 0.001, "measured": ["q", "qd"]},
        **extra,
    }


def _urdf_error(tmp_path: Path, text: str | None = None, **extra) -> DescriptionError:
    urdf = tmp_path / "r.urdf"
    if text is not None:
        urdf.write_text(text)
    with pytest.raises(DescriptionError) as info:
        parse_urdf_robot(_urdf_file(urdf, **extra), str(tmp_path / "robot.yaml"))
    assert "\n" not in str(info.value)
    return info.value


# --------------------------------------------------------------------------- native trees


def _branchy() -> dict:
    """The leg with a second branch on the hip and a fixed body on the knee."""
    data = copy.deepcopy(LEG)
    hip, knee = data["joints"]
    tail = copy.deepcopy(knee)
    tail.update(name="tail", parent="hip", xyz=[0.1, 0, 0])
    weight = {"name": "weight", "type": "fixed", "xyz": [0, 0, -0.25], "rpy": [0.3, 0.2, 0.1],
              "body": {"mass": 0.5, "com": [0.01, 0, 0], "inertia": {"ixx": 0.001, "iyy": 0.002, "izz": 0.0015}}}
    knee_tip = copy.deepcopy(knee)
    knee_tip.update(name="ankle", parent="weight", xyz=[0, 0, -0.1])
    data["joints"] = [hip, knee, weight, tail, knee_tip]
    for key in ("lambda1", "lambda2", "F", "K"):
        data["controller"][key] = data["controller"][key][0]
    return data


def test_native_tree_with_a_fixed_body() -> None:
    robot = RobotModel(parse(_branchy()))
    assert robot.joint_names == ("hip", "knee", "tail", "ankle")
    assert robot.kinematics.parent == (-1, 0, 0, 1)
    knee = robot.description.joints[1]
    # mass adds; the centre of mass is the weighted mean of the two (weight at z = -0.25, rotated)
    assert knee.body.mass == pytest.approx(1.5)
    rot = robot.kinematics.origin[3, :3, :3]  # the ankle frame is the weight's, shifted along it
    assert np.allclose(robot.kinematics.origin[3, :3, 3], np.array([0, 0, -0.25]) + rot @ [0, 0, -0.1])
    assert knee.body.com[2] == pytest.approx((1.0 * -0.125 + 0.5 * (-0.25 + rot[2, 0] * 0.01)) / 1.5)


def test_fixed_body_equals_the_merged_body() -> None:
    """Splitting a link in two by a fixed joint does not change the dynamics."""
    data = copy.deepcopy(LEG)
    knee = data["joints"][1]
    # The knee body as two halves of its rod (mass 1, length 0.25), the lower one on a fixed
    # joint: each half has m (L/2)^2 / 12 about its own centre, and the parallel-axis theorem
    # must give back the file's m L^2 / 12 about the rod's centre (and izz 0.0002).
    half = {"mass": 0.5, "com": [0, 0, -0.0625], "inertia": {"ixx": 0.5 * 0.125**2 / 12, "iyy": 0.5 * 0.125**2 / 12, "izz": 0.0001}}
    knee["body"] = half
    data["joints"].append({"name": "lower", "type": "fixed", "xyz": [0, 0, -0.125], "body": half})
    split, whole = smcgen.RobotModel(parse(data)), smcgen.RobotModel(parse(LEG))
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, qd = rng.normal(size=2), rng.normal(size=2)
        assert np.allclose(split.G(q), whole.G(q), rtol=1e-12, atol=1e-14)
        assert np.allclose(split.M(q), whole.M(q), rtol=1e-12, atol=1e-14)
        assert np.allclose(split.C(q, qd), whole.C(q, qd), rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize(
    "edit, key, reason",
    [
        (lambda j: j[1].update(parent="nope"), "joints[1].parent", "no joint named 'nope'"),
        (lambda j: j[0].update(parent="knee"), "joints[0].parent", "listed after 'hip'"),
        (lambda j: j[1].update(name="base"), "joints[1].name", "names the fixed base"),
        (lambda j: j[1].update(type="fixed"), "joints[1].axis", "a fixed joint does not move"),
        (lambda j: j[1].pop("actuator"), "joints[1].actuator", "required key is missing"),
        (lambda j: j[1].pop("axis"), "joints[1].axis", "required key is missing"),
        (lambda j: j[1].update(type="continuous"), "joints[1].limits.position", "continuous joint has no range"),
        (lambda j: j[1]["limits"].pop("position"), "joints[1].limits.position", "required key is missing"),
        (lambda j: j[1].update(type="floating"), "joints[1].type", "must be one of"),
    ],
)
def test_tree_errors(edit, key, reason) -> None:
    data = copy.deepcopy(LEG)
    edit(data["joints"])
    with pytest.raises(DescriptionError) as info:
        parse(data, "leg.yaml")
    assert info.value.key == key, str(info.value)
    assert reason in info.value.reason, str(info.value)


def test_continuous_joint_is_revolute_without_range() -> None:
    data = copy.deepcopy(LEG)
    data["joints"][1]["type"] = "continuous"
    del data["joints"][1]["limits"]["position"]
    robot, leg = RobotModel(parse(data)), RobotModel(parse(LEG))
    q = np.array([0.3, 2.9])
    assert np.array_equal(robot.M(q), leg.M(q)) and np.array_equal(robot.G(q), leg.G(q))


# --------------------------------------------------------------------------- URDF


def test_urdf_joint_order_is_depth_first_in_file_order() -> None:
    robot = parse_urdf_robot(_urdf_file(URDF_DIR / "tree.urdf"), str(ROOT / "robot.yaml"))
    assert robot.joint_names == (
        "waist_yaw", "l_shoulder", "l_elbow", "l_wrist", "r_shoulder", "r_elbow", "r_wrist", "neck"
    )
    parents = {j.name: j.parent for j in robot.joints}
    assert parents["l_shoulder"] == parents["r_shoulder"] == parents["neck"] == "waist_yaw"
    assert parents["waist_yaw"] == "base"


def test_urdf_values_and_overrides() -> None:
    data = _urdf_file(
        URDF_DIR / "prismatic.urdf",
        default_limits={"acceleration": 50.0},
        default_actuator={"type": "torque", "torque": {"min": -5, "max": 5}},
        joints={"swing": {"friction": {"viscous": 0.7}, "limits": {"velocity": 1.5}, "armature": 0.1,
                          "actuator": {"type": "torque", "torque": {"min": -9, "max": 9}}}},
    )
    robot = parse_urdf_robot(data, str(ROOT / "robot.yaml"))
    lift, swing, extend, spin = robot.joints
    assert (lift.type, spin.type) == ("prismatic", "continuous")
    assert lift.friction.viscous == 2.0 and lift.friction.coulomb == 1.0  # URDF <dynamics>
    assert lift.limits.position == (-0.2, 0.5) and lift.limits.velocity == 0.5
    assert lift.actuator.torque.max == 5
    assert swing.friction.viscous == 0.7 and swing.friction.coulomb == 0.0
    assert swing.limits.velocity == 1.5 and swing.limits.position == (-2.0, 2.0)
    assert swing.armature == 0.1 and swing.actuator.torque.max == 9
    assert spin.limits.position is None
    assert np.allclose(extend.axis, np.array([1, 1, 0]) / np.sqrt(2))
    # the massive fixed tool is merged into the wrist body
    assert spin.body.mass == pytest.approx(0.7)


def test_default_actuator_is_torque_within_effort() -> None:
    robot = load_description(ROOT / "examples" / "ur5_torque.yaml")
    assert [j.actuator.torque.max for j in robot.joints] == [150, 150, 150, 28, 28, 28]
    assert robot.joints[0].actuator.torque.min == -150


def test_urdf_path_is_relative_to_the_robot_file() -> None:
    robot = smcgen.load(ROOT / "examples" / "ur5_pneumatic.yaml")
    assert robot.n == 6 and robot.joint_names[0] == "shoulder_pan_joint"


ONE_LINK = """<robot name="r"><link name="base"/>
<link name="a"><inertial><mass value="{mass}"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
<joint name="j" type="{type}"><parent link="base"/><child link="{child}"/><axis xyz="0 0 1"/>
<limit lower="-1" upper="1" velocity="1" effort="10"/></joint></robot>"""


def test_urdf_missing_file(tmp_path: Path) -> None:
    err = _urdf_error(tmp_path)
    assert err.file == str(tmp_path / "r.urdf") and "cannot read URDF file" in err.reason


def test_urdf_malformed_xml(tmp_path: Path) -> None:
    err = _urdf_error(tmp_path, "<robot name='r'><link name='a'></robot>")
    assert err.file == str(tmp_path / "r.urdf") and "malformed XML" in err.reason and err.key == "line 1"


def test_urdf_listed_joint_missing(tmp_path: Path) -> None:
    err = _urdf_error(tmp_path, ONE_LINK.format(mass=1, type="revolute", child="a"), joints={"elbow": {"armature": 1}})
    assert err.file == str(tmp_path / "robot.yaml") and err.key == "joints.elbow"
    assert "has no joint 'elbow'" in err.reason and str(tmp_path / "r.urdf") in err.reason


@pytest.mark.parametrize("kind", ["floating", "planar"])
def test_urdf_unsupported_joint_type(tmp_path: Path, kind: str) -> None:
    err = _urdf_error(tmp_path, ONE_LINK.format(mass=1, type=kind, child="a"))
    assert err.key == "joint 'j' (line 3)" and f"type {kind!r} is not supported" in err.reason


def test_urdf_undefined_link(tmp_path: Path) -> None:
    err = _urdf_error(tmp_path, ONE_LINK.format(mass=1, type="revolute", child="b"))
    assert err.key == "joint 'j' (line 3)" and "child link 'b' is not defined" in err.reason


def test_urdf_negative_moment_names_the_link(tmp_path: Path) -> None:
    text = ONE_LINK.format(mass=1, type="revolute", child="a").replace('ixx="0.1"', 'ixx="-0.1"')
    err = _urdf_error(tmp_path, text)
    assert err.file == str(tmp_path / "r.urdf") and err.key == "link 'a' (line 2)"
    assert "principal moment -0.1 kg m^2 is negative" in err.reason


def test_urdf_robot_file_keys_are_validated(tmp_path: Path) -> None:
    (tmp_path / "r.urdf").write_text(ONE_LINK.format(mass=1, type="revolute", child="a"))
    data = _urdf_file(tmp_path / "r.urdf", joints={"j": {"armatur": 1}})
    with pytest.raises(DescriptionError) as info:
        parse_urdf_robot(data, "robot.yaml")
    assert info.value.key == "joints.j.armatur" and "did you mean 'armature'" in info.value.reason


def test_urdf_continuous_from_velocity_only(tmp_path: Path) -> None:
    text = ONE_LINK.format(mass=1, type="continuous", child="a").replace('lower="-1" upper="1" ', "")
    (tmp_path / "r.urdf").write_text(text)
    robot = parse_urdf_robot(_urdf_file(tmp_path / "r.urdf"), str(tmp_path / "robot.yaml"))
    assert robot.joints[0].type == "continuous" and robot.joints[0].limits.position is None


# --------------------------------------------------------------------------- generated C


@pytest.mark.parametrize("name", ["ur5_pneumatic", "ur5_torque"])
def test_generated_c_matches_the_model_and_law(builds, name) -> None:
    """The compiled UR5 controllers: model functions and law against CasADi, 50 random states."""
    model, ctl = builds.model(name), builds.controller(name)
    law = model.control_law
    rng = np.random.default_rng(11)
    for _ in range(50):
        q, qd, qdd = rng.uniform(-3, 3, 6), rng.uniform(-2, 2, 6), rng.uniform(-5, 5, 6)
        for fn, args in (("M", (q,)), ("C", (q, qd)), ("G", (q,)), ("Mdot", (q, qd)),
                         ("Cdot", (q, qd, qdd)), ("Gdot", (q, qd)), ("nle", (q, qd)), ("tau", (q, qd, qdd))):
            ref = getattr(model, fn)(*args)
            got = np.asarray(getattr(ctl.module, fn)(*args))
            assert np.abs(got - ref).max() <= 1e-12 * max(1.0, np.abs(ref).max()), fn
        # The fused M, C, G: the same three through the binding, against the separate CasADi functions
        # and the fused one (one function, three outputs).
        fused, fused_ref = ctl.module.MCG(q, qd), model.MCG(q, qd)
        assert isinstance(fused, tuple) and [a.shape for a in fused] == [(6, 6), (6, 6), (6,)]
        for got, ref, ref2 in zip(fused, (model.M(q), model.C(q, qd), model.G(q)), fused_ref):
            scale = 1e-12 * max(1.0, np.abs(ref).max())
            assert np.abs(got - ref).max() <= scale and np.abs(ref2 - ref).max() <= scale
        y = np.concatenate([q, qd, qdd][: law.relative_degree])
        ref_in = rng.uniform(-1, 1, law.nref)
        ctl.reset()
        ctl.step(y, ref_in)
        u_raw, s = model.law(y, ref_in)
        assert np.abs(np.asarray(ctl.u_raw) - u_raw).max() <= 1e-12 * max(1.0, np.abs(u_raw).max())
        assert np.abs(np.asarray(ctl.s) - s).max() <= 1e-12 * max(1.0, np.abs(s).max())


def test_generated_mcg_matches_pinocchio(builds) -> None:
    """The compiled UR5's fused MCG against Pinocchio's crba, computeCoriolisMatrix and
    computeGeneralizedGravity on the same URDF (no armature, so M is the links' alone), 50 states."""
    pin = pytest.importorskip("pinocchio")
    from pin_support import pin_q, rel

    ctl = builds.controller("ur5_torque")
    model = builds.model("ur5_torque")
    pm = pin.buildModelFromUrdf(str(ROOT / "examples" / "urdf" / "ur5_robot.urdf"))
    data = pm.createData()
    ids = [pm.getJointId(name) for name in model.joint_names]
    v = np.array([pm.joints[j].idx_v for j in ids])
    assert pm.nv == 6 and sorted(v) == list(range(6))
    rng = np.random.default_rng(23)
    sel = np.ix_(v, v)
    for _ in range(50):
        q, qd = rng.uniform(-3, 3, 6), rng.uniform(-2, 2, 6)
        pq, pqd = pin_q(pm, ids, q), np.zeros(6)
        pqd[v] = qd
        m_ref = pin.crba(pm, data, pq)
        m_ref = np.triu(m_ref) + np.triu(m_ref, 1).T
        c_ref = pin.computeCoriolisMatrix(pm, data, pq, pqd)
        g_ref = pin.computeGeneralizedGravity(pm, data, pq)
        m, c, g = ctl.module.MCG(q, qd)
        assert max(rel(m, m_ref[sel]), rel(c, c_ref[sel]), rel(g, g_ref[v])) < 1e-9
