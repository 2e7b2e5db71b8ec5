"""The robot file's `rig` section: what the test rig adds to the ideal plant (docs/rig.md).

Like `scenario` and `uncertainty` it never changes the generated controller; `smcgen simulate`,
`robustness`, `tune`, `check` and the C batch simulator read it (through smcgen.rig). The keys
and their meaning:

- valve: ``{time_constant: T}`` (first order, T i̇_v = i − i_v) or ``{frequency: f, damping: ζ}``
  (second order, ï_v = ω² (i − i_v) − 2ζω i̇_v, ω = 2π f), optional ``rate_limit`` (|i̇_v| bound,
  command unit per second): the command that reaches the actuator, starting at rest (0);
- delay: d ≥ 0 [s]: the command computed at t_k acts from t_k + d;
- encoder: ``{counts: N}`` per revolution (per metre on prismatic joints): q_m = round(q/Δ) Δ,
  Δ = 2π/N (1/N); measured q̇, q̈ are backward differences of q_m (zero at the first sample);

valve's keys, delay and encoder.counts are per joint: one value for all joints or a list of one per
joint, ``null`` in a list meaning none for that joint (no valve: the command acts directly, an
electric wrist say; no delay; exact q, q̇, q̈). A joint's valve is first order where its
time_constant is given, second order where its frequency (and damping) is, none where neither;
- pressure_sensor / torque_sensor: ``{noise: σ, resolution: r, offset: o}`` on the measured
  actuator torque τ [N m or N] of fluid-power / torque joints;
- friction: ``{coulomb: F_c, stribeck: F_s, stribeck_velocity: v_s}`` per joint, the torque
  (F_c + (F_s − F_c) exp(−(q̇/v_s)²)) tanh(q̇/10⁻³) added to the true plant only;
- jitter: j [s]: sample k is taken at k T_s + δ_k, δ_k uniform in [0, j] (seeded by `seed`).
"""

from __future__ import annotations

from typing import Annotated, Any, Optional, Union

from pydantic import Field, Strict, model_validator

from .. import actuators
from .perjoint import check_len as _check_len
from .perjoint import moving
from .messages import KeyedValueError, fmt_number
from .types import Frozen, NonNegative, PerJointNonNegative, PerJointPositive, PerJointReal, Positive, Share, expand

# Per joint, where null means none for that joint (a joint without a valve, delay or encoder).
PerJointOptionalPositive = Union[Positive, list[Optional[Positive]]]
PerJointOptionalNonNegative = Union[NonNegative, list[Optional[NonNegative]]]
VALVE_KEYS = ("time_constant", "frequency", "damping", "rate_limit")


class Valve(Frozen):
    """The valve between the controller's command and the actuator: first or second order."""

    time_constant: PerJointOptionalPositive | None = Field(None, description="first order: time constant T [s]")
    frequency: PerJointOptionalPositive | None = Field(None, description="second order: natural frequency f [Hz]")
    damping: PerJointOptionalPositive | None = Field(
        None, description="second order: damping ratio ζ (with frequency)")
    rate_limit: PerJointOptionalPositive | None = Field(
        None, description="bound on the rate of the valve's output [command unit/s] (default none)"
    )

    @model_validator(mode="after")
    def _one_order(self) -> "Valve":
        # One value for every joint is checked here; per-joint lists joint by joint in check_rig,
        # which knows the joints' names.
        if self.time_constant is None and self.frequency is None:
            raise ValueError("give time_constant (first order) or frequency and damping (second order), one of them")
        scalar = all(not isinstance(getattr(self, k), list) for k in VALVE_KEYS)
        if scalar and self.time_constant is not None and self.frequency is not None:
            raise ValueError("give time_constant (first order) or frequency and damping (second order), one of them")
        if scalar and self.frequency is not None and self.damping is None:
            raise KeyedValueError("damping", "a second-order valve needs its damping ratio (with frequency)")
        if scalar and self.time_constant is not None and self.damping is not None:
            raise KeyedValueError("damping", "only a second-order valve (frequency) has a damping ratio")
        return self

    def per_joint(self, n: int) -> dict[str, tuple[float | None, ...]]:
        """Each key as n values, None where that joint has none."""
        return {k: optional_per_joint(getattr(self, k), n) for k in VALVE_KEYS}


def optional_per_joint(value: Any, n: int) -> tuple[float | None, ...]:
    """A scalar, a list with nulls, or None (none anywhere) as n floats or None."""
    if value is None:
        return (None,) * n
    if isinstance(value, list):
        return tuple(None if v is None else float(v) for v in value)
    return expand(value, n)


class Encoder(Frozen):
    """Quantised position; measured velocity and acceleration by backward differences."""

    counts: PerJointOptionalPositive = Field(
        description="counts per revolution (per metre on prismatic joints); null: that joint's q exact")


class Sensor(Frozen):
    """A measured actuator torque: τ_m = round((τ + o + σ w)/r) r, w standard normal (seeded)."""

    noise: PerJointNonNegative = Field(0.0, description="standard deviation σ [N m or N]")
    resolution: PerJointNonNegative = Field(0.0, description="quantisation step r [N m or N] (0: none)")
    offset: PerJointReal = Field(0.0, description="constant offset o [N m or N]")


class RigFriction(Frozen):
    """Coulomb and Stribeck friction of the real joint, on the true plant only."""

    coulomb: PerJointNonNegative = Field(description="Coulomb level F_c [N m or N]")
    stribeck: PerJointNonNegative | None = Field(
        None, description="break-away level F_s [N m or N] (default F_c: no Stribeck peak)"
    )
    stribeck_velocity: PerJointPositive = Field(0.05, description="Stribeck velocity v_s [rad/s or m/s]")


class Rig(Frozen):
    """What the test rig adds to the plant the controller was designed from (docs/rig.md)."""

    valve: Valve | None = Field(None, description="valve dynamics between command and actuator (default none)")
    delay: PerJointOptionalNonNegative = Field(
        0.0, description="the command computed at t_k acts from t_k + delay [s] (per joint; null: none)")
    encoder: Encoder | None = Field(None, description="position quantisation (default exact q, qd, qdd)")
    pressure_sensor: Sensor | None = Field(None, description="measured torque of fluid-power joints")
    torque_sensor: Sensor | None = Field(None, description="measured torque of direct-torque joints")
    friction: RigFriction | None = Field(None, description="friction added to the true plant (default none)")
    jitter: NonNegative = Field(0.0, description="sample k is taken at k T_s + U[0, jitter] [s]")
    seed: Annotated[int, Strict(), Field(ge=0)] = Field(0, description="seed of the jitter and sensor noise")


PerJointShare = Union[Share, list[Share]]


class RigUncertainty(Frozen):
    """Relative half-widths r of rig values: value × [1 − r, 1 + r]; one number draws one factor
    for every joint, a list one factor per joint."""

    valve: PerJointShare = Field(0.0, description="on the valve's time constant, or its frequency")
    damping: PerJointShare = Field(0.0, description="on the second-order valve's damping ratio")
    delay: PerJointShare = Field(0.0, description="on the delay")
    friction: PerJointShare = Field(0.0, description="on the rig friction's levels F_c, F_s")


def check_rig(robot: Any, rig: Rig) -> None:
    """Per-joint lengths, sensors that match the joints' kinds, jitter below the sample time."""
    joints = [j for _, j in moving(robot)]
    n = len(joints)
    _check_len(rig.delay, n, "rig.delay")
    if rig.valve is not None:
        _check_valves(rig.valve, [j.name for j in joints])
    for block, names in (("encoder", ("counts",)), ("pressure_sensor", ("noise", "resolution", "offset")),
                         ("torque_sensor", ("noise", "resolution", "offset")),
                         ("friction", ("coulomb", "stribeck", "stribeck_velocity"))):
        section = getattr(rig, block)
        for name in names if section is not None else ():
            _check_len(getattr(section, name), n, f"rig.{block}.{name}")
    kinds = [actuators.kind_of(j) for j in joints if j.actuator is not None]
    fluid = any(k.state is not None for k in kinds)
    direct = any(k.state is None for k in kinds)
    if rig.pressure_sensor is not None and not fluid:
        raise KeyedValueError("rig.pressure_sensor", "no joint is pneumatic or hydraulic (a torque joint has torque_sensor)")
    if rig.torque_sensor is not None and not direct:
        raise KeyedValueError("rig.torque_sensor", "no joint is driven by direct torque (fluid-power joints have pressure_sensor)")
    ctl = robot.controller
    if ctl is not None and rig.jitter >= ctl.sample_time:
        raise KeyedValueError("rig.jitter", f"{fmt_number(rig.jitter)} s is not below the sample time "
                              f"{fmt_number(ctl.sample_time)} s")


def _check_valves(valve: Valve, names: list[str]) -> None:
    """Per joint: first order (time_constant), second order (frequency and damping) or none."""
    n = len(names)
    for key in VALVE_KEYS:
        _check_len(getattr(valve, key), n, f"rig.valve.{key}")
    per = valve.per_joint(n)
    for j, name in enumerate(names):
        T, f, zeta, rate = (per[k][j] for k in VALVE_KEYS)
        if T is not None and f is not None:
            raise KeyedValueError("rig.valve", f"joint {name!r}: give time_constant (first order) or frequency "
                                  "(second order), not both")
        if f is not None and zeta is None:
            raise KeyedValueError("rig.valve.damping", f"joint {name!r}: a second-order valve needs its damping "
                                  "ratio (with frequency)")
        if f is None and zeta is not None:
            raise KeyedValueError("rig.valve.damping", f"joint {name!r}: only a second-order valve (frequency) "
                                  "has a damping ratio")
        if T is None and f is None and rate is not None:
            raise KeyedValueError("rig.valve.rate_limit", f"joint {name!r} has no valve (null time_constant and "
                                  "frequency) to limit")
