"""Decimal literals of the bounds the emitter computes by sampling (pivot floors, the estimator's
d-hat box): rounded outwards to a few significant digits, so that the literal in the C is short and
the last bits of a sampled extreme (libm, the machine, the eigenvalue solver) cannot change it."""

from __future__ import annotations

import math


def round_down(x: float, digits: int = 2) -> float:
    """x > 0 rounded down to `digits` significant digits, as the decimal literal."""
    e = math.floor(math.log10(x)) - digits + 1
    return float(f"{math.floor(x / 10.0**e)}e{e}")


def round_up(x: float, digits: int = 2) -> float:
    """x > 0 rounded up to `digits` significant digits, as the decimal literal."""
    e = math.floor(math.log10(x)) - digits + 1
    return float(f"{math.ceil(x / 10.0**e)}e{e}")
