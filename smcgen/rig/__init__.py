"""Rig effects: the plant as a test rig has it (docs/rig.md).

One module per effect: valve (first/second order, rate limit), delay, encoder, sensor
(pressure/torque), friction (Coulomb + Stribeck), jitter. :class:`RigEffects` gathers them for one
rig; :func:`rig_of` reads the robot file's `rig` section, :func:`parse_rig` the `--rig` option.
The simulators (smcgen.sim) read RigEffects; the generated controller never does.
"""

from .effects import RigEffects, effects_of, rig_of
from .options import parse_rig

__all__ = ["RigEffects", "effects_of", "parse_rig", "rig_of"]
