"""Per-link overrides of a URDF's inertial parameters (the robot file's ``links``) and their write-back.

- A file with overrides gives the model the overridden parameters: M, C (computeCoriolisMatrix)
  and G at 30 seeded states against Pinocchio's model of the URDF edited in the test to the same
  values, 1e-9 relative to the largest entry (test_pinocchio.py's tolerance): a 3-joint spatial
  chain written here (mass alone, com alone, all three), and the shipped Panda (fingers locked).
- smcgen identify on a URDF robot writes the identified bodies back as overrides: a noise-free
  q, qd, qdd, u log of the chain whose links are heavier than its URDF says (torques by
  Pinocchio's RNEA of the edited URDF), the written file's M and G equal Pinocchio's of the truth;
  a body merged from several links is named, not written.
- Bad overrides are one line naming the key.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from identify_support import fourier, write_log
from pin_support import pin_q, rel, robot_file

import smcgen
from smcgen.cli import main
from smcgen.description import load_description
from smcgen.description.load import parse_urdf_robot
from smcgen.errors import DescriptionError
from smcgen.identify.output import not_written
from smcgen.identify.regressor import prior_vector
from smcgen.model.robot import RobotModel

pin = pytest.importorskip("pinocchio")

ROOT = Path(__file__).resolve().parents[1]
TOL = 1e-9

CHAIN = """<?xml version="1.0"?>
<robot name="chain">
  <link name="base_link"/>
  <link name="l1"><inertial><origin xyz="0.01 0.02 0.1"/><mass value="3.0"/>
    <inertia ixx="0.05" ixy="0.002" ixz="-0.001" iyy="0.04" iyz="0.003" izz="0.02"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.15 0.01 -0.02" rpy="0.1 0 0.2"/><mass value="2.0"/>
    <inertia ixx="0.01" ixy="0.0" ixz="0.0" iyy="0.03" iyz="0.0" izz="0.03"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.1 -0.01 0.02"/><mass value="1.0"/>
    <inertia ixx="0.004" ixy="0.0005" ixz="0.0" iyy="0.008" iyz="-0.0002" izz="0.009"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="100" velocity="3"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.3" rpy="0.3 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" effort="100" velocity="3"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.4 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" effort="100" velocity="3"/></joint>
</robot>
"""

# link -> override as a robot file writes it
OVERRIDES = {
    "l1": {"mass": 3.6},
    "l2": {"com": [0.18, 0.0, -0.03]},
    "l3": {"mass": 1.3, "com": [0.12, 0.01, 0.0],
           "inertia": {"ixx": 0.005, "iyy": 0.009, "izz": 0.011, "ixy": 0.0004, "ixz": 0.0001, "iyz": -0.0003}},
}


def edited_urdf(text: str, overrides: dict, path: Path) -> Path:
    """The URDF with each override written into its link's <inertial> (independent of smcgen's reading)."""
    root = ET.fromstring(text)
    for link in root.iter("link"):
        own = overrides.get(link.get("name"))
        if own is None:
            continue
        inertial = link.find("inertial")
        origin = inertial.find("origin")
        if "mass" in own:
            inertial.find("mass").set("value", repr(own["mass"]))
        if "com" in own:
            origin.set("xyz", " ".join(map(repr, own["com"])))
        if "inertia" in own:
            origin.set("rpy", "0 0 0")  # the override is in link axes
            tensor = inertial.find("inertia")
            for key in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"):
                tensor.set(key, repr(own["inertia"].get(key, 0.0)))
    path.write_text(ET.tostring(root, encoding="unicode"))
    return path


def worst_against(robot: RobotModel, model, states: int = 30) -> dict[str, float]:
    """Largest relative M, C, G difference from a Pinocchio model with the same joint names."""
    jids = [model.getJointId(name) for name in robot.joint_names]
    v = np.array([model.joints[j].idx_v for j in jids])
    data = model.createData()
    rng = np.random.default_rng(20261225)
    worst = {"M": 0.0, "C": 0.0, "G": 0.0}
    sel = np.ix_(v, v)
    for _ in range(states):
        q, qd = rng.uniform(-2.0, 2.0, robot.n), rng.uniform(-2.0, 2.0, robot.n)
        pq, pqd = pin_q(model, jids, q), np.zeros(model.nv)
        pqd[v] = qd
        m_ref = pin.crba(model, data, pq)
        m_ref = np.triu(m_ref) + np.triu(m_ref, 1).T
        worst["M"] = max(worst["M"], rel(robot.M(q), m_ref[sel]))
        worst["C"] = max(worst["C"], rel(robot.C(q, qd), pin.computeCoriolisMatrix(model, data, pq, pqd)[sel]))
        worst["G"] = max(worst["G"], rel(robot.G(q), pin.computeGeneralizedGravity(model, data, pq)[v]))
    return worst


@pytest.fixture()
def chain(tmp_path) -> Path:
    path = tmp_path / "chain.urdf"
    path.write_text(CHAIN)
    return path


def test_overrides_give_the_model_the_overridden_links(chain, tmp_path) -> None:
    robot = RobotModel(parse_urdf_robot(robot_file(chain, links=OVERRIDES), str(tmp_path / "robot.yaml")))
    truth = pin.buildModelFromUrdf(str(edited_urdf(CHAIN, OVERRIDES, tmp_path / "edited.urdf")))
    worst = worst_against(robot, truth)
    assert max(worst.values()) < TOL, worst
    plain = RobotModel(parse_urdf_robot(robot_file(chain), str(tmp_path / "robot.yaml")))
    assert max(worst_against(plain, truth).values()) > 1e-3  # the overrides change the model


def test_panda_override_with_locked_fingers(tmp_path) -> None:
    urdf = ROOT / "examples" / "urdf" / "panda.urdf"
    own = {"panda_link3": {"mass": 2.9, "com": [0.03, 0.04, -0.07],
                           "inertia": {"ixx": 0.04, "iyy": 0.035, "izz": 0.02, "ixy": -0.004}},
           "panda_leftfinger": {"mass": 0.05}}  # merged into joint 7's body with the hand
    locked = {"panda_finger_joint1": 0.0}
    robot = RobotModel(parse_urdf_robot(robot_file(urdf, links=own, locked=locked), str(ROOT / "robot.yaml")))
    full = pin.buildModelFromUrdf(str(edited_urdf(urdf.read_text(), own, tmp_path / "panda.urdf")))
    ids = [full.getJointId(name) for name in ("panda_finger_joint1", "panda_finger_joint2")]
    reduced = pin.buildReducedModel(full, ids, pin.neutral(full))
    worst = worst_against(robot, reduced)
    assert max(worst.values()) < TOL, worst


@pytest.mark.parametrize("links, key, reason", [
    ({"nope": {"mass": 1.0}}, "links.nope", "has no link 'nope'"),
    ({"base_link": {"com": [0, 0, 0]}}, "links.base_link.mass", "has no <inertial> in the URDF"),
    ({"l1": {"mass": -1.0}}, "links.l1.mass", ""),
    ({"l1": {"inertia": {"ixx": 1.0, "iyy": 0.1, "izz": 0.1}}}, "links.l1.inertia", ""),
])
def test_bad_overrides(chain, tmp_path, links, key, reason) -> None:
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(robot_file(chain, links=links)))
    with pytest.raises(DescriptionError) as err:
        load_description(path)
    assert key in str(err.value) and reason in str(err.value), str(err.value)
    assert "\n" not in str(err.value)


def test_identify_writes_the_links_back(chain, tmp_path) -> None:
    """Heavier links than the URDF says; identify writes overrides whose model is the truth's. (No
    base parameter of the truth is zero: a zero one has its interval wider than its value and
    keeps the file's.)"""
    heavier = {"l1": {"mass": 3.5, "com": [0.02, 0.03, 0.12]}, "l2": {"mass": 2.6, "com": [0.2, 0.03, -0.01]},
               "l3": {"mass": 1.4}}
    truth = pin.buildModelFromUrdf(str(edited_urdf(CHAIN, heavier, tmp_path / "truth.urdf")))
    data = truth.createData()
    t = np.arange(0.0, 8.0, 1e-3)
    q, qd, qdd = fourier(t, 3, seed=5, base=0.25, harmonics=4, amplitude=1.2)
    names = ["j1", "j2", "j3"]
    ids = [truth.getJointId(n) for n in names]
    v = np.array([truth.joints[j].idx_v for j in ids])
    tau = np.empty_like(q)
    for k in range(len(t)):
        a, b, c = (np.zeros(truth.nv) for _ in range(3))
        a[v], b[v], c[v] = q[k], qd[k], qdd[k]
        tau[k] = pin.rnea(truth, data, pin_q(truth, ids, q[k]), b, c)[v]
    log = write_log(tmp_path / "log.csv", t, names, q=q, qd=qd, qdd=qdd, u=tau)
    source = tmp_path / "robot.yaml"
    source.write_text(yaml.safe_dump(robot_file(chain)))
    out = tmp_path / "identified.yaml"
    result = CliRunner().invoke(main, ["identify", str(source), str(log), "--groups", "rigid", "--base-frequency",
                                       "0.25", "--out", str(out)])
    assert result.exit_code == 0, result.output
    written = yaml.safe_load(out.read_text())
    assert set(written["links"]) == {"l1", "l2", "l3"}, written.get("links")
    worst = worst_against(smcgen.load(out), truth)
    assert worst["M"] < 1e-6 and worst["G"] < 1e-6, worst  # the base parameters hold the dynamics


def test_merged_body_is_named_not_written() -> None:
    raw = load_description(ROOT / "examples" / "panda_mixed.yaml")
    pi0 = prior_vector(raw)
    ident = SimpleNamespace(model=SimpleNamespace(description=raw), pi=pi0 * 1.05, pi0=pi0, estimates=[])
    (line,) = not_written(ident, raw)
    assert ("joint 'panda_joint7''s body are not written: it is the links panda_link7, " in line
            and "panda_hand" in line and "the data give only their sum" in line), line
