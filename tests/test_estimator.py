"""The estimator of measured [q, tau] (docs/estimator.md) in the generated C.

Checked three ways at seeded random states: the compiled C step (through the binding) against the
symbolic estimator (smcgen.control.estimator, CasADi), and both against a NumPy estimator written
here from docs/estimator.md alone on the independent leg model of tests/reference/leg.py. Then the
step's semantics (start from the measurement, bad input held, a non-finite estimate restarted), the
description's checks (one line naming the key), and simulate / simulate_batch measuring the plant's
own torque.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

import smcgen
from reference import leg as ref
from robots import estimate_box
from smcgen.description.load import parse
from smcgen.sim import Sine, simulate, simulate_batch

NAME = "pneumatic_leg_tau"
SEED = 23
N = 2
REL = 1e-11


def err(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.linalg.norm(a - b) / (np.linalg.norm(b) + 1e-9))


@pytest.fixture(scope="module")
def tau_ctl(builds):
    ctl = builds.controller(NAME)
    ctl.init()
    yield ctl
    ctl.init()


def numpy_estimate(leg, p, xhat, y, substeps, h):
    """docs/estimator.md: Euler sub-steps of (q, qd, d)-hat with y = (q, tau) held, the innovation
    q-hat + (T_s/2) qd-hat - q_k (T_s = substeps h), then qdd-hat = a(q-hat, qd-hat, tau) + d-hat."""
    q, qd, d = xhat[:N].copy(), xhat[N : 2 * N].copy(), xhat[3 * N :].copy()
    qm, tau = y[:N], y[N:]
    g1, g2, g3 = p["Gamma1"], p["Gamma2"], p["Gamma3"]
    for _ in range(substeps):
        e = q + 0.5 * substeps * h * qd - qm
        a = leg.forward_dynamics(q, qd, tau)
        q, qd, d = q + h * (qd - g1 * e), qd + h * (a + d - g2 * e), d + h * (-g3 * e)
    return np.concatenate([q, qd, leg.forward_dynamics(q, qd, tau) + d, d])


def random_case(rng):
    q = rng.uniform(-0.8, 0.8, N)
    xhat = np.concatenate([q, rng.uniform(-2, 2, N), rng.uniform(-20, 20, N), rng.uniform(-5, 5, N)])
    y = np.concatenate([q + rng.normal(0, 1e-3, N), rng.uniform(-3, 3, N)])
    return xhat, y, rng.uniform(-1, 1, 4 * N)


def test_sizes_and_manifest(tau_ctl):
    assert tau_ctl.ny == 2 * N and tau_ctl.nx == 4 * N
    assert tau_ctl.observer["kind"] == "estimator" and tau_ctl.observer["measured"] == ["q", "tau"]


def test_c_equals_symbolic_and_numpy(tau_ctl, builds):
    robot = builds.model(NAME)
    est = robot.observer  # the estimator's functions (the observer's shapes)
    leg = ref.Leg(ref.params_from_file(ref.read_yaml(builds.path(NAME))))
    p = tau_ctl.params.as_dict()
    args = [p[f.name] for f in est.layout.fields]
    lo, hi = estimate_box(builds.path(NAME), free_blocks=1)
    rng = np.random.default_rng(SEED)
    clamped = 0
    for _ in range(20):
        xhat0, y, r = random_case(rng)
        tau_ctl.reset(xhat0)
        tau_ctl.step(y, r)  # a given estimate is the estimate at this step: nothing integrated
        np.testing.assert_array_equal(tau_ctl.xhat, xhat0)
        tau_ctl.step(y, r)
        assert tau_ctl.status & 6 == 0
        sym = xhat0
        for _ in range(est.substeps):
            sym = est.substep(sym, y, np.zeros(N), *args).full()[:, 0]
        sym = est.accel(sym, y, *args).full()[:, 0]
        # the step keeps the estimate in its box (docs/observer.md) and says when it did
        outside = bool(np.any(sym < lo) or np.any(sym > hi))
        clamped += outside
        assert bool(tau_ctl.status & smcgen.STATUS_ESTIMATE_CLAMPED) == outside
        assert err(tau_ctl.xhat, np.clip(sym, lo, hi)) < REL
        mine = numpy_estimate(leg, p, xhat0, y, est.substeps, est.h)
        assert err(tau_ctl.xhat, np.clip(mine, lo, hi)) < 1e-9
    assert clamped <= 10  # most cases compare the unclamped estimate



def test_first_step_starts_from_the_measurement(tau_ctl):
    tau_ctl.reset()
    tau_ctl.step(np.array([0.1, -0.2, 0.5, 0.3]), np.zeros(4 * N))
    np.testing.assert_array_equal(tau_ctl.xhat, [0.1, -0.2, 0, 0, 0, 0, 0, 0])


def test_bad_torque_measurement_holds_the_estimate(tau_ctl):
    tau_ctl.reset()
    tau_ctl.step(np.array([0.1, 0.2, 0.5, 0.3]), np.zeros(4 * N))
    before, u_before = tau_ctl.xhat.copy(), tau_ctl.u.copy()
    u = tau_ctl.step(np.array([0.1, 0.2, np.nan, 0.3]), np.zeros(4 * N))
    assert tau_ctl.status & smcgen.STATUS_BAD_INPUT
    np.testing.assert_array_equal(tau_ctl.xhat, before)
    np.testing.assert_array_equal(u, u_before)


def test_float_build_tracks_the_double_one(builds, tmp_path_factory):
    """The float build's estimate after a few steps stays within single-precision round-off of the double's."""
    from c_support import float_controller

    single, double = float_controller(builds, tmp_path_factory, NAME), builds.controller(NAME)
    rng = np.random.default_rng(SEED)
    xhat0, y, r = random_case(rng)
    for c in (single, double):
        c.init()
        c.reset(xhat0)
        for k in range(5):
            c.step(y + 1e-3 * k, r)
    assert err(single.xhat, double.xhat) < 1e-4
    double.init()


def test_non_finite_estimate_restarts_from_the_next_measurement(tau_ctl):
    try:
        tau_ctl.reset(np.array([0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0]))
        tau_ctl.step(np.zeros(2 * N), np.zeros(4 * N))
        held = tau_ctl.u.copy()
        tau_ctl.params.Gamma3 = 1e308  # finite, but the estimate overflows
        tau_ctl.step(np.array([0.01, 0.0, 0.0, 0.0]), np.zeros(4 * N))
        assert tau_ctl.status & smcgen.STATUS_NUMERIC
        np.testing.assert_array_equal(tau_ctl.u, held)
        assert tau_ctl._c.xhat_phase == 0
        np.testing.assert_array_equal(tau_ctl.xhat, np.zeros(4 * N))
        tau_ctl.init()
        tau_ctl.step(np.array([0.01, 0.02, 0.0, 0.0]), np.zeros(4 * N))
        assert tau_ctl.status & 6 == 0
    finally:
        tau_ctl.init()


BAD = [
    (lambda c: c.pop("estimator"), "controller.estimator: required when q and tau are measured"),
    (lambda c: c.update(measured=["q"]), r"controller.estimator: given with measured \[q\]"),
    (lambda c: c.update(measured=["tau", "q"]), r"controller.measured: \[tau, q\]: tau is measured only as \[q, tau\]"),
    (lambda c: c.update(measured=["q", "qd", "tau"]), r"controller.measured: \[q, qd, tau\]"),
    (lambda c: c.update(observer=dict(Gamma1=1, Gamma2=1, Gamma3=1, lambda1=1, lambda2=1, lambda3=1)),
     "controller.observer: not allowed with measured"),
    (lambda c: c["estimator"].update(Gamma3=1e9), "controller.estimator: p\\^3 .* is not Hurwitz for joint 'hip'"),
    (lambda c: c["estimator"].update(Gamma1=[1, 2, 3]), "controller.estimator.Gamma1: has 3 values"),
    (lambda c: c["estimator"].update(substeps=0), "controller.estimator.substeps"),
    (lambda c: c["estimator"].update(bandwidth=3), "controller.estimator.bandwidth"),
]


@pytest.mark.parametrize("edit, message", BAD)
def test_bad_descriptions_one_clear_line(builds, edit, message):
    data = ref.read_yaml(builds.path(NAME))
    data = copy.deepcopy(data)
    edit(data["controller"])
    with pytest.raises(smcgen.DescriptionError, match=message) as info:
        parse(data, "leg.yaml")
    assert "\n" not in str(info.value) and str(info.value).startswith("leg.yaml")


def test_torque_joints_refuse_tau(builds):
    data = copy.deepcopy(ref.read_yaml(builds.path("torque_leg")))
    ctl = data["controller"]
    ctl["measured"] = ["q", "tau"]
    ctl["estimator"] = {"Gamma1": 90, "Gamma2": 2700, "Gamma3": 27000}
    with pytest.raises(smcgen.DescriptionError, match="tau is the command itself"):
        parse(data, "arm.yaml")


def test_simulate_measures_the_plants_torque(tau_ctl, builds):
    tau_ctl.init()
    traj = simulate(builds.model(NAME), tau_ctl, Sine(0.2, np.pi), 0.2)
    np.testing.assert_array_equal(traj.y[:, :N], traj.q)
    np.testing.assert_allclose(traj.y[:, N:], traj.tau, rtol=0, atol=1e-15)
    assert np.ptp(traj.tau[:, 0]) > 0.1  # a moving torque, not a constant


def test_simulate_batch_equals_simulate(tau_ctl, builds):
    tau_ctl.init()
    traj = simulate(builds.model(NAME), tau_ctl, Sine(0.2, np.pi), 0.3)
    tau_ctl.init()
    batch = simulate_batch(tau_ctl, Sine(0.2, np.pi), 0.3, record=("q", "u", "x", "y"))
    q, x, y = batch.q[0], batch.x[0], batch.y[0]
    assert q.shape == traj.q.shape
    # The batch plant measures its own torque state (pneumatic: x = (q, qd, tau)).
    np.testing.assert_array_equal(y, np.hstack([x[:, :N], x[:, 2 * N :]]))
    assert np.max(np.abs(q - traj.q)) < 1e-6 * 0.2


@pytest.mark.parametrize("precision", ("double", "float"))
@pytest.mark.parametrize("cc", ("gcc", "clang"))
def test_strict_flags_no_warning(builds, tmp_path_factory, tmp_path, cc, precision):
    from c_support import STRICT, check, core_sources, float_controller, require, run

    compiler = require(cc)
    single = precision == "float"
    folder = (float_controller(builds, tmp_path_factory, NAME) if single else builds.controller(NAME)).folder
    for src in core_sources(folder):
        check(run([compiler, *STRICT, "-O2", "-c", src, "-o", tmp_path / (src.stem + ".o")], cwd=folder))


def test_fuzz_under_address_and_undefined_sanitizers(builds, tmp_path, record_property):
    """tests/c/fuzz.c on the estimator build, as on the observer's (tests/test_observer.py): no sanitizer
    report; the one contract exception is the observer's (the estimate is state, so the clean step
    after a wild finite measurement may overflow, then restarts)."""
    from c_support import build_driver, run

    import test_c_safety as safety

    folder = builds.controller(NAME).folder
    exe = build_driver(folder, "fuzz.c", tmp_path / "fuzz", [*safety.SANITIZE, "-Wall", "-Wextra"], batch=True)
    proc = run([exe, str(safety.FUZZ_STEPS), "1"], env={"ASAN_OPTIONS": "detect_leaks=1:abort_on_error=0",
                                                         "UBSAN_OPTIONS": "print_stacktrace=1"})
    assert "runtime error" not in proc.stderr and "Sanitizer" not in proc.stderr, proc.stderr[-3000:]
    failures = [line for line in proc.stderr.splitlines() if line.startswith("step ") or line.startswith("batch")]
    assert all(line.endswith("no recovery on a clean step (status 4)") for line in failures), failures[:5]
    counts = safety._fuzz_counts(proc.stdout)
    assert counts["steps"] == safety.FUZZ_STEPS
    for what in ("ok", "saturated", "bad_input", "numeric", "bad_param"):
        assert counts[what] >= 20, counts
    record_property("figures", "estimator ASan+UBSan fuzz: " + ", ".join(f"{k} {v}" for k, v in counts.items()))


def test_cli_bad_combination_is_one_line(builds, tmp_path):
    import subprocess
    import sys

    import yaml

    data = copy.deepcopy(ref.read_yaml(builds.path(NAME)))
    data["controller"].pop("estimator")
    bad = tmp_path / "leg.yaml"
    bad.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    proc = subprocess.run([sys.executable, "-m", "smcgen.cli", "build", str(bad), "--out", str(tmp_path / "out")],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "controller.estimator: required when q and tau are measured" in lines[0], proc.stderr
    assert not (tmp_path / "out").exists()


def test_scenario_noise_on_tau(builds):
    """A scenario's noise may name tau; the analysis path adds it to the tau block of y only."""
    from smcgen.analysis.simulate.scenario import NoisySensor, resolve

    data = copy.deepcopy(ref.read_yaml(builds.path(NAME)))
    data["scenario"] = {"duration": 0.3, "reference": {"type": "sine", "amplitude": 0.2, "omega": 3.14159},
                        "noise": {"q": 1e-4, "tau": [1e-3, 2e-3], "seed": 3}}
    run = resolve(parse(data, "leg.yaml"))
    assert set(run.noise) == {"q", "tau"}
    np.testing.assert_array_equal(run.noise["tau"], [1e-3, 2e-3])
    sensor = NoisySensor(["q", "tau"], run.noise, run.noise_seed, N)
    std = np.std(np.array([sensor(np.zeros(2 * N)) for _ in range(4000)]), axis=0)
    np.testing.assert_allclose(std, [1e-4, 1e-4, 1e-3, 2e-3], rtol=0.05)
