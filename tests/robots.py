"""The shipped example robots, named in one place for every test."""

from __future__ import annotations

from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

PNEUMATIC_LEG = EXAMPLES / "pneumatic_leg.yaml"  # case study A (relative degree 3)
TORQUE_LEG = EXAMPLES / "torque_leg.yaml"  # the same leg with direct torque (relative degree 2)

UR5_PNEUMATIC = EXAMPLES / "ur5_pneumatic.yaml"  # a UR5 from its URDF, pneumatic (relative degree 3)
UR5_TORQUE = EXAMPLES / "ur5_torque.yaml"  # the same UR5 with the default torque actuators
PANDA_MIXED = EXAMPLES / "panda_mixed.yaml"  # a Franka Panda, pneumatic joints 1-3 and torque joints 4-7 (mixed orders)
HYDRAULIC_ARM = EXAMPLES / "hydraulic_arm.yaml"  # case study B1 (relative degree 3, hydraulic)
HYDRAULIC_ARM_B2 = EXAMPLES / "hydraulic_arm_b2.yaml"  # case study B2: the chapter's reduced controller

PNEUMATIC_LEG_OBSERVER = EXAMPLES / "pneumatic_leg_observer.yaml"  # case study A2: only q measured (§4)
PNEUMATIC_LEG_REDUCED = EXAMPLES / "pneumatic_leg_reduced.yaml"  # case study A3: A2 on the reduced model
HYDRAULIC_ARM_OBSERVER = EXAMPLES / "hydraulic_arm_observer.yaml"  # case study B1 with only q measured
UR5_PNEUMATIC_OBSERVER = EXAMPLES / "ur5_pneumatic_observer.yaml"  # the UR5 with the observer (benchmark)
# equations.md §6 (docs/switching.md): case studies A4 (implicit), A6 (super-twisting), B3.
PNEUMATIC_LEG_IMPLICIT = EXAMPLES / "pneumatic_leg_implicit.yaml"
PNEUMATIC_LEG_SUPER_TWISTING = EXAMPLES / "pneumatic_leg_super_twisting.yaml"
HYDRAULIC_ARM_SUPER_TWISTING = EXAMPLES / "hydraulic_arm_super_twisting.yaml"
HYQ_STAND = EXAMPLES / "hyq_stand.yaml"  # HyQ on a stand: 4 rotary and 8 cylinder hydraulic joints (issue 11)
HYQ_STAND_OBSERVER = EXAMPLES / "hyq_stand_observer.yaml"  # the same with only q measured
# Case study A on first-principles pneumatics (issue 20 item 5): cylinders sized to A1's J, B, E.
PNEUMATIC_LEG_CYLINDER = EXAMPLES / "pneumatic_leg_cylinder.yaml"
# A2's leg measuring q and the actuators' torque (issue 20 item 2; docs/estimator.md).
PNEUMATIC_LEG_TAU = EXAMPLES / "pneumatic_leg_tau.yaml"
# The same, super-twisting gains tuned for the combined rig of its rig section (issue 20 targets; docs/tune.md).
PNEUMATIC_LEG_RIG = EXAMPLES / "pneumatic_leg_rig.yaml"

# Every shipped example, by robot name: examples/<name>.yaml, checked-in output generated/<name>/
# (tests/test_build.py checks that both lists are exactly these).
SHIPPED: dict[str, Path] = {
    "pneumatic_leg": PNEUMATIC_LEG, "torque_leg": TORQUE_LEG,
    "ur5_pneumatic": UR5_PNEUMATIC, "ur5_torque": UR5_TORQUE,
    "hydraulic_arm": HYDRAULIC_ARM, "hydraulic_arm_b2": HYDRAULIC_ARM_B2,
    "pneumatic_leg_observer": PNEUMATIC_LEG_OBSERVER, "pneumatic_leg_reduced": PNEUMATIC_LEG_REDUCED,
    "hydraulic_arm_observer": HYDRAULIC_ARM_OBSERVER, "ur5_pneumatic_observer": UR5_PNEUMATIC_OBSERVER,
    "pneumatic_leg_implicit": PNEUMATIC_LEG_IMPLICIT, "pneumatic_leg_super_twisting": PNEUMATIC_LEG_SUPER_TWISTING,
    "hydraulic_arm_super_twisting": HYDRAULIC_ARM_SUPER_TWISTING,
    "hyq_stand": HYQ_STAND, "hyq_stand_observer": HYQ_STAND_OBSERVER,
    "pneumatic_leg_cylinder": PNEUMATIC_LEG_CYLINDER, "panda_mixed": PANDA_MIXED,
    "pneumatic_leg_tau": PNEUMATIC_LEG_TAU, "pneumatic_leg_rig": PNEUMATIC_LEG_RIG,
}


def _position_only(path: Path) -> bool:
    # measured [q, tau] (docs/estimator.md) runs the observer's C path too: estimated, not full state.
    return yaml.safe_load(path.read_text(encoding="utf-8"))["controller"].get("measured") in (["q"], ["q", "tau"])


# The position-only examples (measured: [q], the observer of equations.md §4), and the others. The
# generated-C tests of the step's contract (safety fuzzing, static analysis, compilers, embedding) run
# on the full-state ones; the observer's C has its own in tests/test_observer.py.
OBSERVED: dict[str, Path] = {name: path for name, path in SHIPPED.items() if _position_only(path)}
FULL_STATE: dict[str, Path] = {name: path for name, path in SHIPPED.items() if name not in OBSERVED}
# The shipped examples read from URDF files.
URDF_ROBOTS: dict[str, Path] = {"ur5_pneumatic": UR5_PNEUMATIC, "ur5_torque": UR5_TORQUE, "hyq_stand": HYQ_STAND,
                                 "panda_mixed": PANDA_MIXED}
# The hydraulic planar arms: the leg's closed form applies to their rigid part, and
# tests/reference/hydraulic.py to their actuators and law (not tests/reference/leg.py's laws).
HYDRAULIC: dict[str, Path] = {"hydraulic_arm": HYDRAULIC_ARM, "hydraulic_arm_b2": HYDRAULIC_ARM_B2}
# The examples that are planar 2-link legs, so that tests/reference/leg.py (the closed form) applies.
LEGS: dict[str, Path] = {"pneumatic_leg": PNEUMATIC_LEG, "torque_leg": TORQUE_LEG}


def estimate_box(path: Path, free_blocks: int = 0) -> tuple["np.ndarray", "np.ndarray"]:
    """The box the generated observer keeps its estimate in, read from the robot file rather than
    from smcgen's emitter: each joint's range widened by a tenth of it on each side, twice the
    velocity and acceleration limits, then `free_blocks` blocks left unbounded here (the estimator's
    d-hat, whose bound tests/test_estimator_box.py checks). lo, hi ((3 + free_blocks) n,) each."""
    import numpy as np
    from smcgen.description import load_description

    joints = [j for j in load_description(path).joints if j.type != "fixed"]
    pos = np.array([j.limits.position for j in joints], dtype=float)
    width = pos[:, 1] - pos[:, 0]
    vel = np.array([2 * j.limits.velocity for j in joints])
    acc = np.array([2 * j.limits.acceleration for j in joints])
    free = np.full(free_blocks * len(joints), np.inf)
    lo = np.concatenate([pos[:, 0] - 0.1 * width, -vel, -acc, -free])
    hi = np.concatenate([pos[:, 1] + 0.1 * width, vel, acc, free])
    return lo, hi
