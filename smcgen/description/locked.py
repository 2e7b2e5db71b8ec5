"""Locked joints: URDF joints fixed at a given position before anything else is read.

A robot file's ``locked`` mapping (URDF joint name -> position, rad or m) turns each named joint
into a fixed joint whose placement includes the joint's motion at that position, as Pinocchio's
``buildReducedModel`` does: ``T = T_origin · T_motion(q_locked)``, the rotation about (or the
translation along) the unit axis. The child link is then merged into its parent body like that of
any fixed joint (:func:`smcgen.description.tree.merge_fixed`), so the locked joint leaves ``q``,
and its settings (actuator, limits, gains) are neither needed nor accepted.

``<mimic>`` joints: a joint that mimics a locked joint is locked with it, at
``multiplier · q + offset`` (unless it is locked itself); a mimic joint whose leader moves is
modelled as an independent joint (as Pinocchio's ``buildModelFromUrdf`` reads it by default) and
the load warns, naming both joints and the way out (lock them).
"""

from __future__ import annotations

import dataclasses
import difflib
from collections.abc import Mapping

import numpy as np

from ..errors import DescriptionError
from .checks import fmt_number
from .tree import matrix_rpy, rpy_matrix
from .urdfxml import Joint, Urdf, where

LOCKABLE = ("revolute", "continuous", "prismatic")


def key(name: str) -> str:
    """The robot-file key of a locked joint: locked.elbow, locked['a.b']."""
    from .load import child_path  # load imports urdf, which imports this module

    return child_path("locked", name)


def _unit(joint: Joint) -> str:
    return "m" if joint.type == "prismatic" else "rad"


def _motion(joint: Joint, position: float, file: str) -> np.ndarray:
    """The joint's motion (4,4) at a position: rotation about, or translation along, the unit axis."""
    axis = np.asarray(joint.axis, dtype=float)
    norm = float(np.linalg.norm(axis))
    if norm == 0.0:
        raise DescriptionError(file, where("joint", joint.name, joint.line), "<axis> xyz is zero")
    axis = axis / norm
    t = np.eye(4)
    if joint.type == "prismatic":
        t[:3, 3] = position * axis
        return t
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    t[:3, :3] = np.eye(3) + np.sin(position) * k + (1.0 - np.cos(position)) * (k @ k)
    return t


def _fixed(joint: Joint, position: float, file: str) -> Joint:
    """The joint as a fixed joint placed where the moving one sits at the position."""
    origin = np.eye(4)
    origin[:3, :3] = rpy_matrix(np.asarray(joint.rpy, dtype=float))
    origin[:3, 3] = joint.xyz
    t = origin @ _motion(joint, position, file)
    xyz = tuple(float(x) for x in t[:3, 3])
    return dataclasses.replace(joint, type="fixed", xyz=xyz, rpy=matrix_rpy(t[:3, :3]), limit=None, mimic=None)


def _check(joint: Joint | None, name: str, position: float, model: Urdf, robot_file: str, how: str = "") -> None:
    """One locked entry against the URDF: a moving joint of one coordinate, within its range."""
    if joint is None:
        close = difflib.get_close_matches(name, [j.name for j in model.joints], n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise DescriptionError(robot_file, key(name), f"the URDF {model.file} has no joint {name!r}{hint}")
    if joint.type == "fixed":
        raise DescriptionError(robot_file, key(name), "is a fixed joint in the URDF; only moving joints can be locked")
    if joint.type not in LOCKABLE:
        raise DescriptionError(
            robot_file, key(name),
            f"is a {joint.type} joint in the URDF; only joints of one coordinate ({', '.join(LOCKABLE)}) can be locked",
        )
    lim = joint.limit
    if joint.type != "continuous" and lim is not None and lim.lower < lim.upper:
        if not lim.lower <= position <= lim.upper:
            unit = _unit(joint)
            raise DescriptionError(
                robot_file, key(name),
                f"{how}position {fmt_number(position)} {unit} is outside the joint's URDF range "
                f"[{fmt_number(lim.lower)}, {fmt_number(lim.upper)}] {unit}",
            )


def positions(model: Urdf, locked: Mapping[str, float], robot_file: str) -> dict[str, float]:
    """URDF joint name -> locked position: the given ones, and mimic joints of locked joints.

    Raises DescriptionError (robot_file, ``locked.<name>``) for an unknown joint, a fixed,
    floating or planar one, or a position outside the joint's URDF range (also for a mimic
    joint locked with its leader, naming both).
    """
    by_name = {j.name: j for j in model.joints}
    out: dict[str, float] = {}
    for name, position in locked.items():
        _check(by_name.get(name), name, float(position), model, robot_file)
        out[name] = float(position)
    grown = True
    while grown:  # mimic chains: a follower of a follower is locked too
        grown = False
        for joint in model.joints:
            m = joint.mimic
            if joint.name in out or m is None or m.joint not in out or joint.type not in LOCKABLE:
                continue
            position = m.multiplier * out[m.joint] + m.offset
            how = f"it mimics joint {m.joint!r}, locked: its "
            try:
                _check(joint, joint.name, position, model, robot_file, how)
            except DescriptionError as err:
                raise DescriptionError(
                    robot_file, key(_root(m.joint, locked, by_name)), f"joint {joint.name!r}: {err.reason}; lock it in "
                    "'locked' too, at a position within its range",
                ) from None
            out[joint.name] = position
            grown = True
    return out


def _root(name: str, locked: Mapping[str, float], by_name: dict[str, Joint]) -> str:
    """The joint of ``locked`` a mimic chain starts from."""
    seen = set()
    while name not in locked and name not in seen:
        seen.add(name)
        name = by_name[name].mimic.joint  # type: ignore[union-attr]
    return name


def lock(model: Urdf, locked: Mapping[str, float], robot_file: str) -> tuple[Urdf, dict[str, float], tuple[str, ...]]:
    """The URDF with its locked joints fixed; the positions used; warnings about mimic joints.

    Warnings are one line each: "joint 'b' (line n): mimics joint 'a' in the URDF; ...".
    """
    at = positions(model, locked, robot_file)
    joints = tuple(_fixed(j, at[j.name], model.file) if j.name in at else j for j in model.joints)
    moving = {j.name for j in joints if j.type != "fixed"}
    notes = tuple(
        f"{where('joint', j.name, j.line)}: mimics joint {j.mimic.joint!r} in the URDF; modelled as an independent "
        "joint (as Pinocchio reads it by default); give both in 'locked' to fix them"
        for j in joints
        if j.mimic is not None and j.name in moving
    )
    return dataclasses.replace(model, joints=joints), at, notes
