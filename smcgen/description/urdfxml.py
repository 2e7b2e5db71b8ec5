"""The parts of a URDF file that the dynamics need, read into plain data.

Only ``<robot>``'s ``<link>`` (name, ``<inertial>``) and ``<joint>`` (name, type, parent, child,
``<origin>``, ``<axis>``, ``<limit>``, ``<dynamics>``, ``<mimic>``) are read, with the defaults of the URDF
specification and the requirements of urdfdom (the parser Pinocchio uses) for what is read.
Everything else (``<visual>``, ``<collision>``, ``<material>``, ``<transmission>``, ``<gazebo>``,
``<calibration>``, ``<safety_controller>``, namespaced elements, the robot's name)
is not looked at, so it cannot make a file fail. Errors name the element and its line.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from lxml import etree

from ..errors import DescriptionError

JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
# A decimal number as urdfdom reads it (no underscores, no nan/inf: those are not data).
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
# No entity expansion, no network, no DTD: a URDF is plain data.
_SAFE = {"resolve_entities": False, "no_network": True, "load_dtd": False, "huge_tree": False}


@dataclass(frozen=True)
class Inertial:
    """A link's ``<inertial>``: mass [kg], centre of mass xyz [m] and frame rpy [rad] in the link
    frame, tensor (3, 3) about the centre of mass in the inertial frame [kg m^2] (zero, and
    no_tensor set, without ``<inertia>``, as urdfdom reads it)."""

    mass: float
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    tensor: np.ndarray
    line: int
    no_tensor: bool = False  # no <inertia>: the zero tensor is assumed


@dataclass(frozen=True)
class Link:
    """A ``<link>``: its inertial (None without one) and the line it starts on."""

    name: str
    inertial: Inertial | None
    line: int


@dataclass(frozen=True)
class Limit:
    """``<limit>``: lower/upper default 0 (URDF); effort and velocity None when absent."""

    lower: float
    upper: float
    effort: float | None
    velocity: float | None


@dataclass(frozen=True)
class Mimic:
    """``<mimic>``: this joint's position is multiplier * q[joint] + offset (URDF defaults 1, 0)."""

    joint: str
    multiplier: float
    offset: float


@dataclass(frozen=True)
class Joint:
    """A ``<joint>``: origin xyz [m] / rpy [rad] in the parent link frame, axis (3,) in the joint
    frame (as written), ``<dynamics>`` damping and friction (0 when absent)."""

    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    limit: Limit | None
    damping: float
    friction: float
    line: int
    mimic: Mimic | None = None


@dataclass(frozen=True)
class Urdf:
    """Links by name and joints, both in file order."""

    file: str
    links: dict[str, Link]
    joints: tuple[Joint, ...]


def where(kind: str, name: str, line: int) -> str:
    """The key of a URDF element in a message: "joint 'elbow' (line 42)"."""
    return f"{kind} {name!r} (line {line})"


class _Reader:
    """Attribute access with messages that name the file, the element and its line."""

    def __init__(self, file: str) -> None:
        self.file = file

    def fail(self, key: str, reason: str) -> DescriptionError:
        return DescriptionError(self.file, key, reason)

    def number(self, el: etree._Element, attr: str, key: str, default: float | None = None) -> float | None:
        text = el.get(attr)
        if text is None:
            return default
        if not _NUMBER.fullmatch(text.strip()) or not math.isfinite(float(text)):
            raise self.fail(key, f"<{el.tag}> {attr}: expected a finite number (got {text!r})")
        return float(text)

    def required(self, el: etree._Element, attr: str, key: str) -> float:
        value = self.number(el, attr, key)
        if value is None:
            raise self.fail(key, f"<{el.tag}> needs the attribute {attr!r}")
        return value

    def vector(
        self, el: etree._Element | None, attr: str, key: str, default: tuple[float, float, float]
    ) -> tuple[float, float, float]:
        text = None if el is None else el.get(attr)
        if text is None:
            return default
        parts = text.split()
        if len(parts) != 3 or not all(_NUMBER.fullmatch(p) and math.isfinite(float(p)) for p in parts):
            raise self.fail(key, f"<{el.tag}> {attr}: expected 3 finite numbers (got {text!r})")
        return tuple(float(p) for p in parts)  # type: ignore[return-value]

    def name(self, el: etree._Element, kind: str) -> str:
        name = el.get("name")
        if not name:
            raise self.fail(f"line {el.sourceline}", f"<{kind}> without a name")
        return name

    def element(self, parent: etree._Element, tag: str, key: str) -> etree._Element:
        el = parent.find(tag)
        if el is None:
            raise self.fail(key, f"<{parent.tag}> needs a <{tag}> element")
        return el

    def inertial(self, link: etree._Element, key: str) -> Inertial | None:
        el = link.find("inertial")  # the first, as urdfdom reads it
        if el is None:
            return None
        origin = el.find("origin")
        mass = self.required(self.element(el, "mass", key), "value", key)
        inertia = el.find("inertia")
        if inertia is None:  # urdfdom keeps the mass with a zero tensor (a point mass)
            tensor = np.zeros((3, 3))
        else:
            i = {a: self.required(inertia, a, key) for a in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
            tensor = np.array(
                [[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]], [i["ixz"], i["iyz"], i["izz"]]]
            )
        zero = (0.0, 0.0, 0.0)
        return Inertial(
            mass, self.vector(origin, "xyz", key, zero), self.vector(origin, "rpy", key, zero), tensor, el.sourceline,
            inertia is None,
        )

    def limit(self, joint: etree._Element, key: str) -> Limit | None:
        el = joint.find("limit")
        if el is None:
            return None
        lower, upper, effort, velocity = (self.number(el, a, key) for a in ("lower", "upper", "effort", "velocity"))
        return Limit(lower or 0.0, upper or 0.0, effort, velocity)

    def mimic(self, joint: etree._Element, key: str) -> Mimic | None:
        el = joint.find("mimic")
        if el is None:
            return None
        leader = el.get("joint")
        if not leader:
            raise self.fail(key, "<mimic> needs the attribute 'joint'")
        multiplier = self.number(el, "multiplier", key, 1.0)
        offset = self.number(el, "offset", key, 0.0)
        return Mimic(leader, 1.0 if multiplier is None else multiplier, offset or 0.0)

    def joint(self, el: etree._Element) -> Joint:
        name = self.name(el, "joint")
        key = where("joint", name, el.sourceline)
        kind = el.get("type")
        if kind not in JOINT_TYPES:
            shown = "no type" if kind is None else f"type {kind!r}"
            raise self.fail(key, f"{shown}; a URDF joint is one of {', '.join(JOINT_TYPES)}")
        links = []
        for role in ("parent", "child"):
            link = self.element(el, role, key).get("link")
            if not link:
                raise self.fail(key, f"<{role}> needs the attribute 'link'")
            links.append(link)
        origin, dynamics = el.find("origin"), el.find("dynamics")
        zero = (0.0, 0.0, 0.0)
        damping = friction = 0.0
        if dynamics is not None:
            damping = self.number(dynamics, "damping", key, 0.0) or 0.0
            friction = self.number(dynamics, "friction", key, 0.0) or 0.0
        return Joint(
            name, kind, links[0], links[1], self.vector(origin, "xyz", key, zero),
            self.vector(origin, "rpy", key, zero), self.vector(el.find("axis"), "xyz", key, (1.0, 0.0, 0.0)),
            self.limit(el, key), damping, friction, el.sourceline, self.mimic(el, key),
        )


def _parse(data: bytes, file: str) -> etree._Element:
    """The XML root; an undeclared namespace prefix (``drake:acceleration``) is no error.

    Such a file is well-formed XML but not namespace-well-formed, which lxml enforces and
    urdfdom, Pinocchio and MuJoCo do not: it is read again with libxml2's recovery, and accepted
    when every complaint of that reading is an undefined namespace (the prefixed names are then
    plain names, which nothing here looks at). Any other error is reported as malformed XML.
    """
    try:
        return etree.fromstring(data, etree.XMLParser(**_SAFE))
    except etree.XMLSyntaxError as err:
        line = err.position[0] if err.position else err.lineno
        failure = DescriptionError(file, f"line {line}", f"malformed XML ({err.msg})")
    parser = etree.XMLParser(recover=True, **_SAFE)
    try:
        root = etree.fromstring(data, parser)
    except etree.XMLSyntaxError:
        raise failure from None
    if root is None or any(e.type != etree.ErrorTypes.NS_ERR_UNDEFINED_NAMESPACE for e in parser.error_log):
        raise failure
    return root


def read_urdf(path: Path) -> Urdf:
    """The links and joints of a URDF file.

    Raises DescriptionError naming the file, the element (with its line) and the reason.
    """
    file = str(path)
    try:
        data = path.read_bytes()
    except OSError as err:
        raise DescriptionError(file, "", f"cannot read URDF file ({err.strerror or err})") from None
    root = _parse(data, file)
    if root.tag != "robot":
        raise DescriptionError(file, f"line {root.sourceline}", f"the root element is <{root.tag}>, not <robot>")
    reader = _Reader(file)
    links: dict[str, Link] = {}
    for el in root.iterchildren("link"):
        name = reader.name(el, "link")
        key = where("link", name, el.sourceline)
        if name in links:
            raise reader.fail(key, f"a second link named {name!r} (the first is on line {links[name].line})")
        links[name] = Link(name, reader.inertial(el, key), el.sourceline)
    joints: dict[str, Joint] = {}
    for el in root.iterchildren("joint"):
        joint = reader.joint(el)
        if joint.name in joints:
            raise reader.fail(
                where("joint", joint.name, joint.line),
                f"a second joint named {joint.name!r} (the first is on line {joints[joint.name].line})",
            )
        joints[joint.name] = joint
    return Urdf(file, links, tuple(joints.values()))
