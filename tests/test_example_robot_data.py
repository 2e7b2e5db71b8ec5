"""Every robot of example-robot-data, read as a new user would, against Pinocchio: M, C, G.

Each URDF of the installed package (its robots/ folder) is wrapped in a robot file with
``urdf:``, the default torque actuator and a generic controller, and loaded by smcgen; Pinocchio
reads the same URDF with a fixed base (``buildModelFromUrdf`` without a root joint: the root
link is fixed, floating-base robots included; mimic joints independent, as smcgen reads them unless locked).
M (crba), C (computeCoriolisMatrix) and G (computeGeneralizedGravity) are compared at STATES
seeded random states, 1e-9 relative to the largest entry of Pinocchio's; continuous joints hold
(cos, sin) in Pinocchio's q.

Robots smcgen refuses must be refused for the reason listed in REFUSED; robots that need more
than the generic robot file get it from SETTINGS, and the test checks that the generic file is
refused with the stated reason first. Each robot's figures (or why it is not compared) go to the
test summary. The model is evaluated through CasADi SX Functions of smcgen's expressions (no C
compilation), and M(q) is checked as `smcgen.load` checks it (model/massmatrix.py).
"""

from __future__ import annotations

import re
import time
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import yaml
from pin_support import ROBOTS, pin_q, rel, robot_file

from smcgen.description import load_description
from smcgen.errors import DescriptionError
from smcgen.model import massmatrix
from smcgen.model.robot import RobotModel

pin = pytest.importorskip("pinocchio")
pytestmark = pytest.mark.slow

STATES = 20
TOL = 1e-9
FLOOR = 1e-6  # relative to a scale from M, for references that are zero up to rounding
URDFS = sorted(str(p.relative_to(ROBOTS)) for p in ROBOTS.rglob("*.urdf")) if ROBOTS is not None else []

# Not compared: smcgen refuses them, for this reason (part of the message).
REFUSED = {
    "ur_description/urdf/ur3.urdf": "the URDF has no <link>",  # an empty <robot>; Pinocchio refuses it too
    "hector_description/robots/quadrotor_base.urdf": "the URDF has no moving joint",
    "iris_description/robots/iris_simple.urdf": "the URDF has no moving joint",
    # LHipPitch_link's principal moments are [-0.0027, 0.040, 0.054] kg m^2: 5 % negative
    "romeo_description/urdf/romeo_laas_small.urdf": "principal moment -0.00272042 kg m^2 is negative",
}
NO_RANGE = "gives no range (<limit> lower = upper = 0)"
RANGE = {"default_limits": {"position": [-3.0, 3.0], "velocity": 5.0, "acceleration": 50.0}}
ROMEO_HANDS = r"[LR](Hand|Finger\d+|Thumb\d+)"  # romeo.urdf's massless finger links
# Compared with more than the generic robot file: the generic file's refusal, the robot-file
# keys that fix it, and the armature (regular expression of joint names -> value) they add.
SETTINGS: dict[str, tuple[str, dict, dict[str, float]]] = {
    "centauro_description/urdf/centauro.urdf": (NO_RANGE, RANGE, {}),
    "double_pendulum_description/urdf/double_pendulum.urdf": (NO_RANGE, RANGE, {}),
    "double_pendulum_description/urdf/double_pendulum_simple.urdf": (NO_RANGE, RANGE, {}),
    "quadruped_description/urdf/quadruped.urdf": (NO_RANGE, RANGE, {}),
    "romeo_description/urdf/romeo.urdf": (
        "move no inertia about their axes", {}, {ROMEO_HANDS: 1e-4}
    ),
}


class Loaded:
    """smcgen's model of a robot file: M, C, G as SX Functions, the load's warnings."""

    def __init__(self, path: Path) -> None:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            description = load_description(path)
        self.warnings = [str(w.message) for w in caught]
        self.model = RobotModel(description)
        d = self.model.symbolic
        self.M = ca.Function("M", [d.q], [d.M])
        self.C = ca.Function("C", [d.q, d.qd], [d.C])
        self.G = ca.Function("G", [d.q], [d.G])
        problem = massmatrix.problem(self.model.description, self.M)
        if problem is not None:
            raise DescriptionError(str(path), f"joints.{problem[0]}.armature", problem[1])


def _load(tmp_path: Path, urdf: Path, **extra) -> Loaded:
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(robot_file(urdf, **extra)), encoding="utf-8")
    return Loaded(path)


def _refusal(tmp_path: Path, urdf: Path, **extra) -> str:
    with pytest.raises(DescriptionError) as info:
        _load(tmp_path, urdf, **extra)
    assert "\n" not in str(info.value)
    return info.value.reason


def _armature(names: tuple[str, ...], patterns: dict[str, float]) -> dict[str, float]:
    return {n: v for n in names for p, v in patterns.items() if re.fullmatch(p, n)}


@pytest.mark.skipif(ROBOTS is None, reason="example-robot-data is not installed")
@pytest.mark.parametrize("relative", URDFS)
def test_matches_pinocchio(relative: str, tmp_path: Path, record_property) -> None:
    urdf = ROBOTS / relative
    start = time.process_time()
    if relative in REFUSED:
        reason = _refusal(tmp_path, urdf)
        assert REFUSED[relative] in reason, reason
        record_property("figures", f"{relative}: not compared, smcgen refuses it: {reason}")
        return
    extra, patterns = {}, {}
    if relative in SETTINGS:
        refusal, extra, patterns = SETTINGS[relative]
        reason = _refusal(tmp_path, urdf)
        assert refusal in reason, reason
    names = ()
    if patterns:  # the armature goes on joints named by the URDF: read them from Pinocchio's model
        names = tuple(pin.buildModelFromUrdf(str(urdf)).names[1:])
        extra = {**extra, "joints": {n: {"armature": a} for n, a in _armature(names, patterns).items()}}
    robot = _load(tmp_path, urdf, **extra)
    model = pin.buildModelFromUrdf(str(urdf))
    for name, value in _armature(tuple(model.names[1:]), patterns).items():
        model.armature[model.joints[model.getJointId(name)].idx_v] = value
    ids = [model.getJointId(name) for name in robot.model.joint_names]
    n = robot.model.n
    assert model.nv == n and all(i < model.njoints for i in ids)
    v = np.array([model.joints[j].idx_v for j in ids])  # smcgen index k -> Pinocchio v index
    data = model.createData()
    rng = np.random.default_rng(20260105)
    worst = {"M": 0.0, "C": 0.0, "G": 0.0}
    for _ in range(STATES):
        q, qd = rng.uniform(-2.0, 2.0, n), rng.uniform(-2.0, 2.0, n)
        pq, pqd = pin_q(model, ids, q), np.zeros(model.nv)
        pqd[v] = qd
        m_ref = pin.crba(model, data, pq)
        m_ref = np.triu(m_ref) + np.triu(m_ref, 1).T
        sel = np.ix_(v, v)
        # Floors for references that vanish (iris's rotors: C = 0 up to 1e-21): M |qd| for C, M |g| / 1 m for G.
        scale = FLOOR * np.abs(m_ref).max()
        worst["M"] = max(worst["M"], rel(robot.M(q).full(), m_ref[sel]))
        c_ref = pin.computeCoriolisMatrix(model, data, pq, pqd)[sel]
        worst["C"] = max(worst["C"], rel(robot.C(q, qd).full(), c_ref, scale * np.abs(qd).max()))
        g_ref = pin.computeGeneralizedGravity(model, data, pq)[v]
        worst["G"] = max(worst["G"], rel(robot.G(q).full()[:, 0], g_ref, scale * 9.81))
    seconds = time.process_time() - start
    setting = f"; robot file adds {sorted(extra)}" if extra else ""
    record_property(
        "figures",
        f"{relative}: n = {n}, worst relative M {worst['M']:.1e}, C {worst['C']:.1e}, G {worst['G']:.1e}; "
        f"{len(robot.warnings)} warnings{setting}; {seconds:.1f} s CPU",
    )
    assert max(worst.values()) < TOL, f"{relative}: {worst}"
