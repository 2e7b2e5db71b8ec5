"""Per-joint rig effects, the sensor on a measured τ in the C batch, and check's rig loop against
the closed loop (issue 20, docs/rig.md).

The reference integrator on a per-joint rig (a valve on one joint only, different delays, an
encoder on one joint) is checked against an independent loop written here from docs/rig.md's
definitions; the C batch against the reference integrator (per-joint rig; the pressure sensor's
noise on `measured: [q, tau]`, the same draws); check's verdict against the C batch's closed loop
on seven rigs.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import smcgen
from analysis_helpers import variant
from reference import leg as ref
from robots import PNEUMATIC_LEG, PNEUMATIC_LEG_IMPLICIT, PNEUMATIC_LEG_SUPER_TWISTING
from smcgen.description.rig import Rig
from smcgen.errors import AnalysisError, DescriptionError
from smcgen.rig import effects_of, parse_rig, rig_of
from smcgen.sim import Sine, metrics, simulate, simulate_batch

AMPLITUDE, OMEGA = 0.2, np.pi
# The hip behind a 100 Hz second-order valve with 1.5 samples of delay; the knee without a valve
# (the command acts directly) and 0.4 ms of delay; an encoder on the hip only.
JOINT_RIG = {"valve": {"frequency": [100.0, None], "damping": [0.7, None]}, "delay": [0.0015, 0.0004],
             "encoder": {"counts": [65536, None]}}


# --------------------------------------------------------------------------- the section


@pytest.mark.parametrize("rig, key, words", [
    ({"valve": {"time_constant": [0.003, None], "frequency": [100.0, None], "damping": [0.7, None]}}, "rig.valve",
     "joint 'hip'"),
    ({"valve": {"frequency": [100.0, None], "damping": [None, 0.7]}}, "rig.valve.damping", "joint 'hip'"),
    ({"valve": {"time_constant": [0.003, None], "rate_limit": [None, 1.0]}}, "rig.valve.rate_limit", "joint 'knee'"),
    ({"valve": {"time_constant": [0.003, 0.004, 0.005]}}, "rig.valve.time_constant", "2 joints"),
    ({"delay": [0.001, 0.002, 0.003]}, "rig.delay", "2 joints"),
    ({"delay": [-0.001, None]}, "rig.delay[0]", ">= 0"),
    ({"encoder": {"counts": [None, -3.0]}}, "rig.encoder.counts[1]", "> 0"),
])
def test_bad_per_joint_values_name_the_key_and_joint(tmp_path, rig, key, words):
    path = variant(PNEUMATIC_LEG, tmp_path, "bad", {"rig": rig})
    with pytest.raises(DescriptionError) as err:
        smcgen.load_description(path)
    assert err.value.key == key and words in str(err.value) and "\n" not in str(err.value), str(err.value)


def test_per_joint_values_in_the_section_and_the_option(tmp_path):
    desc = smcgen.load_description(PNEUMATIC_LEG)
    fx = effects_of(Rig.model_validate(JOINT_RIG), desc)
    assert fx.valve.order == (2, 0) and list(fx.valve.valved) == [True, False]
    assert list(fx.delay) == [0.0015, 0.0004] and fx.encoder_step[0] == 2 * np.pi / 65536 and fx.encoder_step[1] == 0
    same = effects_of(parse_rig("valve.frequency=100/none,valve.damping=0.7/none,delay=0.0015/0.0004,"
                                "encoder.counts=65536/none", desc), desc)
    assert same.valve == fx.valve and np.array_equal(same.delay, fx.delay)
    assert np.array_equal(same.encoder_step, fx.encoder_step)
    mixed = effects_of(parse_rig("valve.time_constant=none/0.004,valve.frequency=100/none,valve.damping=0.7/none",
                                 desc), desc)
    assert mixed.valve.order == (2, 1) and mixed.valve.time_constant[1] == 0.004
    with pytest.raises(AnalysisError, match=r"^--rig valve\.damping: joint 'hip'"):
        parse_rig("valve.frequency=100/none,valve.damping=none/0.7", desc)
    with pytest.raises(AnalysisError, match=r"^--rig delay:"):
        parse_rig("delay=0.001/x", desc)
    # A scalar file is every joint's value, as before.
    scalar = effects_of(Rig.model_validate({"valve": {"time_constant": 0.003}, "delay": 0.001}), desc)
    assert scalar.valve.order == (1, 1) and list(scalar.delay) == [0.001, 0.001]


# --------------------------------------------------------------------------- an independent loop


def independent_joint_loop(data, controller, duration):
    """docs/rig.md per joint, written here: the closed-form leg; the hip's pneumatic actuator fed
    by its own 100 Hz ζ 0.7 valve, the knee's directly; each joint's command acting from its own
    t_k + d_j (the latest arrived one; 0 before the first); the hip's q through a 2^16 encoder
    (its q̇, q̈ by backward differences), the knee's q, q̇, q̈ exact."""
    leg = ref.Leg(ref.params_from_file(data))
    J, B, E = (np.array([float(j["actuator"][k]) for j in data["joints"]]) for k in "JBE")
    w, zeta = 2 * np.pi * 100.0, 0.7
    d = np.array([0.0015, 0.0004])
    step = 2 * np.pi / 65536
    Ts = float(data["controller"]["sample_time"])
    N = int(round(duration / Ts)) + 1

    def qdd_of(z):
        q, qd, tau = z[0:2], z[2:4], z[4:6]
        return np.linalg.solve(leg.M(q), tau - leg.C(q, qd) @ qd - leg.G(q) - leg.Fv(qd))

    def f(z, i):  # z = (q, qd, tau, i_v, di_v/dt) of the hip's valve; i (2,) what each joint's line holds
        qd, tau, iv, ivd = z[2:4], z[4:6], z[6], z[7]
        reach = np.array([iv, i[1]])
        return np.concatenate([qd, qdd_of(z), J * reach - B * tau - E * qd, [ivd, w * w * (i[0] - iv) - 2 * zeta * w * ivd]])

    sent: list[tuple[float, np.ndarray]] = []

    def acting(t):
        out = np.zeros(2)
        for j in range(2):
            arrived = [u[j] for tj, u in sent if tj + d[j] <= t]
            out[j] = arrived[-1] if arrived else 0.0
        return out

    z = np.concatenate([np.zeros(4), leg.G(np.zeros(2)), np.zeros(2)])
    controller.reset()
    qs, us, prev = [], [], None
    for k in range(N):
        t = k * Ts
        qm = np.array([np.round(z[0] / step) * step, z[1]])
        qdd_true = qdd_of(z)
        if prev is None:
            qd_m, qdd_m = np.array([0.0, z[3]]), np.array([0.0, qdd_true[1]])
        else:
            qd_h = (qm[0] - prev[0]) / Ts
            qd_m, qdd_m = np.array([qd_h, z[3]]), np.array([(qd_h - prev[1]) / Ts, qdd_true[1]])
        prev = (qm[0], qd_m[0])
        r = np.concatenate([np.broadcast_to(v, (2,)) for v in Sine(AMPLITUDE, OMEGA)(t)])
        u = np.clip(controller.step(np.concatenate([qm, qd_m, qdd_m]), r), -0.02, 0.02)
        sent.append((t, u))
        qs.append(z[:2].copy())
        us.append(u)
        if k == N - 1:
            break
        t1 = (k + 1) * Ts
        cuts = sorted({t, t1, *(tj + dj for tj, _ in sent for dj in d if t < tj + dj < t1)})
        for a, b in zip(cuts, cuts[1:]):
            held = acting(a)
            z = solve_ivp(lambda _t, x: f(x, held), (a, b), z, method="DOP853", rtol=1e-10, atol=1e-12).y[:, -1]
    return np.array(qs), np.array(us)


@pytest.fixture(scope="module")
def joint_rig_file(tmp_path_factory):
    return variant(PNEUMATIC_LEG_IMPLICIT, tmp_path_factory.mktemp("joint_rig"), "implicit_joint_rig",
                   {"rig": JOINT_RIG})


def test_simulate_on_a_per_joint_rig_equals_an_independent_loop(builds, joint_rig_file):
    """0.2 s of A4 (implicit law) from rest: the same commands and motion, joint by joint."""
    model, ctl = builds.model("pneumatic_leg_implicit"), builds.controller("pneumatic_leg_implicit")
    fx = rig_of(smcgen.load_description(joint_rig_file))
    traj = simulate(model, ctl, Sine(AMPLITUDE, OMEGA), 0.2, rig=fx)
    q, u = independent_joint_loop(ref.read_yaml(joint_rig_file), ctl, 0.2)
    assert np.max(np.abs(traj.q - q)) <= 1e-9
    assert np.max(np.abs(traj.u - u)) <= 1e-7 * np.max(np.abs(u))
    qm = traj.measured_signal("q")
    assert np.any(qm[:, 0] != traj.q[:, 0]) and np.array_equal(qm[:, 1], traj.q[:, 1])  # the hip's encoder only
    # The knee has no valve: what reaches it is its delayed command itself; the hip's is the valve's output.
    assert np.array_equal(traj.u_act[1:, 1], traj.u[:-1, 1])  # 0.4 ms < T_s: u_{k-1} acts at t_k
    assert not np.allclose(traj.u_act[1:, 0], traj.u[:-1, 0])


def test_batch_on_a_per_joint_rig_agrees_with_the_reference_integrator(builds, joint_rig_file):
    model, ctl = builds.model("pneumatic_leg_implicit"), builds.controller("pneumatic_leg_implicit")
    fx = rig_of(smcgen.load_description(joint_rig_file))
    traj = simulate(model, ctl, Sine(AMPLITUDE, OMEGA), 0.3, rig=fx)
    res = simulate_batch(ctl, Sine(AMPLITUDE, OMEGA), 0.3, rig=fx, substeps=8, record=("q", "u", "y"))
    assert res.ok.all()
    assert np.max(np.abs(res.q[0] - traj.q)) <= 1e-8
    assert np.max(np.abs(res.u[0] - traj.u)) <= 1e-5 * np.max(np.abs(traj.u))
    uniform = simulate_batch(ctl, Sine(AMPLITUDE, OMEGA), 0.3, substeps=8, rig=effects_of(Rig.model_validate(
        {"valve": {"frequency": 100.0, "damping": 0.7}, "delay": 0.0015, "encoder": {"counts": 65536}}),
        model.description))
    assert np.max(np.abs(uniform.q[0] - res.q[0])) > 1e-6  # the knee's own rig changed the run


# --------------------------------------------------------------------------- the sensor in the C batch


SENSOR_RIG = {"pressure_sensor": {"noise": [0.002, 0.001], "resolution": 0.0005, "offset": [0.001, -0.0005]},
              "encoder": {"counts": 16384}, "seed": 3}


def test_batch_reads_the_pressure_sensor_as_the_reference_integrator(builds):
    """measured [q, tau] through a noisy, quantised, offset pressure sensor: the batch draws the
    reference integrator's very noise (the rig's seeded stream), so the measurements agree to
    the last bit and the motion to the integrators' difference; without the sensor it differs."""
    model, ctl = builds.model("pneumatic_leg_tau"), builds.controller("pneumatic_leg_tau")
    fx = effects_of(Rig.model_validate(SENSOR_RIG), model.description)
    traj = simulate(model, ctl, Sine(AMPLITUDE, OMEGA), 0.3, rig=fx)
    res = simulate_batch(ctl, Sine(AMPLITUDE, OMEGA), 0.3, rig=[fx, fx.scaled()], substeps=8,
                         record=("q", "u", "y"))
    tau_block = slice(2, 4)  # y = (q, tau)
    assert np.array_equal(res.y[0][:, tau_block], traj.y[:, tau_block])
    assert np.array_equal(res.y[1], res.y[0])  # two runs of one rig (seed): one noise sequence
    assert np.max(np.abs(res.q[0] - traj.q)) <= 1e-9
    assert np.max(np.abs(res.u[0] - traj.u)) <= 1e-9 * np.max(np.abs(traj.u))
    r = 0.0005
    assert np.allclose(res.y[0][:, tau_block] / r, np.round(res.y[0][:, tau_block] / r), rtol=0, atol=1e-9)
    exact = simulate_batch(ctl, Sine(AMPLITUDE, OMEGA), 0.3, substeps=8,
                           rig=effects_of(Rig.model_validate({"encoder": {"counts": 16384}}), model.description))
    assert np.max(np.abs(exact.u[0] - res.u[0])) > 1e-4


def test_batch_sensor_noise_has_the_documented_statistics(builds):
    """Without rounding, τ_m − τ over 4000 samples has mean o and standard deviation σ per joint
    (to 5 standard errors), the draws of a different seed differ, the same seed repeats."""
    model, ctl = builds.model("pneumatic_leg_tau"), builds.controller("pneumatic_leg_tau")
    sigma, offset = np.array([0.002, 0.001]), np.array([0.001, -0.0005])
    rigs = [effects_of(Rig.model_validate({"pressure_sensor": {"noise": list(sigma), "offset": list(offset)},
                                           "seed": s}), model.description) for s in (11, 12, 11)]
    res = simulate_batch(ctl, Sine(AMPLITUDE, OMEGA), 4.0, rig=rigs, record=("q", "x", "y"))
    tau_true = res.x[0][:, 4:6]  # the pneumatic plant's state (q, qd, tau)
    resid = res.y[0][:, 2:4] - tau_true
    N = resid.shape[0]
    assert np.all(np.abs(resid.mean(axis=0) - offset) < 5 * sigma / np.sqrt(N))
    assert np.all(np.abs(resid.std(axis=0) / sigma - 1) < 5 / np.sqrt(2 * N))
    assert np.array_equal(res.y[2], res.y[0]) and not np.array_equal(res.y[1], res.y[0])


# --------------------------------------------------------------------------- check against the closed loop


def _rig_check(path):
    from smcgen.analysis.check import run_checks

    report = run_checks(smcgen.load(path), samples=50)
    return {c.name: c for c in report.checks}["sampled surface loop on the rig"], report


# (rig, what the C batch shows): A1's shipped design.
VERDICTS = [
    ({}, "converges"),
    ({"valve": {"time_constant": 0.003}}, "converges"),  # stable with the rig
    ({"valve": {"time_constant": 0.01}}, "limit cycle"),  # the gap the scalar surface loop missed
    ({"valve": {"frequency": 100.0, "damping": 0.7}}, "limit cycle"),
    ({"delay": 0.001}, "limit cycle"),
    ({"valve": {"time_constant": [None, 0.01]}}, "limit cycle"),  # the knee's valve alone
    ({"valve": {"time_constant": [0.01, None]}}, "converges"),  # the hip's alone
]


@pytest.mark.parametrize("rig, seen", VERDICTS)
def test_check_verdict_agrees_with_the_closed_loop_on_the_rig(tmp_path, builds, rig, seen):
    """check fails exactly the rigs on which A1's closed loop (the C batch, 0.2 sin(πt), 2 s)
    limit-cycles: the command chatters by more than 0.1 mA per sample after 1 s where it fails,
    below 0.01 mA where it passes (measured: 0.008 mA without a rig, 0.3-6 mA on the failing ones)."""
    path = variant(PNEUMATIC_LEG, tmp_path, "rigged", {"rig": rig} if rig else {})
    check, report = _rig_check(path)
    desc = smcgen.load_description(path)
    res = simulate_batch(builds.controller("pneumatic_leg"), Sine(AMPLITUDE, OMEGA), 2.0, rig=rig_of(desc),
                         record=("q", "u", "u_raw"))
    chatter = float(np.max(metrics(res, after=1.0).chattering[0]))
    if seen == "limit cycle":
        assert chatter > 1e-4
        assert check.status == "fail" and report.exit_code() == 1 and check.values["spectral_radius"] > 1
        assert (0 < check.values["margin"] < 1) if check.values["margin"] is not None else (
            check.values["stable_gain_range"][0] > 1)
        assert "knee" in check.summary and "gain margin" in check.summary
    else:
        assert chatter < 1e-5
        assert check.status in ("pass", "n/a") and report.exit_code() == 0
        if rig:
            assert check.values["spectral_radius"] < 1 and check.values["margin"] > 1


def test_check_margin_is_where_the_closed_loop_breaks(tmp_path, builds):
    """The margin on A1 with the 10 ms valve (0.48): F, K × 0.8 margin converges on the rig
    (chatter 2e-5 A at 0.9, slowly decaying near the edge), × 1.2 margin limit-cycles, in the C
    batch (the gains as run-time parameters)."""
    path = variant(PNEUMATIC_LEG, tmp_path, "lag", {"rig": {"valve": {"time_constant": 0.01}}})
    check, _ = _rig_check(path)
    margin = check.values["margin"]
    assert 0.4 < margin < 0.6
    ctl = builds.controller("pneumatic_leg")
    F, K = np.asarray(ctl.params.F), np.asarray(ctl.params.K)
    fx = rig_of(smcgen.load_description(path))
    chatter = {}
    for c in (0.8, 1.2):
        res = simulate_batch(ctl, Sine(0.02, OMEGA), 2.0, rig=fx, params={"F": c * margin * F, "K": c * margin * K},
                             record=("q", "u"))
        chatter[c] = float(np.max(metrics(res, after=1.0).chattering[0]))
    assert chatter[0.8] < 1e-4 < chatter[1.2], chatter


def test_tune_radius_limit_takes_the_tightest_joint(tmp_path):
    """tune's radius limit on a per-joint rig: the smaller of the joints' own critical gains."""
    from smcgen.analysis.check.rigloop import critical_gain
    from smcgen.rig.valve import Valve
    from smcgen.tune.space import rig_radius_limit

    ts = 1e-3
    desc = smcgen.load_description(variant(PNEUMATIC_LEG, tmp_path, "joints", {
        "rig": {"valve": {"frequency": [100.0, None], "damping": [0.7, None]}, "delay": [0.0, 0.0005]}}))
    hip = critical_gain(ts, Valve.uniform(1, 2, omega=2 * np.pi * 100, damping=0.7), 0.0)
    knee = critical_gain(ts, None, 0.0005)
    assert rig_radius_limit(desc) == pytest.approx(min(hip, knee), abs=1e-12)
    assert hip != pytest.approx(knee, abs=1e-3)


def test_per_joint_rig_uncertainty_draws_one_factor_per_joint(tmp_path):
    """uncertainty.rig as a list: each joint its own factor within its own half-width (a scalar
    stays one factor for every joint)."""
    from smcgen.analysis.uncertainty import campaign_factors, rig_for

    path = variant(PNEUMATIC_LEG, tmp_path, "unc", {
        "rig": {"valve": {"time_constant": [0.005, 0.004]}, "delay": [0.001, 0.0005]},
        "uncertainty": {"rig": {"valve": [0.5, 0.0], "delay": 0.4}}})
    desc = smcgen.load_description(path)
    fx = rig_of(desc)
    for f in campaign_factors(desc, 3, 20):
        assert 0.5 <= f["rig.valve"][0] <= 1.5 and f["rig.valve"][1] == 1.0
        assert f["rig.delay"][0] == f["rig.delay"][1] and 0.6 <= f["rig.delay"][0] <= 1.4
        drawn = rig_for(fx, f)
        np.testing.assert_allclose(drawn.valve.time_constant, np.array([0.005, 0.004]) * f["rig.valve"], rtol=1e-15)
        np.testing.assert_allclose(drawn.delay, fx.delay * f["rig.delay"], rtol=1e-15)
    with pytest.raises(DescriptionError) as err:
        smcgen.load_description(variant(PNEUMATIC_LEG, tmp_path, "bad_unc", {
            "rig": {"delay": 0.001}, "uncertainty": {"rig": {"delay": [0.1, 0.2, 0.3]}}}))
    assert err.value.key == "uncertainty.rig.delay"


def test_linearised_loop_is_affine_in_the_gain_factor(builds):
    """check evaluates J(c) = J0 + c J1 from two Jacobians: the full Jacobian at other c agrees
    (A1, the per-joint rig: valves, fractional delays), and without a rig the map's radius has the
    §3.3 loop's limit: F, K × 2/ρ (ρ = 1.39) is where it loses stability, to 5 %."""
    from smcgen.analysis.check import rigmap

    model = builds.model("pneumatic_leg")
    law = model.control_law if hasattr(model, "control_law") else None
    if law is None:
        from smcgen.control.law import build_law
        law = build_law(model.description, model.kinematics)
    fx = effects_of(Rig.model_validate(JOINT_RIG), model.description)
    lmap, jac = rigmap.loop_map(model, law, fx, np.zeros(2))
    used = np.ones(jac.size1_out(0), dtype=bool)
    used[6 + 1] = False  # the knee has no valve: its i_v entry is not a state
    used[6 + 2 + 1] = False
    for c in (0.3, 2.0):
        full = jac(lmap.z0, c).full()[np.ix_(used, used)]
        np.testing.assert_allclose(lmap.matrix(c), full, rtol=1e-12, atol=1e-12)
    ideal, _ = rigmap.loop_map(model, law, effects_of(None, model.description), np.zeros(2))
    lo, hi = ideal.stable_range()
    assert lo == 0.0 and hi == pytest.approx(1.44, rel=0.05)  # 1.40: the plant's own B, E terms


def test_scalar_rig_loop_names_the_tightest_joint(tmp_path):
    """Laws without a finite slope at s = 0 (super-twisting) keep the scalar surface loop, per
    joint: the hip's 100 Hz valve (a_c 0.635) is tighter than the knee's one-sample delay (1.0)."""
    from smcgen.analysis.check.rigloop import critical_gain
    from smcgen.rig.valve import Valve

    path = variant(PNEUMATIC_LEG_SUPER_TWISTING, tmp_path, "st", {
        "rig": {"valve": {"frequency": [100.0, None], "damping": [0.7, None]}, "delay": [0.0, 0.001]}})
    check, report = _rig_check(path)
    gains = check.values["critical_radius_per_joint"]
    np.testing.assert_allclose(gains, [critical_gain(1e-3, Valve.uniform(1, 2, omega=2 * np.pi * 100, damping=0.7),
                                                     0.0), critical_gain(1e-3, None, 0.001)], rtol=1e-12)
    assert check.values["critical_radius"] == gains[0] and "hip's valve/delay the tightest" in check.summary
    assert check.values["max_radius"] > gains[0]  # ρ 0.72 of the shipped super-twisting gains
    assert check.status == "fail" and report.exit_code() == 1 and "joints hip)" in check.summary
