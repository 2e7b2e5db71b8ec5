"""Pneumatic joints: the identified linear model tau_dot = J i - B tau - E qd (docs/equations.md §2.1).

The command is the servo-valve current i [A]; the actuator state is the torque tau. J, B, E are
constants, so the third-order form (§2.4) takes them as they are: B, E diagonal, input gain J.
A rig measures tau from the chamber pressures (§2.1): with the optional ``displacement`` D
(piston area x lever arm) a log's P_p[j], P_n[j] give tau = D (P_p - P_n) for identification.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from pydantic import Field

from ..description.types import Frozen, Positive, Range
from .base import ActuatorKind, Command, Parameter, State, Values


class PneumaticActuator(Frozen):
    """Identified linear pneumatic model: tau_dot = J i - B tau - E qd (docs/equations.md §2.1)."""

    type: Literal["pneumatic"] = Field(description="actuator kind (relative degree 3)")
    J: Positive = Field(description="current gain [N m/(A s)]")
    B: Positive = Field(description="torque decay [1/s]")
    E: Positive = Field(description="velocity feedback [N m/rad]")
    current: Range = Field(description="servo-valve current range [A]")
    displacement: Positive | None = Field(
        None, description="D: piston area x lever arm [m^3/rad, or m^2], tau = D (P_p - P_n) from logged chamber "
                          "pressures (identification only)")


_UNITS = (("J", "N m/(A s)"), ("B", "1/s"), ("E", "N m/rad"))

FORMAT_DOC = """\
**`type: pneumatic`** — identified linear model `τ̇ = J i − B τ − E q̇` (§2.1), relative degree 3.

| key | type | unit | default | meaning |
|---|---|---|---|---|
| `J` | number > 0 | N m/(A s) / N/(A s) | required | current gain |
| `B` | number > 0 | 1/s | required | torque decay |
| `E` | number > 0 | N m/rad / N/m | required | velocity feedback |
| `current` | mapping of numbers `min`, `max` | A | required | servo-valve current range, min < max; the command is saturated to it |
| `displacement` | number > 0 | m³/rad / m² | none | `D`, piston area × lever arm: a log's chamber pressures `P_p[j]`, `P_n[j]` (Pa) give `τ = D (P_p − P_n)` to `smcgen identify`; nothing else uses it |
"""


class Pneumatic(ActuatorKind):
    """The pneumatic kind: state tau, command i, constants J, B, E (true and nominal alike)."""

    name = "pneumatic"
    schema = PneumaticActuator
    relative_degree = 3
    command = Command("servo-valve current", "current", "A", "mA", 1e3)
    state = State("tau", "N m", 1.0)
    log_states = (State("P_p", "Pa", 1e6), State("P_n", "Pa", 1e6))
    physical = tuple(Parameter(key, unit, f"actuator {key}") for key, unit in _UNITS)
    nominal = tuple(Parameter(key, unit, f"nominal actuator {key}", scale=key) for key, unit in _UNITS)
    scales = {
        "J": "factor on the pneumatic current gain J",
        "B": "factor on the pneumatic torque decay B",
        "E": "factor on the pneumatic velocity feedback E",
    }
    uncertain = {"J": "the pneumatic current gain J", "B": "the pneumatic torque decay B",
                 "E": "the pneumatic velocity feedback E"}
    gain_scale = "J"
    gain_parameter = "J"
    plant_doc = "Pneumatic (docs/equations.md §2.1): M qdd = tau - C qd - G - Fv, tau_dot = J u - B tau - E qd."
    rest_doc = ", the actuator torque balancing gravity (tau = G(q0))"
    format_doc = FORMAT_DOC
    ident_theta = ("J", "B", "E")
    ident_physical_names = ("J", "B", "E")
    linear_torque_rate = True

    def torque_bound(self, joint: Any) -> float:
        """(J max|i| + E v_max) / B: where |tau| is larger, tau_dot = J i - B tau - E qd has the sign that
        shrinks it for every current in range and |qd| <= limits.velocity (an invariant interval)."""
        act = joint.actuator
        return (act.J * max(abs(act.current.min), abs(act.current.max)) + act.E * float(joint.limits.velocity)) / act.B

    def torque(self, joint: Any, q: Any, a: Any, u: Any, p: Values) -> Any:
        return a

    def state_rate(self, joint: Any, q: Any, qd: Any, a: Any, u: Any, p: Values) -> Any:
        return p.J * u - p.B * a - p.E * qd

    def rest_state(self, joint: Any, q0: Any, torque: Any, p: Values) -> Any:
        return torque

    def b_e(self, joint: Any, nom: Values, q: Any, qd: Any) -> tuple[Any, Any]:
        return nom.B, nom.E

    def input_gain(self, joint: Any, nom: Values, q: Any, tau: Any, sign: Any) -> Any:
        return nom.J

    def constant_input_gain(self, joint: Any, nom: Values) -> Any:
        return nom.J

    # Identification: tau_dot = J i - B tau - E qd is linear in (J, B, E) given tau (docs/equations.md §7).

    def ident_torque(self, joint: Any, q: np.ndarray, a: np.ndarray | None, u: np.ndarray) -> np.ndarray | None:
        return a

    def ident_torque_of(self, joint: Any, q: np.ndarray, states: dict[str, np.ndarray],
                        u: np.ndarray) -> np.ndarray | None:
        """The logged tau, else D (P_p - P_n) from both chamber pressures [Pa] (ident_columns_problem
        has refused pressures without a displacement)."""
        if "tau" in states:
            return states["tau"]
        if "P_p" in states and "P_n" in states and joint.actuator.displacement is not None:
            return joint.actuator.displacement * (states["P_p"] - states["P_n"])
        return None

    def ident_columns_problem(self, joint: Any, present: set[str]) -> str | None:
        chambers = {"P_p", "P_n"} & present
        if not chambers:
            return None
        if len(chambers) == 1:
            (have,), (lack,) = chambers, {"P_p", "P_n"} - chambers
            return (f"{have}[{joint.name}] without {lack}[{joint.name}]: the torque D (P_p - P_n) needs both "
                    "chamber pressures")
        if joint.actuator.displacement is None:
            return (f"the chamber pressures give the torque D (P_p - P_n) only with joints.{joint.name}.actuator."
                    "displacement (D: piston area x lever arm [m^3/rad]) in the robot file")
        return None

    def ident_state(self, joint: Any, q: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return tau

    def ident_rows(self, joint: Any, q: np.ndarray, qd: np.ndarray, a: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.column_stack([u, -a, -qd])

    def ident_prior(self, joint: Any) -> np.ndarray:
        act = joint.actuator
        return np.array([act.J, act.B, act.E], dtype=float)

    def ident_physical(self, joint: Any, theta: np.ndarray) -> dict[str, float]:
        return {"J": float(theta[0]), "B": float(theta[1]), "E": float(theta[2])}


KIND = Pneumatic()
