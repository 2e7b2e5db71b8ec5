"""Semantic checks used by the schema's validators.

Each raises ValueError with a reason; pydantic attaches the key path and the loader the file.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def nonzero_vector(cls: Any, v: tuple[float, float, float]) -> tuple[float, float, float]:
    norm = float(np.linalg.norm(v))
    if not np.isfinite(norm) or norm < 1e-12:
        raise ValueError("axis has zero length")
    return tuple(float(x) / norm for x in v)  # type: ignore[return-value]


def check_inertia(inertia: Any) -> Any:
    """Symmetric positive definite and satisfying the triangle inequality (physical)."""
    i = inertia
    mat = np.array([[i.ixx, i.ixy, i.ixz], [i.ixy, i.iyy, i.iyz], [i.ixz, i.iyz, i.izz]])
    eig = np.linalg.eigvalsh(mat)
    if not np.all(np.isfinite(eig)) or eig[0] <= 0:
        raise ValueError(f"inertia tensor is not positive definite (eigenvalues {eig.tolist()})")
    a, b, c = eig
    tol = 1e-12 * max(c, 1e-300)
    if a + b < c - tol:
        raise ValueError(
            f"principal moments {eig.tolist()} violate the triangle inequality (no real body has them)"
        )
    return inertia


def expand(value: float | list[float], n: int) -> tuple[float, ...]:
    """A scalar or a per-joint list, as a tuple of n values."""
    if isinstance(value, (int, float)):
        return (float(value),) * n
    return tuple(float(v) for v in value)


def _check_len(value: Any, n: int, key: str) -> None:
    if isinstance(value, list) and len(value) != n:
        raise ValueError(f"{key}: has {len(value)} values, the robot has {n} joints")


def check_robot(robot: Any) -> Any:
    """Whole-robot consistency: list lengths, one actuator kind, gains of the right degree."""
    n = len(robot.joints)
    names = [j.name for j in robot.joints]
    dup = sorted({x for x in names if names.count(x) > 1})
    if dup:
        raise ValueError(f"joint names repeat: {dup}")
    kinds = {j.actuator.type for j in robot.joints}
    if len(kinds) > 1:
        raise ValueError(
            f"joints mix actuator kinds {sorted(kinds)}; one relative degree per robot for now"
        )
    kind = kinds.pop()
    ctl = robot.controller
    for key in ("lambda1", "lambda2", "lambda_", "F", "K", "phi"):
        _check_len(getattr(ctl, key), n, f"controller.{key.rstrip('_')}")
    for key in type(ctl.nominal.scale).model_fields:
        _check_len(getattr(ctl.nominal.scale, key), n, f"controller.nominal.scale.{key}")
    if kind == "torque":
        if ctl.lambda_ is None or ctl.lambda1 is not None or ctl.lambda2 is not None:
            raise ValueError("controller: torque joints (relative degree 2) take 'lambda', not lambda1/lambda2")
        allowed = [["q", "qd"]]
    else:
        if ctl.lambda1 is None or ctl.lambda2 is None or ctl.lambda_ is not None:
            raise ValueError("controller: relative-degree-3 joints take 'lambda1' and 'lambda2', not 'lambda'")
        allowed = [["q", "qd", "qdd"]]
    if list(ctl.measured) not in allowed:
        raise ValueError(f"controller.measured: {list(ctl.measured)} is not supported; use {allowed[0]}")
    nom = ctl.nominal
    if nom.M == "constant_diagonal" and nom.M_at is not None and len(nom.M_at) != n:
        raise ValueError(f"controller.nominal.M_at: has {len(nom.M_at)} values, the robot has {n} joints")
    if nom.M_at is not None and nom.M != "constant_diagonal":
        raise ValueError("controller.nominal.M_at: only meaningful with M: constant_diagonal")
    return robot
