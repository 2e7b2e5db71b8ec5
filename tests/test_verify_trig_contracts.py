"""The sin/cos contracts of the EVA harness (smcgen/verify/eva.trig_contracts, templates/eva.c.j2)
are assumed by the proof, so they must hold: every behaviour's bounds, evaluated here in double
precision (the ACSL text itself, with x substituted), contain math.sin / math.cos at random points
of its domain and at its ends, and they are tight enough to matter (narrower than [-1, 1] near
the centre). No frama-c needed."""

from __future__ import annotations

import math

import numpy as np

from smcgen.verify import eva

SEED = 23


def _value(expr: str, x: float) -> float:
    # the contracts' text is ACSL arithmetic on x and decimal / hex-float literals
    return float(eval(expr.replace("0x1p-40", "2.0**-40"), {"__builtins__": {}}, {"x": x}))


def test_every_behaviour_bounds_the_libm_function():
    rng = np.random.default_rng(SEED)
    contracts = eva.trig_contracts("0x1p-40")
    assert set(contracts) == {"sin", "cos"} and all(len(b) == 2 * eva.TRIG_K + 1 for b in contracts.values())
    for f, fn in (("sin", math.sin), ("cos", math.cos)):
        for b in contracts[f]:
            lo, hi = float(b.lo), float(b.hi)
            assert math.isclose(hi - lo, 2 * eva.TRIG_REACH)
            for x in (lo, hi, *rng.uniform(lo, hi, 800)):
                assert _value(b.lower, x) <= fn(x) <= _value(b.upper, x), (f, b.name, x)
            mid = 0.5 * (lo + hi)  # k pi/2: the bounds pin the value there to the margin
            assert _value(b.upper, mid) - _value(b.lower, mid) < 1e-11, (f, b.name)


def test_the_behaviours_overlap_so_a_piece_of_an_angle_range_fits_in_one():
    contracts = eva.trig_contracts("0x1p-40")["cos"]
    for a, b in zip(contracts, contracts[1:]):
        assert float(a.hi) - float(b.lo) >= eva.SPLIT_WIDTH, (a.name, b.name)
