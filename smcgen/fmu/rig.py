"""The robot file's rig (smcgen.rig.RigEffects) as the plant FMU applies it (docs/fmu.md).

The valve, the delay and the encoder run in the plant FMU's C, the very functions the C batch
simulator runs (templates/rig_core.c.j2); the rig friction is the plant's parameters rig_*, whose
start values become the rig's. Jitter and the pressure/torque sensor's noise are random: a
deterministic co-simulation unit leaves them out (and the sensor's resolution with them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..emit.plan import EmitPlan
from ..errors import BuildError
from ..rig import RigEffects
from ..rig.effects import rig_row

# Commands in flight at most in the FMU's delay line (as the C batch's <robot>_BATCH_QUEUE).
QUEUE = 64
# The encoder's readout replaces these blocks of y by the encoder state's arrays.
_ENCODED = {"q": "qm", "qd": "qdm", "qdd": "qddm"}


@dataclass(frozen=True)
class FmuRig:
    """What fmu_plant.c.j2 prints for a rig."""

    row: tuple[str, ...]  # (7 n,) C literals, per joint: valve order, T, ω, ζ, rate limit, delay, encoder step
    encoded: tuple[tuple[int, str], ...]  # (block of y, the encoder state's array) per encoded block
    start: dict[str, tuple[float, ...]]  # plant parameter -> its start values (the rig friction)
    queue: int = QUEUE


def _literal(v: float) -> str:
    return "INFINITY" if v == np.inf else repr(float(v))


def fmu_rig_of(plan: EmitPlan, rig: RigEffects) -> FmuRig | None:
    """The FMU's rig from the file's effects; None for the ideal plant. Raises BuildError when the
    delay does not fit the line (the message names the key)."""
    if rig.ideal or (not rig.timed and rig.encoder_step is None and rig.coulomb is None):
        return None
    assert plan.plant is not None
    n = len(plan.joint_names)
    if np.max(rig.delay) > (QUEUE - 2) * plan.sample_time:
        raise BuildError(f"rig.delay: {np.max(rig.delay):g} s is beyond the plant FMU's {QUEUE - 2} samples")
    row = rig_row(rig)
    encoded = tuple((k, _ENCODED[b]) for k, b in enumerate(plan.plant.measured)
                    if b in _ENCODED) if rig.encoder_step is not None else ()
    start = {name: tuple(float(v) for v in np.broadcast_to(value, (n,)))
             for name, value in rig.plant_values().items()}
    return FmuRig(tuple(_literal(v) for v in row), encoded, start)
