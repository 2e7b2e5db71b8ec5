"""measured [q, tau] on a rig's encoder: A1's scenario, the estimator against the observer (issue 20).

Both controllers (the project's C through load_controller) run against an independent plant written
here (tests/reference/leg.py: closed-form leg, tau_dot = J u - B tau - E qd, the file's true values;
DOP853, rtol 1e-10 between 1 ms samples, zero-order hold). The plant loop quantises the measured
position to a 2^14-count encoder, q_m = round(q/Delta) Delta, Delta = 2 pi / 2^14; the estimator
also measures the plant's true tau. 0.2 sin(pi t) on both joints from rest at q = 0, 3 s, metrics
over t >= 1 s: max|e| in % of the 0.2 rad peak and chatter = mean |u_k - u_(k-1)| (mA). Targets
(issue 20): <= 1 % on both joints and chatter <= 0.5 mA; the observer of measured [q] on the same
run is the baseline the estimator must beat on error. Then the same on the first-principles
cylinder leg (pneumatic_cylinder, smcgen's nonlinear plant), whose tau is D (P_p - P_n).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from reference import leg as ref

AMPLITUDE, OMEGA, TS, DURATION, AFTER = 0.2, np.pi, 1e-3, 3.0, 1.0
COUNTS = 2**14
DELTA = 2 * np.pi / COUNTS
N = 2


def reference(t):
    s, c = np.sin(OMEGA * t), np.cos(OMEGA * t)
    blocks = (AMPLITUDE * s, AMPLITUDE * OMEGA * c, -AMPLITUDE * OMEGA**2 * s, -AMPLITUDE * OMEGA**3 * c)
    return np.concatenate([np.full(N, b) for b in blocks])


def rig_loop(builds, name, with_tau):
    """(e (K, n), u (K, n), xhat (K, nx), x (K, 6)) over the run, sample by sample."""
    data = ref.read_yaml(builds.path(name))
    leg = ref.Leg(ref.params_from_file(data))
    J, B, E = (np.array([float(j["actuator"][k]) for j in data["joints"]]) for k in "JBE")
    f = ref.plant_rhs(leg, J, B, E)
    ctl = builds.controller(name)
    ctl.init()
    ctl.reset()
    x = np.concatenate([np.zeros(2 * N), leg.G(np.zeros(N))])  # at rest, tau balancing gravity
    es, us, xh, xs = [], [], [], []
    for k in range(int(round(DURATION / TS)) + 1):
        t = k * TS
        q_m = np.round(x[:N] / DELTA) * DELTA
        y = np.concatenate([q_m, x[2 * N :]]) if with_tau else q_m
        r = reference(t)
        u = np.array(ctl.step(y, r), dtype=float)
        assert ctl.status & 6 == 0, (name, t, ctl.status)
        assert not ctl.status & 16, (name, t, ctl.xhat)  # ESTIMATE_CLAMPED: the box never binds a real estimate
        es.append(x[:N] - r[:N])
        us.append(u)
        xh.append(ctl.xhat.copy())
        xs.append(x.copy())
        x = solve_ivp(lambda _, z: f(z, u), (t, t + TS), x, method="DOP853", rtol=1e-10, atol=1e-12).y[:, -1]
    return np.array(es), np.array(us), np.array(xh), np.array(xs)


def figures(e, u):
    late = slice(int(round(AFTER / TS)), None)
    err = 100 * np.max(np.abs(e[late]), axis=0) / AMPLITUDE
    chatter = 1e3 * np.mean(np.abs(np.diff(u[late], axis=0)), axis=0)
    return err, chatter


@pytest.fixture(scope="module")
def runs(builds):
    return {name: rig_loop(builds, name, tau) for name, tau in (("pneumatic_leg_tau", True),
                                                                ("pneumatic_leg_observer", False))}


def test_estimator_meets_the_rig_targets_and_beats_the_observer(runs, record_property):
    (e_t, u_t, xh_t, x_t), (e_o, u_o, _, _) = runs["pneumatic_leg_tau"], runs["pneumatic_leg_observer"]
    err_t, ch_t = figures(e_t, u_t)
    err_o, ch_o = figures(e_o, u_o)
    late = slice(int(round(AFTER / TS)), None)
    vel = np.max(np.abs(xh_t[late, N : 2 * N] - x_t[late, N : 2 * N]), axis=0) / (AMPLITUDE * OMEGA)
    text = (f"2^14 encoder, A1 scenario, t >= 1 s: [q, tau] estimator max|e| {np.round(err_t, 3).tolist()} % "
            "of peak, "
            f"chatter {np.round(ch_t, 4).tolist()} mA, qd-hat error {np.round(100 * vel, 2).tolist()} % of peak "
            f"velocity, max|d-hat| (whole run) {np.round(np.max(np.abs(xh_t[:, 3 * N :]), axis=0), 2).tolist()} "
            "rad/s^2; "
            f"[q] observer max|e| {np.round(err_o, 3).tolist()} %, chatter {np.round(ch_o, 4).tolist()} mA")
    print("\n" + text)
    record_property("figures", text)
    assert np.all(err_t <= 1.0), err_t
    assert np.all(ch_t <= 0.5), ch_t
    assert np.all(err_t < err_o), (err_t, err_o)
    assert np.all(vel < 0.05), vel  # the velocity estimate itself is good, not only the tracking
    assert np.max(np.abs(u_t)) <= 0.02 + 1e-12  # never beyond the valve's range


def test_first_principles_cylinders_measure_d_times_the_pressure_difference(builds, tmp_path, record_property):
    """A1's cylinder leg (pneumatic_cylinder: adiabatic chambers, Sanville orifices) with measured
    [q, tau], through smcgen.sim.simulate's nonlinear plant and the same 2^14 encoder: the plant hands
    the controller tau = D (P_p - P_n) (checked from its own pressures here), and the targets hold."""
    import copy

    import smcgen
    import yaml
    from smcgen.sim import Sine, simulate

    data = copy.deepcopy(ref.read_yaml(builds.path("pneumatic_leg_cylinder")))
    data["name"] = "cylinder_leg_tau"
    ctl_data = data["controller"]
    ctl_data["measured"] = ["q", "tau"]
    ctl_data["estimator"] = ref.read_yaml(builds.path("pneumatic_leg_tau"))["controller"]["estimator"]
    path = tmp_path / "cylinder_leg_tau.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    ctl = smcgen.load_controller(smcgen.build(path, out=tmp_path / "out"))
    ctl.init()

    def encoder(y):
        y = np.array(y, dtype=float)
        y[:N] = np.round(y[:N] / DELTA) * DELTA
        return y

    traj = simulate(smcgen.load(path), ctl, Sine(AMPLITUDE, OMEGA), 2.0, sensor=encoder)
    disp = np.array([float(j["actuator"]["displacement"]) for j in data["joints"]])
    pressures = traj.x[:, 2 * N :].reshape(-1, N, 2)  # (P_p, P_n) per joint
    np.testing.assert_allclose(traj.y[:, N:], disp * (pressures[:, :, 0] - pressures[:, :, 1]), rtol=1e-12, atol=1e-12)
    err, chatter = figures(traj.e, traj.u)
    text = (f"cylinder leg, [q, tau], 2^14 encoder, t in [1, 2] s: max|e| {np.round(err, 3).tolist()} % of peak, "
            f"chatter {np.round(chatter, 4).tolist()} mA")
    print("\n" + text)
    record_property("figures", text)
    assert np.all(err <= 1.0) and np.all(chatter <= 0.5), (err, chatter)
