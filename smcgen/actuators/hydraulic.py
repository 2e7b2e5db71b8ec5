"""Hydraulic joints: a valve-controlled cylinder on a lever, from first principles (docs/equations.md §2.2).

Per joint the torque equation of the third-order form (§2.4) is

    tau_dot + B tau + E qd = J k_o i

with B, E and the gain following from the cylinder geometry and the fluid and valve constants
(derived here from the chain, not from the chapter's printed (0.5.6), whose B and E are wrong,
docs/equations.md §5):

    length  l(q)   = sqrt(l_a^2 + l_b^2 - 2 l_a l_b cos(theta)),  theta = q + theta0
    lever   J_p(q) = dl/dq = l_a l_b sin(theta) / l(q)
    valve   Q_s = K_v K_i i sqrt(P_s - sgn(i) P),   K_v = C_d pi d_1 / sqrt(rho)
    oil     Q_s = A_2 J_p qd + k_f P + V_t/(4 beta0) P_dot
    torque  tau = J_p A_2 P

Differentiating tau and eliminating P_dot with the continuity equation:

    tau_dot = Jdot_p A_2 P + J_p A_2 P_dot
            = (Jdot_p / J_p) tau + (4 beta0 / V_t) J_p A_2 (Q_s - A_2 J_p qd - k_f P)

so B = 4 beta0 k_f / V_t - Jdot_p / J_p, E = 4 beta0 A_2^2 J_p^2 / V_t,
k_o = 4 beta0 K_v A_2 K_i / V_t and J = J_p sqrt(P_s - sgn(i) tau / (A_2 J_p)).

The plant integrates the physical chain in (q, qd, P) (orifice law with its clamp, continuity
equation, |P| <= P_s), not this torque form, so a closed-loop test checks the derivation too.
The command is the valve input i [V]. Everything symbolic is CasADi SX, usable with numbers
(the true model) or with symbols (the run-time parameters of the plant and of the controller).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import casadi as ca
import numpy as np
from pydantic import Field

from ..description.messages import KeyedValueError, fmt_number
from ..description.types import Frozen, NonNegative, Positive, Range, Real, UnitInterval
from .base import ActuatorKind, Command, Parameter, State, Values, joint_range

# Where the estimated load pressure reaches the supply pressure the valve passes no flow in
# that direction and the inverse gain would divide by zero: the root's argument is floored at
# this fraction of P_s, so the command stays finite (and is then saturated by the step).
VALVE_FLOOR = 1e-3
# Identification uses the pressure equation only where |P| < RELIEF_MARGIN P_s (no relief flow).
RELIEF_MARGIN = 0.95


class ValveSupply(Frozen):
    """The fluid and valve constants of a valve-controlled hydraulic actuator (docs/equations.md §2.2),
    the same for a cylinder on a lever and for a rotary motor (§8, hydraulic_rotary.py)."""

    supply_pressure: Positive = Field(description="supply pressure P_s [Pa]")
    density: Positive = Field(description="oil density rho [kg/m^3]")
    bulk_modulus: Positive = Field(description="oil bulk modulus beta0 [Pa]")
    discharge_coefficient: UnitInterval = Field(description="orifice discharge coefficient C_d, in (0, 1]")
    spool_diameter: Positive = Field(description="valve spool diameter d_1 [m]")
    valve_gain: Positive = Field(description="spool displacement per volt K_i [m/V]")
    leakage: NonNegative = Field(description="leakage coefficient k_f [m^3/(s Pa)]")
    oil_volume: Positive = Field(description="total oil volume V_t [m^3]")


class HydraulicActuator(ValveSupply):
    """Valve-controlled cylinder on a lever, from first principles (docs/equations.md §2.2).

    The cylinder joins two points at distances l_a, l_b from the joint axis; theta = q + theta0
    is the angle between them, so its length is sqrt(l_a^2 + l_b^2 - 2 l_a l_b cos theta).
    The shared fluid and valve constants repeat per joint (YAML anchors and merge keys share
    them in a file).
    """

    type: Literal["hydraulic"] = Field(description="actuator kind (relative degree 3)")
    piston_area: Positive = Field(description="piston area A_2 [m^2]")
    l_a: Positive = Field(description="joint axis to the first cylinder attachment [m]")
    l_b: Positive = Field(description="joint axis to the second cylinder attachment [m]")
    theta0: Real = Field(description="mounting offset: theta = q + theta0 [rad]")
    input: Range = Field(description="valve input range [V]")


# --------------------------------------------------------------------------- geometry


@dataclass(frozen=True)
class Cylinder:
    """Fixed cylinder geometry of one joint [m, m, rad]; a generation-time constant."""

    l_a: float
    l_b: float
    theta0: float
    # The law's guards (law_cylinder_of; 0 = none, as in the plant): sin theta is taken no smaller
    # than sin_floor and l^2 no smaller than length_sq_floor, both below their smallest values
    # over the declared joint range, so inside it they never act.
    sin_floor: float = 0.0
    length_sq_floor: float = 0.0

    def sin_cos(self, q: ca.SX) -> tuple[ca.SX, ca.SX]:
        """(sin theta, cos theta) by the angle-addition formulas, theta = q + theta0.

        Written from sin q, cos q, which the rigid-body model of a revolute joint already
        computes: after common-subexpression elimination the generated C evaluates no extra
        trigonometric function for the cylinder.
        """
        s0, c0 = math.sin(self.theta0), math.cos(self.theta0)
        sq, cq = ca.sin(q), ca.cos(q)
        sn = sq * c0 + cq * s0
        return (ca.fmax(sn, self.sin_floor) if self.sin_floor > 0.0 else sn), cq * c0 - sq * s0

    def length_sq(self, q: ca.SX) -> ca.SX:
        """l(q)^2 = l_a^2 + l_b^2 - 2 l_a l_b cos(q + theta0) [m^2]."""
        sq = self.l_a**2 + self.l_b**2 - 2 * self.l_a * self.l_b * self.sin_cos(q)[1]
        return ca.fmax(sq, self.length_sq_floor) if self.length_sq_floor > 0.0 else sq

    def length(self, q: ca.SX) -> ca.SX:
        """l(q) = sqrt(l_a^2 + l_b^2 - 2 l_a l_b cos(q + theta0)) [m]."""
        return ca.sqrt(self.length_sq(q))

    def moment(self, q: ca.SX) -> ca.SX:
        """l_a l_b sin(theta) = J_p l [m^2]: twice the area of the attachment triangle."""
        return self.l_a * self.l_b * self.sin_cos(q)[0]

    def lever_arm(self, q: ca.SX) -> ca.SX:
        """J_p(q) = dl/dq = l_a l_b sin(theta) / l(q) [m/rad] (0.5.1 with the offset)."""
        return self.moment(q) / self.length(q)

    def lever_arm_sq(self, q: ca.SX) -> ca.SX:
        """J_p^2 = (l_a l_b sin theta)^2 / l^2 [m^2/rad^2], without the square root."""
        return self.moment(q) ** 2 / self.length_sq(q)

    def lever_arm_ratio(self, q: ca.SX) -> ca.SX:
        """(dJ_p/dq) / J_p = cot(theta) - l_a l_b sin(theta) / l^2 [1/rad]; Jdot_p/J_p = ratio qd.

        From dJ_p/dq = (l_a l_b cos theta - J_p^2) / l and J_p l = l_a l_b sin theta; written
        without the square root, so that B does not wait for it in the generated code.
        """
        sn, cs = self.sin_cos(q)
        return cs / sn - self.moment(q) / self.length_sq(q)

    def lever_arm_slope(self, q: ca.SX) -> ca.SX:
        """dJ_p/dq = (l_a l_b cos(theta) - J_p^2) / l [m/rad^2]; Jdot_p = slope * qd."""
        jp, ln = self.lever_arm(q), self.length(q)
        return (self.l_a * self.l_b * self.sin_cos(q)[1] - jp**2) / ln

    def max_lever_arm(self, lower: float, upper: float) -> float:
        """max J_p over q in [lower, upper] (theta inside (0, pi), checked on load).

        J_p^2 = l_a^2 l_b^2 (1 - c^2) / (l_a^2 + l_b^2 - 2 l_a l_b c), c = cos(theta), peaks at
        c = min(l_a, l_b) / max(l_a, l_b), where J_p = min(l_a, l_b) (lever perpendicular to the
        cylinder); it rises before and falls after, so otherwise the peak is at an end.
        """
        peak = math.acos(min(self.l_a, self.l_b) / max(self.l_a, self.l_b)) - self.theta0
        if lower <= peak <= upper:
            return min(self.l_a, self.l_b)
        ends = [float(ca.evalf(self.lever_arm(ca.DM(q)))) for q in (lower, upper)]
        return max(ends)


def cylinder_of(joint: Any) -> Cylinder:
    """The cylinder geometry of a hydraulic joint (fixed at generation, like the joint axes)."""
    act = joint.actuator
    return Cylinder(float(act.l_a), float(act.l_b), float(act.theta0))


def law_cylinder_of(joint: Any) -> Cylinder:
    """The geometry the law computes with: cylinder_of(joint) with two guards (docs/hydraulic.md,
    "Guards of the lever geometry").

    Over the declared range theta = q + theta0 stays inside (0, pi) (check_cylinder), so
    sin theta >= s_min > 0 and l^2 >= (l_a - l_b)^2 + 2 l_a l_b (1 - c_max) > 0 (c_max the
    largest cos theta there). The law divides by sin theta (cot theta in B), by l^2 and l and by
    J_p; a measured angle past the range (a sensor fault, an overtravel) would bring theta
    towards 0 or pi, where J_p vanishes and then changes sign, which reverses the command. The
    guards floor sin theta at s_min / 2 and l^2 at (l_a - l_b)^2 + l_a l_b (1 - c_max), half of
    each range minimum's margin: inside the declared range they never act, past it the lever arm
    stays positive. They also make the law's finiteness provable whatever the computed sin q,
    cos q (docs/verification.md).
    """
    cyl = cylinder_of(joint)
    lo, hi = joint_range(joint)
    t_lo, t_hi = lo + cyl.theta0, hi + cyl.theta0
    k = np.ceil(t_lo / (2 * np.pi))
    cos_max = 1.0 if 2 * np.pi * k <= t_hi else max(math.cos(t_lo), math.cos(t_hi))
    # sin is concave on (0, pi): its minimum over [t_lo, t_hi] is at an end.
    sin_min = min(math.sin(t_lo), math.sin(t_hi))
    if not (sin_min > 0.0 and cos_max < 1.0):
        raise KeyedValueError("actuator.theta0", f"theta = q + theta0 spans [{fmt_number(t_lo)}, {fmt_number(t_hi)}] rad, "
                              "which leaves (0, pi): the lever arm J_p = l_a l_b sin(theta) / length vanishes")
    return Cylinder(cyl.l_a, cyl.l_b, cyl.theta0, sin_floor=0.5 * sin_min,
                    length_sq_floor=(cyl.l_a - cyl.l_b) ** 2 + cyl.l_a * cyl.l_b * (1.0 - cos_max))


def lever_arm_values(cyl: Cylinder, q: np.ndarray) -> np.ndarray:
    """J_p at many angles: q (N,) -> (N,), numerically (Cylinder.lever_arm, one CasADi map call)."""
    sym = ca.SX.sym("q")
    fn = ca.Function("J_p", [sym], [cyl.lever_arm(sym)]).map(len(q))
    return np.asarray(fn(np.asarray(q, dtype=float).reshape(1, -1))).reshape(-1)


# --------------------------------------------------------------------------- the lumped constants


@dataclass(frozen=True)
class HydraulicConstants:
    """The lumped constants of one hydraulic joint, named as the controller's run-time parameters.

    k_o = 4 beta0 K_v A_2 K_i / V_t [m^2 Pa^0.5/(V s)], B_leak = 4 beta0 k_f / V_t [1/s],
    E0 = 4 beta0 A_2^2 / V_t [N/m] (E = E0 J_p^2), supply P_s [Pa], piston area A_2 [m^2].
    """

    k_o: Any
    B_leak: Any
    E0: Any
    P_s: Any
    A_2: Any


def orifice_coefficient(p: Any) -> Any:
    """K_v = C_d pi d_1 / sqrt(rho): flow per spool opening and root pressure [m^2/(s Pa^0.5)].

    p: the physical parameters by the schema's names (floats, or SX run-time parameters).
    """
    return p.discharge_coefficient * math.pi * p.spool_diameter / ca.sqrt(p.density)


def oil_constants(p: Any, area: Any) -> dict[str, Any]:
    """k_o, B_leak, E0 of a valve feeding a swept volume `area` per unit of motion (a piston area
    A_2 [m^2], or a motor displacement D [m^3/rad]), from the physical parameters p by name."""
    stiffness = 4.0 * p.bulk_modulus / p.oil_volume  # Pa per m^3 of oil compressed
    return {"k_o": stiffness * orifice_coefficient(p) * area * p.valve_gain, "B_leak": stiffness * p.leakage,
            "E0": stiffness * area**2}


def hydraulic_constants(p: Any) -> HydraulicConstants:
    """The true lumped constants from the physical parameters p (floats, by the schema's names)."""
    return HydraulicConstants(**oil_constants(p, p.piston_area), P_s=float(p.supply_pressure),
                              A_2=float(p.piston_area))


# --------------------------------------------------------------------------- the torque form (law)


def hydraulic_b(cyl: Cylinder, c: Any, q: ca.SX, qd: ca.SX) -> ca.SX:
    """B(q, qd) = 4 beta0 k_f / V_t - Jdot_p / J_p [1/s] (corrected (0.5.6)); c: the lumped constants."""
    return c.B_leak - cyl.lever_arm_ratio(q) * qd


def hydraulic_e(cyl: Cylinder, c: Any, q: ca.SX) -> ca.SX:
    """E(q) = 4 beta0 A_2^2 J_p^2 / V_t [N m/rad] (corrected (0.5.6))."""
    return c.E0 * cyl.lever_arm_sq(q)


def valve_factor(cyl: Cylinder, c: Any, q: ca.SX, tau: ca.SX, sign: ca.SX) -> ca.SX:
    """J(q, tau, sgn i) = J_p sqrt(P_s - sgn(i) tau / (A_2 J_p)) [m Pa^0.5].

    The root's argument is the pressure drop across the open orifice; it is floored at
    VALVE_FLOOR P_s so that an inverse stays finite where the estimated load pressure reaches
    the supply (see VALVE_FLOOR).
    """
    jp = cyl.lever_arm(q)
    # tau / (A_2 J_p) is the load pressure; dividing before applying the sign keeps the
    # division off the path from the law's right-hand side (which sets the sign) to i.
    return jp * valve_root(c.P_s, tau / (c.A_2 * jp), sign)


def valve_root(supply: Any, load_pressure: Any, sign: Any) -> Any:
    """sqrt(P_s - sgn(i) P) [Pa^0.5], the argument floored at VALVE_FLOOR P_s (see valve_factor)."""
    return ca.sqrt(ca.fmax(supply - sign * load_pressure, VALVE_FLOOR * supply))


def torque_rate(cyl: Cylinder, c: Any, q: ca.SX, qd: ca.SX, tau: ca.SX, i: ca.SX) -> ca.SX:
    """The torque form (0.5.6) the law is derived from: tau_dot = J(q, tau, sgn i) k_o i - B tau - E qd."""
    return (
        valve_factor(cyl, c, q, tau, ca.sign(i)) * c.k_o * i
        - hydraulic_b(cyl, c, q, qd) * tau
        - hydraulic_e(cyl, c, q) * qd
    )


# --------------------------------------------------------------------------- the physical chain (plant)


def pressure_rate(cyl: Cylinder, p: Any, q: ca.SX, qd: ca.SX, pressure: ca.SX, i: ca.SX) -> ca.SX:
    """Physical chain: P_dot from the orifice law and the continuity equation [Pa/s].

    Q_s = K_v K_i i sqrt(max(P_s - sgn(i) P, 0)): where the supply cannot push oil in the
    commanded direction the orifice passes none (docs/equations.md §2.2). The |P| <= P_s bound is
    applied by :func:`relieved`. p: floats or SX under the schema's names.
    """
    return oil_pressure_rate(p, p.piston_area * cyl.lever_arm(q) * qd, pressure, i)


def oil_pressure_rate(p: Any, swept: Any, pressure: ca.SX, i: ca.SX) -> ca.SX:
    """P_dot = 4 beta0 / V_t (Q_s - swept - k_f P) [Pa/s]: the orifice flow Q_s of
    :func:`pressure_rate` less the swept flow (A_2 J_p qd for a cylinder, D qd for a motor)."""
    drop = ca.fmax(p.supply_pressure - ca.sign(i) * pressure, 0.0)
    flow = orifice_coefficient(p) * p.valve_gain * i * ca.sqrt(drop)
    return 4.0 * p.bulk_modulus / p.oil_volume * (flow - swept - p.leakage * pressure)


def relieved(p_dot: ca.SX, p: ca.SX, supply: Any) -> ca.SX:
    """P_dot with |P| <= P_s kept: at the bound the pressure cannot rise further (a relief valve)."""
    return ca.if_else(p >= supply, ca.fmin(p_dot, 0), ca.if_else(p <= -supply, ca.fmax(p_dot, 0), p_dot))


# --------------------------------------------------------------------------- validation


def check_cylinder(joint: Any) -> None:
    """A hydraulic joint's cylinder geometry over its whole range (docs/equations.md §2.2).

    theta = q + theta0 spans [lower + theta0, upper + theta0]. The cylinder length must stay
    real and non-zero, and the lever arm J_p = l_a l_b sin(theta) / length must keep one sign
    and never vanish: the law divides by J_p (B = ... - Jdot_p / J_p) and by the gain J k_o,
    and sgn(i) = sgn(RHS) needs J k_o > 0, hence theta strictly inside (0, pi).
    """
    act = joint.actuator
    if joint.type != "revolute":
        raise KeyedValueError(
            "actuator.type",
            f"a hydraulic actuator drives a revolute joint through its lever (l_a, l_b, theta0); "
            f"{joint.type} hydraulic joints are not supported",
        )
    if joint.limits is None or joint.limits.position is None:
        return  # the whole-robot check reports the missing range
    lo, hi = joint.limits.position
    t_lo, t_hi = lo + act.theta0, hi + act.theta0
    # Largest cos(theta) over the range: 1 if a multiple of 2 pi lies in it, else an end's.
    k = np.ceil(t_lo / (2 * np.pi))
    cos_max = 1.0 if 2 * np.pi * k <= t_hi else max(np.cos(t_lo), np.cos(t_hi))
    length_sq = act.l_a**2 + act.l_b**2 - 2 * act.l_a * act.l_b * cos_max
    if length_sq <= (1e-9 * (act.l_a + act.l_b)) ** 2:
        what = "imaginary" if length_sq < 0 else "zero"
        raise KeyedValueError(
            "actuator.l_b",
            f"the cylinder length sqrt(l_a^2 + l_b^2 - 2 l_a l_b cos(q + theta0)) becomes {what} inside the "
            f"joint range [{fmt_number(lo)}, {fmt_number(hi)}] (l_a = {fmt_number(act.l_a)} m, "
            f"l_b = {fmt_number(act.l_b)} m, theta0 = {fmt_number(act.theta0)} rad)",
        )
    if not (0.0 < t_lo and t_hi < np.pi):
        bad = 0.0 if t_lo <= 0.0 else np.pi
        where = (
            f"theta = q + theta0 reaches {'0' if bad == 0.0 else 'pi'} at q = {fmt_number(bad - act.theta0)}"
            if t_lo <= bad <= t_hi
            else f"theta = q + theta0 spans [{fmt_number(t_lo)}, {fmt_number(t_hi)}] rad"
        )
        raise KeyedValueError(
            "actuator.theta0",
            f"the lever arm J_p = l_a l_b sin(q + theta0) / length must stay positive over the joint range "
            f"[{fmt_number(lo)}, {fmt_number(hi)}], but {where}; choose theta0 so that q + theta0 stays "
            "inside (0, pi)",
        )


FORMAT_DOC = """\
**`type: hydraulic`** — a servo-valve driven cylinder acting on a lever, modelled from its
physical parameters (§2.2), relative degree 3. The cylinder joins two attachment points at
distances `l_a`, `l_b` from the joint axis; `θ = q + θ0` is the angle between them, so the
cylinder length is `ℓ = sqrt(l_a² + l_b² − 2 l_a l_b cos θ)` and the lever arm
`J_p = dℓ/dq = l_a l_b sin θ / ℓ`. smcgen derives `J_p(q)`, `B(q, q̇) = 4β0 k_f/V_t − J̇_p/J_p`,
`E(q) = 4β0 A_2² J_p²/V_t`, `k_o = 4β0 K_v A_2 K_i/V_t` (`K_v = C_d π d_1/sqrt(ρ)`) and the valve
nonlinearity `J = J_p sqrt(P_s − sgn(i) τ/(A_2 J_p))` symbolically (see
[hydraulic.md](hydraulic.md)). The command is the valve input in V.

| key | type | unit | default | meaning |
|---|---|---|---|---|
| `supply_pressure` | number > 0 | Pa | required | `P_s` |
| `density` | number > 0 | kg/m³ | required | oil density `ρ` |
| `bulk_modulus` | number > 0 | Pa | required | oil bulk modulus `β0` |
| `discharge_coefficient` | number in (0, 1] | | required | orifice discharge coefficient `C_d` |
| `spool_diameter` | number > 0 | m | required | `d_1` |
| `valve_gain` | number > 0 | m/V | required | spool opening per volt `K_i` |
| `leakage` | number ≥ 0 | m³/(s Pa) | required | leakage coefficient `k_f` |
| `oil_volume` | number > 0 | m³ | required | total oil volume `V_t` |
| `piston_area` | number > 0 | m² | required | `A_2` |
| `l_a`, `l_b` | number > 0 | m | required | joint axis to the two cylinder attachments |
| `theta0` | number | rad | required | mounting offset, `θ = q + θ0` |
| `input` | mapping of numbers `min`, `max` | V | required | valve input range, min < max; the command is saturated to it |

The fluid and valve constants (`supply_pressure`, `density`, `bulk_modulus`,
`discharge_coefficient`, `spool_diameter`, often `valve_gain` and `leakage`) are usually shared by
all joints; they are written per joint, and a YAML anchor with a merge key shares them without
repetition (as in [`examples/hydraulic_arm.yaml`](../examples/hydraulic_arm.yaml)):

```yaml
    actuator: &valve {type: hydraulic, supply_pressure: 175.0e+5, density: 870.0, ...}
  ...
    actuator: {<<: *valve, piston_area: 5.0e-4, l_a: 0.30, l_b: 0.07}
```

Checks beyond the types, each a one-line error:

- **Revolute joints only.** The cylinder acts through a lever; a hydraulic actuator on a
  prismatic joint is rejected (not supported yet).

- **Cylinder length.** `ℓ` must stay real and non-zero over the joint range (with positive `l_a`,
  `l_b` it vanishes only when `l_a = l_b` and `θ` reaches a multiple of 2π).
- **Lever arm.** `θ = q + θ0` must stay strictly inside `(0, π)` over the whole joint range
  `limits.position`: there `J_p > 0`; at `θ = 0` or `π` the lever arm vanishes (no gain, `B`
  singular), beyond it changes sign.
- **Supply pressure against the load** (checked when the model is built, `smcgen.load` and
  `smcgen build`, since it needs the rigid-body model). The torque range of a hydraulic joint is
  `|τ| ≤ J_p(q) A_2 P_s` (the pressure cannot exceed the supply). It must cover the gravity torque
  `|G_j(q)|` over the joint range (a grid of up to 41 points per joint, 20 000 configurations at
  most); a supply pressure too low to hold the robot is reported with the configuration and the
  pressure it would need.
"""

# Physical parameters other than the geometry, in schema order: the plant's run-time parameters.
PHYSICAL = (
    ("supply_pressure", "Pa"), ("density", "kg/m^3"), ("bulk_modulus", "Pa"), ("discharge_coefficient", "-"),
    ("spool_diameter", "m"), ("valve_gain", "m/V"), ("leakage", "m^3/(s Pa)"), ("oil_volume", "m^3"),
    ("piston_area", "m^2"),
)


class PressureIdentification:
    """Identification of a valve-driven hydraulic kind with the load pressure P logged (§7, §8):

        P_dot = (4 beta0/V_t) (K_v K_i i sqrt(P_s - sgn(i) P) - A (tau/P)/A qd - k_f P)

    is linear in theta = 4 beta0/V_t (K_v K_i, A, k_f), A the piston area (cylinder) or the
    displacement D (rotary motor). A kind using it gives ident_arm (torque per pressure, J_p A
    or D) and ident_area (A or D).
    """

    ident_theta = ("valve_flow", "stiffness", "leak_rate")
    ident_physical_names = ("valve_gain", "bulk_modulus", "leakage")

    def ident_arm(self, joint: Any, q: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def ident_area(self, joint: Any) -> float:
        raise NotImplementedError

    def ident_torque(self, joint: Any, q: np.ndarray, a: np.ndarray | None, u: np.ndarray) -> np.ndarray | None:
        return None if a is None else self.ident_arm(joint, q) * a

    def ident_state(self, joint: Any, q: np.ndarray, tau: np.ndarray) -> np.ndarray:
        arm = np.broadcast_to(self.ident_arm(joint, q), np.shape(q))
        return tau / (arm.reshape(arm.shape + (1,) * (np.ndim(tau) - 1)))

    def ident_rows(self, joint: Any, q: np.ndarray, qd: np.ndarray, a: np.ndarray, u: np.ndarray) -> np.ndarray:
        drop = np.sqrt(np.maximum(joint.actuator.supply_pressure - np.sign(u) * a, 0.0))
        velocity = np.broadcast_to(self.ident_arm(joint, q), np.shape(q)) / self.ident_area(joint) * qd
        return np.column_stack([u * drop, -velocity, -a])

    def ident_valid(self, joint: Any, a: np.ndarray) -> np.ndarray:
        """Away from the relief bound |P| = P_s (there the relief valve's flow is not in the equation)."""
        return np.abs(a) < RELIEF_MARGIN * joint.actuator.supply_pressure

    def ident_prior(self, joint: Any) -> np.ndarray:
        act = joint.actuator
        stiffness = 4.0 * act.bulk_modulus / act.oil_volume
        return np.array([stiffness * orifice_coefficient(act) * act.valve_gain, stiffness * self.ident_area(joint),
                         stiffness * act.leakage], dtype=float)

    def ident_physical(self, joint: Any, theta: np.ndarray) -> dict[str, float]:
        """beta0 = theta_A V_t/(4 A); K_i = theta_v A/(theta_A K_v); k_f = theta_f A/theta_A."""
        act, area = joint.actuator, self.ident_area(joint)
        kv = float(orifice_coefficient(act))
        return {"valve_gain": float(theta[0] * area / (theta[1] * kv)),
                "bulk_modulus": float(theta[1] * act.oil_volume / (4.0 * area)),
                "leakage": float(theta[2] * area / theta[1])}


class Hydraulic(PressureIdentification, ActuatorKind):
    """The hydraulic kind: state P (the load pressure), command i [V], geometry compiled in."""

    name = "hydraulic"
    schema = HydraulicActuator
    relative_degree = 3
    command = Command("valve input", "input", "V", "V")
    # P is in Pa (1e6 .. 1e7 in service): its absolute tolerance is larger than q's.
    state = State("P", "Pa", 1e8)
    # The physical constants are run-time (perturbable per run); the geometry is compiled in.
    physical = tuple(Parameter(key, unit, f"hydraulic {key.replace('_', ' ')}") for key, unit in PHYSICAL)
    nominal = (
        Parameter("k_o", "m^2 Pa^0.5/(V s)", "nominal valve gain k_o = 4 beta0 K_v A_2 K_i / V_t", scale="k_o"),
        Parameter("B_leak", "1/s", "nominal leakage term 4 beta0 k_f / V_t of B", scale="leakage"),
        Parameter("E0", "N/m", "nominal E / J_p^2 = 4 beta0 A_2^2 / V_t", scale="E"),
        Parameter("P_s", "Pa", "nominal supply pressure", scale="supply_pressure"),
        Parameter("A_2", "m^2", "nominal piston area (turns torque into pressure)", scale="piston_area"),
    )
    scales = {
        "E": "factor on the hydraulic E0 = 4 beta0 A_2^2/V_t of E(q) = E0 J_p^2",
        "k_o": "factor on the hydraulic valve gain k_o",
        "leakage": "factor on the hydraulic leakage term 4 beta0 k_f/V_t of B",
        "supply_pressure": "factor on the hydraulic supply pressure",
        "piston_area": "factor on the piston area used to turn torque into pressure (hydraulic)",
    }
    uncertain = {"supply_pressure": "the hydraulic supply pressure", "bulk_modulus": "the hydraulic oil bulk modulus",
                 "leakage": "the hydraulic leakage coefficient", "valve_gain": "the hydraulic valve gain K_i"}
    options = {"gain": "a valve gain option"}
    gain_scale = "k_o"
    state_dependent_gain = True
    checks_load = True
    plant_doc = (
        "Hydraulic (docs/equations.md §2.2), state (q, qd, P): M qdd = J_p A_2 P - C qd - G - Fv,\n"
        " * P_dot = 4 beta0 / V_t (K_v K_i u sqrt(max(P_s - sgn(u) P, 0)) - A_2 J_p qd - k_f P), |P| <= P_s."
    )
    rest_doc = ", the cylinder torque balancing gravity (J_p A_2 P = G(q0))"
    format_doc = FORMAT_DOC

    def check_joint(self, joint: Any) -> None:
        check_cylinder(joint)

    def torque_bound(self, joint: Any) -> float:
        """max J_p A_2 P_s over the joint's range: the load pressure is bounded by the supply."""
        act = joint.actuator
        return cylinder_of(joint).max_lever_arm(*joint_range(joint)) * act.piston_area * act.supply_pressure

    def load_problem(self, joint: Any, q: np.ndarray, gravity: np.ndarray, grid: np.ndarray) -> tuple[str, str] | None:
        """Torque range |tau| <= J_p(q) A_2 P_s (the pressure is bounded by the supply) against |G_j(q)|."""
        act = joint.actuator
        g = np.abs(gravity)
        cap = lever_arm_values(cylinder_of(joint), q) * act.piston_area * act.supply_pressure
        short = np.flatnonzero(g >= cap)
        if not short.size:
            return None
        w = short[np.argmax(g[short] / cap[short])]  # where the supply falls shortest
        need = g[w] / (cap[w] / act.supply_pressure)
        return "supply_pressure", (
            f"too low to hold the robot against gravity: at q = [{', '.join(f'{v:.4g}' for v in grid[w])}] "
            f"the gravity torque {g[w]:.4g} N m needs {need:.4g} Pa but the actuator's torque "
            f"range is J_p A_2 P_s = {cap[w]:.4g} N m (P_s = {act.supply_pressure:.4g} Pa)"
        )

    def nominal_values(self, joint: Any, physical: Values) -> dict[str, Any]:
        c = hydraulic_constants(physical)
        return {p.name: getattr(c, p.name) for p in self.nominal}

    def torque(self, joint: Any, q: Any, a: Any, u: Any, p: Values) -> Any:
        return cylinder_of(joint).lever_arm(q) * p.piston_area * a

    def state_rate(self, joint: Any, q: Any, qd: Any, a: Any, u: Any, p: Values) -> Any:
        return relieved(pressure_rate(cylinder_of(joint), p, q, qd, a, u), a, p.supply_pressure)

    def rest_state(self, joint: Any, q0: Any, torque: Any, p: Values) -> Any:
        """The pressure whose torque J_p A_2 P balances `torque`."""
        return torque / (cylinder_of(joint).lever_arm(q0) * p.piston_area)

    def b_e(self, joint: Any, nom: Values, q: Any, qd: Any) -> tuple[Any, Any]:
        cyl = law_cylinder_of(joint)
        return hydraulic_b(cyl, nom, q, qd), hydraulic_e(cyl, nom, q)

    def input_gain(self, joint: Any, nom: Values, q: Any, tau: Any, sign: Any) -> Any:
        """J(q, tau, sgn i) k_o."""
        return valve_factor(law_cylinder_of(joint), nom, q, tau, sign) * nom.k_o

    def constant_input_gain(self, joint: Any, nom: Values) -> Any:
        """J_o k_o, J_o = max J_p sqrt(P_s) over the joint range (§3.1)."""
        lo, hi = joint_range(joint)
        return cylinder_of(joint).max_lever_arm(lo, hi) * ca.sqrt(nom.P_s) * nom.k_o

    def lever_arm(self, joint: Any, q: np.ndarray) -> np.ndarray | None:
        return lever_arm_values(cylinder_of(joint), q)

    def ident_arm(self, joint: Any, q: np.ndarray) -> np.ndarray:
        """J_p(q) A_2 (N,): torque per pressure."""
        return lever_arm_values(cylinder_of(joint), q) * joint.actuator.piston_area

    def ident_area(self, joint: Any) -> float:
        return float(joint.actuator.piston_area)


KIND = Hydraulic()
