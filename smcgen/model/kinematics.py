"""The robot's fixed structure and its parameters, as the CasADi models read them (docs/equations.md §1).

Kinematic structure (joint types, axes, placements) is fixed at generation time; the inertial
and friction parameters are arguments, so the same code builds the robot's true model
(numbers, constant-folded by SX) and the controller's nominal model or the plant's run-time
parameters (symbols).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..description import Robot
from ..description.tree import merge_fixed, pose


@dataclass(frozen=True)
class Kinematics:
    """Fixed structure of a chain or tree; all arrays in the parent joint frame."""

    parent: tuple[int, ...]  # -1 for the base
    revolute: tuple[bool, ...]
    axis: np.ndarray  # (n, 3) unit vectors
    origin: np.ndarray  # (n, 4, 4) homogeneous placement of joint k in its parent frame
    coulomb_eps: np.ndarray  # (n,)
    # (n,) angle added to q_k in a revolute joint's rotation, Rot(a, q + offset): set only by
    # frames.choose_frames (chosen body frames); None (the URDF's frames) everywhere else.
    offset: np.ndarray | None = None

    @property
    def n(self) -> int:
        return len(self.parent)


@dataclass(frozen=True)
class RigidParams:
    """Inertial and friction parameters; each entry is a float array or an SX column.

    mass (n,), com (3n,) body by body, inertia (6n,) per body (ixx, ixy, ixz, iyy, iyz, izz),
    viscous (n,), coulomb (n,), armature (n,), gravity (3,).
    """

    mass: object
    com: object
    inertia: object
    viscous: object
    coulomb: object
    armature: object
    gravity: object


def kinematics_of(robot: Robot) -> Kinematics:
    """Structure of a robot whose fixed joints are merged (see merge_fixed): parents by index."""
    robot = merge_fixed(robot)
    n = len(robot.joints)
    index = {j.name: k for k, j in enumerate(robot.joints)}
    origin = np.zeros((n, 4, 4))
    for k, j in enumerate(robot.joints):
        origin[k] = pose(j)
    return Kinematics(
        parent=tuple(index.get(j.parent, -1) for j in robot.joints),
        revolute=tuple(j.type in ("revolute", "continuous") for j in robot.joints),
        axis=np.array([j.axis for j in robot.joints], dtype=float),
        origin=origin,
        coulomb_eps=np.array([j.friction.coulomb_eps for j in robot.joints], dtype=float),
    )


def true_params(robot: Robot) -> RigidParams:
    """The robot's own parameter values, from its description (fixed joints merged)."""
    js = merge_fixed(robot).joints

    def inertia6(j) -> list[float]:
        i = j.body.inertia
        return [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz]

    return RigidParams(
        mass=np.array([j.body.mass for j in js]),
        com=np.array([c for j in js for c in j.body.com]),
        inertia=np.array([c for j in js for c in inertia6(j)]),
        viscous=np.array([j.friction.viscous for j in js]),
        coulomb=np.array([j.friction.coulomb for j in js]),
        armature=np.array([j.armature for j in js]),
        gravity=np.array(robot.gravity, dtype=float),
    )


def friction(kin: Kinematics, par: RigidParams, qd: ca.SX) -> ca.SX:
    """F_v = f_v qd + f_c tanh(qd / eps), smooth so that its derivative exists."""
    return ca.vertcat(
        *[
            par.viscous[k] * qd[k]
            # Times 1/eps, not divided by eps: a constant product instead of a division
            # (and no division in the derivative either).
            + par.coulomb[k] * ca.tanh(qd[k] * (1.0 / float(kin.coulomb_eps[k])))
            for k in range(kin.n)
        ]
    )


def time_derivative(expr: ca.SX, state: ca.SX, state_dot: ca.SX) -> ca.SX:
    """d/dt expr along state_dot (a directional derivative, same shape as expr)."""
    return ca.reshape(ca.jtimes(ca.vec(expr), state, state_dot), expr.shape)
