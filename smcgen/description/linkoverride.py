"""Per-link overrides of a URDF's inertial parameters: the robot file's ``links`` mapping.

``links: {panda_link3: {mass: 2.4, com: [0.04, 0.03, -0.07], inertia: {ixx: ..., ...}}}`` replaces,
key by key, what the URDF's ``<inertial>`` of that link gives (mass [kg]; com [m] in the link
frame; inertia about the com in link axes [kg m^2], as a robot file's ``body``), before anything
else reads the URDF (locked joints, merging of fixed links): the file's own bodies over the
URDF's, as `smcgen identify` writes them back (docs/robot-format.md#link-overrides). A given
``inertia`` replaces the URDF's tensor and its ``<inertial>`` rpy (the override is in link axes);
a link without ``<inertial>`` takes an override that gives at least its mass.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from ..errors import DescriptionError
from .schema import LinkOverride
from .tree import inertia_matrix
from .urdfxml import Inertial, Urdf


def key(link: str, rest: str = "") -> str:
    """The robot-file key of a link override: links.panda_link3.mass, links['a.b']."""
    from .load import child_path  # load imports urdf, which imports this module

    head = child_path("links", link)
    return f"{head}.{rest}" if rest else head


def apply(model: Urdf, links: Mapping[str, LinkOverride], robot_file: str) -> Urdf:
    """The URDF with the overrides' values in its links' inertials.

    Raises DescriptionError (robot_file, ``links.<name>``) for a link the URDF does not have, and
    for an override of a link without ``<inertial>`` that gives no mass.
    """
    if not links:
        return model
    out = dict(model.links)
    for name, own in links.items():
        link = model.links.get(name)
        if link is None:
            raise DescriptionError(robot_file, key(name), f"the URDF {model.file} has no link {name!r}")
        base = link.inertial
        if base is None:
            if own.mass is None:
                raise DescriptionError(robot_file, key(name, "mass"), f"is required: link {name!r} has no <inertial> "
                                       "in the URDF to take the mass from")
            base = Inertial(own.mass, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), np.zeros((3, 3)), link.line)
        new = base
        if own.mass is not None:
            new = replace(new, mass=float(own.mass))
        if own.com is not None:
            new = replace(new, xyz=tuple(float(v) for v in own.com))
        if own.inertia is not None:
            new = replace(new, rpy=(0.0, 0.0, 0.0), tensor=inertia_matrix(own.inertia), no_tensor=False)
        out[name] = replace(link, inertial=new)
    return replace(model, links=out)
