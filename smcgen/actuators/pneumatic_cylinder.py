"""Pneumatic joints from first principles: a double-acting cylinder on a pulley (seed appendix 0.5.1, Table 1).

Per joint the piston of area S drives a pulley of radius l, so the swept volume per unit of
joint motion is D = S l [m^3/rad] and the torque is D times the pressure difference:

    chambers  V_p = V0 + D q,   V_n = V0 - D q          (V0 at q = 0, dead volume included)
    torque    tau = D (P_p - P_n)
    gas       P_dot = gamma (r T m_dot - P V_dot) / V   (ideal gas, adiabatic chamber)
    valve     four orifices of areas a(i) = clip(a_u +- k i, 0, a_u + k i_max):
              supply -> P and N -> exhaust open with i > 0 (a_u + k i), supply -> N and
              P -> exhaust close (a_u - k i); mirrored for i < 0
    orifice   m_dot = a P_up sqrt(2 gamma / ((gamma - 1) r T)) psi(P_down / P_up),
              psi(x) = x^(1/gamma) sqrt(1 - x^((gamma-1)/gamma)) for x > x_cr, psi(x_cr) below it
              (choked), x_cr = (2/(gamma+1))^(gamma/(gamma-1)): the isentropic ideal-gas nozzle
              (the choked/unchoked "Sanville" law of issue 20 and docs/case-studies.md A7, whose null
              pressure 4.843 bar it reproduces; not ISO 6358's elliptic fit, which gives 4.840),
              continuous with its slope at x_cr; flow runs from the higher pressure.

The law needs the third-order torque form tau_dot + B tau + E qd = J i (docs/equations.md §2.4).
smcgen linearises this plant at its null point: q = 0, qd = 0, i = 0 and P_p = P_n = P0, the
pressure where the supply orifice's inflow equals the exhaust orifice's outflow (both of area
a_u). With K_q = d m_dot_p / d i and K_c = -d m_dot_p / d P_p there,

    J = 2 D gamma r T K_q / V0,   B = gamma r T K_c / V0,   E = 2 gamma P0 D^2 / V0,

taken here as the Jacobians of the plant's own equations (:func:`linearisation_function`),
not from these closed forms. Away from q = 0 the null pressures are still P0 (the orifices do
not see the volumes) and the three scale alike by h(q) = V0^2 / (V0^2 - D^2 q^2) = (V0/2)
(1/V_p + 1/V_n): the option ``linearisation: position`` gives the law J h(q), B h(q), E h(q).

The plant integrates the four states (q, qd, P_p, P_n) of every joint with these equations;
the run-time parameters are the physical constants (perturbable per run), the current range
i_max of the area clip is compiled in, as the hydraulic cylinder's geometry is.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any, Literal

import casadi as ca
import numpy as np
from pydantic import Field

from ..description.messages import KeyedValueError, fmt_number
from ..description.types import Frozen, Positive, Range, Real
from .base import ActuatorKind, Command, Parameter, State, Values

# Bisection steps for the null pressure inside the plant's rest state: 2^-50 of the supply-exhaust
# interval, below a micro-pascal, at about 50 x 30 operations once per run.
NULL_ITERATIONS = 50


class CylinderActuator(Frozen):
    """Double-acting pneumatic cylinder on a pulley with a four-way servo-valve (seed 0.5.1, Table 1)."""

    type: Literal["pneumatic_cylinder"] = Field(description="actuator kind (relative degree 3)")
    displacement: Positive = Field(description="D = S l: piston area times pulley radius [m^3/rad, or m^2]")
    chamber_volume: Positive = Field(description="V0: volume of each chamber at q = 0, dead volume included [m^3]")
    gamma: Real = Field(1.405, gt=1.0, description="ratio of specific heats of the gas (> 1)")
    gas_constant: Positive = Field(286.0, description="specific gas constant r [J/(kg K)]")
    temperature: Positive = Field(293.15, description="gas temperature T [K]")
    supply_pressure: Positive = Field(description="supply pressure P_s, absolute [Pa]")
    exhaust_pressure: Positive = Field(description="exhaust pressure P_e, absolute [Pa]")
    underlap_area: Positive = Field(description="a_u: area of each orifice at i = 0 [m^2]")
    valve_area_gain: Positive = Field(description="k: orifice area per unit current [m^2/A]")
    current: Range = Field(description="servo-valve current range [A]")
    linearisation: Literal["null_point", "position"] = Field(
        "null_point",
        description="the law's model of this joint: null_point (constant J, B, E) or position (J, B, E times "
        "h(q) = V0^2/(V0^2 - D^2 q^2))",
    )


# Physical parameters in schema order: the plant's run-time layout.
PHYSICAL = (
    ("displacement", "m^3/rad", "cylinder displacement D = S l"),
    ("chamber_volume", "m^3", "cylinder chamber volume V0 at q = 0"),
    ("gamma", "-", "ratio of specific heats"),
    ("gas_constant", "J/(kg K)", "specific gas constant r"),
    ("temperature", "K", "gas temperature T"),
    ("supply_pressure", "Pa", "supply pressure (absolute)"),
    ("exhaust_pressure", "Pa", "exhaust pressure (absolute)"),
    ("underlap_area", "m^2", "valve orifice area at zero current a_u"),
    ("valve_area_gain", "m^2/A", "valve orifice area per ampere k"),
)
PHYSICAL_NAMES = tuple(key for key, _, _ in PHYSICAL)


# --------------------------------------------------------------------------- the gas and the valve


def critical_ratio(gamma: Any) -> Any:
    """x_cr = (2/(gamma+1))^(gamma/(gamma-1)): below this downstream/upstream ratio the flow is choked."""
    return (2.0 / (gamma + 1.0)) ** (gamma / (gamma - 1.0))


def orifice_flow(area: Any, p_from: Any, p_to: Any, p: Any) -> Any:
    """Mass flow [kg/s] through an orifice of effective area `area` from pressure p_from to p_to.

    Ideal gas, isentropic nozzle: choked below the critical ratio, the root form above it; the
    flow runs from the higher pressure, so it is negative when p_to > p_from. p: the physical
    parameters by name (gamma, gas_constant, temperature), floats or SX.
    """
    g = p.gamma
    up, down = ca.fmax(p_from, p_to), ca.fmin(p_from, p_to)
    ratio = ca.fmax(down / up, critical_ratio(g))
    # x^(2/g) - x^((g+1)/g) written as x^(1/g) sqrt(1 - x^((g-1)/g)); floored at 0 so that
    # rounding at x = 1 cannot take a root of a negative number.
    psi = ratio ** (1.0 / g) * ca.sqrt(ca.fmax(1.0 - ratio ** ((g - 1.0) / g), 0.0))
    scale = ca.sqrt(2.0 * g / ((g - 1.0) * p.gas_constant * p.temperature))
    return ca.sign(p_from - p_to) * area * up * scale * psi


def valve_areas(p: Any, i: Any, i_max: float) -> tuple[Any, Any]:
    """(opening, closing) orifice areas [m^2]: a_u + k i and a_u - k i, each clipped to [0, a_u + k i_max].

    For i > 0 the opening pair is supply -> P and N -> exhaust, the closing pair supply -> N and
    P -> exhaust; for i < 0 the roles swap by the sign of k i.
    """
    top = p.underlap_area + p.valve_area_gain * i_max
    opening = ca.fmin(ca.fmax(p.underlap_area + p.valve_area_gain * i, 0.0), top)
    closing = ca.fmin(ca.fmax(p.underlap_area - p.valve_area_gain * i, 0.0), top)
    return opening, closing


def chamber_flows(p: Any, i: Any, p_p: Any, p_n: Any, i_max: float) -> tuple[Any, Any]:
    """(m_dot_p, m_dot_n) [kg/s]: the net mass flow into chambers P and N at current i."""
    opening, closing = valve_areas(p, i, i_max)
    into_p = orifice_flow(opening, p.supply_pressure, p_p, p) - orifice_flow(closing, p_p, p.exhaust_pressure, p)
    into_n = orifice_flow(closing, p.supply_pressure, p_n, p) - orifice_flow(opening, p_n, p.exhaust_pressure, p)
    return into_p, into_n


def chamber_volumes(p: Any, q: Any) -> tuple[Any, Any]:
    """(V_p, V_n) = (V0 + D q, V0 - D q) [m^3]."""
    return p.chamber_volume + p.displacement * q, p.chamber_volume - p.displacement * q


def pressure_rates(p: Any, q: Any, qd: Any, p_p: Any, p_n: Any, i: Any, i_max: float) -> tuple[Any, Any]:
    """(P_p_dot, P_n_dot) [Pa/s] = gamma (r T m_dot - P V_dot) / V, V_dot_p = -V_dot_n = D qd."""
    m_p, m_n = chamber_flows(p, i, p_p, p_n, i_max)
    v_p, v_n = chamber_volumes(p, q)
    rt = p.gas_constant * p.temperature
    swept = p.displacement * qd
    return (p.gamma * (rt * m_p - p_p * swept) / v_p, p.gamma * (rt * m_n + p_n * swept) / v_n)


def null_pressure(p: Any, iterations: int = NULL_ITERATIONS) -> Any:
    """P0 [Pa]: where the supply orifice's inflow balances the exhaust orifice's outflow at i = 0.

    The inflow falls and the outflow rises with the chamber pressure on (P_e, P_s), so the
    balance is unique there; found by bisection, straight-line so that it prints as C.
    """
    lo, hi = p.exhaust_pressure, p.supply_pressure
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        filling = orifice_flow(p.underlap_area, p.supply_pressure, mid, p) > orifice_flow(
            p.underlap_area, mid, p.exhaust_pressure, p)
        lo, hi = ca.if_else(filling, mid, lo), ca.if_else(filling, hi, mid)
    return 0.5 * (lo + hi)


def position_factor(ratio: float, q: Any) -> Any:
    """h(q) = 1 / (1 - (D q / V0)^2) = (V0/2)(1/V_p + 1/V_n): J, B, E at q over their null-point values."""
    return 1.0 / (1.0 - (ratio * q) ** 2)


def max_current(joint: Any) -> float:
    """i_max of the area clip: the larger magnitude of the current range [A] (a generation constant)."""
    r = joint.actuator.current
    return max(abs(float(r.min)), abs(float(r.max)))


# --------------------------------------------------------------------------- the linearisation


@lru_cache(maxsize=None)
def linearisation_function(i_max: float) -> ca.Function:
    """(physical (9,) in PHYSICAL order, q) -> (P0, J, B, E): the plant linearised at the null point at q.

    J = d tau_dot / d i, E = -d tau_dot / d qd and B = -d tau_dot / d tau along the differential
    mode (dP_p = -dP_n = dtau / (2 D)), at qd = 0, i = 0, P_p = P_n = P0, by CasADi's exact
    derivatives of :func:`pressure_rates` (tau_dot = D (P_p_dot - P_n_dot)).
    """
    phys = ca.SX.sym("physical", len(PHYSICAL_NAMES))
    p = Values(**{name: phys[k] for k, name in enumerate(PHYSICAL_NAMES)})
    q, qd, i, p_p, p_n = (ca.SX.sym(s) for s in ("q", "qd", "i", "P_p", "P_n"))
    rp, rn = pressure_rates(p, q, qd, p_p, p_n, i, i_max)
    tau_dot = p.displacement * (rp - rn)
    grad = ca.jacobian(tau_dot, ca.vertcat(i, qd, p_p, p_n))
    p0 = null_pressure(p)
    at = {"qd": 0.0, "i": 0.0, "P_p": p0, "P_n": p0}
    grad0 = ca.substitute(grad, ca.vertcat(qd, i, p_p, p_n), ca.vertcat(*at.values()))
    j, e = grad0[0], -grad0[1]
    b = -(grad0[2] - grad0[3]) / (2.0 * p.displacement)
    return ca.Function("cylinder_linearisation", [phys, q], [p0, j, b, e], ["physical", "q"], ["P0", "J", "B", "E"])


def physical_vector(p: Any) -> list[float]:
    """The physical values of a namespace or actuator section, in PHYSICAL order."""
    return [float(getattr(p, name)) for name in PHYSICAL_NAMES]


def linearise(joint: Any, q: np.ndarray, physical: Any | None = None) -> dict[str, np.ndarray]:
    """{"P0", "J", "B", "E"}: (N,) each at positions q (N,), from `physical` (default the file's values)."""
    q = np.atleast_1d(np.asarray(q, dtype=float))
    fn = linearisation_function(max_current(joint)).map(len(q))
    vec = np.array(physical_vector(physical if physical is not None else joint.actuator)).reshape(-1, 1)
    out = fn(np.repeat(vec, len(q), axis=1), q.reshape(1, -1))
    return {name: np.asarray(v).reshape(-1) for name, v in zip(("P0", "J", "B", "E"), out)}


# --------------------------------------------------------------------------- the kind

FORMAT_DOC = """\
**`type: pneumatic_cylinder`** — pneumatics from first principles (seed appendix 0.5.1, Table 1),
relative degree 3: per joint a double-acting cylinder on a pulley, displacement `D = S l`, chamber
volumes `V0 ± D q`, torque `τ = D (P_p − P_n)`, adiabatic chambers `Ṗ = γ (r T ṁ − P V̇)/V` and a
four-way servo-valve whose four orifices have areas `a_u ± k i` clipped to `[0, a_u + k i_max]`,
each with the choked/unchoked ideal-gas (Sanville) flow law. The plant integrates
`(q, q̇, P_p, P_n)`; smcgen derives `J`, `B`, `E` of the law by linearising it at its null point
(`P_p = P_n = P0`, `q = 0`, `i = 0`), and `smcgen check` reports them with their range over the
joint range (see [pneumatic_cylinder.md](pneumatic_cylinder.md)). The command is the valve current in A.

| key | type | unit | default | meaning |
|---|---|---|---|---|
| `displacement` | number > 0 | m³/rad (m² on a prismatic joint) | required | `D = S l`: piston area times pulley radius |
| `chamber_volume` | number > 0 | m³ | required | `V0`: each chamber's volume at `q = 0`, dead volume included |
| `gamma` | number > 1 | | 1.405 | ratio of specific heats `γ` |
| `gas_constant` | number > 0 | J/(kg K) | 286 | specific gas constant `r` |
| `temperature` | number > 0 | K | 293.15 | gas temperature `T` |
| `supply_pressure` | number > 0 | Pa (absolute) | required | `P_s` |
| `exhaust_pressure` | number > 0 | Pa (absolute) | required | `P_e`, below `P_s` |
| `underlap_area` | number > 0 | m² | required | `a_u`: each orifice's area at `i = 0` |
| `valve_area_gain` | number > 0 | m²/A | required | `k`: orifice area per ampere |
| `current` | mapping of numbers `min`, `max` | A | required | servo-valve current range, min < max; the command is saturated to it, `i_max` = the larger magnitude |
| `linearisation` | `null_point` or `position` | | `null_point` | the law's model of the joint: the null-point `J, B, E`, or each times `h(q) = V0²/(V0² − D² q²)` |

`controller.nominal.scale` keys `J`, `B`, `E` act on the derived values as on `type: pneumatic`.
Checks beyond the types, each a one-line error:

- **Revolute or prismatic joints with a position range.** The chambers must keep a positive
  volume: `D max|q| < V0` over `limits.position`.
- **Exhaust below supply**, so that a null point exists.
- **Supply pressure against the load** (checked when the model is built): the torque range
  `|τ| ≤ D (P_s − P_e)` must cover the gravity torque `|G_j(q)|` over the joint range, on the grid of
  `type: hydraulic`.
"""


class PneumaticCylinder(ActuatorKind):
    """The first-principles pneumatic kind: states P_p, P_n, command i [A], J, B, E derived at the null point."""

    name = "pneumatic_cylinder"
    schema = CylinderActuator
    relative_degree = 3
    command = Command("servo-valve current", "current", "A", "mA", 1e3)
    # Chamber pressures are 1e5 .. 1e6 Pa: their absolute tolerance is larger than q's.
    state = State("P_p", "Pa", 1e6)
    more_states = (State("P_n", "Pa", 1e6),)
    physical = tuple(Parameter(key, unit, doc) for key, unit, doc in PHYSICAL)
    nominal = (
        Parameter("J", "N m/(A s)", "nominal J of the cylinder's null-point linearisation", scale="J"),
        Parameter("B", "1/s", "nominal B of the cylinder's null-point linearisation", scale="B"),
        Parameter("E", "N m/rad", "nominal E of the cylinder's null-point linearisation", scale="E"),
    )
    scales = {
        "J": "factor on the cylinder's null-point J",
        "B": "factor on the cylinder's null-point B",
        "E": "factor on the cylinder's null-point E",
    }
    uncertain = {"supply_pressure": "the cylinder supply pressure", "temperature": "the cylinder gas temperature",
                 "displacement": "the cylinder displacement D", "chamber_volume": "the cylinder chamber volume V0",
                 "underlap_area": "the cylinder valve underlap area", "valve_area_gain": "the cylinder valve area gain"}
    gain_scale = "J"
    gain_parameter = "J"
    checks_load = True
    plant_doc = (
        "Pneumatic cylinder (seed 0.5.1), state (q, qd, P_p, P_n): M qdd = D (P_p - P_n) - C qd - G - Fv,\n"
        " * P_dot = gamma (r T m_dot - P V_dot) / V, V = V0 +- D q, m_dot through four orifices a_u +- k u (ideal gas)."
    )
    rest_doc = ", the chamber pressures P0 +- G(q0)/(2 D) about the null pressure P0"
    format_doc = FORMAT_DOC

    def ident_torque_of(self, joint: Any, q: np.ndarray, states: dict[str, np.ndarray], u: np.ndarray) -> np.ndarray | None:
        """D (P_p - P_n) when the log gives both chamber pressures [Pa] (the plant's torque, torque() above)."""
        if "P_p" in states and "P_n" in states:
            return joint.actuator.displacement * (states["P_p"] - states["P_n"])
        return None

    def check_joint(self, joint: Any) -> None:
        act = joint.actuator
        if joint.type not in ("revolute", "prismatic"):
            raise KeyedValueError(
                "actuator.type", f"a pneumatic cylinder drives a revolute or prismatic joint with a position range; "
                                 f"{joint.type} joints are not supported")
        if act.exhaust_pressure >= act.supply_pressure:
            raise KeyedValueError(
                "actuator.exhaust_pressure",
                f"{fmt_number(act.exhaust_pressure)} Pa is not below the supply pressure "
                f"{fmt_number(act.supply_pressure)} Pa: the valve has no null point")
        if joint.limits is None or joint.limits.position is None:
            raise KeyedValueError("limits.position", "a pneumatic cylinder joint needs a position range "
                                                     "(the chamber volumes V0 +- D q must stay positive)")
        lo, hi = joint.limits.position
        reach = act.displacement * max(abs(lo), abs(hi))
        if reach >= act.chamber_volume:
            raise KeyedValueError(
                "actuator.chamber_volume",
                f"{fmt_number(act.chamber_volume)} m^3 is not above D max|q| = {fmt_number(reach)} m^3 over the joint "
                f"range [{fmt_number(lo)}, {fmt_number(hi)}]: a chamber volume V0 +- D q would reach zero")

    def torque_bound(self, joint: Any) -> float:
        """D (P_s - P_e): both chambers' pressures stay between exhaust and supply."""
        act = joint.actuator
        return act.displacement * (act.supply_pressure - act.exhaust_pressure)

    def load_problem(self, joint: Any, q: np.ndarray, gravity: np.ndarray, grid: np.ndarray) -> tuple[str, str] | None:
        """Torque range |tau| <= D (P_s - P_e) (pressures stay between exhaust and supply) against |G_j(q)|."""
        act = joint.actuator
        g = np.abs(gravity)
        cap = act.displacement * (act.supply_pressure - act.exhaust_pressure)
        w = int(np.argmax(g))
        if g[w] < cap:
            return None
        return "supply_pressure", (
            f"too low to hold the robot against gravity: at q = [{', '.join(f'{v:.4g}' for v in grid[w])}] "
            f"the gravity torque {g[w]:.4g} N m needs a pressure difference {g[w] / act.displacement:.4g} Pa but the "
            f"cylinder's torque range is D (P_s - P_e) = {cap:.4g} N m")

    def nominal_values(self, joint: Any, physical: Values) -> dict[str, Any]:
        lin = linearise(joint, np.zeros(1), physical)
        return {name: float(lin[name][0]) for name in ("J", "B", "E")}

    # ----------------------------------------------------------------- plant: a = (P_p, P_n)

    def torque(self, joint: Any, q: Any, a: Any, u: Any, p: Values) -> Any:
        return p.displacement * (a[0] - a[1])

    def state_rate(self, joint: Any, q: Any, qd: Any, a: Any, u: Any, p: Values) -> Any:
        return ca.vertcat(*pressure_rates(p, q, qd, a[0], a[1], u, max_current(joint)))

    def rest_state(self, joint: Any, q0: Any, torque: Any, p: Values) -> Any:
        """P0 +- torque / (2 D): the null pressures shifted to balance `torque` (exact at zero load)."""
        p0, half = null_pressure(p), torque / (2.0 * p.displacement)
        return ca.vertcat(p0 + half, p0 - half)

    # ----------------------------------------------------------------- law

    def _factor(self, joint: Any, q: Any) -> Any:
        act = joint.actuator
        if act.linearisation == "null_point":
            return 1.0
        return position_factor(act.displacement / act.chamber_volume, q)

    def b_e(self, joint: Any, nom: Values, q: Any, qd: Any) -> tuple[Any, Any]:
        h = self._factor(joint, q)
        return nom.B * h, nom.E * h

    def input_gain(self, joint: Any, nom: Values, q: Any, tau: Any, sign: Any) -> Any:
        return nom.J * self._factor(joint, q)

    def constant_input_gain(self, joint: Any, nom: Values) -> Any:
        """The null-point J (the smallest over the range: h(q) >= 1)."""
        return nom.J

    # ----------------------------------------------------------------- analysis

    def linearisation(self, joint: Any, q: np.ndarray) -> dict[str, np.ndarray] | None:
        lin = linearise(joint, q)
        return {name: lin[name] for name in ("J", "B", "E")}


KIND = PneumaticCylinder()

