"""The floors under M-hat's LDL^T pivots (smcgen/control/pivots.py, docs/generated-c.md "Pivot floors").

- the derivation: every LDL^T pivot of a symmetric positive definite M is at least the smallest
  eigenvalue of its leading block, and |L_ij| <= sqrt(M_ii / d_j), checked on seeded random
  matrices against numpy's Cholesky;
- the guarded solve: equal to numpy's solve when every pivot is above its floor and L within its
  bounds (ok = 1), finite with ok = 0 when a pivot is below its floor, an L entry beyond its bound,
  or an entry NaN;
- the generated C (the Panda's mixed law, the UR5's observer): the guard never fires over seeded
  states of the declared ranges (another seed than the floors' own sample), nor with M-hat made
  5x lighter (the floors sit 1/FLOOR_SHARE = 10x below the smallest pivots), and it fires, NUMERIC
  with the held command clipped (the observer: its estimate restarted), with M-hat 1000x lighter.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import smcgen
from smcgen.control import literal, pivots
from smcgen.emit.ranges import ESTIMATE_MARGIN


def _spd(rng: np.random.Generator, k: int) -> np.ndarray:
    a = rng.normal(size=(k, k))
    return a @ a.T + 1e-3 * np.eye(k)


def test_the_floors_sample_the_observers_box():
    assert pivots.RANGE_MARGIN == ESTIMATE_MARGIN


def test_every_pivot_is_above_its_leading_blocks_smallest_eigenvalue():
    rng = np.random.default_rng(7)
    for _ in range(300):
        m = _spd(rng, int(rng.integers(2, 8)))
        c = np.linalg.cholesky(m)
        d = np.diag(c) ** 2  # LDL^T's pivots: the squared Cholesky diagonal
        lead = pivots.leading_eigenvalues(m[None])
        assert np.all(d >= lead * (1 - 1e-12)), (d, lead)
        assert np.all(lead >= np.linalg.eigvalsh(m)[0] * (1 - 1e-12))
        low = c / np.diag(c)  # L = C diag(C)^-1, unit lower
        assert np.all(np.abs(low) <= np.sqrt(np.outer(np.diag(m), 1.0 / d)) * (1 + 1e-12))


def _guarded(k: int, floors: tuple[float, ...], bound: float = 1e300) -> ca.Function:
    m, b = ca.SX.sym("m", k, k), ca.SX.sym("b", k)
    solve = pivots.GuardedSolve(m, floors, [[bound] * k for _ in range(k)])
    return ca.Function("g", [m, b], [solve(b), solve.ok])


def test_the_guarded_solve_is_the_solve_above_the_floors_and_flags_below():
    rng = np.random.default_rng(11)
    for k in (2, 3, 6):
        for _ in range(20):
            m, b = _spd(rng, k), rng.normal(size=k)
            d = np.diag(np.linalg.cholesky(m)) ** 2
            x, ok = _guarded(k, tuple(0.5 * d))(m, b)
            np.testing.assert_allclose(np.asarray(x).ravel(), np.linalg.solve(m, b), rtol=1e-9, atol=1e-12)
            assert float(ok) == 1.0
            j = int(rng.integers(0, k))
            floors = tuple(2.0 * d[i] if i == j else 0.5 * d[i] for i in range(k))
            x, ok = _guarded(k, floors)(m, b)
            assert float(ok) == 0.0 and np.all(np.isfinite(np.asarray(x)))
            c = np.linalg.cholesky(m)
            largest = float(np.max(np.abs(np.tril(c / np.diag(c), -1))))
            x, ok = _guarded(k, tuple(0.5 * d), 1.01 * largest)(m, b)
            assert float(ok) == 1.0
            x, ok = _guarded(k, tuple(0.5 * d), 0.99 * largest)(m, b)
            assert float(ok) == 0.0 and np.all(np.isfinite(np.asarray(x)))
    bad = _spd(rng, 3)
    bad[1, 1] = np.nan
    assert float(_guarded(3, (1e-3,) * 3)(bad, np.ones(3))[1]) == 0.0


def test_rounding_keeps_two_digits_on_the_safe_side():
    assert literal.round_down(0.0158) == 0.015 and literal.round_down(0.10869) == 0.1
    assert literal.round_down(4.3187) == 4.3 and literal.round_down(0.0015) == 0.0015
    assert literal.round_up(0.0158) == 0.016 and literal.round_up(9.71) == 9.8 and literal.round_up(53.2) == 54.0


def _scaled(ctl, factor: float) -> None:
    """M-hat scaled by `factor`: masses and inertias (about the centres of mass) together."""
    d = ctl.params.as_dict()
    ctl.params.mass = np.asarray(d["mass"]) * factor
    ctl.params.inertia = np.asarray(d["inertia"]) * factor


def _box(model) -> tuple[np.ndarray, np.ndarray]:
    """q's range widened as the floors' sample, |qd| <= velocity, |qdd| <= acceleration."""
    lo, hi = [], []
    for j in (j for j in model.description.joints if j.type != "fixed"):
        a, b = j.limits.position
        lo.append(a - 0.1 * (b - a))
        hi.append(b + 0.1 * (b - a))
    return np.array(lo), np.array(hi)


def _limits(model) -> tuple[np.ndarray, np.ndarray]:
    joints = [j for j in model.description.joints if j.type != "fixed"]
    return (np.array([j.limits.velocity for j in joints]),
            np.array([j.limits.acceleration or j.limits.velocity for j in joints]))


def _panda_numeric(ctl, model, rng, samples: int) -> int:
    lo, hi = _box(model)
    vel, acc = _limits(model)
    fired = 0
    for _ in range(samples):
        q = rng.uniform(lo, hi)
        y = np.concatenate([q, rng.uniform(-vel, vel), rng.uniform(-acc, acc)])
        ref = np.concatenate([q + rng.normal(0, 0.01, len(q)), np.zeros(3 * len(q))])
        ctl.step(y, ref)
        fired += bool(ctl.status & smcgen.STATUS_NUMERIC)
    return fired


def test_the_mixed_laws_guard_fires_only_on_a_much_lighter_m_hat(builds):
    ctl, model = builds.controller("panda_mixed"), builds.model("panda_mixed")
    assert model.control_law.pivot_guard and len(model.control_law.pivot_floors) == 3
    rng = np.random.default_rng(2027)
    ctl.init()
    try:
        assert _panda_numeric(ctl, model, rng, 1500) == 0
        _scaled(ctl, 0.2)
        assert _panda_numeric(ctl, model, rng, 300) == 0
        ctl.params.u_min, ctl.params.u_max = ctl.params.u_min * 0.5, ctl.params.u_max * 0.5
        held = ctl.u.copy()
        _scaled(ctl, 1e-3 / 0.2)  # 1e-3 of the file's
        q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
        u = ctl.step(np.concatenate([q, np.zeros(14)]), np.concatenate([q, np.zeros(21)]))
        assert ctl.status & smcgen.STATUS_NUMERIC
        assert np.all(np.isfinite(ctl.u_raw))  # the law divided by the floors: finite, not applied
        np.testing.assert_array_equal(u, np.clip(held, ctl.params.u_min, ctl.params.u_max))
    finally:
        ctl.init()


def _observer_numeric(ctl, model, rng, samples: int) -> int:
    lo, hi = _box(model)
    vel, acc = _limits(model)
    n = len(lo)
    fired = 0
    for _ in range(samples):
        xhat = np.concatenate([rng.uniform(lo, hi), rng.uniform(-2 * vel, 2 * vel), rng.uniform(-2 * acc, 2 * acc)])
        ctl.reset(xhat)
        ctl.step(xhat[:n], np.concatenate([xhat[:n], np.zeros(3 * n)]))  # the given estimate: no model part
        ctl.step(xhat[:n], np.concatenate([xhat[:n], np.zeros(3 * n)]))  # the model part at the estimate
        if ctl.status & smcgen.STATUS_NUMERIC:
            fired += 1
            assert ctl._c.xhat_phase == 0  # restarted from the next measurement
    return fired


def test_the_observers_guard_fires_only_on_a_much_lighter_m_hat(builds):
    ctl, model = builds.controller("ur5_pneumatic_observer"), builds.model("ur5_pneumatic_observer")
    rng = np.random.default_rng(2028)
    ctl.init()
    try:
        assert _observer_numeric(ctl, model, rng, 600) == 0
        _scaled(ctl, 0.2)
        assert _observer_numeric(ctl, model, rng, 100) == 0
        _scaled(ctl, 1e-3 / 0.2)
        assert _observer_numeric(ctl, model, rng, 20) == 20
    finally:
        ctl.init()


@pytest.mark.parametrize("name", ["pneumatic_leg", "ur5_pneumatic"])
def test_laws_without_pivots_have_no_guard(builds, name):
    assert not builds.model(name).control_law.pivot_guard
