"""Sample-time jitter: sample k is taken at k T_s + δ_k, δ_k uniform in [0, j] (docs/rig.md).

Seeded: the same rig seed gives the same instants in the reference integrator and the C batch
simulator (which is handed the offsets).
"""

from __future__ import annotations

import numpy as np

# Streams of the rig's seed: one for the jitter, one for the sensors' noise.
JITTER_STREAM, SENSOR_STREAM = 1, 2


def offsets(jitter: float, n_samples: int, seed: int) -> np.ndarray:
    """δ (N,) in [0, jitter]; zeros without jitter."""
    if jitter <= 0:
        return np.zeros(n_samples)
    return np.random.default_rng([seed, JITTER_STREAM]).uniform(0.0, jitter, n_samples)
