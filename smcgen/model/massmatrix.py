"""Is M(q) positive definite? Checked at sampled joint positions.

A hand-written robot's bodies are positive definite, so its M(q) is. A URDF's may be point
masses, thin rods or empty frames (URDF semantics, description/inertial.py), and then a joint can
move no inertia at all: M(q) is singular and nothing (the law's M^-1, the plant) can work. The
remedy is an armature (the actuator's reflected inertia) or inertia in the URDF.

The test is unit free. With D = diag(M):
- joint k moves no inertia if M_kk <= TOL * max(D) (what remains is rounding: a point mass on
  the axis leaves about 1e-16 of its m r^2; the smallest M_kk / max(D) of example-robot-data's
  robots is 1.4e-7, PR2's);
- else M is singular if the smallest eigenvalue of D^-1/2 M D^-1/2 (ones on the diagonal) is
  <= TOL: joints that together move no inertia (e.g. two coincident axes with nothing between;
  the smallest value over example-robot-data's robots is 1.2e-5, iCub's).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..description import Robot
from ..description.checks import fmt_numbers
from ..actuators import joint_range

TOL = 1e-12
SAMPLES = 8  # seeded random positions within the joint ranges (continuous joints: [-pi, pi])
SEED = 20251


@dataclass(frozen=True)
class Singular:
    """Where M(q) is not positive definite: q (n,) and the joints (indices into q) that each
    move no inertia (alone: True), or that together move none along v (n,), M v = 0 (alone: False)."""

    q: np.ndarray
    joints: tuple[int, ...]
    alone: bool
    v: np.ndarray


def positions(ranges: list[tuple[float, float]], samples: int = SAMPLES, seed: int = SEED) -> np.ndarray:
    """Seeded uniform positions (samples, n) within [lower, upper] per joint."""
    low, high = np.array(ranges, dtype=float).T
    return np.random.default_rng(seed).uniform(low, high, size=(samples, len(ranges)))


def singular(masses: np.ndarray, qs: np.ndarray) -> Singular | None:
    """The first sample at which M is not positive definite: masses (k, n, n) = M at qs (k, n)."""
    for q, m in zip(qs, masses):
        d = np.diag(m)
        zero = np.flatnonzero(d <= TOL * max(float(d.max()), 0.0))
        if zero.size:
            return Singular(q, tuple(int(k) for k in zero), True, np.zeros(len(d)))
        w, vectors = np.linalg.eigh(m / np.sqrt(np.outer(d, d)))
        if w[0] <= TOL:
            v = vectors[:, 0] / np.sqrt(d)
            v /= v[np.argmax(np.abs(v))]
            return Singular(q, tuple(int(k) for k in np.flatnonzero(np.abs(v) >= 0.1)), False, v)
    return None


def _listed(names: list[str], most: int = 4) -> str:
    shown = ", ".join(repr(n) for n in names[:most])
    return shown if len(names) <= most else f"{shown} and {len(names) - most} more"


def problem(description: Robot, mass_matrix: ca.Function) -> tuple[str, str] | None:
    """The first joint (its C name) where M(q) is not positive definite, and the reason, or None.

    description: merged (moving joints only); mass_matrix: q (n,) -> M (n, n). The reason names
    the joints as the robot does (URDF names for a URDF robot).
    """
    joints = description.joints
    qs = positions([joint_range(j) for j in joints])
    n = len(joints)
    masses = np.asarray(mass_matrix.map(len(qs))(qs.T).full()).reshape(n, len(qs), n).transpose(1, 0, 2)
    found = singular(masses, qs)
    if found is None:
        return None
    names = [description.joint_names[k] for k in found.joints]
    first = joints[found.joints[0]]
    if found.alone and len(names) == 1:
        moves = "no mass along" if first.type == "prismatic" else "no inertia about"
        what = f"joint {names[0]!r} moves {moves} its axis (the links it moves, fixed ones merged, have none)"
    elif found.alone:
        what = f"joints {_listed(names)} move no inertia about their axes (the links they move have none)"
    else:
        what = (
            f"joints {_listed(names)} together move no inertia (at q = {fmt_numbers(found.q)}, "
            f"M v = 0 for v = {fmt_numbers(found.v)})"
        )
    return first.name, (
        f"M(q) is not positive definite: {what}; an armature (the actuator's reflected inertia, kg m^2 or kg) "
        "fixes it, or inertia in those links"
    )
