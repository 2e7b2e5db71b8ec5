"""Per-joint factors on the plant's parameters: parameter errors, and draws within the declared uncertainty.

A factor set is a dict name -> (n,) factors, one per joint, named as the per-joint fields of the
plant's parameter layout (smcgen.model.plant): the rigid body's (mass, com, inertia, viscous,
coulomb, armature) and the uncertain keys of the robot's actuator kinds (pneumatic J, B, E;
hydraulic supply_pressure, bulk_modulus, leakage, valve_gain). A factor acts on every entry of
its joint's block; ``robot.plant.params(factors=f)`` gives the plant's parameter vector.
Used by smcgen check (the K bound), simulate (parameter errors) and robustness (the draws).

The rig's values may be uncertain too (`uncertainty.rig`, smcgen.description.rig.RigUncertainty):
their factors are named ``rig.valve``, ``rig.damping``, ``rig.delay``, ``rig.friction`` in a factor
set, one value for the whole rig (repeated per joint) or, where `uncertainty.rig` gives a list, one per
joint; :func:`plant_factors` leaves them out and
:func:`rig_for` applies them to a rig.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import actuators
from ..description import Robot
from ..description.rig import optional_per_joint
from ..description.study import RIGID_PARAMETERS
from ..description.types import expand

Factors = dict[str, np.ndarray]
RIG_PREFIX = "rig."


def parameter_names(robot: Robot) -> tuple[str, ...]:
    """The names that apply to this robot: the rigid body's and its actuator kinds' uncertain keys."""
    own = dict.fromkeys(k for kind in actuators.present(robot) for k in kind.uncertain)
    return RIGID_PARAMETERS + tuple(own)


def applies(robot: Robot) -> dict[str, np.ndarray]:
    """name -> (n,) bool: the joints whose plant a factor acts on. The rigid body's parameters
    (and the rig's) act on every joint; an actuator kind's key (pneumatic J, B, E) only on the
    joints of a kind that has it, so in a mixed robot a torque joint has no J."""
    kinds = actuators.kinds_of(robot)
    out = {k: np.ones(len(kinds), dtype=bool) for k in RIGID_PARAMETERS}
    for name in parameter_names(robot)[len(RIGID_PARAMETERS):]:
        out[name] = np.array([name in kind.uncertain for kind in kinds])
    return out


def factors_of(section: Any, robot: Robot) -> Factors:
    """A factor section (parameter_error, or 1 ± an uncertainty) as name -> (n,) factors."""
    n = len(robot.joints)
    return {k: np.array(expand(getattr(section, k), n)) for k in parameter_names(robot)}


def half_widths(robot: Robot) -> Factors:
    """The declared relative bounds r (n,) per parameter; zeros without an uncertainty section.
    Then the rig's (``rig.valve``, ...) where both `uncertainty.rig` and the rig effect are given."""
    n = len(robot.joints)
    unc = robot.uncertainty
    out = {k: np.array(expand(getattr(unc, k), n)) if unc is not None else np.zeros(n)
           for k in parameter_names(robot)}
    rig, runc = robot.rig, (unc.rig if unc is not None else None)
    if rig is not None and runc is not None:
        present = {"valve": rig.valve is not None, "damping": rig.valve is not None and rig.valve.damping is not None,
                   "delay": any(optional_per_joint(rig.delay, len(robot.joints))), "friction": rig.friction is not None}
        for key, there in present.items():
            if there:
                out[RIG_PREFIX + key] = np.array(expand(getattr(runc, key), n))
    return out


def _draws(robot: Robot, name: str, n: int) -> int:
    """How many factors a parameter draws: n per joint; a rig value 1 for every joint, unless its
    uncertainty is a per-joint list (then one per joint)."""
    if not name.startswith(RIG_PREFIX):
        return n
    return n if isinstance(getattr(robot.uncertainty.rig, name[len(RIG_PREFIX):]), list) else 1


def plant_factors(factors: Factors) -> Factors:
    """The factor set without the rig's factors: what ``plant.params(factors=...)`` takes."""
    return {k: v for k, v in factors.items() if not k.startswith(RIG_PREFIX)}


def rig_for(rig: Any, factors: Factors) -> Any:
    """The rig (smcgen.rig.RigEffects, or None) with a factor set's rig factors applied."""
    if rig is None:
        return None
    get = lambda key: np.broadcast_to(np.asarray(factors.get(RIG_PREFIX + key, 1.0), dtype=float), (rig.n,))  # noqa: E731
    return rig.scaled(valve=get("valve"), damping=get("damping"), delay=get("delay"), friction=get("friction"))


def uncertain_names(robot: Robot) -> tuple[str, ...]:
    return tuple(k for k, r in half_widths(robot).items() if np.any(r > 0))


def draw_factors(robot: Robot, count: int, rng: np.random.Generator, vertices: bool = False) -> list[Factors]:
    """`count` factor sets, each factor uniform in [1 - r, 1 + r] (or at a random end if `vertices`).

    Draws are made parameter by parameter in a fixed order, so one seed gives the same samples
    whatever the backend that runs them.
    """
    n = len(robot.joints)
    r = half_widths(robot)
    names = uncertain_names(robot)
    draws = {}
    for k in names:
        m = _draws(robot, k, n)
        if vertices:
            draws[k] = 1.0 + r[k][:m] * rng.choice([-1.0, 1.0], size=(count, m))
        else:
            draws[k] = rng.uniform(1.0 - r[k][:m], 1.0 + r[k][:m], size=(count, m))
        draws[k] = np.broadcast_to(draws[k], (count, n)).copy()
    return [{k: draws[k][i] for k in names} for i in range(count)]


def campaign_factors(robot: Robot, seed: int, count: int) -> list[Factors]:
    """Factor sets 0..count-1 of a campaign, sample i uniform in the box from its own stream
    (seed, i): sample i is the same whatever the campaign's size or where it runs."""
    n = len(robot.joints)
    r = half_widths(robot)
    names = uncertain_names(robot)
    out = []
    for i in range(count):
        rng = np.random.default_rng([seed, i])
        one = {}
        for k in names:
            m = _draws(robot, k, n)
            one[k] = np.broadcast_to(rng.uniform(1.0 - r[k][:m], 1.0 + r[k][:m], size=m), (n,)).copy()
        out.append(one)
    return out
