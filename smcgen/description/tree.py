"""Fixed joints merged away: a validated robot becomes a tree of moving joints only.

A fixed joint's body is rigidly attached to the nearest moving ancestor, so it is folded into
that body (mass, centre of mass and inertia combined with rotation and the parallel-axis
theorem), and the joints below it get their placement composed through it. Bodies fixed to the
base do not move and are dropped. Everything downstream then sees moving joints only, each
with an explicit parent, in the order of q.
"""

from __future__ import annotations

import numpy as np

from .checks import BASE
from .schema import Body, Inertia, Joint, Robot


def rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll) (3,3)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_rpy(rot: np.ndarray) -> tuple[float, float, float]:
    """Inverse of rpy_matrix; at pitch = ±90° the roll is set to 0 (only the sum is defined)."""
    pitch = float(np.arctan2(-rot[2, 0], np.hypot(rot[0, 0], rot[1, 0])))
    if np.hypot(rot[0, 0], rot[1, 0]) < 1e-12:
        return 0.0, pitch, float(np.arctan2(-rot[0, 1], rot[1, 1]))
    return float(np.arctan2(rot[2, 1], rot[2, 2])), pitch, float(np.arctan2(rot[1, 0], rot[0, 0]))


def pose(joint: Joint) -> np.ndarray:
    """Homogeneous placement (4,4) of a joint frame in its parent frame at q = 0."""
    t = np.eye(4)
    t[:3, :3] = rpy_matrix(np.asarray(joint.rpy, dtype=float))
    t[:3, 3] = joint.xyz
    return t


def inertia_matrix(i: Inertia) -> np.ndarray:
    return np.array([[i.ixx, i.ixy, i.ixz], [i.ixy, i.iyy, i.iyz], [i.ixz, i.iyz, i.izz]])


def merge_bodies(parts: list[tuple[np.ndarray, Body]]) -> Body:
    """One body from parts (placement (4,4) in the result's frame, body); about the joint com.

    I = Σ_i R_i I_i R_iᵀ + m_i (|d_i|² 1 - d_i d_iᵀ), d_i the part's com from the joint com.
    Massless parts (URDF frames, inertia-only links) are allowed: with no mass at all the com is
    the frame origin (it multiplies a zero mass everywhere). The result is built without Body's
    checks: it is derived from checked parts, and URDF parts follow URDF rules (inertial.py).
    """
    if len(parts) == 1 and np.array_equal(parts[0][0], np.eye(4)):
        return parts[0][1]  # unchanged, bit for bit
    masses = np.array([b.mass for _, b in parts])
    coms = np.array([t[:3, :3] @ np.asarray(b.com) + t[:3, 3] for t, b in parts])
    mass = float(masses.sum())
    com = masses @ coms / mass if mass > 0 else np.zeros(3)
    inertia = np.zeros((3, 3))
    for (t, b), m, c in zip(parts, masses, coms):
        d = c - com
        inertia += t[:3, :3] @ inertia_matrix(b.inertia) @ t[:3, :3].T + m * (d @ d * np.eye(3) - np.outer(d, d))
    i = Inertia.model_construct(
        ixx=float(inertia[0, 0]), iyy=float(inertia[1, 1]), izz=float(inertia[2, 2]),
        ixy=float(inertia[0, 1]), ixz=float(inertia[0, 2]), iyz=float(inertia[1, 2]),
    )
    return Body.model_construct(mass=mass, com=tuple(float(x) for x in com), inertia=i)


def merge_fixed(robot: Robot) -> Robot:
    """The same robot with fixed joints merged into their moving ancestors' bodies.

    The result's joints are the moving joints in file order, each with an explicit parent.
    """
    # name -> (moving joint whose body frame it is attached to, or BASE; placement (4,4) in it)
    anchor: dict[str, tuple[str, np.ndarray]] = {}
    parts: dict[str, list[tuple[np.ndarray, Body]]] = {}
    placed: dict[str, tuple[str, np.ndarray]] = {}
    previous = BASE
    for joint in robot.joints:
        parent = joint.parent if joint.parent is not None else previous
        previous = joint.name
        above, frame = anchor[parent] if parent != BASE else (BASE, np.eye(4))
        here = frame @ pose(joint)
        if joint.type == "fixed":
            anchor[joint.name] = (above, here)
            if above != BASE and joint.body is not None:
                parts[above].append((here, joint.body))
        else:
            anchor[joint.name] = (joint.name, np.eye(4))
            parts[joint.name] = [(np.eye(4), joint.body)]
            placed[joint.name] = (above, here if not np.array_equal(frame, np.eye(4)) else None)
    joints = []
    for joint in robot.joints:
        if joint.type == "fixed":
            continue
        above, here = placed[joint.name]
        update: dict[str, object] = {"parent": above, "body": merge_bodies(parts[joint.name])}
        if here is not None:  # composed through a fixed joint
            update["xyz"] = tuple(float(x) for x in here[:3, 3])
            update["rpy"] = matrix_rpy(here[:3, :3])
        joints.append(joint.model_copy(update=update))
    return robot.model_copy(update={"joints": joints})
