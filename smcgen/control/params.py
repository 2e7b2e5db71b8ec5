"""The run-time parameter vector of a generated controller: gains and nominal model.

Its layout is data: one list of fields, read by the law (symbols), by the emitter (the C
struct) and by the binding (named views), so the three cannot drift apart.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..description import Robot
from ..description.checks import expand
from ..description.checks import RELATIVE_DEGREE
from ..model.actuators import ActuatorValues, HydraulicConstants, hydraulic_constants, joints_of, kinds
from ..model.rigid import RigidParams, true_params


@dataclass(frozen=True)
class ParamField:
    name: str
    size: int
    unit: str
    doc: str
    default: tuple[float, ...]


@dataclass(frozen=True)
class ParamLayout:
    fields: tuple[ParamField, ...]

    @property
    def size(self) -> int:
        return sum(f.size for f in self.fields)

    def offsets(self) -> dict[str, tuple[int, int]]:
        out, at = {}, 0
        for f in self.fields:
            out[f.name] = (at, f.size)
            at += f.size
        return out

    def default_vector(self) -> np.ndarray:
        return np.concatenate([np.asarray(f.default, dtype=float) for f in self.fields])

    def vector(self, values: dict[str, np.ndarray]) -> np.ndarray:
        """A full parameter vector from a dict of fields (missing ones at their default)."""
        out = self.default_vector()
        for name, (a, s) in self.offsets().items():
            if name in values:
                out[a : a + s] = np.broadcast_to(np.asarray(values[name], dtype=float), (s,))
        return out


def relative_degree(robot: Robot) -> int:
    """3 for pneumatic and hydraulic joints, 2 for torque joints (one per robot, checked on load)."""
    return RELATIVE_DEGREE[robot.joints[0].actuator.type]


# Unit of the command per actuator kind (the valve input of a hydraulic joint is a voltage).
COMMAND_UNIT = {"pneumatic": "A", "hydraulic": "V", "torque": "N m"}


def command_range(actuator: object) -> tuple[float, float]:
    """(min, max) of a joint's command: current [A], valve input [V] or torque [N m]."""
    rng = {"pneumatic": "current", "hydraulic": "input", "torque": "torque"}[actuator.type]  # type: ignore[attr-defined]
    r = getattr(actuator, rng)
    return float(r.min), float(r.max)


def command_units(robot: Robot) -> tuple[str, ...]:
    """Unit of every joint's command."""
    return tuple(COMMAND_UNIT[j.actuator.type] for j in robot.joints)


def _joint_note(robot: Robot, idx: tuple[int, ...]) -> str:
    """' (joints a, b)' when a field covers only some joints, so its entries can be told apart."""
    if len(idx) == len(robot.joints):
        return ""
    return " (joints " + ", ".join(robot.joints[k].name for k in idx) + ")"


def _actuator_fields(robot: Robot) -> list[ParamField]:
    """Nominal actuator constants: each field has one entry per joint of its kind, in joint order."""
    sc = robot.controller.nominal.scale
    n = len(robot.joints)
    out: list[ParamField] = []
    pn = joints_of(robot, "pneumatic")
    if pn:
        note = _joint_note(robot, pn)
        for key, unit in (("J", "N m/(A s)"), ("B", "1/s"), ("E", "N m/rad")):
            factor = expand(getattr(sc, key), n)
            vals = tuple(float(getattr(robot.joints[k].actuator, key)) * factor[k] for k in pn)
            out.append(ParamField(key, len(pn), unit, f"nominal actuator {key}{note}", vals))
    hy = joints_of(robot, "hydraulic")
    if hy:
        note = _joint_note(robot, hy)
        true = {k: hydraulic_constants(robot.joints[k].actuator) for k in hy}
        for name, attr, scale, unit, doc in HYDRAULIC_FIELDS:
            factor = expand(getattr(sc, scale), n)
            vals = tuple(float(getattr(true[k], attr)) * factor[k] for k in hy)
            out.append(ParamField(name, len(hy), unit, f"{doc}{note}", vals))
    return out


# (field, HydraulicConstants attribute, scale key, unit, doc) of the nominal hydraulic model.
HYDRAULIC_FIELDS = (
    ("k_o", "k_o", "k_o", "m^2 Pa^0.5/(V s)", "nominal valve gain k_o = 4 beta0 K_v A_2 K_i / V_t"),
    ("B_leak", "b_leak", "leakage", "1/s", "nominal leakage term 4 beta0 k_f / V_t of B"),
    ("E0", "e0", "E", "N/m", "nominal E / J_p^2 = 4 beta0 A_2^2 / V_t"),
    ("P_s", "supply", "supply_pressure", "Pa", "nominal supply pressure"),
    ("A_2", "area", "piston_area", "m^2", "nominal piston area (turns torque into pressure)"),
)


def _per_body(values: np.ndarray, factors: tuple[float, ...], width: int) -> tuple[float, ...]:
    return tuple(float(v) for v in values * np.repeat(factors, width))


def layout_of(robot: Robot) -> ParamLayout:
    """Gains first (what users tune), then the nominal model (true values x scale factors)."""
    n = len(robot.joints)
    ctl, sc = robot.controller, robot.controller.nominal.scale
    par = true_params(robot)
    lo, hi = zip(*(command_range(j.actuator) for j in robot.joints))
    units = sorted(set(command_units(robot)))
    unit_u = units[0] if len(units) == 1 else " or ".join(units) + " (per joint)"
    if relative_degree(robot) == 3:
        gains = [
            ParamField("lambda1", n, "1/s", "surface gain on the velocity error", expand(ctl.lambda1, n)),
            ParamField("lambda2", n, "1/s^2", "surface gain on the position error", expand(ctl.lambda2, n)),
        ]
        unit_f = f"{unit_u}-equivalent"
    else:
        gains = [ParamField("lambda", n, "1/s", "surface gain on the position error", expand(ctl.lambda_, n))]
        unit_f = "N m"
    gains += [
        ParamField("F", n, "-", f"linear feedback on s (command {unit_f} per unit s)", expand(ctl.F, n)),
        ParamField("K", n, "-", "switching gain", expand(ctl.K, n)),
        ParamField("phi", n, "-", "boundary layer of sat(s/phi)", expand(ctl.phi, n)),
        ParamField("u_min", n, unit_u, "lower command limit", tuple(float(v) for v in lo)),
        ParamField("u_max", n, unit_u, "upper command limit", tuple(float(v) for v in hi)),
    ]
    gains += observer_fields(robot)
    nominal: list[ParamField] = _actuator_fields(robot) if relative_degree(robot) == 3 else []
    nominal += [
        ParamField("viscous", n, "N m s/rad", "nominal viscous friction", tuple(par.viscous * expand(sc.viscous, n))),
        ParamField("coulomb", n, "N m", "nominal Coulomb friction", tuple(par.coulomb * expand(sc.coulomb, n))),
        ParamField("armature", n, "kg m^2", "nominal reflected inertia", tuple(par.armature * expand(sc.armature, n))),
        ParamField("mass", n, "kg", "nominal body masses", tuple(par.mass * expand(sc.mass, n))),
        ParamField("com", 3 * n, "m", "nominal centres of mass, body by body (x, y, z)", _per_body(par.com, expand(sc.com, n), 3)),
        ParamField(
            "inertia", 6 * n, "kg m^2", "nominal inertia about the centre of mass (ixx, ixy, ixz, iyy, iyz, izz)",
            _per_body(par.inertia, expand(sc.inertia, n), 6),
        ),
        ParamField("gravity", 3, "m/s^2", "gravity in the base frame", tuple(float(g) for g in par.gravity)),
    ]
    return ParamLayout(tuple(gains + nominal))


def observer_fields(robot: Robot) -> list[ParamField]:
    """The observer's run-time gains (equations.md §4); none without an observer.

    Lambda3-o is either the constant obs_lambda3 or the formula's diagonal obs_Q (its other
    factors are the nominal model, already in the layout). The structure (switching, method,
    sub-steps, f4-hat options) is fixed at generation time.
    """
    obs, n = robot.controller.observer, len(robot.joints)
    if obs is None:
        return []
    fields = [
        ParamField("Gamma1", n, "1/s", "observer gain on x1-tilde in dx1-hat", expand(obs.Gamma1, n)),
        ParamField("Gamma2", n, "1/s^2", "observer gain on x1-tilde in dx2-hat", expand(obs.Gamma2, n)),
        ParamField("Gamma3", n, "1/s^3", "observer gain on x1-tilde in dx3-hat", expand(obs.Gamma3, n)),
        ParamField("obs_lambda1", n, "rad/s", "observer sliding gain Lambda1-o", expand(obs.lambda1, n)),
        ParamField("obs_lambda2", n, "rad/s^2", "observer sliding gain Lambda2-o", expand(obs.lambda2, n)),
    ]
    if isinstance(obs.lambda3, (int, float, list)):
        fields.append(ParamField("obs_lambda3", n, "rad/s^3", "observer sliding gain Lambda3-o (constant)",
                                 expand(obs.lambda3, n)))
    else:
        fields.append(ParamField("obs_Q", n, "1/s", "diagonal Q of the Lambda3-o formula", expand(obs.lambda3.Q, n)))
    fields += [
        ParamField("obs_phi", n, "rad", "observer boundary layer of sat(x1-tilde/phi)", expand(obs.phi, n)),
        ParamField("beta02", 1, "rad/s^3", "bound of the robustifying term v (0: off)", (float(obs.beta02),)),
    ]
    return fields


def nominal_rigid(fields: dict[str, ca.SX]) -> RigidParams:
    return RigidParams(
        mass=fields["mass"], com=fields["com"], inertia=fields["inertia"], viscous=fields["viscous"],
        coulomb=fields["coulomb"], armature=fields["armature"], gravity=fields["gravity"],
    )


def nominal_actuators(robot: Robot, fields: dict[str, ca.SX]) -> ActuatorValues:
    """The nominal actuator constants of every joint, as entries of the parameter symbols."""
    pos = {kind: {k: i for i, k in enumerate(joints_of(robot, kind))} for kind in ("pneumatic", "hydraulic")}
    pn: list = []
    hy: list = []
    for k, kind in enumerate(kinds(robot)):
        i = pos.get(kind, {}).get(k)
        pn.append((fields["J"][i], fields["B"][i], fields["E"][i]) if kind == "pneumatic" else None)
        hy.append(
            HydraulicConstants(**{attr: fields[name][i] for name, attr, *_ in HYDRAULIC_FIELDS})
            if kind == "hydraulic"
            else None
        )
    return ActuatorValues(tuple(pn), tuple(hy))
