"""Per-joint factors on the plant's parameters: parameter errors, and draws within the declared uncertainty.

A factor set is a dict name -> (n,) factors, one per joint, named as the per-joint fields of the
plant's parameter layout (smcgen.model.plant): the rigid body's (mass, com, inertia, viscous,
coulomb, armature) and the uncertain keys of the robot's actuator kinds (pneumatic J, B, E;
hydraulic supply_pressure, bulk_modulus, leakage, valve_gain). A factor acts on every entry of
its joint's block; ``robot.plant.params(factors=f)`` gives the plant's parameter vector.
Used by smcgen check (the K bound), simulate (parameter errors) and robustness (the draws).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import actuators
from ..description import Robot
from ..description.study import RIGID_PARAMETERS
from ..description.types import expand

Factors = dict[str, np.ndarray]


def parameter_names(robot: Robot) -> tuple[str, ...]:
    """The names that apply to this robot: the rigid body's and its actuator kinds' uncertain keys."""
    own = dict.fromkeys(k for kind in actuators.present(robot) for k in kind.uncertain)
    return RIGID_PARAMETERS + tuple(own)


def factors_of(section: Any, robot: Robot) -> Factors:
    """A factor section (parameter_error, or 1 ± an uncertainty) as name -> (n,) factors."""
    n = len(robot.joints)
    return {k: np.array(expand(getattr(section, k), n)) for k in parameter_names(robot)}


def half_widths(robot: Robot) -> Factors:
    """The declared relative bounds r (n,) per parameter; zeros without an uncertainty section."""
    n = len(robot.joints)
    unc = robot.uncertainty
    return {k: np.array(expand(getattr(unc, k), n)) if unc is not None else np.zeros(n)
            for k in parameter_names(robot)}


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
        if vertices:
            draws[k] = 1.0 + r[k] * rng.choice([-1.0, 1.0], size=(count, n))
        else:
            draws[k] = rng.uniform(1.0 - r[k], 1.0 + r[k], size=(count, n))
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
        out.append({k: rng.uniform(1.0 - r[k], 1.0 + r[k], size=n) for k in names})
    return out
