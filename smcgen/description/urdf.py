"""URDF robots: the tree and bodies from a URDF file, the rest from the robot file.

The URDF is read by :mod:`smcgen.description.urdfxml` (its dynamics only); this module turns it
into the native format's data (a list of joint mappings), which then goes through the same
validation as a hand-written robot file, except for the bodies: those follow URDF semantics
(:mod:`smcgen.description.inertial`). Conventions are URDF's: joint origin ``xyz``/``rpy`` in the
parent link frame, the child link frame equal to the joint frame, the axis in the joint frame
(default ``1 0 0``), the inertial origin (with ``rpy``) in the link frame, ``limit``
lower/upper/velocity/effort, ``dynamics`` damping/friction as viscous/Coulomb friction.

Moving joints are ordered depth first from the root link, children in file order (as
Pinocchio orders them); fixed joints are merged into their parent body on load.

Names: a joint's C name is its URDF name where that is a C identifier, else derived by
:func:`c_name`; two moving joints with one C name are an error naming both.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DescriptionError
from . import inertial, linkoverride, locked, urdfneeds
from .checks import BASE, C_KEYWORDS, fmt_number
from .schema import Body, Inertia, JointOverride, Robot, UrdfRobot
from .source import Source
from .tree import inertia_matrix, matrix_rpy, rpy_matrix
from .urdfxml import Joint, Link, Urdf, read_urdf, where

SUPPORTED = ("revolute", "continuous", "prismatic", "fixed")
MAX_NAME = 48  # the length limit of a native identifier
# A URDF name is quoted in comments of the generated C: these would end or break them.
UNSAFE_NAME = re.compile(r"\*/|[\x00-\x1f\x7f]")


def c_name(name: str) -> str:
    """The C identifier of a URDF name.

    Every character other than an ASCII letter, digit or ``_`` becomes ``_``; a leading digit gets
    a ``_`` in front; the result is cut to 48 characters; a C keyword or ``base`` gets a ``_``
    appended. So a usable identifier is unchanged; ``joint_8.0`` -> ``joint_8_0``, ``3dof`` ->
    ``_3dof``, ``int`` -> ``int_``.
    """
    out = re.sub(r"[^A-Za-z0-9_]", "_", name)
    if not out or out[0].isdigit():
        out = "_" + out
    out = out[:MAX_NAME]
    return out + "_" if out in C_KEYWORDS or out == BASE else out


@dataclass(frozen=True)
class Expanded:
    """A URDF robot as native robot-file data, and what is checked after its validation.

    joints: the URDF joint of each entry of ``data["joints"]``; urdf_names: C name -> URDF name
    of the moving joints; links: per moving joint's C name,
    the links that make its body (its child link first, then those fixed to it); scale: the
    largest principal moment of the robot's links (inertial.NEGLIGIBLE refers to it); notes:
    warnings of the expansion ("joint 'x' (line n): reason"), issued with those of the bodies.
    """

    data: dict[str, Any]
    urdf: str
    joints: tuple[Joint, ...]
    urdf_names: dict[str, str]
    links: dict[str, tuple[Link, ...]]
    scale: float
    notes: tuple[str, ...] = ()


def _depth_first(model: Urdf) -> list[Joint]:
    """Joints depth first from the root link, children in file order; one root, no loops."""
    file = model.file
    children: dict[str, list[Joint]] = {}
    child_of: dict[str, Joint] = {}
    for joint in model.joints:
        key = where("joint", joint.name, joint.line)
        for role, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in model.links:
                raise DescriptionError(file, key, f"{role} link {link!r} is not defined")
        if joint.child in child_of:
            raise DescriptionError(
                file, key, f"link {joint.child!r} is already the child of joint {child_of[joint.child].name!r}"
            )
        child_of[joint.child] = joint
        children.setdefault(joint.parent, []).append(joint)
    roots = [name for name in model.links if name not in child_of]
    if not model.links:
        raise DescriptionError(file, "", "the URDF has no <link>")
    if len(roots) != 1:
        raise DescriptionError(file, "", f"expected one root link, found {len(roots)} ({', '.join(roots)})")
    order: list[Joint] = []
    stack = list(reversed(children.get(roots[0], [])))
    while stack:
        joint = stack.pop()
        order.append(joint)
        stack.extend(reversed(children.get(joint.child, [])))
    if len(order) != len(model.joints):
        raise DescriptionError(file, "", "the joints do not form a tree (a loop is not reachable from the root)")
    return order


def _c_names(order: list[Joint], file: str) -> dict[str, str]:
    """URDF joint name -> C name. Moving joints' C names must differ; fixed joints' (never
    emitted, merged away) are made unique silently."""
    out: dict[str, str] = {}
    owner: dict[str, Joint] = {}
    for joint in order:
        if joint.type == "fixed":
            continue
        if UNSAFE_NAME.search(joint.name):
            raise DescriptionError(
                file, where("joint", joint.name, joint.line),
                "the name holds '*/' or a control character, which cannot be quoted in a C comment; rename the joint",
            )
        name = c_name(joint.name)
        if name in owner:
            first = owner[name]
            raise DescriptionError(
                file, where("joint", joint.name, joint.line),
                f"its C name {name!r} is also that of joint {first.name!r} (line {first.line}); rename one of them "
                "(C names: characters other than letters, digits and _ become _)",
            )
        owner[name] = joint
        out[joint.name] = name
    taken = set(owner)
    for joint in order:
        if joint.type == "fixed":
            base, name, k = c_name(joint.name)[: MAX_NAME - 6], c_name(joint.name), 0
            while name in taken:
                k += 1
                name = f"{base}_{k}"
            taken.add(name)
            out[joint.name] = name
    return out


def _body(link: Link) -> Body | None:
    """The native body of a link: com and inertia rotated out of the inertial frame.

    Built without Body's checks (those of a hand-written file): URDF bodies are checked by
    :mod:`smcgen.description.inertial`.
    """
    if link.inertial is None:
        return None
    i = link.inertial
    tensor = i.tensor
    if any(i.rpy):  # inertia given in a rotated frame: the native format wants link axes
        rot = rpy_matrix(np.asarray(i.rpy))
        tensor = rot @ tensor @ rot.T
    return Body.model_construct(
        mass=i.mass, com=i.xyz,
        inertia=Inertia.model_construct(
            ixx=float(tensor[0, 0]), iyy=float(tensor[1, 1]), izz=float(tensor[2, 2]),
            ixy=float(tensor[0, 1]), ixz=float(tensor[0, 2]), iyz=float(tensor[1, 2]),
        ),
    )


ZERO_BODY = Body.model_construct(
    mass=0.0, com=(0.0, 0.0, 0.0), inertia=Inertia.model_construct(ixx=0.0, iyy=0.0, izz=0.0, ixy=0.0, ixz=0.0, iyz=0.0)
)


def _friction(joint: Joint, own: JointOverride | None) -> dict[str, Any]:
    if own is not None and own.friction is not None:
        return own.friction.model_dump(exclude_unset=True)
    return {"viscous": joint.damping, "coulomb": joint.friction}


def _bodies(order: list[Joint], model: Urdf, names: dict[str, str]) -> dict[str, tuple[Link, ...]]:
    """Per moving joint's C name, the links that make its body: the child, then the links fixed to it.

    Links fixed to the base (the root and those fixed to it) never move and are left out.
    """
    anchor: dict[str, str | None] = {}
    out: dict[str, list[Link]] = {}
    for joint in order:
        above = anchor.get(joint.parent)
        if joint.type == "fixed":
            anchor[joint.child] = above
            if above is not None:
                out[above].append(model.links[joint.child])
        else:
            anchor[joint.child] = names[joint.name]
            out[names[joint.name]] = [model.links[joint.child]]
    return {name: tuple(links) for name, links in out.items()}


def _check_masses(links: dict[str, tuple[Link, ...]], file: str) -> None:
    for link in (link for group in links.values() for link in group):
        if link.inertial is not None and link.inertial.mass < 0:
            raise DescriptionError(
                file, where("link", link.name, link.line),
                f"mass {fmt_number(link.inertial.mass)} kg is negative",
            )


def _resolve(spec: UrdfRobot, robot_file: str) -> Path:
    path = Path(spec.urdf)
    return path if path.is_absolute() else Path(robot_file).parent / path


def expand(spec: UrdfRobot, robot_file: str) -> Expanded:
    """The native robot data (as a robot file would hold it) of a UrdfRobot, with its URDF facts.

    Raises DescriptionError naming the URDF file and element, or the robot file and key.
    """
    model = linkoverride.apply(read_urdf(_resolve(spec, robot_file)), spec.links, robot_file)
    file = model.file
    by_name = {j.name: j for j in model.joints}
    model, at, notes = locked.lock(model, spec.locked, robot_file)
    for name in spec.joints:
        if name not in by_name:
            raise DescriptionError(robot_file, urdfneeds.key(name, ""), f"the URDF {file} has no joint {name!r}")
        if by_name[name].type == "fixed":
            raise DescriptionError(robot_file, urdfneeds.key(name, ""), "is a fixed joint in the URDF; it takes no settings")
        if name in at:
            how = "" if name in spec.locked else f" (it mimics joint {by_name[name].mimic.joint!r}, locked)"  # type: ignore[union-attr]
            raise DescriptionError(
                robot_file, urdfneeds.key(name, ""), f"is locked{how}; a locked joint takes no settings"
            )
    order = _depth_first(model)
    if all(j.type == "fixed" for j in order):
        if at:
            raise DescriptionError(robot_file, "locked", "locks every moving joint of the URDF; at least one must move")
        raise DescriptionError(file, "", "the URDF has no moving joint (revolute, continuous or prismatic)")
    names = _c_names(order, file)
    links = _bodies(order, model, names)
    _check_masses(links, file)
    parent_joint = {j.child: names[j.name] for j in model.joints}
    needs = urdfneeds.Needs(model_only=spec.controller is None)
    joints = []
    for joint in order:
        if joint.type not in SUPPORTED:
            raise DescriptionError(
                file, where("joint", joint.name, joint.line),
                f"type {joint.type!r} is not supported (a fixed base with revolute, continuous, "
                "prismatic and fixed joints)",
            )
        entry: dict[str, Any] = {
            "name": names[joint.name], "type": joint.type, "parent": parent_joint.get(joint.parent, BASE),
            "xyz": list(joint.xyz), "rpy": list(joint.rpy),
        }
        body = _body(model.links[joint.child])
        if joint.type == "fixed":
            if body is not None:
                entry["body"] = body
        else:
            own = spec.joints.get(joint.name)
            entry["body"] = body if body is not None else ZERO_BODY
            entry["axis"] = list(joint.axis)
            entry["limits"] = urdfneeds.limits(joint, spec.default_limits, own.limits if own else None, needs)
            entry["actuator"] = urdfneeds.actuator(joint, spec, own, needs)
            entry["friction"] = _friction(joint, own)
            if own is not None and own.armature is not None:
                entry["armature"] = own.armature
        joints.append(entry)
    needs.raise_missing(robot_file)
    # exclude_unset: the native checks treat an explicitly given key differently from a default.
    data = spec.model_dump(
        by_alias=True, exclude_unset=True, exclude={"urdf", "default_actuator", "default_limits", "joints", "locked", "links"}
    )
    data["joints"] = joints
    tensors = [link.inertial.tensor for group in links.values() for link in group if link.inertial is not None]
    moving = {names[j.name]: j.name for j in order if j.type != "fixed"}
    return Expanded(data, file, tuple(order), moving, links, inertial.robot_scale(tensors), notes + needs.warnings())


def finish(robot: Robot, expanded: Expanded) -> Robot:
    """The validated, merged robot with its Source; its bodies checked with URDF semantics.

    Raises DescriptionError for a body (after merging) with a clearly negative principal moment.
    """
    file, scale = expanded.urdf, expanded.scale
    for joint in robot.joints:
        tensor = inertia_matrix(joint.body.inertia)
        reason = inertial.negative_moment(tensor, scale)
        if reason is not None:
            group = expanded.links[joint.name]
            culprit = next((link for link in group if _negative(link, scale)), group[0])
            if len(group) > 1:
                others = ", ".join(repr(link.name) for link in group if link is not culprit)
                reason = (
                    f"{_negative(culprit, scale) or reason}; merged with {others} into the body of joint "
                    f"{expanded.urdf_names[joint.name]!r} it leaves a principal moment of "
                    f"{fmt_number(inertial.principal(tensor)[0])} kg m^2"
                )
            raise DescriptionError(file, where("link", culprit.name, culprit.line), reason)
    warnings = list(expanded.notes)
    for joint in robot.joints:
        group = expanded.links[joint.name]
        for link in (link for link in group if link.inertial is not None):
            problems = inertial.unphysical(link.inertial.mass, link.inertial.tensor, scale)
            if link.inertial.no_tensor:
                problems.insert(0, "<inertial> without <inertia>: a zero tensor assumed (a point mass, as urdfdom reads it)")
            negative = _negative(link, scale)
            if negative is not None:  # merged into a body that is fine
                problems.append(f"{negative}, but the body it is fixed to (link {group[0].name!r}) is not")
            if problems:
                warnings.append(f"{where('link', link.name, link.line)}: {'; '.join(problems)}; used as given")
    names = tuple((j.name, expanded.urdf_names[j.name]) for j in robot.joints)
    # the child link, then the links fixed to it that carry mass (a massless one adds nothing)
    bodies = tuple((j.name, tuple(link.name for i, link in enumerate(expanded.links[j.name])
                                  if i == 0 or (link.inertial is not None
                                                and (link.inertial.mass > 0 or np.any(link.inertial.tensor)))))
                   for j in robot.joints)
    return robot.with_source(Source(file, names, tuple(warnings), bodies))


def _negative(link: Link, scale: float) -> str | None:
    return None if link.inertial is None else inertial.negative_moment(link.inertial.tensor, scale)


__all__ = ["Expanded", "c_name", "expand", "finish", "matrix_rpy"]
