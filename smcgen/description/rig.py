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
- pressure_sensor / torque_sensor: ``{noise: σ, resolution: r, offset: o}`` on the measured
  actuator torque τ [N m or N] of fluid-power / torque joints;
- friction: ``{coulomb: F_c, stribeck: F_s, stribeck_velocity: v_s}`` per joint, the torque
  (F_c + (F_s − F_c) exp(−(q̇/v_s)²)) tanh(q̇/10⁻³) added to the true plant only;
- jitter: j [s]: sample k is taken at k T_s + δ_k, δ_k uniform in [0, j] (seeded by `seed`).
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import Field, Strict, model_validator

from .. import actuators
from .perjoint import check_len as _check_len
from .perjoint import moving
from .messages import KeyedValueError, fmt_number
from .types import Frozen, NonNegative, PerJointNonNegative, PerJointPositive, PerJointReal, Positive, Share


class Valve(Frozen):
    """The valve between the controller's command and the actuator: first or second order."""

    time_constant: Positive | None = Field(None, description="first order: time constant T [s]")
    frequency: Positive | None = Field(None, description="second order: natural frequency f [Hz]")
    damping: Positive | None = Field(None, description="second order: damping ratio ζ (with frequency)")
    rate_limit: Positive | None = Field(
        None, description="bound on the rate of the valve's output [command unit/s] (default none)"
    )

    @model_validator(mode="after")
    def _one_order(self) -> "Valve":
        if (self.time_constant is None) == (self.frequency is None):
            raise ValueError("give time_constant (first order) or frequency and damping (second order), one of them")
        if self.frequency is not None and self.damping is None:
            raise KeyedValueError("damping", "a second-order valve needs its damping ratio (with frequency)")
        if self.time_constant is not None and self.damping is not None:
            raise KeyedValueError("damping", "only a second-order valve (frequency) has a damping ratio")
        return self


class Encoder(Frozen):
    """Quantised position; measured velocity and acceleration by backward differences."""

    counts: PerJointPositive = Field(description="counts per revolution (per metre on prismatic joints)")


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
    delay: NonNegative = Field(0.0, description="the command computed at t_k acts from t_k + delay [s]")
    encoder: Encoder | None = Field(None, description="position quantisation (default exact q, qd, qdd)")
    pressure_sensor: Sensor | None = Field(None, description="measured torque of fluid-power joints")
    torque_sensor: Sensor | None = Field(None, description="measured torque of direct-torque joints")
    friction: RigFriction | None = Field(None, description="friction added to the true plant (default none)")
    jitter: NonNegative = Field(0.0, description="sample k is taken at k T_s + U[0, jitter] [s]")
    seed: Annotated[int, Strict(), Field(ge=0)] = Field(0, description="seed of the jitter and sensor noise")


class RigUncertainty(Frozen):
    """Relative half-widths r of rig values (scalars): value × [1 − r, 1 + r]."""

    valve: Share = Field(0.0, description="on the valve's time constant, or its frequency")
    damping: Share = Field(0.0, description="on the second-order valve's damping ratio")
    delay: Share = Field(0.0, description="on the delay")
    friction: Share = Field(0.0, description="on the rig friction's levels F_c, F_s")


def check_rig(robot: Any, rig: Rig) -> None:
    """Per-joint lengths, sensors that match the joints' kinds, jitter below the sample time."""
    joints = [j for _, j in moving(robot)]
    n = len(joints)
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
