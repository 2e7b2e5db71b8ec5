"""URDFs as they come: what is read and what is not, inertial data as given, C names, M(q).

Closed forms (point masses, rods) and Pinocchio check the model of the unusual bodies; the
messages are checked for their file, key and reason.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

import smcgen
from smcgen.description import load_description
from smcgen.description.load import parse_urdf_robot
from smcgen.description.urdf import c_name
from smcgen.emit.render import render
from smcgen.errors import DescriptionError, DescriptionWarning
from smcgen.model import massmatrix
from smcgen.model.robot import RobotModel
from smcgen.pipeline import plan_of

G = 9.81
LIMIT = '<limit lower="-1.5" upper="1.5" velocity="5" effort="20"/>'


def link(name: str, mass: float | None = None, com: str = "0 0 0", tensor=(0, 0, 0, 0, 0, 0), extra: str = "") -> str:
    """A <link>; tensor (ixx, iyy, izz, ixy, ixz, iyz); no <inertial> when mass is None."""
    if mass is None:
        return f'<link name="{name}">{extra}</link>'
    ixx, iyy, izz, ixy, ixz, iyz = tensor
    return (
        f'<link name="{name}">{extra}<inertial><origin xyz="{com}"/><mass value="{mass}"/>'
        f'<inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="{ixy}" ixz="{ixz}" iyz="{iyz}"/></inertial></link>'
    )


def joint(name: str, parent: str, child: str, kind: str = "revolute", axis: str = "0 1 0", xyz: str = "0 0 0",
          extra: str = "", limit: str = LIMIT) -> str:
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}"/><axis xyz="{axis}"/>{limit if kind != "fixed" else ""}{extra}</joint>'
    )


def urdf(*parts: str, head: str = '<robot name="r">') -> str:
    return head + "\n" + "\n".join(parts) + "\n</robot>\n"


def files(tmp_path: Path, text: str, **extra) -> Path:
    """Write the URDF and a torque robot file around it; the robot file's path."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    (tmp_path / "r.urdf").write_text(text)
    data = {
        "version": 1, "name": "t", "urdf": "r.urdf",
        "default_limits": {"velocity": 5.0, "acceleration": 50.0},
        "controller": {"lambda": 10, "F": 1, "K": 1, "sample_time": 0.001, "measured": ["q", "qd"]},
        **extra,
    }
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def loaded(tmp_path: Path, text: str, **extra) -> tuple[smcgen.LoadedRobot, list[str]]:
    """smcgen.load of the files, and the warnings it issued."""
    path = files(tmp_path, text, **extra)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = smcgen.load(path)
    return robot, [str(w.message) for w in caught if issubclass(w.category, DescriptionWarning)]


def error(tmp_path: Path, text: str, **extra) -> DescriptionError:
    path = files(tmp_path, text, **extra)
    with pytest.raises(DescriptionError) as info:
        smcgen.load(path)
    assert "\n" not in str(info.value)
    return info.value


ARM = [
    '<link name="base"/>',
    link("upper", 1.5, "0 0 -0.15", (0.0075, 0.0075, 0.0005, 0, 0, 0)),
    link("lower", 1.0, "0 0 -0.125", (0.0052, 0.0052, 0.0002, 0, 0, 0)),
    joint("shoulder", "base", "upper"),
    joint("elbow", "upper", "lower", xyz="0 0 -0.3"),
]


# --------------------------------------------------------------------------- what is read


NOISE = [
    '<material name="grey"><texture/></material>',  # a texture without filename (iCub)
    '<transmission name="t"><joint name="elbow"/></transmission>',  # no type (PR2)
    '<gazebo reference="upper"><mu1>0.2</mu1><anything/></gazebo>',
    '<xacro:property xmlns:xacro="http://wiki.ros.org/xacro" name="x" value="1"/>',
    "<!-- a comment -->",
]
NOISY_UPPER = (
    '<visual><geometry><mesh/></geometry><material name="m"><texture/></material></visual>'
    "<collision><geometry><box/></geometry></collision>"
)


def test_what_the_dynamics_do_not_need_is_not_read(tmp_path: Path) -> None:
    plain, _ = loaded(tmp_path / "a", urdf(*ARM))
    upper = link("upper", 1.5, "0 0 -0.15", (0.0075, 0.0075, 0.0005, 0, 0, 0), extra=NOISY_UPPER)
    elbow = joint("elbow", "upper", "lower", xyz="0 0 -0.3",
                  extra='<calibration rising="0"/><safety_controller k_velocity="1"/>')
    text = urdf(ARM[0], upper, ARM[2], ARM[3], elbow, *NOISE, head="<robot>")  # no robot name
    noisy, issued = loaded(tmp_path / "b", text)
    assert noisy.description.model_dump() == plain.description.model_dump() and issued == []


@pytest.mark.parametrize(
    "old, new, key, reason",
    [
        ('izz="0.0005" ', "", "link 'upper' (line 3)", "<inertia> needs the attribute 'izz'"),
        ('mass value="1.5"', 'mass value="heavy"', "link 'upper' (line 3)", "value: expected a finite number (got 'heavy')"),
        ('mass value="1.5"', 'mass value="nan"', "link 'upper' (line 3)", "expected a finite number (got 'nan')"),
        ('<mass value="1.5"/>', "", "link 'upper' (line 3)", "<inertial> needs a <mass> element"),
        ('origin xyz="0 0 -0.15"', 'origin xyz="0 -0.15"', "link 'upper' (line 3)", "xyz: expected 3 finite numbers"),
        ('type="revolute"', "", "joint 'shoulder' (line 5)", "no type; a URDF joint is one of revolute"),
        ('type="revolute"', 'type="ball"', "joint 'shoulder' (line 5)", "type 'ball'; a URDF joint is one of"),
        ('<link name="lower">', '<link name="upper">', "link 'upper' (line 4)", "a second link named 'upper' (the first is on line 3)"),
        ('<link name="lower">', "<link>", "line 4", "<link> without a name"),
        ('velocity="5"', 'velocity="1e999"', "joint 'shoulder' (line 5)", "expected a finite number (got '1e999')"),
        ('<parent link="base"/>', "<parent/>", "joint 'shoulder' (line 5)", "<parent> needs the attribute 'link'"),
        ('<child link="upper"/>', "", "joint 'shoulder' (line 5)", "<joint> needs a <child> element"),
    ],
)
def test_reader_errors_name_the_element_and_line(tmp_path: Path, old: str, new: str, key: str, reason: str) -> None:
    text = urdf(*ARM)
    assert text.count(old) >= 1
    err = error(tmp_path, text.replace(old, new, 1))
    assert err.file == str(tmp_path / "r.urdf") and err.key == key and reason in err.reason, str(err)


@pytest.mark.parametrize(
    "text, key, reason",
    [
        ("<sdf/>", "line 1", "the root element is <sdf>, not <robot>"),
        ("<robot>", "line 1", "malformed XML"),
        ("<robot/>", "", "the URDF has no <link>"),
        (urdf('<link name="a"/>', '<link name="b"/>', joint("f", "a", "b", "fixed")), "", "has no moving joint"),
        (urdf(*ARM, joint("shoulder", "lower", "base")), "joint 'shoulder' (line 7)", "a second joint named 'shoulder'"),
    ],
)
def test_file_errors(tmp_path: Path, text: str, key: str, reason: str) -> None:
    err = error(tmp_path, text)
    assert err.key == key and reason in err.reason, str(err)


def test_entities_are_not_expanded(tmp_path: Path) -> None:
    """No external entity is read (the reader parses with resolve_entities off and no network)."""
    secret = tmp_path / "secret.txt"
    secret.write_text("31415.9265")
    text = urdf(*ARM).replace('mass value="1.5"', 'mass value="&x;"')
    text = f'<!DOCTYPE robot [<!ENTITY x SYSTEM "{secret}">]>\n' + text
    err = error(tmp_path, text)
    assert "31415" not in str(err) and "external entity" in err.reason


# --------------------------------------------------------------------------- inertial data as given


def _pendulum(body: str, axis: str = "0 1 0") -> str:
    return urdf('<link name="base"/>', body, joint("j", "base", "a", axis=axis))


def test_point_mass_is_m_r2(tmp_path: Path) -> None:
    """A point mass m at r below a horizontal axis: M = m r^2, G = m g r sin q (no warning)."""
    m, r = 2.0, 0.4
    robot, issued = loaded(tmp_path, _pendulum(link("a", m, f"0 0 {-r}")))
    for q in (-1.0, 0.3, 1.2):
        assert robot.M([q]).item() == pytest.approx(m * r**2, rel=1e-14)
        assert robot.G([q]).item() == pytest.approx(m * G * r * np.sin(q), rel=1e-13)
    assert issued == []


def test_thin_rod_about_its_end(tmp_path: Path) -> None:
    """A rod of length L along z hung from its end: I = m L^2 / 12 about its centre, 0 about its axis."""
    m, length = 1.2, 0.5
    i = m * length**2 / 12
    robot, issued = loaded(tmp_path, _pendulum(link("a", m, f"0 0 {-length / 2}", (i, i, 0, 0, 0, 0))))
    assert robot.M([0.7]).item() == pytest.approx(m * length**2 / 3, rel=1e-14) and issued == []


def test_massless_link_with_inertia_is_used_and_warned(tmp_path: Path) -> None:
    robot, issued = loaded(tmp_path, _pendulum(link("a", 0, "0 0 -0.2", (0.1, 0.2, 0.3, 0, 0, 0))))
    assert robot.M([0.4]).item() == pytest.approx(0.2, rel=1e-14) and robot.G([0.4]).item() == 0
    assert issued == [f"{tmp_path / 'r.urdf'}: link 'a' (line 3): zero mass with a non-zero inertia tensor; used as given"]
    assert robot.description.source.warnings == ("link 'a' (line 3): zero mass with a non-zero inertia tensor; used as given",)


def test_triangle_inequality_violation_is_used_and_warned(tmp_path: Path) -> None:
    robot, issued = loaded(tmp_path, _pendulum(link("a", 1.0, "0 0 -0.1", (0.01, 0.05, 0.01, 0, 0, 0))))
    assert robot.M([0.0]).item() == pytest.approx(0.05 + 0.01, rel=1e-14)
    assert len(issued) == 1 and "link 'a' (line 3): principal moments [0.01, 0.01, 0.05] kg m^2 violate" in issued[0]


def test_rounding_noise_is_zero(tmp_path: Path) -> None:
    """iCub-like tensors of 1e-20 kg m^2 with a negative moment: zero up to rounding, no message."""
    noise = (1e-20, 0, 1e-20, 1.3e-20, 0, 0)
    text = urdf(*ARM[:2], link("lower", 1.0, "0 0 -0.125", noise), *ARM[3:])
    robot, issued = loaded(tmp_path, text)
    assert issued == [] and robot.n == 2


def test_negative_moment_of_a_fixed_link_merged_into_a_fine_body_is_a_warning(tmp_path: Path) -> None:
    sensor = link("sensor", 0.01, "0 0 0", (-1e-5, 1e-5, 1e-5, 0, 0, 0))
    text = urdf(*ARM, sensor, joint("sensor_joint", "lower", "sensor", "fixed"))
    robot, issued = loaded(tmp_path, text)
    assert len(issued) == 1 and "link 'sensor' (line 7): principal moment -1e-05 kg m^2 is negative" in issued[0]
    assert "but the body it is fixed to (link 'lower') is not" in issued[0]


def test_links_fixed_to_the_base_are_not_checked(tmp_path: Path) -> None:
    """TIAGo's antennas: a clearly negative tensor on a link that never moves."""
    antenna = link("antenna", 1e-6, "0 0 0", (-3.5e-8, 3.5e-8, 9e-8, 0, 0, 0))
    robot, issued = loaded(tmp_path, urdf(*ARM, antenna, joint("antenna_joint", "base", "antenna", "fixed")))
    assert issued == [] and robot.n == 2


def test_zero_inertia_sensor_links_merge(tmp_path: Path) -> None:
    """TALOS's and HyQ's sensor and foot frames: zero or rank-deficient tensors on fixed links."""
    foot = link("foot", 0.1, "0 0 0", (0, 0, 0, 0, 0, 0))
    frame = link("frame")
    text = urdf(*ARM, foot, joint("foot_joint", "lower", "foot", "fixed", xyz="0 0 -0.25"),
                frame, joint("frame_joint", "foot", "frame", "fixed"))
    robot, issued = loaded(tmp_path, text)
    plain, _ = loaded(tmp_path / "plain", urdf(*ARM))
    assert issued == [] and robot.description.joints[1].body.mass == pytest.approx(1.1)
    q = np.array([0.3, -0.4])
    # the foot is a point mass 0.1 at 0.25 below the elbow: it adds m d^2 about the elbow axis
    assert robot.M(q)[1, 1] - plain.M(q)[1, 1] == pytest.approx(0.1 * 0.25**2, rel=1e-12)


def test_moving_link_without_inertial(tmp_path: Path) -> None:
    """A massless link between two joints (human.urdf's virtual links): the child carries the inertia."""
    text = urdf(ARM[0], link("upper"), *ARM[2:])
    robot, issued = loaded(tmp_path, text)
    assert issued == [] and robot.description.joints[0].body.mass == 0.0


def test_negative_mass_is_an_error(tmp_path: Path) -> None:
    err = error(tmp_path, urdf(*ARM).replace('mass value="1.0"', 'mass value="-1.0"'))
    assert err.file == str(tmp_path / "r.urdf") and err.key == "link 'lower' (line 4)"
    assert err.reason == "mass -1 kg is negative"


def test_negative_moment_after_merging_names_the_link(tmp_path: Path) -> None:
    """A clearly negative tensor on a fixed link that dominates its body: the merged body is not fine."""
    big = link("plate", 0.01, "0 0 0", (-1.0, 1.0, 1.0, 0, 0, 0))
    err = error(tmp_path, urdf(*ARM, big, joint("plate_joint", "lower", "plate", "fixed")))
    assert err.key == "link 'plate' (line 7)" and "principal moment -1 kg m^2 is negative" in err.reason
    assert "; merged with 'lower' into the body of joint 'elbow' it leaves a principal moment of -0.994645" in err.reason


def test_urdf_bodies_match_pinocchio(tmp_path: Path) -> None:
    """Massless inertia, a triangle violation, a point mass and merged sensor frames, against Pinocchio."""
    pin = pytest.importorskip("pinocchio")
    text = urdf(
        '<link name="base"/>',
        link("a", 0, "0.1 0 0", (0.1, 0.2, 0.3, 0.01, 0, 0)),
        link("b", 1.0, "0 0.05 -0.2", (0.01, 0.05, 0.01, 0, 0.002, 0)),
        link("c", 0.5, "0.1 0 -0.1"),
        link("d", 0.2, "0 0 0.03", (0, 1e-4, 1e-4, 0, 0, 0)),
        joint("ja", "base", "a", axis="0 0 1"),
        joint("jb", "a", "b", axis="1 0 0", xyz="0.2 0 0"),
        joint("jc", "b", "c", kind="continuous", axis="0 1 1", xyz="0 0 -0.4"),
        joint("jd", "c", "d", kind="fixed", xyz="0.1 0.1 0"),
    )
    robot, issued = loaded(tmp_path, text)
    assert len(issued) == 2  # a: massless with inertia; b: triangle inequality
    model = pin.buildModelFromUrdf(str(tmp_path / "r.urdf"))
    data = model.createData()
    rng = np.random.default_rng(5)
    for _ in range(20):
        q, qd = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3)
        pq = np.array([q[0], q[1], np.cos(q[2]), np.sin(q[2])])
        m = pin.crba(model, data, pq)
        m = np.triu(m) + np.triu(m, 1).T
        assert np.abs(robot.M(q) - m).max() <= 1e-12 * np.abs(m).max()
        c = pin.computeCoriolisMatrix(model, data, pq, qd)
        assert np.abs(robot.C(q, qd) - c).max() <= 1e-12 * np.abs(c).max()
        g = pin.computeGeneralizedGravity(model, data, pq)
        assert np.abs(robot.G(q) - g).max() <= 1e-12 * np.abs(g).max()


# --------------------------------------------------------------------------- M(q)


def test_point_mass_on_the_axis_needs_an_armature(tmp_path: Path) -> None:
    text = _pendulum(link("a", 2.0, "0 0 -0.4"), axis="0 0 1")
    err = error(tmp_path, text)
    assert err.file == str(tmp_path / "robot.yaml") and err.key == "joints.j.armature"
    assert err.reason.startswith("M(q) is not positive definite: joint 'j' moves no inertia about its axis")
    assert "an armature (the actuator's reflected inertia" in err.reason
    robot, _ = loaded(tmp_path, text, joints={"j": {"armature": 0.01}})
    assert robot.M([0.5]).item() == pytest.approx(0.01, rel=1e-12)


def test_prismatic_joint_without_mass(tmp_path: Path) -> None:
    text = urdf('<link name="base"/>', link("a"), joint("slide", "base", "a", kind="prismatic"))
    err = error(tmp_path, text)
    assert err.key == "joints.slide.armature" and "joint 'slide' moves no mass along its axis" in err.reason


def test_coincident_axes_with_nothing_between(tmp_path: Path) -> None:
    """Two joints on one axis, a massless link between: each has inertia, together they have none."""
    text = urdf('<link name="base"/>', link("a"), link("b", 1.0, "0.1 0 0", (0.01, 0.01, 0.01, 0, 0, 0)),
                joint("j1", "base", "a", axis="0 0 1"), joint("j2", "a", "b", axis="0 0 1"))
    err = error(tmp_path, text)
    assert err.key == "joints.j1.armature" and "joints 'j1', 'j2' together move no inertia" in err.reason
    assert "M v = 0 for v = [1, -1]" in err.reason


def test_singular_finds_each_kind() -> None:
    qs = np.zeros((1, 3))
    pd = np.array([[[2.0, 0.5, 0], [0.5, 1.0, 1e-4], [0, 1e-4, 1e-6]]])
    assert massmatrix.singular(pd, qs) is None
    zero = pd.copy()
    zero[0, 2, :] = zero[0, :, 2] = 0.0
    found = massmatrix.singular(zero, qs)
    assert found.alone and found.joints == (2,)
    coupled = np.array([[[1.0, 1.0, 0], [1.0, 1.0, 0], [0, 0, 1.0]]])
    found = massmatrix.singular(coupled, qs)
    assert not found.alone and found.joints == (0, 1) and np.allclose(found.v, [1, -1, 0])


# --------------------------------------------------------------------------- names


@pytest.mark.parametrize(
    "name, expected",
    [("elbow", "elbow"), ("joint_8.0", "joint_8_0"), ("arm/elbow-1", "arm_elbow_1"), ("3dof", "_3dof"),
     ("int", "int_"), ("base", "base_"), ("grüß", "gr__"), ("x" * 60, "x" * 48)],
)
def test_c_name_rule(name: str, expected: str) -> None:
    assert c_name(name) == expected


def test_urdf_names_are_kept_and_c_names_derived(tmp_path: Path) -> None:
    text = urdf(*ARM).replace('"shoulder"', '"joint_8.0"').replace('"elbow"', '"int"')
    robot, _ = loaded(tmp_path, text, joints={"joint_8.0": {"armature": 0.1}})
    assert robot.joint_names == ("joint_8.0", "int")
    assert [j.name for j in robot.description.joints] == ["joint_8_0", "int_"]
    assert robot.description.joints[0].armature == 0.1
    plan = plan_of(robot)
    assert [s.name for s in plan.u] == ["u[joint_8.0]", "u[int]"]
    out = render(plan)
    manifest = json.loads(out["manifest.json"])
    assert manifest["joint_names"] == ["joint_8.0", "int"] and "warnings" not in manifest
    assert "Joints, in the order of every per-joint array: joint_8.0, int." in out["t.h"]


def test_messages_name_the_urdf_joint(tmp_path: Path) -> None:
    text = urdf(*ARM).replace('"elbow"', '"elbow.1"')
    err = error(tmp_path, text, joints={"elbow.1": {"limits": {"velocity": -1}}})
    assert err.file == str(tmp_path / "robot.yaml")
    assert err.key == "joints['elbow.1'].limits.velocity" and "must be > 0" in err.reason
    # Accelerations are optional (only smcgen check's gain bound needs them: tests/test_model_only.py).
    path = files(tmp_path, text, default_limits={"velocity": 5.0}, joints={"shoulder": {"limits": {"acceleration": 9.0}}})
    robot = load_description(path)
    assert [j.limits.acceleration for j in robot.joints] == [9.0, None]


def test_c_name_collision_names_both(tmp_path: Path) -> None:
    text = urdf(*ARM).replace('"shoulder"', '"a.b"').replace('"elbow"', '"a-b"')
    err = error(tmp_path, text)
    assert err.file == str(tmp_path / "r.urdf") and err.key == "joint 'a-b' (line 6)"
    assert "its C name 'a_b' is also that of joint 'a.b' (line 5)" in err.reason


def test_fixed_joint_names_may_collide(tmp_path: Path) -> None:
    frames = [link("f1"), link("f2"), joint("f.1", "lower", "f1", "fixed"), joint("f-1", "f1", "f2", "fixed")]
    robot, _ = loaded(tmp_path, urdf(*ARM, *frames))
    assert robot.joint_names == ("shoulder", "elbow")


def test_name_that_would_end_a_c_comment(tmp_path: Path) -> None:
    err = error(tmp_path, urdf(*ARM).replace('"elbow"', '"el*/bow"'))
    assert err.key == "joint 'el*/bow' (line 6)" and "cannot be quoted in a C comment" in err.reason


# --------------------------------------------------------------------------- limits


def test_no_range_is_reported_at_the_robot_file(tmp_path: Path) -> None:
    text = urdf(*ARM).replace('lower="-1.5" upper="1.5"', 'lower="0" upper="0"', 1)
    err = error(tmp_path, text)
    assert err.file == str(tmp_path / "robot.yaml") and err.key == "joints.shoulder.limits.position"
    assert "revolute joint 'shoulder' gives no range (<limit> lower = upper = 0)" in err.reason
    robot, _ = loaded(tmp_path, text, default_limits={"position": [-2, 2], "velocity": 5.0, "acceleration": 50.0})
    assert [j.limits.position for j in robot.description.joints] == [(-2, 2), (-2, 2)]


def test_default_position_skips_continuous_joints(tmp_path: Path) -> None:
    text = urdf(*ARM).replace('name="elbow" type="revolute"', 'name="elbow" type="continuous"')
    robot, _ = loaded(tmp_path, text, default_limits={"position": [-1, 1], "velocity": 5.0, "acceleration": 50.0})
    assert [j.limits.position for j in robot.description.joints] == [(-1, 1), None]


# --------------------------------------------------------------------------- warnings on the command line


def test_cli_prints_warnings_and_the_manifest_lists_them(tmp_path: Path) -> None:
    """One build of a renamed robot with an unphysical link: stderr, manifest, header, compiled C."""
    import subprocess
    import sys

    text = urdf(*ARM).replace('"shoulder"', '"joint_8.0"').replace(
        '<inertia ixx="0.0052" iyy="0.0052"', '<inertia ixx="0.0052" iyy="0.0152"'
    )
    path = files(tmp_path, text)
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "smcgen.cli", "build", str(path), "--out", str(out), "--no-python"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    line = "link 'lower' (line 4): principal moments [0.0002, 0.0052, 0.0152] kg m^2 violate the triangle inequality; used as given"
    assert proc.stderr.splitlines() == [f"warning: {tmp_path / 'r.urdf'}: {line}"]
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["warnings"] == [line] and manifest["joint_names"] == ["joint_8.0", "elbow"]
    assert "q[joint_8.0]" in (out / "t.h").read_text()


def test_parse_keeps_the_source(tmp_path: Path) -> None:
    path = files(tmp_path, urdf(*ARM))
    robot = parse_urdf_robot(yaml.safe_load(path.read_text()), str(path))
    assert robot.source.urdf == str(tmp_path / "r.urdf")
    assert robot.source.names == (("shoulder", "shoulder"), ("elbow", "elbow")) and robot.source.warnings == ()
    assert RobotModel(robot).joint_names == ("shoulder", "elbow")
    assert load_description(path).source == robot.source


def test_input_hash_covers_urdf_names(tmp_path: Path) -> None:
    """The manifest and header show the URDF names, so the input hash covers them."""
    from smcgen.pipeline import input_hash

    dotted = urdf(*ARM).replace('"elbow"', '"elbow.1"')
    plain = load_description(files(tmp_path / "a", dotted.replace('"elbow.1"', '"elbow_1"')))
    renamed = load_description(files(tmp_path / "b", dotted))
    assert [j.name for j in plain.joints] == [j.name for j in renamed.joints]
    assert input_hash(plain) != input_hash(renamed)


def test_input_hash_ignores_values_at_their_defaults(tmp_path: Path) -> None:
    """A key written at its default (or added later with one, e.g. a new actuator kind's scale
    factors) leaves the hash alone; a changed value does not."""
    import yaml

    from robots import PNEUMATIC_LEG
    from smcgen.pipeline import input_hash

    data = yaml.safe_load(PNEUMATIC_LEG.read_text(encoding="utf-8"))
    base = input_hash(load_description(PNEUMATIC_LEG))
    for mass, same in ((1.0, True), (1.1, False)):
        data["controller"]["nominal"]["scale"]["mass"] = mass
        path = tmp_path / f"leg{mass}.yaml"
        path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
        assert (input_hash(load_description(path)) == base) == same
