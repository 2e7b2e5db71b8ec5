"""Pressure and torque sensors: the measured actuator torque (docs/rig.md).

τ_m = round((τ + o + σ w)/r) r with w standard normal (seeded), no rounding where r = 0. A
pressure sensor measures the torque of a fluid-power joint (the law's τ is the differential
pressure times the lever arm), a torque sensor that of a direct-torque joint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

Array = np.ndarray


@dataclass(frozen=True)
class Sensor:
    """noise σ, resolution r, offset o (n,) each."""

    noise: Array
    resolution: Array
    offset: Array

    def measure(self, tau: Array, rng: np.random.Generator) -> Array:
        """τ_m (n,) of the true τ (n,); draws n normals from rng."""
        raw = tau + self.offset + self.noise * rng.standard_normal(tau.shape)
        r = self.resolution
        return np.where(r > 0, np.round(raw / np.where(r > 0, r, 1.0)) * r, raw)
