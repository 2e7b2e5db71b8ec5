"""Helpers that several description checks share: the moving joints, the per-joint list rule,
the observer polynomial's Hurwitz test.

A module of its own so that checks.py and the modules it calls (estimated.py, rig.py, study.py)
all import it and not each other.
"""

from __future__ import annotations

from typing import Any

from .messages import KeyedValueError, plural


def moving(robot: Any) -> list[tuple[int, Any]]:
    """(index in the file, joint) of every moving joint, in the order of q."""
    return [(k, j) for k, j in enumerate(robot.joints) if j.type != "fixed"]


def check_len(value: Any, n: int, key: str) -> None:
    """A per-joint list must have one value per joint (a scalar always fits)."""
    if isinstance(value, list) and len(value) != n:
        raise KeyedValueError(
            key,
            f"has {plural(len(value), 'value', 'values')} but the robot has {plural(n, 'joint', 'joints')} "
            "(give one value, or one per joint)",
        )


def hurwitz_cubic(g1: float, g2: float, g3: float) -> bool:
    """p^3 + g1 p^2 + g2 p + g3 has all roots in the open left half plane (Routh-Hurwitz)."""
    return g1 > 0 and g2 > 0 and g3 > 0 and g1 * g2 > g3
