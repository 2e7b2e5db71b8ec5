"""The shipped example robots, named in one place for every test."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

PNEUMATIC_LEG = EXAMPLES / "pneumatic_leg.yaml"  # case study A (relative degree 3)
TORQUE_LEG = EXAMPLES / "torque_leg.yaml"  # the same leg with direct torque (relative degree 2)

# Every shipped example, by name.
SHIPPED: dict[str, Path] = {"pneumatic_leg": PNEUMATIC_LEG, "torque_leg": TORQUE_LEG}
# The examples that are planar 2-link legs, so that tests/reference/leg.py (the closed form) applies.
LEGS: dict[str, Path] = {"pneumatic_leg": PNEUMATIC_LEG, "torque_leg": TORQUE_LEG}
