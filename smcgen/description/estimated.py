"""Checks of measured [q, tau] and its estimator section (docs/estimator.md).

The estimator needs the actuator's torque as a signal distinct from the command: the fluid-power
kinds (pneumatic, hydraulic, the cylinder), whose torque is a state (relative degree 3). A torque
joint's torque is its command, so a torque sensor there reads back what the controller sent.
"""

from __future__ import annotations

from typing import Any

from .. import actuators
from .messages import KeyedValueError, fmt_number
from .perjoint import check_len, hurwitz_cubic, moving
from .types import expand

ESTIMATED = ["q", "tau"]


def check_estimated(kinds: list[actuators.ActuatorKind], ctl: Any) -> None:
    """measured [q, tau] and the estimator section go together, on relative-degree-3 joints only."""
    kind = actuators.label(kinds)
    if list(ctl.measured) != ESTIMATED:
        key = "controller.measured"
        if "tau" in ctl.measured:
            raise KeyedValueError(key, f"[{', '.join(ctl.measured)}]: tau is measured only as [q, tau], "
                                  "with an estimator section (docs/estimator.md)")
        raise KeyedValueError("controller.estimator", f"given with measured [{', '.join(ctl.measured)}]; "
                              "the estimator takes measured: [q, tau] only")
    if any(k.relative_degree != 3 for k in kinds):
        raise KeyedValueError(
            "controller.measured", f"[q, tau] needs actuators whose torque is a state (pneumatic, hydraulic); "
            f"on {kind} joints tau is the command itself, so a torque sensor reads back u: measure [q, qd]",
        )
    if ctl.observer is not None:
        raise KeyedValueError("controller.observer", "not allowed with measured [q, tau]; its estimator section "
                              "estimates qd and qdd")
    if ctl.estimator is None:
        raise KeyedValueError("controller.estimator", "required when q and tau are measured (measured: [q, tau]); "
                              "it estimates qd and qdd")


def check_estimator(robot: Any) -> None:
    """Per-joint lengths and the Hurwitz condition on the estimator's Gamma1..3."""
    est = robot.controller.estimator
    if est is None:
        return
    joints = [j for _, j in moving(robot)]
    n = len(joints)
    for key in ("Gamma1", "Gamma2", "Gamma3"):
        check_len(getattr(est, key), n, f"controller.estimator.{key}")
    for j, (g1, g2, g3) in enumerate(zip(expand(est.Gamma1, n), expand(est.Gamma2, n), expand(est.Gamma3, n))):
        if not hurwitz_cubic(g1, g2, g3):
            raise KeyedValueError(
                "controller.estimator",
                f"p^3 + Gamma1 p^2 + Gamma2 p + Gamma3 is not Hurwitz for joint {joints[j].name!r} "
                f"(Gamma1 Gamma2 = {fmt_number(g1 * g2)} must exceed Gamma3 = {fmt_number(g3)})",
            )
