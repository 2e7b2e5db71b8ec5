"""What a URDF joint lacks for the robot file: its limits and its default actuator's range.

URDF leaves them out where its model does not need them: a continuous wheel without
``<limit>`` (the specification allows it), a revolute joint with ``lower = upper = 0``, no
``effort``. A file with a controller needs them (the law's range, the checks' samples, the
command's saturation): every missing one of the file is reported at once, in one line. A
model-only file (no ``controller``) never uses them beyond defaults that a model-only folder
carries (the plant's actuator range) and the inertia check's sample positions, so it gets
stated values and one warning per joint naming them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from ..errors import DescriptionError
from .checks import fmt_number
from .schema import JointOverride, LimitsOverride, UrdfRobot
from .urdfxml import Joint, where

# Assumed in a model-only file where the URDF gives nothing (warned): a full turn, 1 m of
# travel, a speed of one range per second, and a command range wide enough never to clip.
ASSUMED_RANGE = {"revolute": (-math.pi, math.pi), "prismatic": (-1.0, 1.0)}
ASSUMED_VELOCITY = {"revolute": 2 * math.pi, "continuous": 2 * math.pi, "prismatic": 1.0}
ASSUMED_EFFORT = 1e6


def key(urdf_name: str, rest: str) -> str:
    """The robot-file key of a URDF joint's setting: joints.elbow.armature, joints['a.b'].armature."""
    from .load import child_path  # load imports urdf, which imports this module

    head = child_path("joints", urdf_name)
    return f"{head}.{rest}" if rest else head


@dataclass
class Needs:
    """The missing values of a file, collected joint by joint: (key, reason) or assumed values."""

    model_only: bool
    missing: list[tuple[str, str]] = field(default_factory=list)
    assumed: list[tuple[str, str, str]] = field(default_factory=list)  # (joint, reason, value)

    def lack(self, joint: Joint, rest: str, reason: str, assumed: str) -> bool:
        """Record a missing value; True when a model-only file assumes it (the caller fills it in)."""
        if self.model_only:
            self.assumed.append((where("joint", joint.name, joint.line), reason, assumed))
            return True
        self.missing.append((key(joint.name, rest), f"required: the URDF's {joint.type} joint {joint.name!r} {reason}"))
        return False

    def raise_missing(self, robot_file: str) -> None:
        """One DescriptionError naming every missing key (the first as its key), if any."""
        if not self.missing:
            return
        (first, reason), *rest = self.missing
        also = "".join(f"; also {k}: {r}" for k, r in rest)
        raise DescriptionError(
            robot_file, first,
            f"{reason}{also} (give them in the joints' entries, default_limits or default_actuator; a file "
            "without a controller needs none)",
        )

    def warnings(self) -> tuple[str, ...]:
        """One line per joint: "joint 'x' (line n): has no <limit>: position [...], velocity ... assumed (...)"."""
        by_joint: dict[str, dict[str, list[str]]] = {}
        for head, reason, value in self.assumed:
            by_joint.setdefault(head, {}).setdefault(reason, []).append(value)
        def said(reasons: dict[str, list[str]]) -> str:
            return "; ".join(f"{reason}: {', '.join(values)} assumed" for reason, values in reasons.items())

        return tuple(
            f"{head}: {said(reasons)} "
            "(a model-only file: defaults of the plant and the inertia check's sample positions only; give them "
            "before adding a controller)"
            for head, reasons in by_joint.items()
        )


def limits(
    joint: Joint, default: LimitsOverride | None, own: LimitsOverride | None, needs: Needs
) -> dict[str, Any]:
    """URDF limits, then default_limits, then the joint's own entry, key by key.

    A URDF range with lower = upper (both default to 0) gives no range; default_limits.position
    applies to the joints that have one (not to continuous joints). Missing values go to needs.
    """
    out: dict[str, Any] = {}
    lim = joint.limit
    if lim is not None and joint.type != "continuous" and lim.lower < lim.upper:
        out["position"] = [lim.lower, lim.upper]
    if lim is not None and lim.velocity:
        out["velocity"] = lim.velocity
    for override in (default, own):
        if override is not None:
            given = override.model_dump(exclude_none=True, exclude_unset=True)
            if override is default and joint.type == "continuous":
                given.pop("position", None)
            out.update({k: (list(v) if isinstance(v, tuple) else v) for k, v in given.items()})
    unit = "m" if joint.type == "prismatic" else "rad"
    if "position" not in out and joint.type != "continuous":
        urdf = (
            "has no <limit>" if lim is None
            else f"gives no range (<limit> lower = upper = {fmt_number(lim.lower)})" if lim.lower == lim.upper
            else None
        )
        if urdf is not None:
            lo, hi = ASSUMED_RANGE[joint.type]
            if needs.lack(joint, "limits.position", urdf, f"position [{fmt_number(lo)}, {fmt_number(hi)}] {unit}"):
                out["position"] = [lo, hi]
    if "velocity" not in out:
        urdf = "has no <limit>" if lim is None else "gives no velocity (<limit> velocity absent or 0)"
        speed = ASSUMED_VELOCITY[joint.type]
        if needs.lack(joint, "limits.velocity", urdf, f"velocity {fmt_number(speed)} {unit}/s"):
            out["velocity"] = speed
    return out


def actuator(joint: Joint, spec: UrdfRobot, own: JointOverride | None, needs: Needs) -> dict[str, Any] | None:
    """The joint's own actuator, else default_actuator, else torque within the URDF effort (None: missing)."""
    chosen = own.actuator if own is not None and own.actuator is not None else spec.default_actuator
    if chosen is not None:
        return chosen.model_dump(by_alias=True, exclude_unset=True)
    effort = joint.limit.effort if joint.limit is not None and joint.limit.effort else 0.0
    if effort <= 0.0:
        unit = "N" if joint.type == "prismatic" else "N m"
        reason = "gives no effort limit for the default torque actuator (give default_actuator or the joint's actuator)"
        if not needs.lack(joint, "actuator", reason, f"torque range ±{fmt_number(ASSUMED_EFFORT)} {unit}"):
            return None
        effort = ASSUMED_EFFORT
    return {"type": "torque", "torque": {"min": -effort, "max": effort}}
