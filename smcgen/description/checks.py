"""Semantic checks used by the schema's validators.

Each raises ValueError with a reason; pydantic attaches the key path and the loader the file.
Whole-robot checks run at the root, where pydantic knows no useful key path, so they raise
:class:`KeyedValueError`, which carries the path itself.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import actuators
from .estimated import check_estimated, check_estimator
from .messages import KeyedValueError, fmt_number, fmt_numbers, plural, show_value
from .perjoint import check_len as _check_len
from .perjoint import hurwitz_cubic, moving
from .types import expand

# C11 keywords and the names the generated code cannot shadow safely: a robot or joint name
# becomes part of C identifiers, and on its own (e.g. a struct member) it must not be a keyword.
C_KEYWORDS = frozenset(
    """auto break case char const continue default do double else enum extern float for goto if
    inline int long register restrict return short signed sizeof static struct switch typedef
    union unsigned void volatile while _Alignas _Alignof _Atomic _Bool _Complex _Generic
    _Imaginary _Noreturn _Static_assert _Thread_local bool true false NULL""".split()
)

# The full state the law of each relative degree needs when no observer estimates it.
MEASURED = {3: ["q", "qd", "qdd"], 2: ["q", "qd"]}
# With an observer (docs/equations.md §4) only the position is measured.
OBSERVED = ["q"]
ORDER = {2: "second", 3: "third"}
# Coordinate-descent sweeps of the implicit law with a full M-hat (docs/equations.md §6.1); the
# residual they leave is measured in docs/switching.md.
SWEEPS_DEFAULT = 5
# The keys each switching law reads (beyond lambda, F, sample_time); any other is refused.
SWITCHING_KEYS = {
    "sat": ("K", "phi"),
    "sign": ("K", "phi"),
    "implicit": ("K", "sweeps"),
    "super_twisting": ("k1", "k2", "L", "discretisation"),
}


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


def nonzero_vector(cls: Any, v: tuple[float, float, float] | None) -> tuple[float, float, float] | None:
    """Normalise an axis; the model code relies on unit axes."""
    if v is None:
        return v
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


def not_null(value: Any) -> Any:
    """An optional section written as null: an error (leaving the key out is how to omit it)."""
    if value is None:
        raise ValueError("expected a mapping of keys (got null); leave the key out for a model-only robot file")
    return value


def _check_names(robot: Any) -> None:
    """Joint names are unique: they name generated C symbols and signals."""
    first: dict[str, int] = {}
    for k, joint in enumerate(robot.joints):
        if joint.name in first:
            raise KeyedValueError(
                f"joints[{k}].name", f"duplicate joint name {joint.name!r} (also joints[{first[joint.name]}])"
            )
        first[joint.name] = k


BASE = "base"  # the parent name of joints attached to the fixed base
# Keys a fixed joint cannot have (it does not move), and keys a moving joint needs.
FIXED_FORBIDDEN = ("axis", "armature", "friction", "limits", "actuator")
MOVING_REQUIRED = ("axis", "body", "limits", "actuator")


def _check_tree(robot: Any) -> None:
    """Parents name earlier joints (so the file order is a valid order of the tree)."""
    seen: set[str] = set()
    for k, joint in enumerate(robot.joints):
        if joint.name == BASE:
            raise KeyedValueError(f"joints[{k}].name", f"{BASE!r} names the fixed base; choose another name")
        parent = joint.parent
        if parent is not None and parent != BASE and parent not in seen:
            later = any(j.name == parent for j in robot.joints[k + 1 :])
            raise KeyedValueError(
                f"joints[{k}].parent",
                f"joint {parent!r} is listed after {joint.name!r}; list parents before their children"
                if later else f"no joint named {parent!r} (give an earlier joint's name, or {BASE!r})",
            )
        seen.add(joint.name)


def _check_joint_keys(robot: Any) -> None:
    """Moving joints need an axis, a body, limits and an actuator; fixed joints take none."""
    for k, joint in enumerate(robot.joints):
        if joint.type == "fixed":
            given = [key for key in FIXED_FORBIDDEN if key in joint.model_fields_set]
            if given:
                raise KeyedValueError(f"joints[{k}].{given[0]}", "a fixed joint does not move; remove this key")
            continue
        for key in MOVING_REQUIRED:
            if getattr(joint, key) is None:
                raise KeyedValueError(f"joints[{k}].{key}", f"required key is missing (for a {joint.type} joint)")
        position = joint.limits.position
        if joint.type == "continuous" and position is not None:
            raise KeyedValueError(
                f"joints[{k}].limits.position", "a continuous joint has no range; remove position (or use revolute)"
            )
        if joint.type != "continuous" and position is None:
            raise KeyedValueError(f"joints[{k}].limits.position", f"required key is missing (for a {joint.type} joint)")
    if not moving(robot):
        raise KeyedValueError("joints", "the robot has no moving joint (all joints are fixed)")


def _actuator_kinds(robot: Any) -> list[actuators.ActuatorKind]:
    """The actuator kinds of the robot's moving joints, in order of first use.

    Kinds of either relative degree may mix: each joint's surface has the order of its own kind
    (docs/equations.md §3.1 and §3.2; the mixed law is in docs/mixed.md).
    """
    kinds: list[actuators.ActuatorKind] = []
    for _, joint in moving(robot):
        kind = actuators.kind_of(joint)
        if kind not in kinds:
            kinds.append(kind)
    return kinds


def _order_joints(robot: Any, order: int) -> list[str]:
    """Names of the moving joints whose actuator has relative degree `order`."""
    return [j.name for _, j in moving(robot) if actuators.kind_of(j).relative_degree == order]


def _check_lengths(robot: Any) -> None:
    """Per-joint lists have one value per joint; in a robot whose orders mix, the surface gains one
    per joint of their order (lambda1, lambda2: third order; lambda: second order)."""
    n = len(moving(robot))
    ctl = robot.controller
    third, second = _order_joints(robot, 3), _order_joints(robot, 2)
    mixed = bool(third) and bool(second)
    for attr, key, names, order in (("lambda1", "lambda1", third, 3), ("lambda2", "lambda2", third, 3),
                                    ("lambda_", "lambda", second, 2)):
        if mixed:
            _check_order_len(getattr(ctl, attr), names, ORDER[order], f"controller.{key}")
        else:
            _check_len(getattr(ctl, attr), n, f"controller.{key}")
    for attr, key in (("F", "F"), ("K", "K"), ("phi", "phi"), ("k1", "k1"), ("k2", "k2"), ("L", "L")):
        _check_len(getattr(ctl, attr), n, f"controller.{key}")
    for key in type(ctl.nominal.scale).model_fields:
        _check_len(getattr(ctl.nominal.scale, key), n, f"controller.nominal.scale.{key}")


def _check_order_len(value: Any, names: list[str], order: str, key: str) -> None:
    """A surface gain of a mixed robot has one value per joint of its order (a scalar always fits)."""
    if isinstance(value, list) and len(value) != len(names):
        raise KeyedValueError(
            key,
            f"has {plural(len(value), 'value', 'values')} but the robot has "
            f"{plural(len(names), f'{order}-order joint', f'{order}-order joints')} ({', '.join(names)}); "
            "in a robot whose actuators mix orders, give one value, or one per joint of that order",
        )


def _check_surface(robot: Any, kinds: list[actuators.ActuatorKind], ctl: Any) -> None:
    """Surface gains must match the relative degrees: lambda (RD2), lambda1 and lambda2 (RD3); a
    robot with joints of both orders takes all three."""
    third = [k for k in kinds if k.relative_degree == 3]
    second = [k for k in kinds if k.relative_degree == 2]
    if third and second:
        for attr, key, group, order in (("lambda1", "lambda1", third, 3), ("lambda2", "lambda2", third, 3),
                                        ("lambda_", "lambda", second, 2)):
            if getattr(ctl, attr) is None:
                raise KeyedValueError(
                    f"controller.{key}",
                    f"required for the {actuators.label(group)} joints (relative degree {order}: "
                    f"{', '.join(_order_joints(robot, order))})",
                )
        return
    kind = actuators.label(kinds)
    if second:
        for attr in ("lambda1", "lambda2"):
            if getattr(ctl, attr) is not None:
                raise KeyedValueError(
                    f"controller.{attr}",
                    f"{kind} joints (relative degree 2) take 'lambda', not lambda1/lambda2",
                )
        if ctl.lambda_ is None:
            raise KeyedValueError("controller.lambda", f"required for {kind} joints (relative degree 2)")
    else:
        if ctl.lambda_ is not None:
            raise KeyedValueError(
                "controller.lambda",
                f"{kind} joints (relative degree 3) take 'lambda1' and 'lambda2', not 'lambda'",
            )
        for attr in ("lambda1", "lambda2"):
            if getattr(ctl, attr) is None:
                raise KeyedValueError(f"controller.{attr}", f"required for {kind} joints (relative degree 3)")


def _check_switching(ctl: Any) -> None:
    """Each switching law takes its own keys (docs/equations.md §6): a key another law reads is refused,
    so that a phi left over from a sat law, say, is not silently ignored."""
    law = ctl.switching
    # phi and sweeps have defaults: only keys written in the file count.
    given = set(ctl.model_fields_set)
    owned = set(SWITCHING_KEYS[law])
    for key in ("K", "phi", "sweeps", "k1", "k2", "L", "discretisation"):
        if key in given and key not in owned:
            users = [name for name, keys in SWITCHING_KEYS.items() if key in keys]
            raise KeyedValueError(
                f"controller.{key}",
                f"switching {law!r} does not use {key} (only {', '.join(users)}); remove it",
            )
    if law == "super_twisting":
        pair = ctl.k1 is not None and ctl.k2 is not None
        if ctl.L is not None and (ctl.k1 is not None or ctl.k2 is not None):
            raise KeyedValueError("controller.L", "give either k1 and k2 or L (Levant's gains from L), not both")
        if not pair and ctl.L is None:
            missing = "k2" if ctl.k1 is not None else "k1"
            raise KeyedValueError(
                f"controller.{missing}", "super_twisting needs k1 and k2, or L (the perturbation-rate bound)"
            )
    elif ctl.K is None:
        raise KeyedValueError("controller.K", f"required key is missing (for switching {law!r})")


def _check_measured(kinds: list[actuators.ActuatorKind], ctl: Any) -> None:
    """The law needs the full state of its relative degree, measured or from the observer (§4)."""
    kind = actuators.label(kinds)
    # The highest order decides: a third-order joint needs qdd, and the mixed law all of it (docs/mixed.md).
    allowed = MEASURED[max(k.relative_degree for k in kinds)]
    if getattr(ctl, "estimator", None) is not None or "tau" in ctl.measured:
        check_estimated(kinds, ctl)
        return
    if ctl.observer is not None or list(ctl.measured) == OBSERVED:
        _check_observed(kind, allowed, ctl)
        return
    if list(ctl.measured) != allowed:
        raise KeyedValueError(
            "controller.measured",
            f"[{', '.join(ctl.measured)}] is not supported for {kind} joints; use [{', '.join(allowed)}]",
        )


def _check_observed(kind: str, allowed: list[str], ctl: Any) -> None:
    """Position-only measurement and the observer section go together, for relative degree 3."""
    if len(allowed) != 3:
        key = "controller.observer" if ctl.observer is not None else "controller.measured"
        raise KeyedValueError(
            key, f"the observer of §4 is third order; {kind} joints (relative degree 2) need measured "
            f"[{', '.join(allowed)}] and no observer",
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


def _check_observer(robot: Any) -> None:
    """Per-joint lengths and the Hurwitz condition on Gamma1..3 (docs/equations.md §4)."""
    obs = robot.controller.observer
    joints = [j for _, j in moving(robot)]
    n = len(joints)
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
                f"p^3 + Gamma1 p^2 + Gamma2 p + Gamma3 is not Hurwitz for joint {joints[j].name!r} "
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


def _check_nominal(kinds: list[actuators.ActuatorKind], n: int, nom: Any) -> None:
    """Nominal-model options that do not fit the actuator kinds or the joint count."""
    label = actuators.label(kinds)
    # model_fields_set: a default factor of 1 is harmless, an explicit one is a mistake.
    own = set().union(*(k.scale_keys for k in kinds))
    foreign = set().union(*(k.scale_keys for k in actuators.KINDS.values())) - own
    given = sorted(nom.scale.model_fields_set & foreign)
    if given:
        raise KeyedValueError(
            f"controller.nominal.scale.{given[0]}", f"{label} joints have no parameter {given[0]} to scale"
        )
    # The RD2 law has no H-hat term; accepting H: zero there would silently change nothing.
    if all(k.relative_degree == 2 for k in kinds) and nom.H != "full":
        raise KeyedValueError(
            "controller.nominal.H", f"{label} joints (relative degree 2) have no H term; remove H"
        )
    for option in sorted(nom.model_fields_set):
        owners = [k for k in actuators.KINDS.values() if option in k.options]
        if owners and not set(owners) & set(kinds):
            raise KeyedValueError(
                f"controller.nominal.{option}",
                f"only {actuators.label(owners)} joints have {owners[0].options[option]} ({label} robot)",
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


def check_actuator(joint: Any) -> Any:
    """What the joint's actuator kind requires of the joint (e.g. a hydraulic cylinder's geometry)."""
    if joint.actuator is not None:
        actuators.kind_of(joint).check_joint(joint)
    return joint


def check_robot(robot: Any) -> Any:
    """Whole-robot consistency: unique names, the tree, list lengths, the surface gains of the joints' orders.

    Per-joint lists count the moving joints (fixed ones have no q).
    """
    _check_names(robot)
    _check_tree(robot)
    _check_joint_keys(robot)
    kinds = _actuator_kinds(robot)
    ctl = robot.controller
    if ctl is None:  # model only: nothing of a law to check
        return robot
    _check_lengths(robot)
    _check_surface(robot, kinds, ctl)
    _check_switching(ctl)
    _check_measured(kinds, ctl)
    _check_nominal(kinds, len(moving(robot)), ctl.nominal)
    _check_observer(robot)
    check_estimator(robot)
    return robot
