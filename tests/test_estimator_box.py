"""The bound on the estimator's disturbance estimate d-hat (docs/estimator.md, "The box of d-hat").

The generated step keeps d-hat within +-D, D = 2 (A + max |a|): A the declared acceleration limit and
a = M-hat^-1 (tau - C-hat qd - G-hat - Fv-hat) over every declared state (q in its range, |qd| <=
velocity) and every torque the actuator can apply (|tau| <= (J max|i| + E v_max) / B for the linear
pneumatic kind). Checked here against that bound computed independently: the closed-form leg of
tests/reference/leg.py on a grid, the torque range from the file's J, B, E and current range, the
torque box's corners (a is linear in tau, so its extremes are there). Then the clamp itself on the
compiled C: it engages exactly outside +-D (one ulp beyond) and sets ESTIMATE_CLAMPED, and leaves D
itself alone.
"""

from __future__ import annotations

import functools
import itertools

import numpy as np
import pytest

import smcgen
from reference import leg as ref

NAMES = ("pneumatic_leg_tau", "pneumatic_leg_rig")
N = 2
MARGIN = 2.0  # docs/estimator.md: the factor the observer's box takes on the velocity and acceleration limits


@functools.lru_cache(maxsize=None)
def reference_bound(path) -> np.ndarray:
    """D (n,) from the robot file alone: the closed-form leg with the controller's nominal rigid
    parameters (the file's: nominal.scale acts on J, B, E only here), q on a 31 x 61 grid of the
    ranges, qd on {-v, -v/2, 0, v/2, v} per joint, tau on the corners of its range."""
    data = ref.read_yaml(path)
    assert set(data["controller"]["nominal"]["scale"]) <= {"J", "B", "E"}  # the rigid model is the file's
    leg = ref.Leg(ref.params_from_file(data))
    joints = data["joints"]
    act = [j["actuator"] for j in joints]
    vel = np.array([float(j["limits"]["velocity"]) for j in joints])
    acc = np.array([float(j["limits"]["acceleration"]) for j in joints])
    torque = np.array([(a["J"] * max(abs(a["current"]["min"]), abs(a["current"]["max"])) + a["E"] * v) / a["B"]
                       for a, v in zip(act, vel)])
    corners = np.array(list(itertools.product((-1.0, 1.0), repeat=N))) * torque  # (4, n)
    q1 = np.linspace(*joints[0]["limits"]["position"], 31)
    q2 = np.linspace(*joints[1]["limits"]["position"], 61)
    speeds = [np.linspace(-v, v, 5) for v in vel]
    peak = np.zeros(N)
    for q in itertools.product(q1, q2):
        q = np.array(q)
        inverse = np.linalg.inv(leg.M(q))
        for qd in itertools.product(*speeds):
            qd = np.array(qd)
            bias = leg.C(q, qd) @ qd + leg.G(q) + leg.Fv(qd)
            a = (corners - bias) @ inverse.T  # (4, n): the acceleration at each torque corner
            peak = np.maximum(peak, np.abs(a).max(axis=0))
    return MARGIN * (acc + peak)


def clamped_d(ctl, d: np.ndarray) -> tuple[np.ndarray, bool]:
    """(d-hat after one step from an estimate given with d-hat = d (n,), the rest at rest inside
    the box; whether the step set ESTIMATE_CLAMPED). A given estimate is the estimate at that
    step: nothing is integrated, only the box applies."""
    xhat0 = np.concatenate([np.zeros(3 * N), d])
    ctl.reset(xhat0)
    ctl.step(np.zeros(2 * N), np.zeros(ctl.nref))
    assert not ctl.status & smcgen.STATUS_ERROR_MASK, ctl.status
    np.testing.assert_array_equal(ctl.xhat[: 3 * N], 0.0)
    return ctl.xhat[3 * N :].copy(), bool(ctl.status & smcgen.STATUS_ESTIMATE_CLAMPED)


@pytest.fixture(scope="module", params=NAMES)
def estimator(request, builds):
    ctl = builds.controller(request.param)
    ctl.init()
    yield request.param, ctl
    ctl.init()


def test_the_bound_is_the_largest_disturbance_the_declared_limits_allow(estimator, builds, record_property):
    name, ctl = estimator
    want = reference_bound(builds.path(name))
    bound, clamped = clamped_d(ctl, np.array([1e9, -1e9]))
    assert clamped
    got = np.abs(bound)
    record_property("figures", f"{name}: d-hat bound {got.tolist()} rad/s^2, independent {np.round(want, 1).tolist()}")
    # the build samples 20,000 states and rounds up to 3 significant digits: within 1 % above,
    # and not below by more than what a sample misses of the grid's maximum
    assert np.all(got >= 0.997 * want) and np.all(got <= 1.011 * want), (got, want)


def test_the_clamp_engages_exactly_outside_the_bound(estimator):
    _, ctl = estimator
    bound = np.abs(clamped_d(ctl, np.array([1e9, 1e9]))[0])
    for sign in (1.0, -1.0):
        at, clamped = clamped_d(ctl, sign * bound)  # on the face: kept, no warning
        np.testing.assert_array_equal(at, sign * bound)
        assert not clamped
        inside = sign * np.nextafter(bound, 0.0)
        at, clamped = clamped_d(ctl, inside)
        np.testing.assert_array_equal(at, inside)
        assert not clamped
        for j in range(N):  # one ulp beyond on one joint: that joint back on the face, the bit set
            d = sign * 0.5 * bound
            d[j] = sign * np.nextafter(bound[j], np.inf)
            at, clamped = clamped_d(ctl, d)
            assert clamped
            assert at[j] == sign * bound[j] and at[1 - j] == d[1 - j]
