"""Rotary hydraulic joints: a valve-controlled vane or gear motor on the joint axis (docs/equations.md §8).

A motor of displacement D [m^3/rad] turns the load pressure P straight into torque, with no
lever geometry (the hip abduction joints of IIT's HyQ2Max are driven so):

    valve   Q_s = K_v K_i i sqrt(P_s - sgn(i) P),   K_v = C_d pi d_1 / sqrt(rho)
    oil     Q_s = D qd + k_f P + V_t/(4 beta0) P_dot
    torque  tau = D P,   |tau| <= D P_s

This is the cylinder of §2.2 with J_p = 1 and A_2 = D (no theta0, no Jdot_p), so the torque form
of the law (§2.4) is tau_dot + B tau + E qd = J k_o i with the constants

    B = 4 beta0 k_f / V_t,   E = 4 beta0 D^2 / V_t,   k_o = 4 beta0 K_v D K_i / V_t,
    J = sqrt(P_s - sgn(i) tau / D).

The fluid and valve constants, the orifice law, the relief bound and the valve-root floor are the
cylinder kind's (hydraulic.py); this module adds the motor. The run-time parameters share their
names with the cylinder kind (k_o, B_leak, E0, P_s, and the physical constants), so a robot
mixing both kinds has one entry per joint in each; the motor's own are D and displacement.
"""

from __future__ import annotations

from typing import Any, Literal

import casadi as ca
import numpy as np
from pydantic import Field

from ..description.messages import KeyedValueError
from ..description.types import Positive, Range
from .base import ActuatorKind, Command, Parameter, State, Values
from .hydraulic import PHYSICAL, PressureIdentification, ValveSupply, oil_constants, oil_pressure_rate, relieved, valve_root


class RotaryActuator(ValveSupply):
    """Valve-controlled rotary motor (vane or gear) of displacement D on the joint (docs/equations.md §8)."""

    type: Literal["hydraulic_rotary"] = Field(description="actuator kind (relative degree 3)")
    displacement: Positive = Field(description="motor displacement D: oil volume per radian [m^3/rad]")
    input: Range = Field(description="valve input range [V]")


FORMAT_DOC = """\
**`type: hydraulic_rotary`** — a servo-valve driven rotary motor (vane or gear) on the joint
axis, of displacement `D` (oil volume per radian), modelled from its physical parameters (§8),
relative degree 3. It is the `hydraulic` cylinder without the lever: `τ = D P`, continuity
`Q_s = D q̇ + k_f P + V_t/(4β0) Ṗ`, the same valve. smcgen derives the constants
`B = 4β0 k_f/V_t`, `E = 4β0 D²/V_t`, `k_o = 4β0 K_v D K_i/V_t` (`K_v = C_d π d_1/sqrt(ρ)`) and the
valve nonlinearity `J = sqrt(P_s − sgn(i) τ/D)` (see [hydraulic.md](hydraulic.md#rotary-actuators)).
The command is the valve input in V. The fluid and valve keys are those of `type: hydraulic`:

| key | type | unit | default | meaning |
|---|---|---|---|---|
| `supply_pressure` … `oil_volume` | as for `type: hydraulic` | | required | `P_s`, `ρ`, `β0`, `C_d`, `d_1`, `K_i`, `k_f`, `V_t` |
| `displacement` | number > 0 | m³/rad | required | motor displacement `D` (torque per pressure, N m/Pa) |
| `input` | mapping of numbers `min`, `max` | V | required | valve input range, min < max; the command is saturated to it |

A YAML anchor written for the cylinders can be merged here too, with `type: hydraulic_rotary`
and `displacement` replacing `piston_area`, `l_a`, `l_b`, `theta0` (the unknown keys are errors).
Checks beyond the types, each a one-line error:

- **Revolute or continuous joints only.** The motor turns the joint; on a prismatic joint it is
  rejected.
- **Supply pressure against the load** (checked when the model is built): the torque range
  `|τ| ≤ D P_s` must cover the gravity torque `|G_j(q)|` over the joint range, on the grid of
  `type: hydraulic`; a shortfall is reported with the configuration and the pressure it needs.
"""


class HydraulicRotary(PressureIdentification, ActuatorKind):
    """The rotary hydraulic kind: state P (the load pressure), command i [V], constant B and E."""

    name = "hydraulic_rotary"
    schema = RotaryActuator
    relative_degree = 3
    command = Command("valve input", "input", "V", "V")
    state = State("P", "Pa", 1e8)  # as the cylinder's: P is 1e6 .. 1e7 Pa in service
    physical = tuple(
        Parameter(key, unit, f"hydraulic {key.replace('_', ' ')}") for key, unit in PHYSICAL if key != "piston_area"
    ) + (Parameter("displacement", "m^3/rad", "rotary hydraulic motor displacement D"),)
    nominal = (
        Parameter("k_o", "m^3 Pa^0.5/(V s)", "nominal valve gain k_o = 4 beta0 K_v D K_i / V_t (rotary)", scale="k_o"),
        Parameter("B_leak", "1/s", "nominal leakage term 4 beta0 k_f / V_t of B", scale="leakage"),
        Parameter("E0", "N m/rad", "nominal E = 4 beta0 D^2 / V_t (rotary)", scale="E"),
        Parameter("P_s", "Pa", "nominal supply pressure", scale="supply_pressure"),
        Parameter("D", "m^3/rad", "nominal motor displacement (turns torque into pressure)", scale="displacement"),
    )
    scales = {
        "E": "factor on the rotary hydraulic E = 4 beta0 D^2/V_t",
        "k_o": "factor on the rotary hydraulic valve gain k_o",
        "leakage": "factor on the rotary hydraulic leakage term B = 4 beta0 k_f/V_t",
        "supply_pressure": "factor on the rotary hydraulic supply pressure",
        "displacement": "factor on the motor displacement used to turn torque into pressure (hydraulic_rotary)",
    }
    uncertain = {"supply_pressure": "the rotary hydraulic supply pressure",
                 "bulk_modulus": "the rotary hydraulic oil bulk modulus",
                 "leakage": "the rotary hydraulic leakage coefficient", "valve_gain": "the rotary hydraulic valve gain K_i",
                 "displacement": "the rotary hydraulic motor displacement D"}
    options = {"gain": "a valve gain option"}
    gain_scale = "k_o"
    state_dependent_gain = True
    checks_load = True
    plant_doc = (
        "Rotary hydraulic (docs/equations.md §8), state (q, qd, P): M qdd = D P - C qd - G - Fv,\n"
        " * P_dot = 4 beta0 / V_t (K_v K_i u sqrt(max(P_s - sgn(u) P, 0)) - D qd - k_f P), |P| <= P_s."
    )
    rest_doc = ", the motor torque balancing gravity (D P = G(q0))"
    format_doc = FORMAT_DOC

    def check_joint(self, joint: Any) -> None:
        if joint.type not in ("revolute", "continuous"):
            raise KeyedValueError(
                "actuator.type",
                f"a rotary hydraulic motor turns a revolute or continuous joint; {joint.type} joints are not supported",
            )

    def torque_bound(self, joint: Any) -> float:
        """D P_s: the load pressure is bounded by the supply."""
        return joint.actuator.displacement * joint.actuator.supply_pressure

    def load_problem(self, joint: Any, q: np.ndarray, gravity: np.ndarray, grid: np.ndarray) -> tuple[str, str] | None:
        """Torque range |tau| <= D P_s (the pressure is bounded by the supply) against |G_j(q)|."""
        act = joint.actuator
        g = np.abs(gravity)
        cap = act.displacement * act.supply_pressure
        w = int(np.argmax(g))
        if g[w] < cap:
            return None
        return "supply_pressure", (
            f"too low to hold the robot against gravity: at q = [{', '.join(f'{v:.4g}' for v in grid[w])}] "
            f"the gravity torque {g[w]:.4g} N m needs {g[w] / act.displacement:.4g} Pa but the motor's torque "
            f"range is D P_s = {cap:.4g} N m (P_s = {act.supply_pressure:.4g} Pa)"
        )

    def nominal_values(self, joint: Any, physical: Values) -> dict[str, Any]:
        return {**oil_constants(physical, physical.displacement), "P_s": float(physical.supply_pressure),
                "D": float(physical.displacement)}

    def torque(self, joint: Any, q: Any, a: Any, u: Any, p: Values) -> Any:
        return p.displacement * a

    def state_rate(self, joint: Any, q: Any, qd: Any, a: Any, u: Any, p: Values) -> Any:
        return relieved(oil_pressure_rate(p, p.displacement * qd, a, u), a, p.supply_pressure)

    def rest_state(self, joint: Any, q0: Any, torque: Any, p: Values) -> Any:
        """The pressure whose torque D P balances `torque`."""
        return torque / p.displacement

    def b_e(self, joint: Any, nom: Values, q: Any, qd: Any) -> tuple[Any, Any]:
        return nom.B_leak, nom.E0

    def input_gain(self, joint: Any, nom: Values, q: Any, tau: Any, sign: Any) -> Any:
        """J(tau, sgn i) k_o = sqrt(P_s - sgn(i) tau / D) k_o, the root floored as the cylinder's."""
        return valve_root(nom.P_s, tau / nom.D, sign) * nom.k_o

    def constant_input_gain(self, joint: Any, nom: Values) -> Any:
        """J_o k_o with J_o = sqrt(P_s): the gain at zero load, the same over the whole range."""
        return ca.sqrt(nom.P_s) * nom.k_o

    # Identification (PressureIdentification): the motor's torque per pressure and flow per rad are D.

    def ident_arm(self, joint: Any, q: np.ndarray) -> np.ndarray:
        return np.full(np.shape(q), float(joint.actuator.displacement))

    def ident_area(self, joint: Any) -> float:
        return float(joint.actuator.displacement)


KIND = HydraulicRotary()
