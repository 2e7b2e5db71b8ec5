"""The true plant in C, for closed-loop simulation: forward dynamics with its parameters as inputs.

The controller's model functions carry the robot's own parameter values as constants; the plant
here takes them as one run-time vector instead (`<robot>_plant_params` layout below), so that a
batch of simulations can perturb masses, friction or the actuator per run. Emitted always in
double precision (the plant is the truth the controller is measured against).

    x = (q, qd, tau) pneumatic (§2.1): M qdd = tau - C qd - G - Fv,  tau_dot = J u - B tau - E qd
    x = (q, qd)      torque (§2.3):    M qdd = u - C qd - G - Fv
    x = (q, qd, P)   hydraulic (§2.2): M qdd = J_p A_2 P - C qd - G - Fv, P_dot from the orifice
                     law (clamped) and the continuity equation, |P| <= P_s (smcgen.plant)

qdd is M^-1 (...) by a symbolic LDL^T factorisation of the symmetric positive definite M
(straight-line, no pivoting needed), about n^3/6 multiply-adds, which for the small n of a
robot leg or arm is cheaper than any general solve.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import casadi as ca
import numpy as np

from .. import naming
from ..control.params import ParamField, ParamLayout
from ..model.actuators import PHYSICAL, cylinders, pressure_rate, relieved
from ..model.recursive import Recursive
from ..model.rigid import RigidParams, friction, true_params
from ..model.robot import RobotModel
from .cexpr import DOUBLE, CFunction, emit_function

# Actuator kinds whose plant is emitted (others: no plant, so no batch simulation).
PLANT_ACTUATORS = ("pneumatic", "hydraulic", "torque")


@dataclass(frozen=True)
class PlantPlan:
    """What the plant files hold: sizes, layouts and the three C functions."""

    actuator: str
    nx: int
    ny: int
    state: tuple[tuple[str, str], ...]  # (name, unit) per state entry
    measured: tuple[str, ...]  # blocks of y, e.g. ("q", "qd", "qdd")
    params: ParamLayout  # the plant parameter vector; defaults = the robot file's values
    rhs: CFunction  # (x, u, p) -> xdot
    y: CFunction  # (x, u, p) -> y, the controller's measurement
    rest: CFunction  # (q0, p) -> x0, at rest at q0 (pneumatic torque balancing gravity)


def spd_solve(m: ca.SX, b: ca.SX) -> ca.SX:
    """x with m x = b for a symmetric positive definite m, by LDL^T (no square roots)."""
    n = m.shape[0]
    low = [[ca.SX(0)] * n for _ in range(n)]
    d: list[ca.SX] = []
    for j in range(n):
        d.append(m[j, j] - sum((low[j][k] * low[j][k] * d[k] for k in range(j)), ca.SX(0)))
        for i in range(j + 1, n):
            low[i][j] = (m[i, j] - sum((low[i][k] * low[j][k] * d[k] for k in range(j)), ca.SX(0))) / d[j]
    z: list[ca.SX] = []
    for i in range(n):
        z.append(b[i] - sum((low[i][k] * z[k] for k in range(i)), ca.SX(0)))
    x: list[ca.SX] = [ca.SX(0)] * n
    for i in reversed(range(n)):
        x[i] = z[i] / d[i] - sum((low[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0))
    return ca.vertcat(*x)


def _actuator(robot: RobotModel) -> str:
    kinds = {j.actuator.type for j in robot.description.joints}
    return kinds.pop() if len(kinds) == 1 else "mixed"


def plant_layout(robot: RobotModel) -> ParamLayout:
    """Plant parameters, defaults from the robot file: rigid body, friction, actuator, range."""
    n = robot.n
    par = true_params(robot.description)
    joints = robot.description.joints
    tup = lambda a: tuple(float(v) for v in np.asarray(a, dtype=float))  # noqa: E731
    fields = [
        ParamField("mass", n, "kg", "body masses", tup(par.mass)),
        ParamField("com", 3 * n, "m", "centres of mass, body by body (x, y, z)", tup(par.com)),
        ParamField("inertia", 6 * n, "kg m^2", "inertia about the centre of mass (ixx, ixy, ixz, iyy, iyz, izz)",
                   tup(par.inertia)),
        ParamField("viscous", n, "N m s/rad", "viscous friction", tup(par.viscous)),
        ParamField("coulomb", n, "N m", "Coulomb friction", tup(par.coulomb)),
        ParamField("armature", n, "kg m^2", "reflected actuator inertia", tup(par.armature)),
        ParamField("gravity", 3, "m/s^2", "gravity in the base frame", tup(par.gravity)),
    ]
    if _actuator(robot) == "pneumatic":
        for key, unit in (("J", "N m/(A s)"), ("B", "1/s"), ("E", "N m/rad")):
            fields.append(ParamField(key, n, unit, f"actuator {key}", tup([getattr(j.actuator, key) for j in joints])))
        rng, unit = [j.actuator.current for j in joints], "A"
    elif _actuator(robot) == "hydraulic":
        # The physical constants are run-time (perturbable per run); the geometry is compiled in.
        for key, unit in PHYSICAL:
            fields.append(ParamField(key, n, unit, f"hydraulic {key.replace('_', ' ')}",
                                     tup([getattr(j.actuator, key) for j in joints])))
        rng, unit = [j.actuator.input for j in joints], "V"
    else:
        rng, unit = [j.actuator.torque for j in joints], "N m"
    fields += [
        ParamField("u_min", n, unit, "actuator range: the applied command is clipped to it", tup([r.min for r in rng])),
        ParamField("u_max", n, unit, "actuator range (upper)", tup([r.max for r in rng])),
    ]
    return ParamLayout(tuple(fields))


def make_plant(robot: RobotModel, ny: int) -> PlantPlan | None:
    """The plant of a robot, or None when its actuators (or measurement) have no plant here."""
    kind = _actuator(robot)
    measured = tuple(robot.description.controller.measured)
    n = robot.n
    if kind not in PLANT_ACTUATORS or len(measured) * n != ny:
        return None
    layout = plant_layout(robot)
    p = ca.SX.sym("p", layout.size)
    f = {name: p[a : a + s] for name, (a, s) in layout.offsets().items()}
    rigid = RigidParams(mass=f["mass"], com=f["com"], inertia=f["inertia"], viscous=f["viscous"],
                        coulomb=f["coulomb"], armature=f["armature"], gravity=f["gravity"])
    pneumatic = kind == "pneumatic"
    hydraulic = kind == "hydraulic"
    nx = 2 * n if kind == "torque" else 3 * n
    x, u, q0 = ca.SX.sym("x", nx), ca.SX.sym("u", n), ca.SX.sym("q0", n)
    q, qd = x[:n], x[n : 2 * n]
    tau = x[2 * n :] if pneumatic else u
    if hydraulic:
        cyl = cylinders(robot.description)
        lever = ca.vertcat(*[cyl[k].lever_arm(q[k]) for k in range(n)])
        tau = lever * f["piston_area"] * x[2 * n :]
    kin = robot.kinematics
    rec = Recursive(kin, rigid)  # recursive, so the plant stays small for 6-12 joints too
    m = rec.mass_matrix(q)
    bias = rec.tau(q, qd, ca.SX.zeros(n)) + friction(kin, rigid, qd)  # C qd + G + Fv
    qdd = spd_solve(m, tau - bias)
    parts = [qd, qdd]
    if pneumatic:
        parts.append(f["J"] * u - f["B"] * tau - f["E"] * qd)
    if hydraulic:
        rates = []
        for k in range(n):
            act = SimpleNamespace(**{key: f[key][k] for key, _ in PHYSICAL})
            p_k = x[2 * n + k]
            rates.append(relieved(pressure_rate(cyl[k], act, q[k], qd[k], p_k, u[k]), p_k, act.supply_pressure))
        parts.append(ca.vertcat(*rates))
    xdot = ca.vertcat(*parts)
    blocks = {"q": q, "qd": qd, "qdd": qdd}
    y = ca.vertcat(*[blocks[b] for b in measured])
    rest_a = []
    if pneumatic:
        rest_a = [rec.gravity_torque(q0)]
    elif hydraulic:  # the pressure whose torque J_p A_2 P balances gravity
        lever0 = ca.vertcat(*[cyl[k].lever_arm(q0[k]) for k in range(n)])
        rest_a = [rec.gravity_torque(q0) / (lever0 * f["piston_area"])]
    rest = ca.vertcat(q0, ca.SX.zeros(n), *rest_a)

    real = "double"
    sym = lambda q_: naming.symbol(robot.name, q_)  # noqa: E731
    cse = {"cse": True}
    rhs_c = emit_function(ca.Function("rhs", [x, u, p], [xdot], cse), sym("plant_rhs"), ["x", "u", "p"], ["xdot"],
                          DOUBLE, static=False, real=real)
    y_c = emit_function(ca.Function("y", [x, u, p], [y], cse), sym("plant_y"), ["x", "u", "p"], ["y"],
                        DOUBLE, static=False, real=real)
    rest_c = emit_function(ca.Function("rest", [q0, p], [rest], cse), sym("plant_rest"), ["q0", "p"], ["x0"],
                           DOUBLE, static=False, real=real)
    units = {"q": "rad", "qd": "rad/s", "tau": "N m", "P": "Pa"}
    blocks_x = ["q", "qd"] + (["tau"] if pneumatic else ["P"] if hydraulic else [])
    state = tuple((f"{b}[{j}]", units[b]) for b in blocks_x for j in robot.joint_names)
    return PlantPlan(kind, nx, ny, state, measured, layout, rhs_c, y_c, rest_c)
