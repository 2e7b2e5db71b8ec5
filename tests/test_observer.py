"""The sliding-mode observer (equations.md §4) in the generated C, against the NumPy reference.

Step semantics: the first step after reset takes x^ = (y, 0, 0) and integrates nothing; a given
estimate (reset(xhat0)) is the estimate at the next step; every later step first integrates over
the last period with the new y and the previous command held, then runs the law on x^. The C
sub-steps equal tests/reference/observer.py (written from §4 alone) for every build-time option,
and u_raw equals the NumPy law of §3.1 on x^.
"""

from __future__ import annotations

import numpy as np
import pytest

import smcgen
from conftest import OBSERVER_VARIANTS
from robots import PNEUMATIC_LEG_OBSERVER, estimate_box
from reference import observer as robs
from smcgen.description import load_description
from smcgen.description.perjoint import hurwitz_cubic
from smcgen.errors import BindingError

SEED = 17
REL = 1e-11  # ten Euler sub-steps with gains up to 1e6: a little above the single-law 1e-12
FLOOR = 1e-9
N = 2
NAMES = ["pneumatic_leg_observer", *OBSERVER_VARIANTS]


def err(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.linalg.norm(a - b) / (np.linalg.norm(b) + FLOOR))


@pytest.fixture(scope="module", params=NAMES)
def observed(request, builds):
    """(name, compiled controller, NumPy observer at the controller's parameters)."""
    name = request.param
    ctl = builds.controller(name)
    ctl.init()
    return name, ctl, robs.ReferenceObserver(builds.path(name), ctl.params.as_dict())


def random_case(rng):
    """A state, an estimate near it, a measurement, a command and a reference."""
    q = rng.uniform(-0.8, 0.8, N)
    x = np.concatenate([q, rng.uniform(-2, 2, N), rng.uniform(-20, 20, N)])
    # Estimate errors from inside to well outside the sat boundary layer (1e-4 rad).
    scale = 10.0 ** rng.uniform(-6, -2)
    xhat = x + np.concatenate([rng.normal(0, scale, N), rng.normal(0, 100 * scale, N), rng.normal(0, 1e4 * scale, N)])
    y = q + rng.normal(0, 1e-4, N)
    u = rng.uniform(-0.02, 0.02, N)
    reference = rng.uniform(-1, 1, 4 * N)
    return xhat, y, u, reference


def test_controller_takes_q_only(observed):
    _, ctl, _ = observed
    assert ctl.ny == N and ctl.nx == 3 * N
    assert ctl.observer["measured"] == ["q"]
    with pytest.raises(ValueError, match="y must have 2 entries"):
        ctl.step(np.zeros(3 * N), np.zeros(4 * N))


def test_first_step_starts_from_the_measurement(observed):
    _, ctl, ref_obs = observed
    ctl.reset()
    assert ctl._c.xhat_phase == 0
    y, reference = np.array([0.1, -0.3]), np.linspace(-0.5, 0.5, 4 * N)
    ctl.step(y, reference)
    np.testing.assert_array_equal(ctl.xhat, np.concatenate([y, np.zeros(2 * N)]))
    u_raw, s = ref_obs.law(ctl.xhat, reference)
    assert err(ctl.u_raw, u_raw) <= REL and err(ctl.s, s) <= REL
    assert ctl._c.xhat_phase == 2


def test_given_estimate_is_the_estimate_at_the_next_step(observed):
    _, ctl, _ = observed
    xhat0 = np.array([0.02, 0.0, 0.1, -0.2, 3.0, -4.0])
    ctl.reset(xhat0)
    assert ctl._c.xhat_phase == 1
    np.testing.assert_array_equal(ctl.xhat, xhat0)
    ctl.step(np.array([0.0, 0.0]), np.zeros(4 * N))
    np.testing.assert_array_equal(ctl.xhat, xhat0)  # nothing integrated before the first sample
    ctl.reset()
    np.testing.assert_array_equal(ctl.xhat, np.zeros(3 * N))


def test_sub_steps_and_law_equal_the_reference(observed):
    """At 200 seeded cases: one step integrates the reference observer over T_s with y_k and
    u_(k-1) held, and the law of §3.1 runs on the result."""
    name, ctl, ref_obs = observed
    rng = np.random.default_rng(SEED)
    worst = 0.0
    for _ in range(200):
        xhat, y, u, reference = random_case(rng)
        ctl.reset(xhat)
        ctl.step(y, reference)  # phase GIVEN: the law on xhat, which sets the held command
        u_prev = ctl.u.copy()
        ctl.step(y, reference)  # integrates over one period with y and u_prev held
        expect = ref_obs.advance(xhat, y, u_prev)
        worst = max(worst, err(ctl.xhat, expect))
        u_raw, s = ref_obs.law(expect, reference)
        assert err(ctl.u_raw, u_raw) <= REL and err(ctl.s, s) <= REL, name
        np.testing.assert_array_equal(ctl.u, np.clip(ctl.u_raw, ctl.params.u_min, ctl.params.u_max))
    assert worst <= REL, (name, worst)


def test_held_command_is_the_applied_one(builds):
    """u_(k-1) in the observer is the saturated command returned (what the valve received)."""
    ctl = builds.controller("pneumatic_leg_observer")
    ctl.init()
    ref_obs = robs.ReferenceObserver(builds.path("pneumatic_leg_observer"), ctl.params.as_dict())
    xhat = np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.0])
    ctl.reset(xhat)
    ctl.step(np.zeros(N), np.zeros(4 * N))
    assert np.any(np.abs(ctl.u_raw) > 0.02)  # saturated: raw and applied differ
    u_applied = ctl.u.copy()
    ctl.step(np.zeros(N), np.zeros(4 * N))
    assert err(ctl.xhat, ref_obs.advance(xhat, np.zeros(N), u_applied)) <= REL


def test_run_time_gains_act(builds):
    """Observer gains live in the params struct: changing one changes the next sub-steps."""
    name = "pneumatic_leg_observer"
    ctl = builds.controller(name)
    ctl.init()
    ctl.params.Gamma1 = [250.0, 350.0]
    ctl.params.obs_lambda3 = [5.0, 1.0]
    ctl.params.beta02 = 0.7
    try:
        ref_obs = robs.ReferenceObserver(builds.path(name), ctl.params.as_dict())
        rng = np.random.default_rng(SEED + 1)
        for _ in range(20):
            xhat, y, u, reference = random_case(rng)
            ctl.reset(xhat)
            ctl.step(y, reference)
            u_prev = ctl.u.copy()
            ctl.step(y, reference)
            assert err(ctl.xhat, ref_obs.advance(xhat, y, u_prev)) <= REL
    finally:
        ctl.init()


def test_bad_measurement_holds_the_estimate(builds):
    ctl = builds.controller("pneumatic_leg_observer")
    ctl.init()
    ctl.reset()
    ctl.step(np.array([0.1, 0.2]), np.zeros(4 * N))
    before, u_before = ctl.xhat.copy(), ctl.u.copy()
    u = ctl.step(np.array([np.nan, 0.2]), np.zeros(4 * N))
    assert ctl.status & smcgen.STATUS_BAD_INPUT
    np.testing.assert_array_equal(ctl.xhat, before)
    np.testing.assert_array_equal(u, u_before)


def test_non_finite_estimate_restarts_from_the_next_measurement(builds):
    ctl = builds.controller("pneumatic_leg_observer")
    ctl.init()
    try:
        ctl.reset(np.array([0.0, 0.0, 1.0, 1.0, 1.0, 1.0]))
        ctl.step(np.zeros(N), np.zeros(4 * N))
        held = ctl.u.copy()
        ctl.params.Gamma3 = 1e308  # finite, but the estimate overflows
        ctl.step(np.array([0.01, 0.0]), np.zeros(4 * N))
        assert ctl.status & smcgen.STATUS_NUMERIC
        np.testing.assert_array_equal(ctl.u, held)
        assert ctl._c.xhat_phase == 0
        ctl.init()  # good gains again; init resets: the estimate restarts from y
        ctl.step(np.array([0.01, 0.02]), np.zeros(4 * N))
        assert ctl.status & 6 == 0
        np.testing.assert_array_equal(ctl.xhat[:N], [0.01, 0.02])
    finally:
        ctl.init()


def test_reset_xhat0_errors(builds):
    ctl = builds.controller("pneumatic_leg_observer")
    with pytest.raises(BindingError, match="xhat0"):
        ctl.reset(np.array([np.inf, 0, 0, 0, 0, 0]))
    with pytest.raises(BindingError, match="xhat0"):
        ctl.reset(np.zeros(4))
    full = builds.controller("pneumatic_leg")
    with pytest.raises(BindingError, match="no observer"):
        full.reset(np.zeros(6))
    with pytest.raises(AttributeError, match="no observer"):
        _ = full.xhat


def test_hurwitz_condition():
    assert hurwitz_cubic(300, 30000, 1e6)  # (p + 100)^3
    assert not hurwitz_cubic(1, 1, 1)  # Gamma1 Gamma2 = Gamma3: roots on the imaginary axis
    assert not hurwitz_cubic(1, 2, 3)
    assert hurwitz_cubic(1, 2, 1.999)
    # Routh-Hurwitz against the roots themselves, at seeded random gains.
    rng = np.random.default_rng(SEED)
    for g in 10.0 ** rng.uniform(-2, 6, (300, 3)):
        stable = bool(np.all(np.roots([1.0, *g]).real < 0))
        if abs(g[0] * g[1] - g[2]) > 1e-9 * g[2]:
            assert hurwitz_cubic(*g) == stable, g


def test_example_values():
    robot = load_description(PNEUMATIC_LEG_OBSERVER)
    obs = robot.controller.observer
    assert robot.controller.measured == ["q"]
    w0 = 100.0
    assert (obs.Gamma1, obs.Gamma2, obs.Gamma3) == (3 * w0, 3 * w0**2, w0**3)
    assert (obs.lambda1, obs.lambda2, obs.lambda3, obs.beta02) == (0.001, 0.05, 2.0, 0.0)
    assert (obs.switching, obs.phi, obs.method, obs.substeps) == ("sat", 1e-4, "euler", 10)


def test_law_overflow_restarts_the_estimate(builds):
    """A non-finite command on a finite estimate restarts the estimate from the next measurement
    (a wild estimate is the likely cause), so a good sample afterwards gives a command again."""
    ctl = builds.controller("pneumatic_leg_observer")
    ctl.init()
    try:
        ctl.reset()
        ctl.step(np.array([0.01, 0.0]), np.zeros(4 * N))
        ctl.params.F = 1e308  # finite, but F s overflows
        ctl.step(np.array([0.02, 0.0]), np.full(4 * N, 0.5))
        assert ctl.status & smcgen.STATUS_NUMERIC and ctl._c.xhat_phase == 0
        ctl.init()
        ctl.step(np.array([0.03, 0.01]), np.zeros(4 * N))
        assert ctl.status & 14 == 0
        np.testing.assert_array_equal(ctl.xhat, [0.03, 0.01, 0, 0, 0, 0])
    finally:
        ctl.init()


@pytest.mark.slow
def test_fuzz_under_address_and_undefined_sanitizers(builds, tmp_path, record_property):
    """tests/c/fuzz.c on the observer build: no sanitizer report and every contract check of the
    header holds, "a clean step right after a bad one has no error bit" included. That one failed
    before the estimate had its box: wild but finite measurements (the fuzzer's +-1e300) entered
    the estimate and the step after overflowed. The estimate is now brought back into the box
    (ESTIMATE_CLAMPED, tested above), so a clean step after them is clean."""
    from c_support import build_driver, run

    import test_c_safety as safety

    folder = builds.controller("pneumatic_leg_observer").folder
    exe = build_driver(folder, "fuzz.c", tmp_path / "fuzz", [*safety.SANITIZE, "-Wall", "-Wextra"], batch=True)
    proc = run([exe, str(safety.FUZZ_STEPS), "1"], env={"ASAN_OPTIONS": "detect_leaks=1:abort_on_error=0",
                                                         "UBSAN_OPTIONS": "print_stacktrace=1"})
    assert "runtime error" not in proc.stderr and "Sanitizer" not in proc.stderr, proc.stderr[-3000:]
    failures = [line for line in proc.stderr.splitlines() if line.startswith("step ") or line.startswith("batch")]
    assert not failures, failures[:5]
    counts = safety._fuzz_counts(proc.stdout)
    assert counts["steps"] == safety.FUZZ_STEPS
    for what in ("ok", "saturated", "bad_input", "numeric", "bad_param"):
        assert counts[what] >= 20, counts
    record_property("figures", "observer ASan+UBSan fuzz: " + ", ".join(f"{k} {v}" for k, v in counts.items()))


def test_the_estimate_is_kept_in_its_box(builds):
    """A finite estimate outside the box (each joint's range widened by a tenth of it on each side,
    twice the velocity and acceleration limits, read here from the robot file) is brought back to
    the box's face and the step says so (ESTIMATE_CLAMPED, a warning: the law runs on the clamped
    estimate); an estimate inside it is left alone and the bit stays clear."""
    lo, hi = estimate_box(PNEUMATIC_LEG_OBSERVER)
    ctl = builds.controller("pneumatic_leg_observer")
    ctl.init()
    try:
        far = np.array([5.0, -7.0, 1e3, -1e3, 1e6, -1e6])  # every entry beyond its face
        ctl.reset(far)
        ctl.step(np.array([1.4, -1.9]), np.zeros(ctl.nref))
        assert ctl.status & smcgen.STATUS_ESTIMATE_CLAMPED and not ctl.status & smcgen.STATUS_ERROR_MASK
        np.testing.assert_array_equal(ctl.xhat, np.where(far > 0, hi, lo))
        inside = 0.5 * (lo + hi) + 0.25 * (hi - lo)
        ctl.reset(inside)
        ctl.step(np.array([0.0, 0.0]), np.zeros(ctl.nref))
        assert not ctl.status & smcgen.STATUS_ESTIMATE_CLAMPED
        np.testing.assert_array_equal(ctl.xhat, inside)
    finally:
        ctl.init()
