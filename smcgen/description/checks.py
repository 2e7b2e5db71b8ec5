"""Semantic checks used by the schema's validators.

Each raises ValueError with a reason; pydantic attaches the key path and the loader the file.
Whole-robot checks run at the root, where pydantic knows no useful key path, so they raise
:class:`KeyedValueError`, which carries the path itself.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

# C11 keywords and the names the generated code cannot shadow safely: a robot or joint name
# becomes part of C identifiers, and on its own (e.g. a struct member) it must not be a keyword.
C_KEYWORDS = frozenset(
    """auto break case char const continue default do double else enum extern float for goto if
    inline int long register restrict return short signed sizeof static struct switch typedef
    union unsigned void volatile while _Alignas _Alignof _Atomic _Bool _Complex _Generic
    _Imaginary _Noreturn _Static_assert _Thread_local bool true false NULL""".split()
)

# The full state each actuator kind's law needs when no observer estimates it.
MEASURED = {"pneumatic": ["q", "qd", "qdd"], "torque": ["q", "qd"]}
# With an observer (equations.md §4) only the position is measured.
OBSERVED = ["q"]
# Scale factors that only exist for one actuator kind.
ACTUATOR_SCALES = {"pneumatic": {"J", "B", "E"}, "torque": set()}


class KeyedValueError(ValueError):
    """A validation failure that names its own key path, relative to the validated model."""

    def __init__(self, key: str, reason: str) -> None:
        super().__init__(reason)
        self.key, self.reason = key, reason


def fmt_number(x: float) -> str:
    """Short, exact-enough rendering for messages (6 significant digits)."""
    return f"{x:.6g}"


def fmt_numbers(xs: Sequence[float]) -> str:
    """A vector for a message: [a, b, c] with fmt_number entries."""
    return "[" + ", ".join(fmt_number(float(x)) for x in xs) + "]"


def plural(n: int, one: str, many: str) -> str:
    """"1 joint", "2 joints"."""
    return f"{n} {one if n == 1 else many}"


def show_value(value: Any, limit: int = 60) -> str:
    """A value as the user wrote it (YAML spelling for true/null), shortened for a message."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif value is None:
        text = "null"
    elif isinstance(value, float):
        text = fmt_number(value)
    elif isinstance(value, (list, tuple)):
        text = "[" + ", ".join(show_value(v, limit) for v in value) + "]"
    elif isinstance(value, dict):
        text = "a mapping with keys " + ", ".join(str(k) for k in value)
    else:
        text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def check_version(cls: Any, v: Any) -> Any:
    """Only the integer 1; bool is rejected because YAML's `true` would equal 1."""
    if isinstance(v, bool) or not isinstance(v, int):
        raise ValueError(f"must be the integer 1 (got {show_value(v)})")
    if v != 1:
        raise ValueError(f"unsupported format version {v}; this smcgen reads version 1")
    return v


def not_c_keyword(name: str) -> str:
    """Names end up in generated C; a keyword there would not compile."""
    if name in C_KEYWORDS:
        raise ValueError(f"{name!r} is a C keyword; choose another name")
    return name


def nonzero_vector(cls: Any, v: tuple[float, float, float]) -> tuple[float, float, float]:
    """Normalise an axis; the model code relies on unit axes."""
    norm = float(np.linalg.norm(v))
    if not np.isfinite(norm) or norm < 1e-12:
        raise ValueError(f"has zero length (got {fmt_numbers(v)}); give a direction such as [0, 1, 0]")
    return tuple(float(x) / norm for x in v)  # type: ignore[return-value]


def check_inertia(inertia: Any) -> Any:
    """Symmetric positive definite and satisfying the triangle inequality (physical)."""
    i = inertia
    mat = np.array([[i.ixx, i.ixy, i.ixz], [i.ixy, i.iyy, i.iyz], [i.ixz, i.iyz, i.izz]])
    eig = np.linalg.eigvalsh(mat)
    if not np.all(np.isfinite(eig)) or eig[0] <= 0:
        raise ValueError(
            f"inertia tensor is not positive definite (principal moments {fmt_numbers(eig)} kg m^2)"
        )
    a, b, c = eig
    # Relative tolerance: a thin rod or flat plate sits exactly on the boundary (a + b = c).
    tol = 1e-9 * c
    if a + b < c - tol:
        raise ValueError(
            f"principal moments {fmt_numbers(eig)} kg m^2 violate the triangle inequality "
            "(the largest must not exceed the sum of the other two; no real body has them)"
        )
    return inertia


def expand(value: float | Sequence[float], n: int) -> tuple[float, ...]:
    """A scalar or a per-joint list, as a tuple of n floats.

    The schema has already checked list lengths; the check here guards direct callers.
    """
    if isinstance(value, (int, float)):
        return (float(value),) * n
    if len(value) != n:
        raise ValueError(f"has {len(value)} values, expected {n} (one per joint)")
    return tuple(float(v) for v in value)


def _check_len(value: Any, n: int, key: str) -> None:
    """A per-joint list must have one value per joint (a scalar always fits)."""
    if isinstance(value, list) and len(value) != n:
        raise KeyedValueError(
            key,
            f"has {plural(len(value), 'value', 'values')} but the robot has {plural(n, 'joint', 'joints')} "
            "(give one value, or one per joint)",
        )


def _check_names(robot: Any) -> None:
    """Joint names are unique: they name generated C symbols and signals."""
    first: dict[str, int] = {}
    for k, joint in enumerate(robot.joints):
        if joint.name in first:
            raise KeyedValueError(
                f"joints[{k}].name", f"duplicate joint name {joint.name!r} (also joints[{first[joint.name]}])"
            )
        first[joint.name] = k


def _actuator_kind(robot: Any) -> str:
    """The single actuator kind of the robot: the law has one relative degree for all joints."""
    kind = robot.joints[0].actuator.type
    for k, joint in enumerate(robot.joints):
        if joint.actuator.type != kind:
            raise KeyedValueError(
                f"joints[{k}].actuator.type",
                f"{joint.actuator.type!r} differs from joints[0]'s {kind!r}; "
                "all joints of a robot must use one actuator kind",
            )
    return kind


def _check_lengths(robot: Any) -> None:
    n = len(robot.joints)
    ctl = robot.controller
    for attr, key in (("lambda1", "lambda1"), ("lambda2", "lambda2"), ("lambda_", "lambda"),
                      ("F", "F"), ("K", "K"), ("phi", "phi")):
        _check_len(getattr(ctl, attr), n, f"controller.{key}")
    for key in type(ctl.nominal.scale).model_fields:
        _check_len(getattr(ctl.nominal.scale, key), n, f"controller.nominal.scale.{key}")


def _check_surface(kind: str, ctl: Any) -> None:
    """Surface gains must match the relative degree: lambda (RD2) or lambda1, lambda2 (RD3)."""
    if kind == "torque":
        for attr in ("lambda1", "lambda2"):
            if getattr(ctl, attr) is not None:
                raise KeyedValueError(
                    f"controller.{attr}",
                    "torque joints (relative degree 2) take 'lambda', not lambda1/lambda2",
                )
        if ctl.lambda_ is None:
            raise KeyedValueError("controller.lambda", "required for torque joints (relative degree 2)")
    else:
        if ctl.lambda_ is not None:
            raise KeyedValueError(
                "controller.lambda",
                f"{kind} joints (relative degree 3) take 'lambda1' and 'lambda2', not 'lambda'",
            )
        for attr in ("lambda1", "lambda2"):
            if getattr(ctl, attr) is None:
                raise KeyedValueError(f"controller.{attr}", f"required for {kind} joints (relative degree 3)")


def _check_measured(kind: str, ctl: Any) -> None:
    """The law needs the full state of its relative degree, measured or from the observer (§4)."""
    allowed = MEASURED[kind]
    if ctl.observer is not None or list(ctl.measured) == OBSERVED:
        _check_observed(kind, ctl)
        return
    if list(ctl.measured) != allowed:
        raise KeyedValueError(
            "controller.measured",
            f"[{', '.join(ctl.measured)}] is not supported for {kind} joints; use [{', '.join(allowed)}]",
        )


def _check_observed(kind: str, ctl: Any) -> None:
    """Position-only measurement and the observer section go together, for relative degree 3."""
    if len(MEASURED[kind]) != 3:
        key = "controller.observer" if ctl.observer is not None else "controller.measured"
        raise KeyedValueError(
            key, f"the observer of §4 is third order; {kind} joints (relative degree 2) need measured "
            f"[{', '.join(MEASURED[kind])}] and no observer",
        )
    if ctl.observer is None:
        raise KeyedValueError(
            "controller.observer", "required when only q is measured (measured: [q]); it estimates qd and qdd"
        )
    if list(ctl.measured) != OBSERVED:
        raise KeyedValueError(
            "controller.measured",
            f"[{', '.join(ctl.measured)}] with an observer; the observer takes measured: [q] only",
        )


def hurwitz_cubic(g1: float, g2: float, g3: float) -> bool:
    """p^3 + g1 p^2 + g2 p + g3 has all roots in the open left half plane (Routh-Hurwitz)."""
    return g1 > 0 and g2 > 0 and g3 > 0 and g1 * g2 > g3


def _check_observer(robot: Any) -> None:
    """Per-joint lengths and the Hurwitz condition on Gamma1..3 (equations.md §4)."""
    obs, n = robot.controller.observer, len(robot.joints)
    if obs is None:
        return
    for key in ("Gamma1", "Gamma2", "Gamma3", "lambda1", "lambda2", "phi"):
        _check_len(getattr(obs, key), n, f"controller.observer.{key}")
    if isinstance(obs.lambda3, (int, float, list)):
        _check_len(obs.lambda3, n, "controller.observer.lambda3")
    else:
        _check_len(obs.lambda3.Q, n, "controller.observer.lambda3.Q")
    gains = zip(expand(obs.Gamma1, n), expand(obs.Gamma2, n), expand(obs.Gamma3, n))
    for j, (g1, g2, g3) in enumerate(gains):
        if not hurwitz_cubic(g1, g2, g3):
            raise KeyedValueError(
                "controller.observer",
                f"p^3 + Gamma1 p^2 + Gamma2 p + Gamma3 is not Hurwitz for joint {robot.joints[j].name!r} "
                f"(Gamma1 Gamma2 = {fmt_number(g1 * g2)} must exceed Gamma3 = {fmt_number(g3)})",
            )
    nom = obs.nominal
    if nom.M_at is not None:
        if (nom.M or robot.controller.nominal.M) != "constant_diagonal":
            raise KeyedValueError(
                "controller.observer.nominal.M_at", "only meaningful when the observer's M is constant_diagonal"
            )
        if len(nom.M_at) != n:
            raise KeyedValueError(
                "controller.observer.nominal.M_at",
                f"has {plural(len(nom.M_at), 'value', 'values')} but the robot has {plural(n, 'joint', 'joints')}",
            )


def _check_nominal(kind: str, n: int, nom: Any) -> None:
    """Nominal-model options that do not fit the actuator kind or the joint count."""
    # model_fields_set: a default factor of 1 is harmless, an explicit one is a mistake.
    foreign = set().union(*ACTUATOR_SCALES.values()) - ACTUATOR_SCALES[kind]
    given = sorted(nom.scale.model_fields_set & foreign)
    if given:
        raise KeyedValueError(
            f"controller.nominal.scale.{given[0]}", f"{kind} joints have no parameter {given[0]} to scale"
        )
    # The RD2 law has no H-hat term; accepting H: zero there would silently change nothing.
    if kind == "torque" and nom.H != "full":
        raise KeyedValueError(
            "controller.nominal.H", "torque joints (relative degree 2) have no H term; remove H"
        )
    if nom.M_at is not None:
        if nom.M != "constant_diagonal":
            raise KeyedValueError("controller.nominal.M_at", "only meaningful with M: constant_diagonal")
        if len(nom.M_at) != n:
            raise KeyedValueError(
                "controller.nominal.M_at",
                f"has {plural(len(nom.M_at), 'value', 'values')} "
                f"but the robot has {plural(n, 'joint', 'joints')}",
            )


def check_robot(robot: Any) -> Any:
    """Whole-robot consistency: unique names, one actuator kind, list lengths, the law's degree."""
    _check_names(robot)
    kind = _actuator_kind(robot)
    _check_lengths(robot)
    ctl = robot.controller
    _check_surface(kind, ctl)
    _check_measured(kind, ctl)
    _check_nominal(kind, len(robot.joints), ctl.nominal)
    _check_observer(robot)
    return robot
