"""The one rule that names everything generated: `{robot}_{quantity}`."""

from __future__ import annotations


def symbol(robot: str, quantity: str) -> str:
    """C function or type name, e.g. symbol('leg', 'M') -> 'leg_M'."""
    return f"{robot}_{quantity}"


def macro(robot: str, quantity: str) -> str:
    """C macro name, e.g. macro('leg', 'N') -> 'LEG_N'."""
    return f"{macro_prefix(robot)}_{quantity.upper()}"


def extension_module(robot: str) -> str:
    """Python extension module compiled from a generated folder."""
    return f"_{robot}"


def macro_prefix(robot: str) -> str:
    """Prefix of every macro of a robot, e.g. 'LEG' (then LEG_N, LEG_STATUS_OK)."""
    return robot.upper()
