"""The run-time parameter vector of a generated controller: gains and nominal model.

Its layout is data: one list of fields, read by the law (symbols), by the emitter (the C
struct) and by the binding (named views), so the three cannot drift apart.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .. import actuators
from ..description import Robot
from ..description.types import expand
from ..model.kinematics import RigidParams, true_params
from ..model.layout import ParamField, ParamLayout
from .switching import levant_gains


def relative_degree(robot: Robot) -> int:
    """The highest of the joints' orders: 3 with any pneumatic or hydraulic joint, else 2 (torque)."""
    return actuators.relative_degree(robot)


def order_joints(robot: Robot, order: int) -> tuple[int, ...]:
    """Indices (in the order of q) of the joints whose surface has this order (2 or 3)."""
    return tuple(k for k, o in enumerate(actuators.orders(robot)) if o == order)


def _surface_fields(robot: Robot) -> list[ParamField]:
    """The surface gains: Lambda1, Lambda2 (third order), Lambda (second order).

    A robot whose orders mix has each field over the joints of its order only (like the kinds'
    parameters: one entry per joint that has it, in joint order).
    """
    ctl, n = robot.controller, len(robot.joints)
    third, second = order_joints(robot, 3), order_joints(robot, 2)
    if not second:
        return [
            ParamField("lambda1", n, "1/s", "surface gain on the velocity error", expand(ctl.lambda1, n)),
            ParamField("lambda2", n, "1/s^2", "surface gain on the position error", expand(ctl.lambda2, n)),
        ]
    if not third:
        return [ParamField("lambda", n, "1/s", "surface gain on the position error", expand(ctl.lambda_, n))]
    n3, n2 = len(third), len(second)
    on3, on2 = actuators.joint_note(robot, third), actuators.joint_note(robot, second)
    return [
        ParamField("lambda1", n3, "1/s", f"surface gain on the velocity error{on3}", expand(ctl.lambda1, n3)),
        ParamField("lambda2", n3, "1/s^2", f"surface gain on the position error{on3}", expand(ctl.lambda2, n3)),
        ParamField("lambda", n2, "1/s", f"surface gain on the position error{on2}", expand(ctl.lambda_, n2)),
    ]


def _per_joint_unit(robot: Robot, unit) -> str:
    """One unit text for a per-joint field: unit(linear, r) for each joint, joined when they differ.

    unit: (whether the joint is prismatic, its relative degree) -> its unit, e.g. "N m s/rad" or "N s/m".
    """
    units = list(dict.fromkeys(unit(j.type == "prismatic", r) for j, r in zip(robot.joints, actuators.orders(robot))))
    return units[0] if len(units) == 1 else " or ".join(units) + " (per joint)"


def gain_units(robot: Robot) -> dict[str, str]:
    """The units of the law's gains (docs/robot-format.md#controller), s of relative degree r.

    s is in rad/s^(r-1) (m for prismatic joints), the feedback -F s - K sat(s/phi) in N m
    (r = 2) or N m/s (r = 3): F in N m s/rad either way, K as the feedback, phi as s; the
    super-twisting gains k1 in (units of s)^1/2 / s, k2 in units of s / s^2.
    """
    def s(lin: bool, r: int) -> str:
        return f"{'m' if lin else 'rad'}/s" + ("^2" if r == 3 else "")

    def force(lin: bool, r: int) -> str:
        return ("N" if lin else "N m") + ("/s" if r == 3 else "")

    return {
        "F": _per_joint_unit(robot, lambda lin, r: "N s/m" if lin else "N m s/rad"),
        "K": _per_joint_unit(robot, force),
        "phi": _per_joint_unit(robot, s),
        "k1": _per_joint_unit(robot, lambda lin, r: f"({s(lin, r)})^1/2/s"),
        "k2": _per_joint_unit(robot, lambda lin, r: f"{'m' if lin else 'rad'}/s^{r + 1}"),
    }


def _actuator_fields(robot: Robot) -> list[ParamField]:
    """Nominal actuator constants: each field has one entry per joint whose kind has it, in joint order."""
    sc = robot.controller.nominal.scale
    n = len(robot.joints)
    true = actuators.true_nominal(robot)
    out: list[ParamField] = []
    for par, idx in actuators.grouped(robot, "nominal"):
        factor = expand(getattr(sc, par.scale), n)
        vals = tuple(float(getattr(true[k], par.name)) * factor[k] for k in idx)
        out.append(ParamField(par.name, len(idx), par.unit, f"{par.doc}{actuators.joint_note(robot, idx)}", vals))
    return out


def _per_body(values: np.ndarray, factors: tuple[float, ...], width: int) -> tuple[float, ...]:
    return tuple(float(v) for v in values * np.repeat(factors, width))


def layout_of(robot: Robot) -> ParamLayout:
    """Gains first (what users tune), then the nominal model (true values x scale factors)."""
    n = len(robot.joints)
    ctl, sc = robot.controller, robot.controller.nominal.scale
    par = true_params(robot)
    lo, hi = actuators.command_ranges(robot)
    units = sorted(set(actuators.command_units(robot)))
    unit_u = units[0] if len(units) == 1 else " or ".join(units) + " (per joint)"
    gains = _surface_fields(robot)
    gains += [
        ParamField("F", n, gain_units(robot)["F"], "linear feedback on s", expand(ctl.F, n)),
        *switching_fields(robot),
        ParamField("u_min", n, unit_u, "lower command limit", tuple(float(v) for v in lo)),
        ParamField("u_max", n, unit_u, "upper command limit", tuple(float(v) for v in hi)),
    ]
    gains += observer_fields(robot) + estimator_fields(robot)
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


def switching_fields(robot: Robot) -> list[ParamField]:
    """The switching law's run-time gains (docs/equations.md §3, §6): K (and phi for sat and sign), or
    super-twisting's k1, k2 (from L by Levant's rule when L is given)."""
    ctl, n = robot.controller, len(robot.joints)
    units = gain_units(robot)
    if ctl.switching == "super_twisting":
        if ctl.L is not None:
            k1, k2 = zip(*(levant_gains(v) for v in expand(ctl.L, n)))
        else:
            k1, k2 = expand(ctl.k1, n), expand(ctl.k2, n)
        return [
            ParamField("k1", n, units["k1"], "super-twisting gain on |s|^1/2 sgn(s)", tuple(k1)),
            ParamField("k2", n, units["k2"], "super-twisting integral gain (dw/dt = -k2 sgn s)", tuple(k2)),
        ]
    fields = [ParamField("K", n, units["K"], "switching gain", expand(ctl.K, n))]
    if ctl.switching in ("sat", "sign"):
        fields.append(ParamField("phi", n, units["phi"], "boundary layer of sat(s/phi)", expand(ctl.phi, n)))
    return fields


def observer_fields(robot: Robot) -> list[ParamField]:
    """The observer's run-time gains (docs/equations.md §4); none without an observer.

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


def estimator_fields(robot: Robot) -> list[ParamField]:
    """The estimator's run-time gains (docs/estimator.md); none without an estimator section."""
    est, n = getattr(robot.controller, "estimator", None), len(robot.joints)
    if est is None:
        return []
    return [
        ParamField("Gamma1", n, "1/s", "estimator gain on q-hat - q in dq-hat", expand(est.Gamma1, n)),
        ParamField("Gamma2", n, "1/s^2", "estimator gain on q-hat - q in dqd-hat", expand(est.Gamma2, n)),
        ParamField("Gamma3", n, "1/s^3", "estimator gain on q-hat - q in the disturbance estimate",
                   expand(est.Gamma3, n)),
    ]


def nominal_rigid(fields: dict[str, ca.SX]) -> RigidParams:
    return RigidParams(
        mass=fields["mass"], com=fields["com"], inertia=fields["inertia"], viscous=fields["viscous"],
        coulomb=fields["coulomb"], armature=fields["armature"], gravity=fields["gravity"],
    )


def nominal_actuators(robot: Robot, fields: dict[str, ca.SX]) -> list[actuators.Values]:
    """The nominal actuator constants of every joint, as entries of the parameter symbols."""
    return actuators.per_joint(robot, fields, "nominal")
