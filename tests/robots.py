"""The shipped example robots, named in one place for every test."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

PNEUMATIC_LEG = EXAMPLES / "pneumatic_leg.yaml"  # case study A (relative degree 3)
TORQUE_LEG = EXAMPLES / "torque_leg.yaml"  # the same leg with direct torque (relative degree 2)

UR5_PNEUMATIC = EXAMPLES / "ur5_pneumatic.yaml"  # a UR5 from its URDF, pneumatic (relative degree 3)
UR5_TORQUE = EXAMPLES / "ur5_torque.yaml"  # the same UR5 with the default torque actuators

# Every shipped example, by name.
SHIPPED: dict[str, Path] = {
    "pneumatic_leg": PNEUMATIC_LEG, "torque_leg": TORQUE_LEG,
    "ur5_pneumatic": UR5_PNEUMATIC, "ur5_torque": UR5_TORQUE,
}
# The shipped examples read from URDF files.
URDF_ROBOTS: dict[str, Path] = {"ur5_pneumatic": UR5_PNEUMATIC, "ur5_torque": UR5_TORQUE}
# The examples that are planar 2-link legs, so that tests/reference/leg.py (the closed form) applies.
LEGS: dict[str, Path] = {"pneumatic_leg": PNEUMATIC_LEG, "torque_leg": TORQUE_LEG}
