"""The robot with its actuators as one plant, defined once on the recursive model.

    x = (q, qd, a):  M(q) qdd = tau(q, a, u) - C(q, qd) qd - G(q) - Fv(qd) - f_rig(qd),   a_dot = f_a(q, qd, a, u)

with the actuator state entries of every joint whose kind has them (pneumatic: tau, docs/equations.md
§2.1; hydraulic: the load pressure P through its physical chain, §2.2; a first-principles
pneumatic cylinder: its two chamber pressures P_p, P_n, docs/pneumatic_cylinder.md) and none for
direct torque (§2.3: tau = u). The pieces per joint come from the actuator kinds (smcgen.actuators).

Every physical parameter is an input: one vector p whose layout (:attr:`Plant.layout`) is the
rigid body (mass, com, inertia, friction, armature, gravity), then the kinds' physical
parameters, then the rig friction f_rig (smcgen.rig.friction; zero by default), then the actuator range u_min, u_max (which the simulators clip the command to).
Its defaults are the robot file's values; parameter errors and uncertainty are factors on its
per-joint fields. The same CasADi functions serve the reference simulator (smcgen.sim), the
emitted C plant of the batch simulator (smcgen.emit.plant prints them) and the vector runner
of smcgen robustness.

qdd is M^-1 (...) by a symbolic LDL^T factorisation of the symmetric positive definite M
(straight-line, no pivoting needed), about n^3/6 multiply-adds, which for the small n of a
robot leg or arm is cheaper than any general solve.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .. import actuators
from ..description import Robot
from ..rig import friction as rig_friction
from .dynamics import cheapest_frames
from .kinematics import Kinematics, RigidParams, friction, true_params
from .layout import ParamField, ParamLayout
from .recursive import Recursive

# Units of the joint blocks of the state (the actuator states carry their kind's unit).
JOINT_UNITS = {"q": "rad", "qd": "rad/s"}
# What the reference simulator records at every sample, (n,) each.
SIGNALS = ("q", "qd", "qdd", "tau")


@dataclass(frozen=True)
class Plant:
    """The plant's layouts and CasADi functions (SX, so that they print as C).

    rhs: (x (nx,), u (n,), p (np,)) -> xdot (nx,), the command u held;
    y: (x, u, p) -> the controller's measurement (its measured blocks of q, qd, qdd);
    signals: (x, u, p) -> (q, qd, qdd, tau), (n,) each: what the reference simulator records;
    rest: (q0 (n,), p) -> x0 (nx,), at rest at q0 with the actuators balancing gravity.
    """

    n: int
    nx: int
    actuator: str  # the kinds by name, one or several joined by "and" (actuators.label)
    state: tuple[tuple[str, str], ...]  # (name, unit) per state entry
    measured: tuple[str, ...]  # blocks of y, e.g. ("q", "qd", "qdd")
    layout: ParamLayout  # the parameter vector p; defaults = the robot file's values
    rhs: ca.Function
    y: ca.Function
    signals: ca.Function
    rest: ca.Function
    atol_scale: np.ndarray  # (nx,) factor on the reference integrator's absolute tolerance
    command_free: bool  # qdd (hence y) depends on the state alone: every joint's torque is a state
    doc: str  # the equations, for the C header
    rest_doc: str  # what the rest state holds, appended to "at rest at q0"

    @property
    def defaults(self) -> np.ndarray:
        """p (np,) of the robot file."""
        return self.layout.default_vector()

    def params(self, values: Mapping[str, np.ndarray] | None = None,
               factors: Mapping[str, np.ndarray] | None = None) -> np.ndarray:
        """p (np,): the defaults, then absolute field values, then per-joint factors (n,) on fields."""
        p = self.layout.vector(dict(values or {}))
        return p * self.layout.per_joint_factors(factors or {}, self.n) if factors else p


def spd_solve(m: ca.SX, b: ca.SX) -> ca.SX:
    """x with m x = b for a symmetric positive definite m, by LDL^T (no square roots)."""
    low, _, d, _ = ldl_pivots(m)
    return ldl_substitute(low, d, b)


def ldl_pivots(m: ca.SX, floors: Sequence[float] | None = None,
               bounds: Sequence[Sequence[float]] | None = None) -> tuple[list[list[ca.SX]], list[ca.SX], list[ca.SX], list[ca.SX]]:
    """LDL^T of a symmetric positive definite m (n, n), no square roots: (L (n x n lists, unit lower,
    entries as used), the pivots d_j as computed (n,), the pivots divided by: max(d_j, floors[j]), or
    d_j without floors, and the L entries as computed (below the diagonal, row by row)). With bounds
    (n x n, used below the diagonal), L_ij is used clamped into [-bounds[i][j], bounds[i][j]]."""
    n = m.shape[0]
    low = [[ca.SX(0)] * n for _ in range(n)]
    raw: list[ca.SX] = []
    used: list[ca.SX] = []
    raw_low: list[ca.SX] = []
    for j in range(n):
        raw.append(m[j, j] - sum((low[j][k] * low[j][k] * used[k] for k in range(j)), ca.SX(0)))
        used.append(raw[j] if floors is None else ca.fmax(raw[j], floors[j]))
        for i in range(j + 1, n):
            entry = (m[i, j] - sum((low[i][k] * low[j][k] * used[k] for k in range(j)), ca.SX(0))) / used[j]
            raw_low.append(entry)
            low[i][j] = entry if bounds is None else ca.fmin(ca.fmax(entry, -bounds[i][j]), bounds[i][j])
    return low, raw, used, raw_low


def ldl_substitute(low: list[list[ca.SX]], d: list[ca.SX], b: ca.SX) -> ca.SX:
    """x (n,) with L diag(d) L^T x = b (n,)."""
    n = len(d)
    z: list[ca.SX] = []
    for i in range(n):
        z.append(b[i] - sum((low[i][k] * z[k] for k in range(i)), ca.SX(0)))
    x: list[ca.SX] = [ca.SX(0)] * n
    for i in reversed(range(n)):
        x[i] = z[i] / d[i] - sum((low[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0))
    return ca.vertcat(*x)


def _tup(a: object) -> tuple[float, ...]:
    return tuple(float(v) for v in np.asarray(a, dtype=float))


def plant_layout(robot: Robot) -> ParamLayout:
    """Plant parameters, defaults from the robot file: rigid body, friction, actuators, range."""
    n = len(robot.joints)
    par = true_params(robot)
    every = tuple(range(n))
    fields = [
        ParamField("mass", n, "kg", "body masses", _tup(par.mass), every),
        ParamField("com", 3 * n, "m", "centres of mass, body by body (x, y, z)", _tup(par.com), every),
        ParamField("inertia", 6 * n, "kg m^2", "inertia about the centre of mass (ixx, ixy, ixz, iyy, iyz, izz)",
                   _tup(par.inertia), every),
        ParamField("viscous", n, "N m s/rad", "viscous friction", _tup(par.viscous), every),
        ParamField("coulomb", n, "N m", "Coulomb friction", _tup(par.coulomb), every),
        ParamField("armature", n, "kg m^2", "reflected actuator inertia", _tup(par.armature), every),
        ParamField("gravity", 3, "m/s^2", "gravity in the base frame", _tup(par.gravity)),
    ]
    kinds = actuators.kinds_of(robot)
    values = [kind.physical_values(j) for kind, j in zip(kinds, robot.joints)]
    for p, idx in actuators.grouped(robot, "physical"):
        fields.append(ParamField(p.name, len(idx), p.unit, f"{p.doc}{actuators.joint_note(robot, idx)}",
                                 tuple(getattr(values[k], p.name) for k in idx), idx))
    fields += [  # the rig's friction (smcgen.rig.friction), none in the robot file's own plant
        ParamField("rig_coulomb", n, "N m", "rig friction: Coulomb level F_c (rig section)", (0.0,) * n, every),
        ParamField("rig_stribeck", n, "N m", "rig friction: break-away level F_s", (0.0,) * n, every),
        ParamField("rig_stribeck_velocity", n, "rad/s", "rig friction: Stribeck velocity v_s", (1.0,) * n, every),
    ]
    lo, hi = actuators.command_ranges(robot)
    units = list(dict.fromkeys(actuators.command_units(robot)))
    unit = units[0] if len(units) == 1 else " or ".join(units) + " (per joint)"
    fields += [
        ParamField("u_min", n, unit, "actuator range: the applied command is clipped to it", lo, every),
        ParamField("u_max", n, unit, "actuator range (upper)", hi, every),
    ]
    return ParamLayout(tuple(fields))


def build_plant(robot: Robot, kin: Kinematics) -> Plant:
    """The plant of a robot (fixed joints merged), its parameters symbolic in p.

    Its rigid-body model in the URDF's body frames or in chosen ones (model/frames.py: p, in the
    URDF's frames, re-expressed inside), whichever has fewer operations (the URDF's of equals).
    """
    return cheapest_frames(kin, lambda reframe: _build_plant(robot, kin, reframe),
                           lambda pl: (pl.rhs, pl.y, pl.signals, pl.rest))


def _build_plant(robot: Robot, kin: Kinematics, reframe: bool) -> Plant:
    n = len(robot.joints)
    # What the controller measures; for a model-only robot the full state of its relative degree.
    full = ("q", "qd", "qdd")[: actuators.relative_degree(robot)]
    measured = tuple(robot.controller.measured) if robot.controller is not None else full
    kinds = actuators.kinds_of(robot)
    stateful = [k for k, kind in enumerate(kinds) if kind.states]
    layout = plant_layout(robot)
    p = ca.SX.sym("p", layout.size)
    f = {name: p[a : a + s] for name, (a, s) in layout.offsets().items()}
    rigid = RigidParams(mass=f["mass"], com=f["com"], inertia=f["inertia"], viscous=f["viscous"],
                        coulomb=f["coulomb"], armature=f["armature"], gravity=f["gravity"])
    physical = actuators.per_joint(robot, f, "physical")
    widths = [len(kinds[k].states) for k in stateful]
    nx = 2 * n + sum(widths)
    x, u, q0 = ca.SX.sym("x", nx), ca.SX.sym("u", n), ca.SX.sym("q0", n)
    q, qd = x[:n], x[n : 2 * n]
    a: list[ca.SX | None] = [None] * n
    start = 2 * n
    for k, width in zip(stateful, widths):  # a scalar per joint, or the kind's vector of entries
        a[k] = x[start] if width == 1 else x[start : start + width]
        start += width
    joints = robot.joints
    tau = ca.vertcat(*[kinds[k].torque(joints[k], q[k], a[k], u[k], physical[k]) for k in range(n)])
    rec = Recursive(kin, rigid, reframe)  # recursive, so the plant stays small for 6-12 joints too
    m = rec.mass_matrix(q)
    bias = rec.tau(q, qd, ca.SX.zeros(n)) + friction(kin, rigid, qd)  # C qd + G + Fv
    bias += rig_friction.torque(qd, *(f[name] for name in rig_friction.FIELDS))
    qdd = spd_solve(m, tau - bias)
    rates = [kinds[k].state_rate(joints[k], q[k], qd[k], a[k], u[k], physical[k]) for k in stateful]
    xdot = ca.vertcat(qd, qdd, *rates)
    blocks = {"q": q, "qd": qd, "qdd": qdd, "tau": tau}  # tau: the actuator's torque (measured [q, tau])
    y = ca.vertcat(*[blocks[b] for b in measured])
    g0 = rec.gravity_torque(q0)
    rest_a = [kinds[k].rest_state(joints[k], q0[k], g0[k], physical[k]) for k in stateful]
    rest = ca.vertcat(q0, ca.SX.zeros(n), *rest_a)
    cse = {"cse": True}
    names = [j.name for j in joints]
    state = tuple((f"{b}[{j}]", JOINT_UNITS[b]) for b in ("q", "qd") for j in names)
    state += tuple((f"{st.name}[{names[k]}]", st.unit) for k in stateful for st in kinds[k].states)
    used = actuators.present(robot)
    return Plant(
        n=n, nx=nx, actuator=actuators.label(used), state=state, measured=measured, layout=layout,
        rhs=ca.Function("rhs", [x, u, p], [xdot], cse),
        y=ca.Function("y", [x, u, p], [y], cse),
        signals=ca.Function("signals", [x, u, p], [q, qd, qdd, tau], ["x", "u", "p"], list(SIGNALS), cse),
        rest=ca.Function("rest", [q0, p], [rest], cse),
        atol_scale=np.array([1.0] * (2 * n) + [st.atol_scale for k in stateful for st in kinds[k].states]),
        command_free=len(stateful) == n,
        doc="\n * ".join(k.plant_doc for k in used),
        rest_doc=used[0].rest_doc if len(used) == 1 else ", the actuator states balancing gravity",
    )
