"""Rig friction: Coulomb and Stribeck on the true plant only (docs/rig.md).

    f(q̇) = (F_c + (F_s − F_c) exp(−(q̇/v_s)²)) tanh(q̇/10⁻³)

per joint, added to the plant's C q̇ + G + F_v. The plant carries F_c, F_s, v_s as parameters
(``rig_coulomb``, ``rig_stribeck``, ``rig_stribeck_velocity`` of smcgen.model.plant's layout,
defaults 0, 0, 1: none), so that the C batch simulator and uncertainty draws set them per run.
"""

from __future__ import annotations

from typing import Any

import casadi as ca

# The velocity that smooths the sign of q̇ [rad/s or m/s]: fixed by the definition above.
SMOOTHING_VELOCITY = 1e-3
FIELDS = ("rig_coulomb", "rig_stribeck", "rig_stribeck_velocity")


def torque(qd: Any, coulomb: Any, stribeck: Any, velocity: Any) -> Any:
    """f(q̇) (n,) of q̇ (n,) and the levels F_c, F_s and v_s (n,) (CasADi or NumPy via ca.* ops)."""
    ratio = qd / velocity
    return (coulomb + (stribeck - coulomb) * ca.exp(-ratio * ratio)) * ca.tanh(qd * (1.0 / SMOOTHING_VELOCITY))
