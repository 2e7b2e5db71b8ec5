"""The switching laws of equations.md §6 (implicit, super-twisting) against independent code.

- The implicit one-step prediction: smcgen's soft-threshold solve (exact for a diagonal M-hat,
  coordinate descent otherwise) against a brute-force NumPy solve over every sign pattern of the
  optimality conditions, and the scalar closed form of §6.1; the residual the default 3 sweeps
  leave on the UR5's M-hat (the figure in docs/switching.md).
- Super-twisting: the implicit closed form satisfies the implicit equations it solves.
- The whole law (CasADi) on the leg against the closed-form leg of tests/reference/leg.py plus a
  NumPy switching term, for every variant; the compiled C step against the CasADi law, with the
  state w: reset clears it, bad input freezes it, the anti-wind-up rule while clipped.
"""

from __future__ import annotations

import functools
import itertools

import casadi as ca
import numpy as np
import pytest
from conftest import SWITCHING_VARIANTS

from reference import leg as ref
from smcgen import STATUS_BAD_INPUT, STATUS_ERROR_MASK
from smcgen.control.switching import implicit_residual, implicit_surface, super_twisting

TS = 1e-3


def brute_force_surface(M: np.ndarray, s: np.ndarray, F: np.ndarray, K: np.ndarray, Ts: float) -> np.ndarray:
    """The exact minimiser of 1/2 x'Wx - x'Ms + Ts sum K|x| by its optimality conditions: for the
    sign pattern sigma of x, W_AA x_A = b_A - Ts K_A sigma_A on the active set A, and
    |b_j - W_jA x_A| <= Ts K_j off it. W SPD: exactly one pattern fits."""
    n = len(s)
    W, b = M + np.diag(Ts * F), M @ s
    found = []
    for sigma in itertools.product((-1, 0, 1), repeat=n):
        sig = np.array(sigma, dtype=float)
        act = sig != 0
        x = np.zeros(n)
        if act.any():
            x[act] = np.linalg.solve(W[np.ix_(act, act)], b[act] - Ts * K[act] * sig[act])
        if np.any(np.sign(x[act]) != sig[act]):
            continue
        off = ~act
        if np.all(np.abs(b[off] - W[np.ix_(off, act)] @ x[act]) <= Ts * K[off] * (1 + 1e-12)):
            found.append(x)
    assert len(found) == 1, found
    return found[0]


def numpy_solver(M, s, F, K, Ts, sweeps):
    """The documented solver written again: sweeps of coordinate descent from 0, then the
    active-set step on the signs found, kept when it satisfies the optimality conditions."""
    n = len(s)
    W, b, x = M + np.diag(Ts * F), M @ s, np.zeros(n)
    for _ in range(sweeps):
        for j in range(n):
            r = b[j] - W[j] @ x + W[j, j] * x[j]
            x[j] = np.sign(r) * max(abs(r) - Ts * K[j], 0) / W[j, j]
    sig = np.sign(x)
    act = sig != 0
    y = np.zeros(n)
    if act.any():
        y[act] = np.linalg.solve(W[np.ix_(act, act)], b[act] - Ts * K[act] * sig[act])
    r = b - W @ y
    ok = np.all(y[act] * sig[act] > 0) and np.all(np.abs(r[~act]) <= Ts * K[~act])
    return y if ok else x


@functools.lru_cache(maxsize=None)
def _surface_function(n: int, Ts: float, sweeps: int, diagonal: bool) -> ca.Function:
    # One Function per shape: building the expression (60 sweeps on 6 joints) costs far more than
    # evaluating it, and the tests evaluate each shape at many random points.
    ms = ca.SX.sym("m", n) if diagonal else ca.SX.sym("m", n, n)
    ss, fs, ks = ca.SX.sym("s", n), ca.SX.sym("F", n), ca.SX.sym("K", n)
    return ca.Function("sx", [ms, ss, fs, ks], [implicit_surface(ms, ss, fs, ks, Ts, sweeps, diagonal)])


def casadi_surface(M, s, F, K, Ts, sweeps, diagonal):
    fn = _surface_function(len(s), Ts, sweeps, diagonal)
    return fn(np.diag(M) if diagonal else M, s, F, K).full()[:, 0]


def random_spd(rng, n):
    a = rng.normal(size=(n, n))
    return a @ a.T + n * np.eye(n) * rng.uniform(0.05, 1.0)


def test_scalar_closed_form():
    """§6.1: v = -K sgn(s) when m|s| > T_s K, else s~ = 0 and v = -m s / T_s."""
    rng = np.random.default_rng(10)
    for _ in range(200):
        m, F, K = rng.uniform(0.01, 2.0), rng.uniform(0.1, 50), rng.uniform(0.1, 50)
        s = rng.uniform(-1, 1) * 3 * TS * K / m  # around the threshold T_s K / m: both branches
        x = casadi_surface(np.array([[m]]), np.array([s]), np.array([F]), np.array([K]), TS, 1, True)[0]
        v = ((m + TS * F) * x - m * s) / TS
        expect = -K * np.sign(s) if m * abs(s) > TS * K else -m * s / TS
        assert v == pytest.approx(expect, rel=1e-12, abs=1e-12 * K)
        assert abs(v) <= K * (1 + 1e-12)  # never more than K: no boundary layer to tune


@pytest.mark.parametrize("n", [2, 3, 6])
def test_coordinate_descent_converges_to_the_exact_solution(n):
    rng = np.random.default_rng(n)
    for _ in range(40):
        M = random_spd(rng, n)
        F, K = rng.uniform(1, 20, n), rng.uniform(1, 20, n)
        s = rng.uniform(-1, 1, n) * 3 * TS * K / np.diag(M)
        exact = brute_force_surface(M, s, F, K, TS)
        for sweeps in (1, 3):  # the fixed-sweep solver itself, against its NumPy twin
            np.testing.assert_allclose(casadi_surface(M, s, F, K, TS, sweeps, False), numpy_solver(M, s, F, K, TS, sweeps),
                                       rtol=1e-9, atol=1e-12 * (1 + np.abs(s).max()))
        cd = casadi_surface(M, s, F, K, TS, 60, False)
        np.testing.assert_allclose(cd, exact, rtol=0, atol=1e-10 * (1 + np.abs(exact).max()))
        assert implicit_residual(M, s, cd, F, K, TS) <= 1e-8
        # A diagonal M-hat is one exact pass.
        D = np.diag(np.diag(M))
        np.testing.assert_allclose(casadi_surface(D, s, F, K, TS, 1, True), brute_force_surface(D, s, F, K, TS),
                                   rtol=0, atol=1e-12 * (1 + np.abs(s).max()))


def test_default_sweeps_residual_on_the_ur5(builds, record_property):
    """The residual the sweeps (default 5) leave on the UR5's M-hat (docs/switching.md): max over
    samples of dist(v, -K Sgn(s~)) / K, and the error of u_fb = M-hat (s~ - s) / T_s."""
    model = builds.model("ur5_pneumatic")
    n = model.n
    rng = np.random.default_rng(5)
    F, K = np.full(n, 10.0), np.full(n, 5.0)
    samples = []
    for _ in range(100):
        M = model.M(rng.uniform(-np.pi, np.pi, n))
        s = rng.uniform(-1, 1, n) * 3 * TS * K / np.diag(M)
        samples.append((M, s, brute_force_surface(M, s, F, K, TS)))
    worst = {}
    for sweeps in (1, 3, 5, 8):
        res = ufb = 0.0
        for M, s, exact in samples:
            x = casadi_surface(M, s, F, K, TS, sweeps, False)
            res = max(res, implicit_residual(M, s, x, F, K, TS))
            ufb = max(ufb, np.max(np.abs(M @ (x - exact))) / TS / K.max())
        worst[sweeps] = (res, ufb)
    text = "; ".join(f"{k} sweeps: residual {r:.2e} K, |u_fb error| {u:.2e} K" for k, (r, u) in worst.items())
    record_property("figures", f"UR5 implicit solve, 100 random q, |s| ~ 3 T_s K / M_jj: {text}")
    assert worst[8][1] <= worst[5][1] <= worst[3][1] <= worst[1][1]
    assert worst[5][1] <= 0.1  # the default: the switching term within a tenth of K of the exact one
    assert worst[8][1] <= 1e-6


def test_implicit_super_twisting_solves_its_equations():
    """s+ = s + T_s nu, nu = -k1 |s+|^1/2 sgn(s+) + w_next, w_next in w - T_s k2 Sgn(s+)."""
    ss, ws, k1s, k2s = (ca.SX.sym(x) for x in ("s", "w", "k1", "k2"))
    nu, wn = super_twisting(ss, ws, k1s, k2s, TS, "implicit")
    fn = ca.Function("st", [ss, ws, k1s, k2s], [nu, wn])
    rng = np.random.default_rng(7)
    for _ in range(500):
        k1, k2 = rng.uniform(1, 50), rng.uniform(10, 1000)
        s, w = rng.uniform(-1, 1) * 3 * TS**2 * k2, rng.uniform(-1, 1) * 3 * TS * k2
        v, w_next = (float(a) for a in fn(s, w, k1, k2))
        s_plus = s + TS * v
        assert s_plus == pytest.approx(s + TS * (-k1 * np.sqrt(abs(s_plus)) * np.sign(s_plus) + w_next),
                                       abs=1e-12 * (abs(s) + TS * abs(w) + 1e-12))
        if s_plus != 0:
            assert w_next == pytest.approx(w - TS * k2 * np.sign(s_plus), rel=1e-12)
        else:
            assert abs(w_next - w) <= TS * k2 * (1 + 1e-12)


# ---------------------------------------------------------------- the whole law on the leg

LEG_LAWS = ["pneumatic_leg_implicit", "pneumatic_leg_super_twisting", *(
    v for v in SWITCHING_VARIANTS if v.startswith(("pneumatic_leg_implicit", "pneumatic_leg_super", "torque_leg")))]


def _numpy_feedback(data, law, q, s, w, p):
    """u_fb (n,) of §6 in NumPy, from the closed-form leg's M(q) (nominal = true rigid body here)."""
    leg = ref.Leg(ref.params_from_file(data))
    nom = data["controller"].get("nominal", {})
    mode = nom.get("M", "full")
    if mode == "constant_diagonal":
        M = np.diag(np.diag(leg.M(np.asarray(nom.get("M_at", [0, 0]), dtype=float))))
    elif mode == "median":
        M = leg.M(np.zeros(2))  # the ranges are symmetric: the midpoints are 0
    else:
        M = leg.M(q)
    # M is linear in the bodies' masses and inertias (centres of mass fixed): one common factor
    # (the torque leg's 30 % heavier nominal bodies) scales it.
    scale = nom.get("scale", {})
    assert scale.get("mass", 1.0) == scale.get("inertia", 1.0) and not any(j.get("armature") for j in data["joints"])
    M = M * scale.get("mass", 1.0)
    F = p["F"]
    if data["controller"]["switching"] == "implicit":
        if mode == "constant_diagonal":  # exact
            return M @ (brute_force_surface(M, s, F, p["K"], TS) - s) / TS
        return M @ (numpy_solver(M, s, F, p["K"], TS, data["controller"].get("sweeps", 5)) - s) / TS
    k1, k2 = p["k1"], p["k2"]
    if data["controller"].get("discretisation", "explicit") == "explicit":
        nu = -k1 * np.sqrt(np.abs(s)) * np.sign(s) + w
    else:
        a = s + TS * w
        x = (-TS * k1 + np.sqrt(TS**2 * k1**2 + 4 * np.maximum(np.abs(a) - TS**2 * k2, 0))) / 2
        nu = (np.where(np.abs(a) <= TS**2 * k2, 0, np.sign(a) * x**2) - s) / TS
    return -F * s + M @ nu


@pytest.mark.parametrize("name", LEG_LAWS)
def test_law_equals_closed_form_leg(builds, tmp_path_factory, name):
    """u_raw of the new law minus that of the sat law of the same file with the sat term taken
    out = the NumPy switching term, divided by the nominal input gain (pneumatic: J-hat)."""
    model = builds.model(name)
    data = ref.read_yaml(builds.path(name))
    law = model.control_law
    p = model.default_params()
    if "L" in data["controller"]:
        L = float(data["controller"]["L"])
        np.testing.assert_allclose(p["k1"], 1.5 * np.sqrt(L), rtol=1e-15)
        np.testing.assert_allclose(p["k2"], 1.1 * L, rtol=1e-15)
    # The same file with switching: sign and F -> F, K -> 0: the model term minus F s, exactly.
    base = {k: v for k, v in data["controller"].items() if k not in ("k1", "k2", "L", "discretisation", "sweeps")}
    base.update(switching="sign", K=1e-300)
    sat_model = builds_like(tmp_path_factory, name, {**data, "controller": base})
    rng = np.random.default_rng(11)
    rd = law.relative_degree
    gain = _input_gain(data, model, rd)
    for _ in range(50):
        y = rng.uniform(-0.5, 0.5, law.ny)
        r = rng.uniform(-0.5, 0.5, law.nref)
        w = rng.uniform(-5, 5, 2)
        u, s, w_next = model.law_step(y, r, w=w)
        u0, s0 = sat_model.law(y, r)
        np.testing.assert_allclose(s, s0, rtol=1e-14, atol=1e-14)
        expect = _numpy_feedback(data, law, y[:2], s, w, p) + p["F"] * s
        got = (u - u0) * gain
        np.testing.assert_allclose(got, expect, rtol=1e-9, atol=1e-9 * np.abs(expect).max())
        assert (w_next is None) == (law.state == 0)


def _input_gain(data, model, rd):
    if rd == 2:
        return np.ones(2)
    scale = data["controller"].get("nominal", {}).get("scale", {}).get("J", 1.0)
    return np.array([float(j["actuator"]["J"]) for j in data["joints"]]) * scale


_LIKE: dict = {}


def builds_like(factory, name, data):
    """A model of the robot file `data` (another law of the same robot), loaded once."""
    import yaml

    import smcgen

    if name not in _LIKE:
        path = factory.mktemp(f"{name}-sign") / f"{name}-sign.yaml"
        path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
        _LIKE[name] = smcgen.load(path)
    return _LIKE[name]


# ---------------------------------------------------------------- the C step and its state w

ST_ROBOTS = ["pneumatic_leg_super_twisting", "hydraulic_arm_super_twisting", "pneumatic_leg_super_twisting-implicit",
             "torque_leg-super_twisting", "pneumatic_leg_observer-super_twisting"]


@pytest.mark.parametrize("name", ["pneumatic_leg_implicit", *ST_ROBOTS[:4], "torque_leg-implicit"])
def test_c_step_equals_the_casadi_law_with_w(builds, name):
    """u_raw, s of the C against the CasADi law fed the C's own w; w follows the stated rule."""
    model, ctl = builds.model(name), builds.controller(name)
    law = model.control_law
    ctl.init()
    # Narrow limits, so that the command is often clipped and the anti-wind-up rule runs.
    ctl.params.u_min, ctl.params.u_max = 0.02 * ctl.params.u_min, 0.02 * ctl.params.u_max
    rng = np.random.default_rng(12)
    clipped = kept = 0
    for k in range(400):
        y, r = rng.uniform(-0.3, 0.3, law.ny), rng.uniform(-0.3, 0.3, law.nref)
        w = ctl.w.copy() if law.state else None
        ctl.step(y, r)
        u, s, w_next = model.law_step(y, r, w=w)
        scale = np.abs(u) + 1e-9
        assert np.all(np.abs(ctl.u_raw - u) <= 1e-10 * scale), (k, ctl.u_raw, u)
        np.testing.assert_allclose(ctl.s, s, rtol=1e-12, atol=1e-12)
        if law.state:
            lo, hi = ctl.params.u_min, ctl.params.u_max
            out = ((u > hi) & (w_next > w)) | ((u < lo) & (w_next < w))
            expect = np.where(out, w, w_next)
            np.testing.assert_allclose(ctl.w, expect, rtol=1e-12, atol=1e-12 * (np.abs(expect).max() + 1))
            clipped += int(out.any())
            kept += int((~out).any())
    ctl.init()
    if law.state:
        assert clipped > 0 and kept > 0  # both sides of the anti-wind-up rule ran


@pytest.mark.parametrize("name", ST_ROBOTS)
def test_w_reset_and_frozen_on_bad_input(builds, name):
    ctl = builds.controller(name)
    ctl.init()
    rng = np.random.default_rng(13)
    for _ in range(20):
        ctl.step(rng.uniform(-0.01, 0.01, ctl.ny), rng.uniform(-0.01, 0.01, ctl.nref))
    w = ctl.w.copy()
    assert np.any(w != 0)
    y = rng.uniform(-0.01, 0.01, ctl.ny)
    y[0] = np.nan
    ctl.step(y, np.zeros(ctl.nref))
    assert ctl.status & STATUS_BAD_INPUT and np.array_equal(ctl.w, w)
    ctl.params.k2 = [np.inf] * len(ctl.params.k2)
    ctl.step(rng.uniform(-0.01, 0.01, ctl.ny), np.zeros(ctl.nref))
    assert ctl.status & STATUS_ERROR_MASK and np.array_equal(ctl.w, w)
    ctl.init()
    assert np.all(ctl.w == 0)
    ctl.step(rng.uniform(-0.01, 0.01, ctl.ny), np.zeros(ctl.nref))
    ctl.reset()
    assert np.all(ctl.w == 0)
    with pytest.raises(AttributeError, match="has no state w"):
        builds.controller("pneumatic_leg_implicit").w


# ---------------------------------------------------------------- smcgen check


def _check(report, name):
    (c,) = [c for c in report.checks if c.name.startswith(name) and not c.name.startswith(f"{name} on the rig")]
    return c


def test_check_knows_the_new_laws(builds):
    from smcgen.analysis.check import report as checks

    imp = checks.run_checks(builds.model("pneumatic_leg_implicit"), samples=32, seed=1)
    loop = _check(imp, "sampled surface loop")
    assert loop.status == "n/a" and "implicit" in loop.summary
    assert _check(imp, "K against eta").status in ("pass", "warn")  # K still bounds the implicit term
    st = checks.run_checks(builds.model("pneumatic_leg_super_twisting"), samples=32, seed=1)
    assert _check(st, "sampled surface loop").status == "pass"
    gains = _check(st, "super-twisting gains")
    assert gains.status in ("pass", "warn") and not gains.values["L_declared"]
    L = gains.values["L"]
    np.testing.assert_allclose(gains.values["k2_needed"], 1.1 * L)
    # With L declared the configured gains are Levant's: pass, and the estimate is shown beside.
    declared = checks.run_checks(builds.model("pneumatic_leg_super_twisting-L"), samples=32, seed=1)
    g = _check(declared, "super-twisting gains")
    assert g.status == "pass" and g.values["L_declared"] and np.all(g.values["L"] == 200.0)
    assert g.values["L_estimate"] is not None


def test_perturbation_rate_does_not_depend_on_the_difference_step(builds):
    """The estimate of |d/dt (M^-1 delta)| is a derivative, not an artefact of h."""
    from smcgen.analysis.check.gainbound import perturbation_rate
    from smcgen.sim import Sine

    model = builds.model("pneumatic_leg_super_twisting")
    a = perturbation_rate(model, Sine(0.2, np.pi), 4.0, 64, np.random.default_rng(3), h=1e-4)
    b = perturbation_rate(model, Sine(0.2, np.pi), 4.0, 64, np.random.default_rng(3), h=1e-3)
    np.testing.assert_allclose(a, b, rtol=1e-2)
    assert np.all(a > 0)


@pytest.mark.parametrize("name", ["pneumatic_leg_implicit", "pneumatic_leg_super_twisting"])
def test_batch_simulator_runs_the_new_laws(builds, name):
    """The batch simulator (generated C plant, RK4) follows the reference integrator with the new
    laws, w included (it lives in the C struct each run resets)."""
    from smcgen.sim import Sine, simulate, simulate_batch
    from smcgen.sim.batch import DEFAULT_SUBSTEPS

    model, ctl = builds.model(name), builds.controller(name)
    ctl.init()
    traj = simulate(model, ctl, Sine(0.2, np.pi), 0.5)
    res = simulate_batch(ctl, Sine(0.2, np.pi), 0.5, runs=2, substeps=DEFAULT_SUBSTEPS, record=("q", "u"))
    assert np.max(np.abs(res.q - traj.q[None])) <= 1e-6
    assert np.max(np.abs(res.u - traj.u[None])) <= 1e-6


@pytest.mark.parametrize("name", ST_ROBOTS[:3])
def test_w_stays_finite_under_fuzzed_inputs(builds, name):
    """Random, huge (+-1e300), NaN and Inf signals and gains: w stays finite (an update that is not
    finite is never stored) and the command finite and within its limits."""
    ctl = builds.controller(name)
    ctl.init()
    rng = np.random.default_rng(14)
    defaults = ctl.params.as_dict()
    specials = np.array([np.nan, np.inf, -np.inf, 1e300, -1e300, 0.0])
    for k in range(3000):
        y, r = rng.uniform(-0.5, 0.5, ctl.ny), rng.uniform(-0.5, 0.5, ctl.nref)
        if k % 3 == 0:
            y[rng.integers(ctl.ny)] = rng.choice(specials)
        if k % 7 == 0:
            ctl.params.k2 = np.full(ctl.n, rng.choice([1e300, 1e-300, 400.0]))
        if k % 11 == 0:
            ctl.params.k2 = defaults["k2"]
        u = ctl.step(y, r)
        assert np.all(np.isfinite(ctl.w)), (k, ctl.w)
        assert np.all(np.isfinite(u)) and np.all(u >= ctl.params.u_min) and np.all(u <= ctl.params.u_max)
    ctl.init()


@pytest.mark.slow
@pytest.mark.parametrize("name", ["pneumatic_leg_implicit", "pneumatic_leg_super_twisting"])
def test_robustness_and_simulate_run_the_new_laws(builds, tmp_path, name):
    """smcgen robustness (the batch simulator over the uncertainty) and smcgen simulate (with
    chattering.png) on the new laws' examples, their own controllers given."""
    import json

    from analysis_helpers import smcgen_cli

    folder = str(builds.controller(name).folder)
    path = str(builds.path(name))
    proc = smcgen_cli("robustness", path, "--samples", "4", "--duration", "1.5", "--after", "1.0", "--seed", "2",
                      "--controller", folder, "--json", "--workers", "1")
    assert proc.returncode == 0, proc.stderr
    rep = json.loads(proc.stdout)
    assert rep["samples"] == 4 and rep["success_rate"] == 1.0
    proc = smcgen_cli("simulate", path, "--out", str(tmp_path / "sim"), "--duration", "1.2", "--controller", folder)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "sim" / "chattering.png").stat().st_size > 10_000
