"""Rig effects (issue 20, docs/rig.md): the `rig` section, the reference integrator, the C batch.

The reference integrator with a rig is checked against an independent loop written here from the
definitions of docs/rig.md alone (closed-form leg of tests/reference/leg.py, its own valve
states, its own delay bookkeeping, encoder and friction); the C batch simulator against the
reference integrator; then the qualitative rows of case-studies.md A7 on the batch.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import smcgen
from analysis_helpers import variant
from reference import leg as ref
from robots import PNEUMATIC_LEG, PNEUMATIC_LEG_IMPLICIT, PNEUMATIC_LEG_OBSERVER, TORQUE_LEG
from smcgen.description.rig import Rig
from smcgen.errors import AnalysisError, DescriptionError
from smcgen.rig import effects_of, parse_rig, rig_of
from smcgen.sim import Sine, metrics, simulate, simulate_batch

AMPLITUDE, OMEGA = 0.2, np.pi
# A rig with every effect that changes the loop: second-order valve, a delay of 1.5 samples,
# a 2^16 encoder, Coulomb + Stribeck friction, jitter.
RIG = {"valve": {"frequency": 100.0, "damping": 0.7}, "delay": 0.0015, "encoder": {"counts": 65536},
       "friction": {"coulomb": [0.0186, 0.0064], "stribeck": [0.0279, 0.0096], "stribeck_velocity": 0.05},
       "jitter": 0.0002, "seed": 7}


# --------------------------------------------------------------------------- the section


@pytest.mark.parametrize("rig, key", [
    ({"valve": {"frequency": 100.0}}, "rig.valve.damping"),
    ({"valve": {"time_constant": -1.0}}, "rig.valve.time_constant"),
    ({"valve": {"time_constant": 0.01, "frequency": 100.0, "damping": 0.7}}, "rig.valve"),
    ({"delay": -0.001}, "rig.delay"),
    ({"encoder": {"counts": [1000.0, 2000.0, 3000.0]}}, "rig.encoder.counts"),
    ({"friction": {"coulomb": "a"}}, "rig.friction.coulomb"),
    ({"torque_sensor": {"noise": 0.1}}, "rig.torque_sensor"),
    ({"jitter": 0.002}, "rig.jitter"),
    ({"valves": {}}, "rig.valves"),
])
def test_bad_rig_values_name_the_key(tmp_path, rig, key):
    path = variant(PNEUMATIC_LEG, tmp_path, "bad", {"rig": rig})
    with pytest.raises(DescriptionError) as err:
        smcgen.load_description(path)
    assert err.value.key == key and "\n" not in str(err.value), str(err.value)


def test_option_is_checked_as_the_section():
    desc = smcgen.load_description(PNEUMATIC_LEG)
    assert parse_rig("none", desc) is None
    for spec, start in (("valve.frequency=100", "--rig valve.damping:"), ("delay=x", "--rig delay:"),
                        ("jitter=0.01", "--rig jitter:"), ("foo=1", "--rig foo:"), ("delay", "--rig:")):
        with pytest.raises(AnalysisError, match="^" + start.replace(".", r"\.")):
            parse_rig(spec, desc)
    fx = effects_of(parse_rig("valve.frequency=100,valve.damping=0.7,encoder.counts=4096/8192,delay=0.002", desc), desc)
    assert fx.valve.order == (2, 2) and fx.valve.omega == pytest.approx((200 * np.pi,) * 2)
    assert list(fx.delay) == [0.002, 0.002]
    np.testing.assert_allclose(fx.encoder_step, 2 * np.pi / np.array([4096, 8192]), rtol=1e-15)


def test_rig_never_changes_the_generated_code(tmp_path):
    from smcgen.pipeline import input_hash

    plain = smcgen.load_description(PNEUMATIC_LEG)
    rigged = smcgen.load_description(variant(PNEUMATIC_LEG, tmp_path, "rigged", {"rig": RIG}))
    assert rigged.rig is not None and input_hash(rigged) == input_hash(plain)


# --------------------------------------------------------------------------- an independent loop


def rig_friction(qd, fc, fs, vs):
    return (fc + (fs - fc) * np.exp(-((qd / vs) ** 2))) * np.tanh(qd / 1e-3)


def independent_rig_loop(data, rig, controller, duration):
    """The sampled loop on the rig, from docs/rig.md: closed-form leg with rig friction, the
    pneumatic actuator behind a second-order valve, every computed command applied from
    t_j + d on (the latest arrived one; 0 before the first), the encoder's q with backward
    differences, sample instants k T_s + U[0, j] from the seed's stream 1."""
    leg = ref.Leg(ref.params_from_file(data))
    J, B, E = (np.array([float(j["actuator"][k]) for j in data["joints"]]) for k in "JBE")
    fc, fs, vs = (np.asarray(rig["friction"][k], dtype=float) for k in ("coulomb", "stribeck", "stribeck_velocity"))
    w, zeta = 2 * np.pi * rig["valve"]["frequency"], rig["valve"]["damping"]
    d, step = rig["delay"], 2 * np.pi / rig["encoder"]["counts"]
    Ts = float(data["controller"]["sample_time"])
    N = int(round(duration / Ts)) + 1
    times = np.arange(N) * Ts + np.random.default_rng([rig["seed"], 1]).uniform(0.0, rig["jitter"], N)

    def f(z, i):  # z = (q, qd, tau, i_v, di_v/dt)
        q, qd, tau, iv, ivd = z[0:2], z[2:4], z[4:6], z[6:8], z[8:10]
        qdd = np.linalg.solve(leg.M(q), tau - leg.C(q, qd) @ qd - leg.G(q) - leg.Fv(qd) - rig_friction(qd, fc, fs, vs))
        return np.concatenate([qd, qdd, J * iv - B * tau - E * qd, ivd, w * w * (i - iv) - 2 * zeta * w * ivd])

    sent: list[tuple[float, np.ndarray]] = []

    def acting(t):
        arrived = [u for tj, u in sent if tj + d <= t]
        return arrived[-1] if arrived else np.zeros(2)

    z = np.concatenate([np.zeros(4), leg.G(np.zeros(2)), np.zeros(4)])
    controller.reset()
    qs, us, prev_q, prev_qd = [], [], None, None
    for k in range(N):
        qm = np.round(z[:2] / step) * step
        qd_m = np.zeros(2) if prev_q is None else (qm - prev_q) / Ts
        qdd_m = np.zeros(2) if prev_q is None else (qd_m - prev_qd) / Ts
        prev_q, prev_qd = qm, qd_m
        r = np.concatenate([np.broadcast_to(v, (2,)) for v in Sine(AMPLITUDE, OMEGA)(k * Ts)])
        u = np.clip(controller.step(np.concatenate([qm, qd_m, qdd_m]), r), -0.02, 0.02)
        sent.append((times[k], u))
        qs.append(z[:2].copy())
        us.append(u)
        if k == N - 1:
            break
        cuts = sorted({times[k], times[k + 1], *(tj + d for tj, _ in sent if times[k] < tj + d < times[k + 1])})
        for a, b in zip(cuts, cuts[1:]):
            held = acting(a)
            z = solve_ivp(lambda _t, x: f(x, held), (a, b), z, method="DOP853", rtol=1e-10, atol=1e-12).y[:, -1]
    return times, np.array(qs), np.array(us)


@pytest.fixture(scope="module")
def rig_file(tmp_path_factory):
    return variant(PNEUMATIC_LEG_IMPLICIT, tmp_path_factory.mktemp("rig"), "implicit_rig", {"rig": RIG})


def test_simulate_on_the_rig_equals_an_independent_loop(builds, rig_file):
    """0.25 s of A4 (implicit law) from rest on the full rig: same instants, commands, motion."""
    desc = smcgen.load_description(rig_file)
    model, ctl = builds.model("pneumatic_leg_implicit"), builds.controller("pneumatic_leg_implicit")
    traj = simulate(model, ctl, Sine(AMPLITUDE, OMEGA), 0.25, rig=rig_of(desc))
    t, q, u = independent_rig_loop(ref.read_yaml(rig_file), RIG, ctl, 0.25)
    np.testing.assert_allclose(traj.t, t, rtol=0, atol=1e-15)
    assert np.max(np.abs(traj.q - q)) <= 1e-9
    assert np.max(np.abs(traj.u - u)) <= 1e-7 * np.max(np.abs(u))
    # What the controller measured is the encoder's, apart from the true q.
    qm = traj.measured_signal("q")
    assert np.all(np.abs(qm - traj.q) <= np.pi / 65536 + 1e-15) and np.any(qm != traj.q)
    assert np.max(np.abs(traj.q)) > 0.01 and np.ptp(traj.u_act) > 0  # it moved, the valve acted


# --------------------------------------------------------------------------- the C batch


@pytest.mark.parametrize("rig, tol", [
    ({k: RIG[k] for k in ("valve", "delay", "friction", "jitter", "seed")}, 1e-8),
    ({"encoder": {"counts": 65536}, "valve": {"time_constant": 0.003}}, 1e-8),
])
def test_batch_agrees_with_the_reference_integrator(builds, rig, tol):
    desc = builds.model("pneumatic_leg_implicit").description
    fx = effects_of(Rig.model_validate(rig), desc)
    model, ctl = builds.model("pneumatic_leg_implicit"), builds.controller("pneumatic_leg_implicit")
    traj = simulate(model, ctl, Sine(AMPLITUDE, OMEGA), 0.3, rig=fx)
    res = simulate_batch(ctl, Sine(AMPLITUDE, OMEGA), 0.3, rig=fx, substeps=8, record=("q", "u", "y"))
    assert res.ok.all()
    assert np.max(np.abs(res.q[0] - traj.q)) <= tol
    assert np.max(np.abs(res.u[0] - traj.u)) <= 1e3 * tol * np.max(np.abs(traj.u))
    ideal = simulate_batch(ctl, Sine(AMPLITUDE, OMEGA), 0.3, substeps=8)
    assert np.max(np.abs(ideal.q[0] - res.q[0])) > 100 * tol  # the rig did change the run


def test_rig_friction_is_the_plant_parameters(builds):
    """The plant's rig_* fields are the documented friction: M qdd changes by exactly -f(qd)."""
    model = builds.model("pneumatic_leg")
    plant = model.plant
    p0 = plant.defaults
    p1 = plant.params(values={"rig_coulomb": [0.3, 0.1], "rig_stribeck": [0.45, 0.2], "rig_stribeck_velocity": [0.05, 0.1]})
    rng = np.random.default_rng(5)
    for _ in range(20):
        x = np.concatenate([rng.uniform(-1, 1, 2), rng.uniform(-0.2, 0.2, 2), rng.uniform(-1, 1, 2)])
        d_qdd = plant.rhs(x, np.zeros(2), p1).full()[2:4, 0] - plant.rhs(x, np.zeros(2), p0).full()[2:4, 0]
        f = rig_friction(x[2:4], np.array([0.3, 0.1]), np.array([0.45, 0.2]), np.array([0.05, 0.1]))
        np.testing.assert_allclose(model.M(x[:2]) @ d_qdd, -f, rtol=1e-9, atol=1e-13)


# --------------------------------------------------------------------------- case study A7


def a7(builds, name, spec, duration=3.0):
    """Metrics over t >= 1 s of 0.2 sin(pi t) with the rig `spec`, on the C batch (docs/rig.md)."""
    desc = builds.model(name).description
    res = simulate_batch(builds.controller(name), Sine(AMPLITUDE, OMEGA), duration,
                         rig=effects_of(parse_rig(spec, desc), desc), record=("q", "u", "u_raw"))
    return metrics(res, after=1.0)


def test_a7_valve_lag_breaks_the_sat_law_not_the_implicit_one(builds):
    """A7: A1's sat law with a 10 ms valve saturates half the time and chatters in mA; A4 stays
    below 0.2 % of the peak at sub-mA chatter."""
    sat, implicit = (a7(builds, name, "valve.time_constant=0.01") for name in ("pneumatic_leg", "pneumatic_leg_implicit"))
    assert sat.saturated_share[0, 1] > 0.3 and sat.chattering[0, 1] > 2e-3
    assert np.all(implicit.max_error[0] < 0.002 * AMPLITUDE) and np.all(implicit.chattering[0] < 5e-4)
    assert np.all(implicit.saturated_share[0] < 0.05)


def test_a7_delay_and_encoder(builds):
    """A7: one sample of delay makes A1 chatter (mA) but not A4; a 2^14 encoder with differenced
    q̇, q̈ breaks both (tens of % of the peak)."""
    sat, implicit = (a7(builds, name, "delay=0.001", duration=2.0) for name in ("pneumatic_leg", "pneumatic_leg_implicit"))
    assert sat.chattering[0, 1] > 2e-3 and np.all(implicit.chattering[0] < 5e-5)
    for name in ("pneumatic_leg", "pneumatic_leg_implicit"):
        m = a7(builds, name, "encoder.counts=16384", duration=2.0)
        assert np.all(m.max_error[0] > 0.05 * AMPLITUDE)


def test_torque_joints_take_the_rig_too(builds):
    """Direct torque: the delay reaches the torque itself (the plant's acceleration at t_k)."""
    desc = builds.model("torque_leg").description
    fx = effects_of(parse_rig("delay=0.0005,friction.coulomb=0.05", desc), desc)
    traj = simulate(builds.model("torque_leg"), builds.controller("torque_leg"), Sine(AMPLITUDE, OMEGA), 0.2, rig=fx)
    np.testing.assert_allclose(traj.u_act[1:], traj.u[:-1], rtol=0, atol=0)  # half a sample late: u_{k-1} at t_k
    assert np.all(traj.u_act[0] == 0)


# --------------------------------------------------------------------------- smcgen check


def _linear_loop_grows(a, ts, valve_w, zeta, samples=400):
    """The sampled surface loop written out: ṡ = i_v/T_s, ï_v = ω²(u − i_v) − 2ζω i̇_v, u_k = −a s_k
    held; True when the envelope of |s| grows (samples 50-150 against the last 100), integrated
    by SciPy rather than a matrix power."""
    x, s = np.array([1.0, 0.0, 0.0]), []
    for _ in range(samples):
        u = -a * x[0]
        x = solve_ivp(lambda _t, z: [z[1] / ts, z[2], valve_w ** 2 * (u - z[1]) - 2 * zeta * valve_w * z[2]],
                      (0, ts), x, rtol=1e-10, atol=1e-14).y[:, -1]
        s.append(abs(x[0]))
    return max(s[-100:]) > max(s[50:150])


def test_critical_gain_against_closed_forms_and_a_simulated_loop():
    from smcgen.analysis.check.rigloop import critical_gain
    from smcgen.rig.valve import Valve

    ts = 1e-3
    assert critical_gain(ts, None, 0.0) == pytest.approx(2.0, abs=1e-5)  # s_{k+1} = (1 - a) s_k
    assert critical_gain(ts, None, ts) == pytest.approx(1.0, abs=1e-5)  # s_{k+1} = s_k - a s_{k-1}
    # A fraction f of a sample: z² − (1 − a(1 − f)) z + a f, stable (Jury) for a < min(1/f, 2/(1 − 2f)).
    assert critical_gain(ts, None, 0.75 * ts) == pytest.approx(4 / 3, abs=1e-5)
    assert critical_gain(ts, None, 1.75 * ts) < critical_gain(ts, None, ts)
    w = 2 * np.pi * 100
    a_c = critical_gain(ts, Valve.uniform(1, 2, omega=w, damping=0.7), 0.0)
    assert 0.3 < a_c < 1.0
    assert not _linear_loop_grows(0.95 * a_c, ts, w, 0.7) and _linear_loop_grows(1.05 * a_c, ts, w, 0.7)


def _check(robot_file):
    from smcgen.analysis.check import run_checks

    report = run_checks(smcgen.load(robot_file), samples=50)
    return {c.name: c for c in report.checks}, report


def test_check_fails_a1_with_a_100_hz_valve_and_passes_it_without(tmp_path):
    plain, report = _check(PNEUMATIC_LEG)
    assert plain["sampled surface loop on the rig"].status == "n/a" and report.exit_code() == 0
    valve, report = _check(variant(PNEUMATIC_LEG, tmp_path, "valve", {"rig": {"valve": {"frequency": 100.0, "damping": 0.7}}}))
    c = valve["sampled surface loop on the rig"]
    assert c.status == "fail" and report.exit_code() == 1
    assert c.values["margin"] == c.values["stable_gain_range"][1] and c.values["spectral_radius"] > 1
    assert c.values["margin"] < 1 and "gain margin" in c.summary
    # The same valve with F_eff lowered below the margin passes: the check follows the gains.
    slow, _ = _check(variant(PNEUMATIC_LEG, tmp_path, "slow", {"rig": {"valve": {"frequency": 100.0, "damping": 0.7}},
                                                           "controller": {"F": [2, 1], "phi": 5.0}}))
    assert slow["sampled surface loop on the rig"].status in ("pass", "warn")


def test_check_says_what_a_rig_measures(tmp_path):
    a1, _ = _check(PNEUMATIC_LEG)
    assert a1["measurements a rig has"].status == "warn" and "encoders (q)" in a1["measurements a rig has"].summary
    torque, _ = _check(TORQUE_LEG)
    assert torque["measurements a rig has"].status == "pass"  # a torque leg may have tachometers
    coarse = variant(PNEUMATIC_LEG_OBSERVER, tmp_path, "coarse", {"rig": {"encoder": {"counts": 16384}}})
    obs, _ = _check(coarse)
    assert obs["measurements a rig has"].status == "warn" and "observer.phi" in obs["measurements a rig has"].summary
    fine, _ = _check(variant(PNEUMATIC_LEG_OBSERVER, tmp_path, "fine", {"rig": {"encoder": {"counts": 2 ** 24}}}))
    assert fine["measurements a rig has"].status == "pass"


# --------------------------------------------------------------------------- robustness over the rig


def test_rig_values_are_drawn_within_their_uncertainty(tmp_path, builds):
    from smcgen.analysis.robustness import make_spec, run_campaign
    from smcgen.analysis.uncertainty import campaign_factors, plant_factors, rig_for

    path = variant(PNEUMATIC_LEG_IMPLICIT, tmp_path, "uncertain_rig", {
        "rig": {"valve": {"time_constant": 0.005}, "delay": 0.0005},
        "uncertainty": {"rig": {"valve": 0.5, "delay": 0.9, "friction": 0.3}},  # no friction: not drawn
        "scenario": {"duration": 0.6}, "requirements": {"after": 0.3}})
    robot = smcgen.load(path)
    draws = campaign_factors(robot.description, 3, 12)
    for f in draws:
        assert set(k for k in f if k.startswith("rig.")) == {"rig.valve", "rig.delay"}
        assert 0.5 <= f["rig.valve"][0] <= 1.5 and 0.1 <= f["rig.delay"][0] <= 1.9
        assert np.all(f["rig.valve"] == f["rig.valve"][0])  # one rig for every joint
        assert "rig.valve" not in plant_factors(f)
    rig = rig_for(rig_of(robot.description), draws[0])
    assert rig.valve.time_constant == pytest.approx((0.005 * draws[0]["rig.valve"][0],) * 2)
    np.testing.assert_allclose(rig.delay, 0.0005 * draws[0]["rig.delay"][0], rtol=1e-15)
    # A campaign's sample is the batch run of its own rig and plant.
    ctl = builds.controller("pneumatic_leg_implicit")
    spec = make_spec(robot, str(path), str(ctl.folder), "batch")
    res = run_campaign(robot, spec, 4, 3)
    p = robot.plant.params(factors=plant_factors(draws[0]))
    plant = {name: p[a : a + size] for name, (a, size) in robot.plant.layout.offsets().items()}
    one = simulate_batch(ctl, spec.reference, 0.6, plant=plant, rig=rig, record=("q", "u", "u_raw"))
    m = metrics(one, after=0.3)
    np.testing.assert_allclose(res.results[0].max_error, m.max_error[0], rtol=1e-12)


def test_simulate_cli_takes_the_rig_and_refuses_bad_values_in_one_line(tmp_path, builds):
    from analysis_helpers import smcgen_cli

    bad = smcgen_cli("simulate", str(PNEUMATIC_LEG), "--out", str(tmp_path / "bad"), "--rig", "valve.frequency=100")
    assert bad.returncode == 2 and bad.stderr.strip() == (
        "error: --rig valve.damping: a second-order valve needs its damping ratio (with frequency)")
    ok = smcgen_cli("simulate", str(TORQUE_LEG), "--out", str(tmp_path / "ok"), "--duration", "0.2", "--after", "0.1",
                    "--no-plots", "--json", "--rig", "delay=0.0005,encoder.counts=4096,torque_sensor.resolution=0.01",
                    "--controller", str(builds.controller("torque_leg").folder))
    assert ok.returncode in (0, 1), ok.stderr
    import json

    assert json.loads(ok.stdout)["rig"].startswith("delay 0.0005 s, encoder")
    from smcgen.description.log import read_log  # the log as smcgen identify reads it

    log = read_log(tmp_path / "ok" / "trajectory.csv", ("hip", "knee"))
    assert log.has("tau", ("hip", "knee"))
    tau = log.get("tau", ("hip", "knee"))  # the torque sensor's reading, a multiple of its resolution
    assert np.allclose(tau / 0.01, np.round(tau / 0.01), atol=1e-9) and np.ptp(tau) > 0
    q = log.get("q", ("hip", "knee"))  # the encoder's reading, apart from the truth
    step = 2 * np.pi / 4096
    raw = np.genfromtxt(tmp_path / "ok" / "trajectory.csv", delimiter=",", names=True, deletechars="")
    assert np.allclose(q / step, np.round(q / step), atol=1e-6) and np.any(q[:, 0] != raw["q_true[hip]"])


# --------------------------------------------------------------------------- identification


@pytest.mark.parametrize("spec, order, truth", [
    ("valve.time_constant=0.005,delay=0.0013", 1, {"time_constant": 0.005, "delay": 0.0013}),
    ("valve.frequency=100,valve.damping=0.7,delay=0.0006", 2, {"frequency": 100.0, "damping": 0.7, "delay": 0.0006}),
])
def test_valve_and_delay_identified_from_a_rig_log(builds, spec, order, truth):
    """A log of the reference integrator on the rig (u, q̇ and the actuator torque τ, as pressures
    give it) gives back the rig's valve and delay by output error on τ."""
    from smcgen.identify.rigfit import fit_valve_delay

    model, ctl = builds.model("pneumatic_leg_implicit"), builds.controller("pneumatic_leg_implicit")
    desc = model.description
    traj = simulate(model, ctl, Sine(AMPLITUDE, OMEGA), 0.2, rig=effects_of(parse_rig(spec, desc), desc))
    J, B, E = (np.array([float(j.actuator.model_dump()[k]) for j in desc.joints]) for k in "JBE")
    fit = fit_valve_delay(traj.t, traj.u, traj.qd, traj.tau, J, B, E, order=order)
    got = fit.section()
    for key, value in truth.items():
        found = got["delay"] if key == "delay" else got["valve"][key]
        assert found == pytest.approx(value, rel=2e-3), (key, found)
    assert fit.rel < 1e-3
