"""Actuator kinds: one module per kind behind this small registry (see base.py for what a kind owns).

Every stage reaches a joint's actuator through :func:`kind_of`; nothing else compares kind
names. The functions below assemble the per-joint pieces of the kinds for a whole robot: the
run-time layouts (a parameter has one entry per joint whose kind has it, in joint order, so
kinds mix), and the diagonals of the third-order form. ``robot`` is a description whose joints
are the moving ones (fixed joints merged, as smcgen.model sees it).

A new kind is one module defining an :class:`ActuatorKind` subclass and its schema, added to
:data:`KINDS`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Annotated, Any, Callable, Union

import casadi as ca
import numpy as np
from pydantic import Field

from . import hydraulic, hydraulic_rotary, pneumatic, pneumatic_cylinder, torque
from .base import ActuatorKind, Command, Parameter, State, Values, joint_range

# Registry order is the order of the schema's union and of the kinds' parameters in the layouts.
KINDS: dict[str, ActuatorKind] = {
    k.name: k for k in (pneumatic.KIND, hydraulic.KIND, torque.KIND, hydraulic_rotary.KIND, pneumatic_cylinder.KIND)
}

# The `actuator:` section of a joint: one of the kinds' schemas, selected by `type`.
ActuatorSchema = Annotated[Union[tuple(k.schema for k in KINDS.values())], Field(discriminator="type")]

__all__ = [
    "KINDS", "ActuatorKind", "ActuatorSchema", "Command", "Parameter", "State", "Values", "command_ranges",
    "command_unit_label", "command_units", "constant_gain", "fields_of", "grouped", "input_gain", "joint_note", "joint_range", "kind_of", "kinds_of",
    "label", "load_problem", "nominal_of", "orders", "per_joint", "present", "relative_degree", "section_keys", "third_order_be", "true_nominal",
]


def section_keys(attr: str) -> dict[str, str]:
    """The keys the kinds add to a robot-file section ("scales": controller.nominal.scale,
    "uncertain": uncertainty and scenario.parameter_error) -> description, in registry order;
    a key several kinds share gets their descriptions joined."""
    out: dict[str, list[str]] = {}
    for kind in KINDS.values():
        for key, doc in getattr(kind, attr).items():
            out.setdefault(key, []).append(doc)
    return {key: "; ".join(docs) for key, docs in out.items()}


def kind_of(joint: Any) -> ActuatorKind:
    """The kind of a moving joint's actuator."""
    return KINDS[joint.actuator.type]


def kinds_of(robot: Any) -> tuple[ActuatorKind, ...]:
    """The kind of every joint, in the order of q."""
    return tuple(kind_of(j) for j in robot.joints)


def present(robot: Any) -> tuple[ActuatorKind, ...]:
    """The kinds the robot uses, in registry order."""
    used = {k.name for k in kinds_of(robot)}
    return tuple(k for k in KINDS.values() if k.name in used)


def label(kinds: Sequence[ActuatorKind]) -> str:
    """'pneumatic', or 'pneumatic and hydraulic' for a robot whose third-order kinds mix."""
    return " and ".join(dict.fromkeys(k.name for k in kinds))


def orders(robot: Any) -> tuple[int, ...]:
    """Each joint's relative degree (n,): the order of its sliding surface, 3 for the fluid-power
    kinds and 2 for direct torque (docs/equations.md §3.1, §3.2); kinds of either order may mix."""
    return tuple(k.relative_degree for k in kinds_of(robot))


def relative_degree(robot: Any) -> int:
    """The highest of the joints' relative degrees: the state (q, qd[, qdd]) the law needs."""
    return max(orders(robot))


def command_ranges(robot: Any) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(u_min, u_max), (n,) each: every joint's command range."""
    lo, hi = zip(*(kind_of(j).command_range(j) for j in robot.joints))
    return tuple(lo), tuple(hi)


def command_units(robot: Any) -> tuple[str, ...]:
    """Unit of every joint's command."""
    return tuple(k.command.unit for k in kinds_of(robot))


def command_unit_label(robot: Any) -> str:
    """'A', or 'A or N m (per joint)' when the kinds' command units differ (in order of first use)."""
    units = list(dict.fromkeys(command_units(robot)))
    return units[0] if len(units) == 1 else " or ".join(units) + " (per joint)"


# --------------------------------------------------------------------------- run-time layouts


def grouped(robot: Any, which: str) -> list[tuple[Parameter, tuple[int, ...]]]:
    """The kinds' "physical" or "nominal" parameters of a robot, each with the joints that have it.

    In registry order of the kinds present, then the kind's own order; a name two kinds share
    is one parameter over the joints of both.
    """
    out: dict[str, tuple[Parameter, list[int]]] = {}
    kinds = kinds_of(robot)
    for kind in present(robot):
        for par in getattr(kind, which):
            if par.name not in out:
                out[par.name] = (par, [])
            else:  # shared: one entry per joint; the kinds' own units and docs both kept
                out[par.name] = (_shared(out[par.name][0], par), out[par.name][1])
    for k, kind in enumerate(kinds):
        for par in getattr(kind, which):
            out[par.name][1].append(k)
    return [(par, tuple(idx)) for par, idx in out.values()]


def _shared(first: Parameter, other: Parameter) -> Parameter:
    """One parameter two kinds declare: the same scale key, units and docs joined where they differ
    (a motor's k_o is per radian where a cylinder's is per metre)."""
    if first.scale != other.scale:
        raise ValueError(f"kinds declare parameter {first.name!r} with scale keys {first.scale!r} and {other.scale!r}")
    unit = first.unit if other.unit in first.unit.split(" or ") else f"{first.unit} or {other.unit}"
    doc = first.doc if other.doc in first.doc.split("; ") else f"{first.doc}; {other.doc}"
    return Parameter(first.name, unit, doc, first.scale)


def joint_note(robot: Any, idx: Sequence[int]) -> str:
    """' (joints a, b)' when a parameter covers only some joints, so its entries can be told apart."""
    if len(idx) == len(robot.joints):
        return ""
    return " (joints " + ", ".join(robot.joints[k].name for k in idx) + ")"


def nominal_of(robot: Any, physical: Sequence[Values]) -> list[Values]:
    """Each joint's nominal parameters (no scale factors) from its physical ones."""
    return [Values(**kind.nominal_values(j, physical[k])) for k, (kind, j) in enumerate(zip(kinds_of(robot), robot.joints))]


def true_nominal(robot: Any) -> list[Values]:
    """Each joint's nominal parameters at the robot file's own values (no scale factors)."""
    return nominal_of(robot, [kind.physical_values(j) for kind, j in zip(kinds_of(robot), robot.joints)])


def fields_of(robot: Any, values: Sequence[Values], which: str) -> dict[str, list[Any]]:
    """Per-joint namespaces back into layout fields name -> entries (the inverse of :func:`per_joint`)."""
    return {par.name: [getattr(values[k], par.name) for k in idx] for par, idx in grouped(robot, which)}


def per_joint(robot: Any, fields: Mapping[str, Any], which: str) -> list[Values]:
    """Each joint's parameters as a namespace, from layout fields name -> (entries,) (SX or arrays).

    fields[name][i] is the i-th joint having parameter `name` (the layout of :func:`grouped`).
    """
    out = [Values() for _ in robot.joints]
    for par, idx in grouped(robot, which):
        for i, k in enumerate(idx):
            setattr(out[k], par.name, fields[par.name][i])
    return out


# --------------------------------------------------------------------------- the law's third-order pieces


# A second-order (direct torque) joint among third-order ones has tau = u, held between samples:
# tau_dot = 0 there, i.e. B = E = 0 and no input term. Only the observer's f4-hat reads those rows
# (the mixed law takes its torque rows from the second-order form, docs/mixed.md).


def third_order_be(robot: Any, nominal: Sequence[Values], q: ca.SX, qd: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Diagonals of B(q, qd) and E(q), (n,) each, for the third-order form (§2.4); 0 on torque joints."""
    zero = (ca.SX(0), ca.SX(0))
    pairs = [kind_of(j).b_e(j, nominal[k], q[k], qd[k]) if kind_of(j).relative_degree == 3 else zero
             for k, j in enumerate(robot.joints)]
    return ca.vertcat(*[b for b, _ in pairs]), ca.vertcat(*[e for _, e in pairs])


def input_gain(robot: Any, nominal: Sequence[Values], q: ca.SX, tau: ca.SX, sign: ca.SX) -> ca.SX:
    """The input gain g (n,) of every joint at (q, tau) for commands of sign `sign`; 0 on torque joints."""
    return ca.vertcat(*[kind_of(j).input_gain(j, nominal[k], q[k], tau[k], sign[k])
                        if kind_of(j).relative_degree == 3 else ca.SX(0) for k, j in enumerate(robot.joints)])


def constant_gain(robot: Any, nominal: Sequence[Values]) -> ca.SX:
    """A constant input gain (n,) per joint, for the whole joint range (nominal option gain: constant);
    0 on torque joints."""
    return ca.vertcat(*[kind_of(j).constant_input_gain(j, nominal[k]) if kind_of(j).relative_degree == 3
                        else ca.SX(0) for k, j in enumerate(robot.joints)])


# --------------------------------------------------------------------------- checks with the model


def load_problem(
    robot: Any, gravity_of: Callable[[np.ndarray], np.ndarray], samples: int = 41
) -> tuple[int, str, str] | None:
    """The first joint that cannot hold the robot against gravity, as (joint index, actuator key, reason).

    Checked on a grid of `samples` points per joint over the joint box (at most 20 000
    configurations, fewer points per joint for many joints), only when a kind of the robot has
    a bounded torque range. gravity_of(Q (N, n)) -> G (N, n) is the true model's gravity torque.
    """
    kinds = kinds_of(robot)
    if not any(k.checks_load for k in kinds):
        return None
    n = len(robot.joints)
    per = max(3, min(samples, int(20000 ** (1.0 / n))))
    axes = [np.linspace(*joint_range(j), per) for j in robot.joints]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, n)
    g = np.asarray(gravity_of(grid), dtype=float).reshape(grid.shape)
    for k, (kind, joint) in enumerate(zip(kinds, robot.joints)):
        problem = kind.load_problem(joint, grid[:, k], g[:, k], grid)
        if problem is not None:
            return (k, *problem)
    return None
