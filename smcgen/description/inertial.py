"""Inertial data of URDF links as Pinocchio uses it: as given, refused only where it cannot work.

A hand-written robot file is held to physics (mass > 0, a positive definite tensor satisfying the
triangle inequality: :func:`smcgen.description.checks.check_inertia`): a person typed those numbers.
A URDF is taken as the robotics tools take it: point masses, thin rods (positive semi-definite
tensors), massless links with inertia and tensors that violate the triangle inequality are used
as given. Only what makes the model meaningless is an error:

- a negative mass;
- a clearly negative principal moment: below ``-NEGATIVE * s``, ``s`` the tensor's scale (its
  largest principal moment, but at least ``NEGLIGIBLE`` times the largest principal moment of any
  link of the robot, so that a tensor that is zero up to rounding, such as iCub's 1e-20 kg m^2
  entries, counts as zero). Moments within the tolerance are rounding (printed values);
- ``M(q)`` not positive definite (checked on the model: :mod:`smcgen.model.massmatrix`).

Everything accepted that is not physical gives one warning per link.
"""

from __future__ import annotations

import numpy as np

from .checks import fmt_number, fmt_numbers

NEGATIVE = 1e-3  # clearly negative: printing values with 4 significant digits stays within it
NEGLIGIBLE = 1e-12  # a tensor this small relative to the robot's largest is zero up to rounding


def principal(tensor: np.ndarray) -> np.ndarray:
    """Principal moments (3,) of a symmetric tensor (3, 3), ascending."""
    return np.linalg.eigvalsh(tensor)


def robot_scale(tensors: list[np.ndarray]) -> float:
    """The largest principal moment of any of the robot's tensors (0 for none)."""
    return max((float(np.abs(principal(t)).max()) for t in tensors), default=0.0)


def scale(moments: np.ndarray, robot: float) -> float:
    """The scale of a tensor's tolerances: its largest |moment|, at least NEGLIGIBLE x the robot's."""
    return max(float(np.abs(moments).max()), NEGLIGIBLE * robot)


def negligible(moments: np.ndarray, robot: float) -> bool:
    """Zero up to rounding, relative to the robot's largest principal moment."""
    return float(np.abs(moments).max()) <= NEGLIGIBLE * robot


def negative_moment(tensor: np.ndarray, robot: float) -> str | None:
    """Why a tensor (3, 3) has a clearly negative principal moment, or None."""
    moments = principal(tensor)
    if moments[0] >= -NEGATIVE * scale(moments, robot):
        return None
    return (
        f"principal moment {fmt_number(moments[0])} kg m^2 is negative (principal moments "
        f"{fmt_numbers(moments)}; tolerance {NEGATIVE:g} of the largest)"
    )


def unphysical(mass: float, tensor: np.ndarray, robot: float) -> list[str]:
    """What is not physical about an accepted link (mass >= 0): massless with inertia, the
    triangle inequality violated (both beyond rounding)."""
    moments = principal(tensor)
    if negligible(moments, robot):
        return []
    out = []
    if mass == 0.0:
        out.append("zero mass with a non-zero inertia tensor")
    a, b, c = moments
    tol = NEGATIVE * scale(moments, robot)
    if a >= -tol and a + b < c - tol:  # (a negative moment is reported as such)
        out.append(f"principal moments {fmt_numbers(moments)} kg m^2 violate the triangle inequality")
    return out
