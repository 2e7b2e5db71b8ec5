"""Third-order actuators: pneumatic (identified, equations.md §2.1) and hydraulic (§2.2).

Both give, per joint j, the torque equation

    tau_dot_j + B_j tau_j + E_j qd_j = g_j i_j,      g_j = J_j k_o,j  (k_o = 1 for pneumatic)

which is all the third-order form (§2.4) needs: diagonal B, E and the input gain g. For the
pneumatic model they are constants; for the hydraulic one they follow from the cylinder
geometry and the fluid and valve constants (derived below from the chain, not from the
chapter's printed (0.5.6), whose B and E are wrong, equations.md §5):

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

Everything here is CasADi SX, usable with numbers (the true model) or with symbols (the
controller's nominal model, whose values are run-time parameters).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..description import Robot
from ..description.schema import HydraulicActuator

# Where the estimated load pressure reaches the supply pressure the valve passes no flow in
# that direction and the inverse gain would divide by zero: the root's argument is floored at
# this fraction of P_s, so the command stays finite (and is then saturated by the step).
VALVE_FLOOR = 1e-3


@dataclass(frozen=True)
class Cylinder:
    """Fixed cylinder geometry of one joint [m, m, rad]; a generation-time constant."""

    l_a: float
    l_b: float
    theta0: float

    def sin_cos(self, q: ca.SX) -> tuple[ca.SX, ca.SX]:
        """(sin theta, cos theta) by the angle-addition formulas, theta = q + theta0.

        Written from sin q, cos q, which the rigid-body model of a revolute joint already
        computes: after common-subexpression elimination the generated C evaluates no extra
        trigonometric function for the cylinder.
        """
        s0, c0 = math.sin(self.theta0), math.cos(self.theta0)
        sq, cq = ca.sin(q), ca.cos(q)
        return sq * c0 + cq * s0, cq * c0 - sq * s0

    def length_sq(self, q: ca.SX) -> ca.SX:
        """l(q)^2 = l_a^2 + l_b^2 - 2 l_a l_b cos(q + theta0) [m^2]."""
        return self.l_a**2 + self.l_b**2 - 2 * self.l_a * self.l_b * self.sin_cos(q)[1]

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


def cylinder_of(act: HydraulicActuator) -> Cylinder:
    return Cylinder(float(act.l_a), float(act.l_b), float(act.theta0))


@dataclass(frozen=True)
class HydraulicConstants:
    """The lumped constants of one hydraulic joint (floats, or SX for the nominal model).

    b_leak = 4 beta0 k_f / V_t [1/s], e0 = 4 beta0 A_2^2 / V_t [N/m] (E = e0 J_p^2),
    k_o = 4 beta0 K_v A_2 K_i / V_t [m^2 Pa^0.5/(V s)], supply P_s [Pa], area A_2 [m^2].
    """

    b_leak: object
    e0: object
    k_o: object
    supply: object
    area: object


def orifice_coefficient(act: HydraulicActuator) -> float:
    """K_v = C_d pi d_1 / sqrt(rho): flow per spool opening and root pressure [m^2/(s Pa^0.5)].

    act may hold floats (a robot file's actuator) or SX (plant parameters) under the same names.
    """
    return act.discharge_coefficient * math.pi * act.spool_diameter / ca.sqrt(act.density)


def hydraulic_constants(act: HydraulicActuator) -> HydraulicConstants:
    """The true lumped constants of a hydraulic actuator, from its physical parameters."""
    stiffness = 4.0 * act.bulk_modulus / act.oil_volume  # Pa per m^3 of oil compressed
    return HydraulicConstants(
        b_leak=stiffness * act.leakage,
        e0=stiffness * act.piston_area**2,
        k_o=stiffness * orifice_coefficient(act) * act.piston_area * act.valve_gain,
        supply=float(act.supply_pressure),
        area=float(act.piston_area),
    )


def hydraulic_b(cyl: Cylinder, c: HydraulicConstants, q: ca.SX, qd: ca.SX) -> ca.SX:
    """B(q, qd) = 4 beta0 k_f / V_t - Jdot_p / J_p [1/s] (corrected (0.5.6))."""
    return c.b_leak - cyl.lever_arm_ratio(q) * qd


def hydraulic_e(cyl: Cylinder, c: HydraulicConstants, q: ca.SX) -> ca.SX:
    """E(q) = 4 beta0 A_2^2 J_p^2 / V_t [N m/rad] (corrected (0.5.6))."""
    return c.e0 * cyl.lever_arm_sq(q)


def valve_factor(cyl: Cylinder, c: HydraulicConstants, q: ca.SX, tau: ca.SX, sign: ca.SX) -> ca.SX:
    """J(q, tau, sgn i) = J_p sqrt(P_s - sgn(i) tau / (A_2 J_p)) [m Pa^0.5].

    The root's argument is the pressure drop across the open orifice; it is floored at
    VALVE_FLOOR P_s so that an inverse stays finite where the estimated load pressure reaches
    the supply (see VALVE_FLOOR).
    """
    jp = cyl.lever_arm(q)
    # tau / (A_2 J_p) is the load pressure; dividing before applying the sign keeps the
    # division off the path from the law's right-hand side (which sets the sign) to i.
    drop = c.supply - sign * (tau / (c.area * jp))
    return jp * ca.sqrt(ca.fmax(drop, VALVE_FLOOR * c.supply))


def hydraulic_torque_rate(
    cyl: Cylinder, c: HydraulicConstants, q: ca.SX, qd: ca.SX, tau: ca.SX, i: ca.SX
) -> ca.SX:
    """The torque form (0.5.6): tau_dot = J(q, tau, sgn i) k_o i - B tau - E qd."""
    return (
        valve_factor(cyl, c, q, tau, ca.sign(i)) * c.k_o * i
        - hydraulic_b(cyl, c, q, qd) * tau
        - hydraulic_e(cyl, c, q) * qd
    )


def pressure_rate(cyl: Cylinder, act: HydraulicActuator, q: ca.SX, qd: ca.SX, p: ca.SX, i: ca.SX) -> ca.SX:
    """Physical chain: P_dot from the orifice law and the continuity equation [Pa/s].

    Q_s = K_v K_i i sqrt(max(P_s - sgn(i) P, 0)): where the supply cannot push oil in the
    commanded direction the orifice passes none (equations.md §2.2). The |P| <= P_s bound is
    applied by :func:`relieved`. act: floats or SX under the schema's names.
    """
    drop = ca.fmax(act.supply_pressure - ca.sign(i) * p, 0.0)
    flow = orifice_coefficient(act) * act.valve_gain * i * ca.sqrt(drop)
    return 4.0 * act.bulk_modulus / act.oil_volume * (
        flow - act.piston_area * cyl.lever_arm(q) * qd - act.leakage * p
    )


def relieved(p_dot: ca.SX, p: ca.SX, supply: object) -> ca.SX:
    """P_dot with |P| <= P_s kept: at the bound the pressure cannot rise further (a relief valve)."""
    return ca.if_else(p >= supply, ca.fmin(p_dot, 0), ca.if_else(p <= -supply, ca.fmax(p_dot, 0), p_dot))


# Physical parameters of a hydraulic actuator other than its geometry, in schema order: the
# plant's run-time parameters (smcgen.emit.plant) and the attributes pressure_rate reads.
PHYSICAL = (
    ("supply_pressure", "Pa"), ("density", "kg/m^3"), ("bulk_modulus", "Pa"), ("discharge_coefficient", "-"),
    ("spool_diameter", "m"), ("valve_gain", "m/V"), ("leakage", "m^3/(s Pa)"), ("oil_volume", "m^3"),
    ("piston_area", "m^2"),
)


# --------------------------------------------------------------------------- per robot


@dataclass(frozen=True)
class ActuatorValues:
    """The actuator constants of every third-order joint, as floats or SX (one entry per joint).

    pneumatic[j] = (J, B, E) for pneumatic joints, hydraulic[j] = HydraulicConstants for
    hydraulic joints; None for joints of the other kind.
    """

    pneumatic: tuple[tuple[object, object, object] | None, ...]
    hydraulic: tuple[HydraulicConstants | None, ...]


def kinds(robot: Robot) -> tuple[str, ...]:
    """Actuator kind of every joint."""
    return tuple(j.actuator.type for j in robot.joints)


def joints_of(robot: Robot, kind: str) -> tuple[int, ...]:
    """Indices of the joints driven by one actuator kind."""
    return tuple(k for k, t in enumerate(kinds(robot)) if t == kind)


def cylinders(robot: Robot) -> tuple[Cylinder | None, ...]:
    """Cylinder geometry per joint (None for joints that are not hydraulic)."""
    return tuple(cylinder_of(j.actuator) if j.actuator.type == "hydraulic" else None for j in robot.joints)


def true_values(robot: Robot) -> ActuatorValues:
    """The robot's own actuator constants, from its description."""
    pn: list = []
    hy: list = []
    for j in robot.joints:
        a = j.actuator
        pn.append((float(a.J), float(a.B), float(a.E)) if a.type == "pneumatic" else None)
        hy.append(hydraulic_constants(a) if a.type == "hydraulic" else None)
    return ActuatorValues(tuple(pn), tuple(hy))


def third_order_be(robot: Robot, vals: ActuatorValues, q: ca.SX, qd: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Diagonals of B(q, qd) and E(q), (n,) each, for the third-order form (§2.4)."""
    cyl = cylinders(robot)
    b, e = [], []
    for k, kind in enumerate(kinds(robot)):
        if kind == "pneumatic":
            b.append(vals.pneumatic[k][1])
            e.append(vals.pneumatic[k][2])
        elif kind == "hydraulic":
            b.append(hydraulic_b(cyl[k], vals.hydraulic[k], q[k], qd[k]))
            e.append(hydraulic_e(cyl[k], vals.hydraulic[k], q[k]))
        else:
            raise ValueError(f"joint {k} is {kind}-driven: it has no third-order form")
    return ca.vertcat(*b), ca.vertcat(*e)


def input_gain(robot: Robot, vals: ActuatorValues, q: ca.SX, tau: ca.SX, sign: ca.SX) -> ca.SX:
    """g = J k_o per joint (n,): J (pneumatic); J(q, tau, sgn i) k_o (hydraulic)."""
    cyl = cylinders(robot)
    g = []
    for k, kind in enumerate(kinds(robot)):
        if kind == "pneumatic":
            g.append(vals.pneumatic[k][0])
        else:
            c = vals.hydraulic[k]
            g.append(valve_factor(cyl[k], c, q[k], tau[k], sign[k]) * c.k_o)
    return ca.vertcat(*g)


def constant_gain(robot: Robot, vals: ActuatorValues) -> ca.SX:
    """J_o k_o per joint (n,): J_o = max J_p sqrt(P_s) over the joint range (hydraulic, §3.1).

    Pneumatic joints keep their constant J.
    """
    cyl = cylinders(robot)
    g = []
    for k, joint in enumerate(robot.joints):
        if joint.actuator.type == "pneumatic":
            g.append(vals.pneumatic[k][0])
        else:
            lo, hi = joint_range(joint)
            c = vals.hydraulic[k]
            g.append(cyl[k].max_lever_arm(lo, hi) * ca.sqrt(c.supply) * c.k_o)
    return ca.vertcat(*g)


def lever_arm_values(cyl: Cylinder, q: np.ndarray) -> np.ndarray:
    """J_p at many angles: q (N,) -> (N,), numerically (one CasADi map call)."""
    sym = ca.SX.sym("q")
    fn = ca.Function("J_p", [sym], [cyl.lever_arm(sym)]).map(len(q))
    return np.asarray(fn(np.asarray(q, dtype=float).reshape(1, -1))).reshape(-1)


def joint_range(joint) -> tuple[float, float]:
    """A moving joint's position range; a full turn for a continuous joint (no range)."""
    position = joint.limits.position
    return (-math.pi, math.pi) if position is None else (float(position[0]), float(position[1]))


def capacity_problem(robot: Robot, gravity_of, samples: int = 41) -> tuple[str, str] | None:
    """The first hydraulic joint that cannot hold the robot against gravity, as (joint name, reason).

    "Torque range" of a hydraulic joint: |tau| <= J_p(q) A_2 P_s (the pressure is bounded by
    the supply). Where the static gravity torque |G_j(q)| needs more, the supply pressure is too
    low for the load: checked on a grid of `samples` points per joint over the joint box
    (at most 20 000 configurations, fewer points per joint for many joints).
    gravity_of(Q (N, n)) -> G (N, n) is the true model's gravity torque at N configurations.
    """
    idx = joints_of(robot, "hydraulic")
    if not idx:
        return None
    n = len(robot.joints)
    per = max(3, min(samples, int(20000 ** (1.0 / n))))
    axes = [np.linspace(*joint_range(j), per) for j in robot.joints]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, n)
    g = np.abs(np.asarray(gravity_of(grid), dtype=float).reshape(grid.shape))
    cyl = cylinders(robot)
    for k in idx:
        act = robot.joints[k].actuator
        cap = lever_arm_values(cyl[k], grid[:, k]) * act.piston_area * act.supply_pressure
        short = np.flatnonzero(g[:, k] >= cap)
        if short.size:
            w = short[np.argmax(g[short, k] / cap[short])]  # where the supply falls shortest
            q, need = grid[w], g[w, k] / (cap[w] / act.supply_pressure)
            return (
                robot.joints[k].name,
                f"too low to hold the robot against gravity: at q = [{', '.join(f'{v:.4g}' for v in q)}] "
                f"the gravity torque {g[w, k]:.4g} N m needs {need:.4g} Pa but the actuator's torque "
                f"range is J_p A_2 P_s = {cap[w]:.4g} N m (P_s = {act.supply_pressure:.4g} Pa)",
            )
    return None
