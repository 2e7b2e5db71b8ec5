"""Helpers of the Pinocchio cross-validations (test_pinocchio.py, test_example_robot_data.py)."""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import numpy as np
import pytest

# The example-robot-data package's robots/ folder, as installed by pip (None without the package).
try:
    ROBOTS: Path | None = Path(
        str(importlib.metadata.distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data/robots"))
    )
except importlib.metadata.PackageNotFoundError:
    ROBOTS = None


def example_robot_data(relative: str) -> Path:
    """A file of the example-robot-data package; skips the test if it is not there."""
    path = ROBOTS / relative if ROBOTS is not None else None
    if path is None or not path.exists():
        pytest.skip(f"example-robot-data has no {relative}")
    return path


def robot_file(urdf: Path, **extra) -> dict:
    """A torque-driven robot file around a URDF (limits and actuators where the URDF lacks them)."""
    return {
        "version": 1,
        "name": "xval",
        "urdf": str(urdf),
        "default_actuator": {"type": "torque", "torque": {"min": -100, "max": 100}},
        "default_limits": {"velocity": 5.0, "acceleration": 50.0},
        "controller": {"lambda": 10, "F": 1, "K": 1, "sample_time": 0.001, "measured": ["q", "qd"]},
        **extra,
    }


def pin_q(model, ids: list[int], q: np.ndarray) -> np.ndarray:
    """Pinocchio's configuration of smcgen's q (n,); ids: Pinocchio joint id of each entry of q.

    Continuous joints hold (cos, sin) in Pinocchio.
    """
    out = np.zeros(model.nq)
    for k, jid in enumerate(ids):
        joint = model.joints[jid]
        if joint.nq == 2:
            out[joint.idx_q : joint.idx_q + 2] = np.cos(q[k]), np.sin(q[k])
        else:
            out[joint.idx_q] = q[k]
    return out


def rel(a: np.ndarray, b: np.ndarray, floor: float = 0.0) -> float:
    """Largest difference relative to the largest entry of the reference b (at least floor).

    The floor keeps a reference that is zero up to rounding from being divided by itself; a zero
    scale gives 0 for equal arrays and inf otherwise (never NaN, which would compare as passing).
    """
    diff, scale = float(np.abs(a - b).max()), max(float(np.abs(b).max()), floor)
    return diff / scale if scale > 0 else (0.0 if diff == 0 else float("inf"))
