"""Direct torque joints: tau = u (docs/equations.md §2.3), relative degree 2, no actuator state."""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from pydantic import Field

from ..description.types import Frozen, Range
from .base import ActuatorKind, Command, Values


class TorqueActuator(Frozen):
    """Direct torque input (relative degree 2)."""

    type: Literal["torque"] = Field(description="actuator kind (relative degree 2)")
    torque: Range = Field(description="torque range [N m or N]")


FORMAT_DOC = """\
**`type: torque`** — direct torque input `τ = u` (§2.3), relative degree 2.

| key | type | unit | default | meaning |
|---|---|---|---|---|
| `torque` | mapping of numbers `min`, `max` | N m / N | required | torque range, min < max; the command is saturated to it |
"""


class Torque(ActuatorKind):
    """The torque kind: the command is the joint torque itself."""

    name = "torque"
    schema = TorqueActuator
    relative_degree = 2
    command = Command("torque", "torque", "N m", "N m")
    plant_doc = "Direct torque (docs/equations.md §2.3): M qdd = u - C qd - G - Fv."
    format_doc = FORMAT_DOC

    def torque_bound(self, joint: Any) -> float:
        """The command's own range: the torque is the saturated command."""
        return max(abs(v) for v in self.command_range(joint))

    def torque(self, joint: Any, q: Any, a: Any, u: Any, p: Values) -> Any:
        return u

    def ident_torque(self, joint: Any, q: np.ndarray, a: np.ndarray | None, u: np.ndarray) -> np.ndarray | None:
        return u


KIND = Torque()
