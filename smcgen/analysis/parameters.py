"""Plant parameters by name, per-joint factors on them, and draws within the declared uncertainty.

A parameter set is a dict name -> float array, with the names of the robot file's scale keys
(mass (n,), com (3n,), inertia (6n,), viscous, coulomb, armature (n,), J, B, E (n,) pneumatic)
plus gravity (3,). Factors are per joint, (n,), and apply to every entry of a joint's block.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from .. import actuators
from ..description import Robot
from ..description.study import RIGID_PARAMETERS
from ..description.types import expand
from ..model.kinematics import true_params

Params = dict[str, np.ndarray]


def parameter_names(robot: Robot) -> tuple[str, ...]:
    """The names that apply to this robot: the rigid body's and its actuator kinds' uncertain keys."""
    own = dict.fromkeys(k for kind in actuators.present(robot) for k in kind.uncertain)
    return RIGID_PARAMETERS + tuple(own)


def true_parameters(robot: Robot) -> Params:
    """The robot file's own values (the truth the controller's nominal model is scaled from)."""
    par = true_params(robot)
    out: Params = {
        "mass": np.asarray(par.mass, dtype=float),
        "com": np.asarray(par.com, dtype=float),
        "inertia": np.asarray(par.inertia, dtype=float),
        "viscous": np.asarray(par.viscous, dtype=float),
        "coulomb": np.asarray(par.coulomb, dtype=float),
        "armature": np.asarray(par.armature, dtype=float),
        "gravity": np.asarray(par.gravity, dtype=float),
    }
    for par, idx in actuators.grouped(robot, "physical"):
        out[par.name] = np.array([getattr(robot.joints[k].actuator, par.name) for k in idx], dtype=float)
    return out


def factors_of(section: Any, robot: Robot) -> dict[str, np.ndarray]:
    """A factor section (parameter_error, or 1 ± an uncertainty) as name -> (n,) factors."""
    n = len(robot.joints)
    return {k: np.array(expand(getattr(section, k), n)) for k in parameter_names(robot)}


def apply_factors(base: Params, factors: Mapping[str, np.ndarray], n: int) -> Params:
    """base with every named block scaled by its per-joint factor (n,); others unchanged."""
    out = {k: v.copy() for k, v in base.items()}
    for name, f in factors.items():
        width = out[name].size // n
        out[name] = out[name] * np.repeat(np.asarray(f, dtype=float), width)
    return out


def half_widths(robot: Robot) -> dict[str, np.ndarray]:
    """The declared relative bounds r (n,) per parameter; zeros without an uncertainty section."""
    n = len(robot.joints)
    unc = robot.uncertainty
    return {k: np.array(expand(getattr(unc, k), n)) if unc is not None else np.zeros(n)
            for k in parameter_names(robot)}


def uncertain_names(robot: Robot) -> tuple[str, ...]:
    return tuple(k for k, r in half_widths(robot).items() if np.any(r > 0))


def draw_factors(robot: Robot, count: int, rng: np.random.Generator, vertices: bool = False) -> list[dict[str, np.ndarray]]:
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


def campaign_factors(robot: Robot, seed: int, count: int) -> list[dict[str, np.ndarray]]:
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
