"""URDF robots: the tree and bodies from a URDF file, the rest from the robot file.

The URDF is parsed by ``urdf_parser_py`` (the ROS parser); this module only checks what the
model needs and turns it into the native format's data (a list of joint mappings), which then
goes through the same validation as a hand-written robot file. Conventions are URDF's:
joint origin ``xyz``/``rpy`` in the parent link frame, the child link frame equal to the
joint frame, the axis in the joint frame (default ``1 0 0``), the inertial origin (with
``rpy``) in the link frame, ``limit`` lower/upper/velocity/effort, ``dynamics``
damping/friction as viscous/Coulomb friction.

Moving joints are ordered depth first from the root link, children in file order (as
Pinocchio orders them); fixed joints are merged into their parent body on load.
"""

from __future__ import annotations

import io
import re
import xml.etree.ElementTree as ET
from contextlib import redirect_stderr
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DescriptionError
from .schema import JointOverride, LimitsOverride, UrdfRobot
from .tree import matrix_rpy, rpy_matrix

SUPPORTED = ("revolute", "continuous", "prismatic", "fixed")


def _parse(path: Path) -> Any:
    """The urdf_parser_py robot of a file; unreadable or malformed files name the file."""
    from urdf_parser_py.urdf import URDF  # imported here: only the URDF path needs it

    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise DescriptionError(str(path), "", f"cannot read URDF file ({err.strerror or err})") from None
    except UnicodeDecodeError as err:
        raise DescriptionError(str(path), "", f"cannot read URDF file (not UTF-8 text: {err.reason})") from None
    try:
        ET.fromstring(text.encode("utf-8"))
    except ET.ParseError as err:
        raise DescriptionError(str(path), f"line {err.position[0]}", f"malformed XML ({err})") from None
    # The parser reports unknown tags (gazebo, transmission) on stderr; they do not matter here.
    try:
        with redirect_stderr(io.StringIO()):
            return URDF.from_xml_string(text.encode("utf-8"))
    except Exception as err:  # noqa: BLE001 - the parser raises many kinds; all mean a bad file
        reason = " ".join(str(err).split()) or type(err).__name__
        raise DescriptionError(str(path), "", f"not a valid URDF ({reason})") from None


def _origin(origin: Any) -> tuple[list[float], list[float]]:
    if origin is None:
        return [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
    xyz = [float(x) for x in (origin.xyz if origin.xyz is not None else [0, 0, 0])]
    rpy = [float(x) for x in (origin.rpy if origin.rpy is not None else [0, 0, 0])]
    return xyz, rpy


def _body(link: Any, file: str, moving: bool, joint: str) -> dict[str, Any] | None:
    """The native body mapping of a link: com and inertia rotated out of the inertial frame."""
    inertial = link.inertial
    mass = float(inertial.mass) if inertial is not None and inertial.mass is not None else 0.0
    if mass <= 0.0:
        if moving:
            raise DescriptionError(
                file, f"link {link.name!r}",
                f"zero mass on a moving body (the child of joint {joint!r}); give it an <inertial> with mass > 0",
            )
        return None
    xyz, rpy = _origin(inertial.origin)
    i = inertial.inertia
    tensor = np.array([[i.ixx, i.ixy, i.ixz], [i.ixy, i.iyy, i.iyz], [i.ixz, i.iyz, i.izz]], dtype=float)
    if any(rpy):  # inertia given in a rotated frame: the native format wants body axes
        rot = rpy_matrix(np.asarray(rpy))
        tensor = rot @ tensor @ rot.T
    return {
        "mass": mass,
        "com": xyz,
        "inertia": {
            "ixx": float(tensor[0, 0]), "iyy": float(tensor[1, 1]), "izz": float(tensor[2, 2]),
            "ixy": float(tensor[0, 1]), "ixz": float(tensor[0, 2]), "iyz": float(tensor[1, 2]),
        },
    }


def _limits(joint: Any, default: LimitsOverride | None, own: LimitsOverride | None) -> dict[str, Any]:
    """URDF limits, then default_limits, then the joint's own entry, key by key."""
    out: dict[str, Any] = {}
    lim = joint.limit
    if lim is not None and joint.type != "continuous":
        if lim.lower is not None and lim.upper is not None:
            out["position"] = [float(lim.lower), float(lim.upper)]
    if lim is not None and lim.velocity:
        out["velocity"] = float(lim.velocity)
    for override in (default, own):
        if override is not None:
            out.update({k: (list(v) if isinstance(v, tuple) else v)
                        for k, v in override.model_dump(exclude_none=True, exclude_unset=True).items()})
    return out


def _actuator(joint: Any, spec: UrdfRobot, own: JointOverride | None, file: str) -> dict[str, Any]:
    """The joint's own actuator, else default_actuator, else torque within the URDF effort."""
    chosen = own.actuator if own is not None and own.actuator is not None else spec.default_actuator
    if chosen is not None:
        return chosen.model_dump(by_alias=True, exclude_unset=True)
    effort = float(joint.limit.effort) if joint.limit is not None and joint.limit.effort else 0.0
    if effort <= 0.0:
        raise DescriptionError(
            file, f"joint {joint.name!r}",
            "no effort limit for the default torque actuator; give default_actuator or joints."
            f"{joint.name}.actuator in the robot file",
        )
    return {"type": "torque", "torque": {"min": -effort, "max": effort}}


def _friction(joint: Any, own: JointOverride | None) -> dict[str, Any]:
    if own is not None and own.friction is not None:
        return own.friction.model_dump(exclude_unset=True)
    dyn = joint.dynamics
    viscous = float(dyn.damping) if dyn is not None and dyn.damping else 0.0
    coulomb = float(dyn.friction) if dyn is not None and dyn.friction else 0.0
    return {"viscous": viscous, "coulomb": coulomb}


def _depth_first(model: Any, file: str) -> list[Any]:
    """Joints depth first from the root link, children in file order; one root, no loops."""
    children: dict[str, list[Any]] = {}
    child_of: dict[str, Any] = {}
    links = {link.name for link in model.links}
    for joint in model.joints:
        for role, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in links:
                raise DescriptionError(file, f"joint {joint.name!r}", f"{role} link {link!r} is not defined")
        if joint.child in child_of:
            raise DescriptionError(
                file, f"joint {joint.name!r}",
                f"link {joint.child!r} is already the child of joint {child_of[joint.child].name!r}",
            )
        child_of[joint.child] = joint
        children.setdefault(joint.parent, []).append(joint)
    roots = [link.name for link in model.links if link.name not in child_of]
    if len(roots) != 1:
        raise DescriptionError(file, "", f"expected one root link, found {len(roots)} ({', '.join(roots)})")
    order: list[Any] = []
    stack = list(reversed(children.get(roots[0], [])))
    while stack:
        joint = stack.pop()
        order.append(joint)
        stack.extend(reversed(children.get(joint.child, [])))
    if len(order) != len(model.joints):
        raise DescriptionError(file, "", "the joints do not form a tree (a loop is not reachable from the root)")
    return order


def _fixed_aliases(order: list[Any]) -> dict[str, str]:
    """C-identifier names for fixed joints whose URDF names are not (e.g. 'a-b_fixed_joint').

    A fixed joint is merged away, so its name never reaches generated code; moving joints
    keep their names (they name signals and must be identifiers already).
    """
    taken = {j.name for j in order}
    out: dict[str, str] = {}
    for joint in order:
        if joint.type == "fixed" and not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", joint.name):
            base = re.sub(r"[^A-Za-z0-9_]", "_", joint.name)
            name = base if re.match(r"[A-Za-z_]", base) else "_" + base
            while name in taken:
                name += "_"
            taken.add(name)
            out[joint.name] = name[:48]
    return out


def expand(spec: UrdfRobot, robot_file: str) -> dict[str, Any]:
    """The native robot data (as a robot file would hold it) of a UrdfRobot.

    Raises DescriptionError naming the URDF file and element, or the robot file and key.
    """
    path = Path(spec.urdf)
    if not path.is_absolute():
        path = Path(robot_file).parent / path
    file = str(path)
    model = _parse(path)
    order = _depth_first(model, file)
    names = {j.name for j in model.joints}
    for name in spec.joints:
        if name not in names:
            raise DescriptionError(
                robot_file, f"joints.{name}", f"the URDF {file} has no joint {name!r}"
            )
    links = {link.name: link for link in model.links}
    alias = _fixed_aliases(order)
    parent_joint = {j.child: alias.get(j.name, j.name) for j in model.joints}
    joints = []
    for joint in order:
        if joint.type not in SUPPORTED:
            raise DescriptionError(
                file, f"joint {joint.name!r}",
                f"type {joint.type!r} is not supported (a fixed base with revolute, continuous, "
                "prismatic and fixed joints)",
            )
        own = spec.joints.get(joint.name)
        moving = joint.type != "fixed"
        if not moving and own is not None:
            raise DescriptionError(robot_file, f"joints.{joint.name}", "is a fixed joint in the URDF; it takes no settings")
        xyz, rpy = _origin(joint.origin)
        entry: dict[str, Any] = {
            "name": alias.get(joint.name, joint.name),
            "type": joint.type,
            "parent": parent_joint.get(joint.parent, "base"),
            "xyz": xyz,
            "rpy": rpy,
        }
        body = _body(links[joint.child], file, moving, joint.name)
        if body is not None:
            entry["body"] = body
        if moving:
            entry["axis"] = [float(a) for a in (joint.axis if joint.axis is not None else [1.0, 0.0, 0.0])]
            entry["limits"] = _limits(joint, spec.default_limits, own.limits if own else None)
            entry["actuator"] = _actuator(joint, spec, own, file)
            entry["friction"] = _friction(joint, own)
            if own is not None and own.armature is not None:
                entry["armature"] = own.armature
        joints.append(entry)
    # exclude_unset: the native checks treat an explicitly given key differently from a default.
    out = spec.model_dump(
        by_alias=True, exclude_unset=True, exclude={"urdf", "default_actuator", "default_limits", "joints"}
    )
    out["joints"] = joints
    return out


__all__ = ["expand", "matrix_rpy"]
