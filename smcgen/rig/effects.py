"""The rig as numbers: what smcgen's simulators add to the ideal plant (docs/rig.md).

:class:`RigEffects` is the one interface every simulator reads (the reference integrator, the
C batch simulator, robustness, tune, check, and a plant FMU): built from the robot file's `rig`
section (or `smcgen simulate --rig`), scaled by uncertainty draws, and asked

- valve (smcgen.rig.valve.Valve or None): extra plant states between command and actuator;
- delay [s]: the command computed at t_k acts from t_k + delay (smcgen.rig.delay);
- encoder_step (n,) or None: q quantised, q̇ and q̈ by differences (smcgen.rig.encoder);
- sensor (smcgen.rig.sensor.Sensor or None): the measured actuator torque;
- plant_values(): the friction as the plant's parameters rig_coulomb, rig_stribeck,
  rig_stribeck_velocity (smcgen.rig.friction);
- jitter [s], seed: sample instants k T_s + U[0, jitter] (smcgen.rig.jitter).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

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
    delay: float = 0.0
    encoder_step: Array | None = None  # (n,) Δ per joint
    sensor: Sensor | None = None
    coulomb: Array | None = None  # (n,) F_c, F_s, v_s of the rig friction
    stribeck: Array | None = None
    stribeck_velocity: Array | None = None
    jitter: float = 0.0
    seed: int = 0

    @property
    def ideal(self) -> bool:
        """True when the rig adds nothing (the simulators then run their plain loop)."""
        return (self.valve is None and self.delay == 0.0 and self.encoder_step is None and self.sensor is None
                and self.coulomb is None and self.jitter == 0.0)

    @property
    def timed(self) -> bool:
        """True when the loop's timing changes (valve states, delay events or jitter)."""
        return self.valve is not None or self.delay > 0.0 or self.jitter > 0.0

    def plant_values(self) -> dict[str, Array]:
        """The plant's rig friction parameters (n,) each (empty without friction)."""
        if self.coulomb is None:
            return {}
        return dict(zip(_friction.FIELDS, (self.coulomb, self.stribeck, self.stribeck_velocity)))

    def scaled(self, valve: float = 1.0, damping: float = 1.0, delay: float = 1.0, friction: float = 1.0) -> "RigEffects":
        """The rig with factors on the valve's time constant or frequency, its ζ, the delay and the friction levels."""
        out = replace(self, delay=self.delay * delay,
                      valve=None if self.valve is None else self.valve.scaled(valve, damping))
        if self.coulomb is not None:
            out = replace(out, coulomb=self.coulomb * friction, stribeck=self.stribeck * friction)
        return out

    def describe(self) -> str:
        """One line for reports: the effects present."""
        parts = []
        if self.valve is not None:
            v = self.valve
            parts.append(f"valve T = {v.time_constant:g} s" if v.order == 1 else
                         f"valve {v.omega / (2 * np.pi):g} Hz ζ {v.damping:g}")
        if self.delay:
            parts.append(f"delay {self.delay:g} s")
        if self.encoder_step is not None:
            parts.append("encoder Δ " + "/".join(f"{s:.3g}" for s in self.encoder_step))
        if self.coulomb is not None:
            parts.append("friction F_c " + "/".join(f"{c:g}" for c in self.coulomb))
        if self.sensor is not None:
            parts.append("torque sensor")
        if self.jitter:
            parts.append(f"jitter {self.jitter:g} s")
        return ", ".join(parts) or "none"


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
        valve=None if section.valve is None else Valve.from_section(section.valve),
        delay=float(section.delay),
        encoder_step=None if section.encoder is None else count_steps(per(section.encoder.counts), prismatic),
        sensor=None if sensor_sec is None else Sensor(per(sensor_sec.noise), per(sensor_sec.resolution),
                                                     per(sensor_sec.offset)),
        coulomb=None if fr is None else per(fr.coulomb),
        stribeck=None if fr is None else per(fr.coulomb if fr.stribeck is None else fr.stribeck),
        stribeck_velocity=None if fr is None else per(fr.stribeck_velocity),
        jitter=float(section.jitter),
        seed=int(section.seed),
    )


def rig_of(description: Any) -> RigEffects:
    """The robot file's own rig (ideal without a `rig` section)."""
    return effects_of(description.rig, description)
