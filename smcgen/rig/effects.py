"""The rig as numbers: what smcgen's simulators add to the ideal plant (docs/rig.md).

:class:`RigEffects` is the one interface every simulator reads (the reference integrator, the
C batch simulator, robustness, tune, check, and a plant FMU): built from the robot file's `rig`
section (or `smcgen simulate --rig`), scaled by uncertainty draws, and asked

- valve (smcgen.rig.valve.Valve or None): extra plant states between command and actuator, per
  joint (a joint may have none);
- delay (n,) [s]: joint j's command computed at t_k acts from t_k + delay_j (smcgen.rig.delay);
- encoder_step (n,) or None: q quantised, q̇ and q̈ by differences (smcgen.rig.encoder), 0 where
  a joint's q is exact;
- sensor (smcgen.rig.sensor.Sensor or None): the measured actuator torque;
- plant_values(): the friction as the plant's parameters rig_coulomb, rig_stribeck,
  rig_stribeck_velocity (smcgen.rig.friction);
- jitter [s], seed: sample instants k T_s + U[0, jitter] (smcgen.rig.jitter).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..description.rig import optional_per_joint
from ..description.types import expand
from . import friction as _friction
from .encoder import count_steps
from .sensor import Sensor
from .valve import Valve

Array = np.ndarray


@dataclass(frozen=True)
class RigEffects:
    """One rig, for n joints. The default (no argument) is the ideal plant."""

    n: int
    valve: Valve | None = None
    delay: Any = 0.0  # (n,) [s] per joint; a scalar is every joint's
    encoder_step: Array | None = None  # (n,) Δ per joint, 0: exact
    sensor: Sensor | None = None
    coulomb: Array | None = None  # (n,) F_c, F_s, v_s of the rig friction
    stribeck: Array | None = None
    stribeck_velocity: Array | None = None
    jitter: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "delay", np.broadcast_to(np.asarray(self.delay, dtype=float), (self.n,)).copy())

    @property
    def delayed(self) -> bool:
        """True when any joint's command is delayed."""
        return bool(np.any(self.delay > 0.0))

    @property
    def uniform_delay(self) -> float | None:
        """The one delay of every joint, or None when they differ."""
        return float(self.delay[0]) if np.all(self.delay == self.delay[0]) else None

    @property
    def ideal(self) -> bool:
        """True when the rig adds nothing (the simulators then run their plain loop)."""
        return (self.valve is None and not self.delayed and self.encoder_step is None and self.sensor is None
                and self.coulomb is None and self.jitter == 0.0)

    @property
    def timed(self) -> bool:
        """True when the loop's timing changes (valve states, delay events or jitter)."""
        return self.valve is not None or self.delayed or self.jitter > 0.0

    def joint(self, j: int) -> "RigEffects":
        """Joint j's valve and delay alone, on an n-joint robot (the others ideal): what check asks
        of each joint."""
        valve = None
        if self.valve is not None and self.valve.order[j]:
            keep = lambda vals, zero: tuple(v if k == j else zero for k, v in enumerate(vals))  # noqa: E731
            v = self.valve
            valve = Valve(keep(v.order, 0), keep(v.time_constant, 0.0), keep(v.omega, 0.0), keep(v.damping, 0.0),
                          keep(v.rate_limit, np.inf))
        return RigEffects(self.n, valve=valve, delay=np.where(np.arange(self.n) == j, self.delay, 0.0))

    def plant_values(self) -> dict[str, Array]:
        """The plant's rig friction parameters (n,) each (empty without friction)."""
        if self.coulomb is None:
            return {}
        return dict(zip(_friction.FIELDS, (self.coulomb, self.stribeck, self.stribeck_velocity)))

    def scaled(self, valve: Any = 1.0, damping: Any = 1.0, delay: Any = 1.0, friction: Any = 1.0) -> "RigEffects":
        """The rig with factors (scalars or (n,) per joint) on the valves' time constants or
        frequencies, their ζ, the delays and the friction levels."""
        out = replace(self, delay=self.delay * delay,
                      valve=None if self.valve is None else self.valve.scaled(valve, damping))
        if self.coulomb is not None:
            out = replace(out, coulomb=self.coulomb * friction, stribeck=self.stribeck * friction)
        return out

    def describe(self) -> str:
        """One line for reports: the effects present."""
        parts = []
        if self.valve is not None:
            parts.append(self.valve.describe())
        if self.delayed:
            d = self.uniform_delay
            parts.append(f"delay {d:g} s" if d is not None else "delay " + "/".join(f"{v:g}" for v in self.delay) + " s")
        if self.encoder_step is not None:
            parts.append("encoder Δ " + "/".join(f"{s:.3g}" if s > 0 else "exact" for s in self.encoder_step))
        if self.coulomb is not None:
            parts.append("friction F_c " + "/".join(f"{c:g}" for c in self.coulomb))
        if self.sensor is not None:
            parts.append("torque sensor")
        if self.jitter:
            parts.append(f"jitter {self.jitter:g} s")
        return ", ".join(parts) or "none"


# The C simulators' rig row, per joint (templates/rig_core.c.j2): valve order, T, ω, ζ, rate
# limit (0: none), delay, encoder step (0: exact).
ROW = 7


def rig_row(rig: RigEffects) -> Array:
    """(7 n,) the C simulators' rig row of one rig."""
    row = np.zeros((rig.n, ROW))
    if rig.valve is not None:
        row[:, :5] = rig.valve.as_rows()
    row[:, 5] = rig.delay
    if rig.encoder_step is not None:
        row[:, 6] = rig.encoder_step
    return row.reshape(-1)


def effects_of(section: Any, description: Any) -> RigEffects:
    """RigEffects of a validated `rig` section (smcgen.description.rig.Rig, or None: ideal)."""
    n = len(description.joints)
    if section is None:
        return RigEffects(n)
    per = lambda v: np.array(expand(v, n))  # noqa: E731
    prismatic = np.array([j.type == "prismatic" for j in description.joints])
    sensor_sec = section.pressure_sensor or section.torque_sensor
    fr = section.friction
    return RigEffects(
        n=n,
        valve=None if section.valve is None else Valve.from_section(section.valve, n),
        delay=np.array([d or 0.0 for d in optional_per_joint(section.delay, n)]),
        encoder_step=None if section.encoder is None else _steps(section.encoder.counts, n, prismatic),
        sensor=None if sensor_sec is None else Sensor(per(sensor_sec.noise), per(sensor_sec.resolution),
                                                     per(sensor_sec.offset)),
        coulomb=None if fr is None else per(fr.coulomb),
        stribeck=None if fr is None else per(fr.coulomb if fr.stribeck is None else fr.stribeck),
        stribeck_velocity=None if fr is None else per(fr.stribeck_velocity),
        jitter=float(section.jitter),
        seed=int(section.seed),
    )


def _steps(counts: Any, n: int, prismatic: Array) -> Array | None:
    """Δ (n,), 0 where a joint has no encoder (null counts); None when no joint has one."""
    per = optional_per_joint(counts, n)
    if all(c is None for c in per):
        return None
    have = np.array([c is not None for c in per])
    steps = count_steps(np.array([c if c is not None else 1.0 for c in per]), prismatic)
    return np.where(have, steps, 0.0)


def rig_of(description: Any) -> RigEffects:
    """The robot file's own rig (ideal without a `rig` section)."""
    return effects_of(description.rig, description)
