"""Case study A2 (case-studies.md): position-only control of the pneumatic leg, generated C in the loop.

The plant is smcgen.sim.simulate's reference integrator (DOP853, rtol 1e-10, between 1 ms samples,
zero-order hold); the controller sees q only and runs the observer (0.4.2) + law (§3.1) on x^.
First the loop is checked against a hand-written one (closed-form plant, NumPy observer and law).
Then A2 with its bounds (issue 5): max|e| over [1, 4] s <= 2 % of the amplitude; for t >= 0.25 s
the observer's position error <= 0.5 % of the amplitude and its velocity error <= 3 % of the peak
velocity; the current inside +-20 mA at every sample. Then with seeded Gaussian noise
(sigma = 1e-4 rad) and with 1e-4 rad quantisation: stable, figures recorded.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from reference import leg as ref
from reference import observer as robs
from smcgen.sim import Sine, metrics, simulate

AMPLITUDE, OMEGA = 0.2, np.pi
PEAK_VELOCITY = AMPLITUDE * OMEGA
NAME = "pneumatic_leg_observer"
XHAT0 = np.array([0.02, 0.0, 0.0, 0.0, 0.0, 0.0])  # A2: 0.02 rad off on joint 1, x2^ = x3^ = 0
NOISE_SEED = 2024
N = 2


def run_a2(builds, sensor=None, duration=4.0, name=NAME):
    ctl = builds.controller(name)
    ctl.init()
    ctl.reset(XHAT0)
    return simulate(builds.model(name), ctl, Sine(AMPLITUDE, OMEGA), duration, reset=False, sensor=sensor)


def observer_errors(traj, t0=0.25):
    """max |x1^ - q| and max |x2^ - qd| (n,) over t >= t0."""
    late = traj.window(t0)
    pos = np.max(np.abs(traj.xhat[late, :N] - traj.q[late]), axis=0)
    vel = np.max(np.abs(traj.xhat[late, N : 2 * N] - traj.qd[late]), axis=0)
    return pos, vel


def figures(label, traj, record_property):
    m = metrics(traj, after=1.0, until=4.0)
    pos, vel = observer_errors(traj)
    text = (
        f"{label}: " + m.summary(amplitude=AMPLITUDE, unit="A")
        + f"\nobserver for t >= 0.25 s: max|x1^ - q| {np.round(100 * pos / AMPLITUDE, 3).tolist()} % of the amplitude, "
        f"max|x2^ - qd| {np.round(100 * vel / PEAK_VELOCITY, 3).tolist()} % of the peak velocity"
        f"\nmax|u| {np.round(1e3 * np.max(np.abs(traj.u), axis=0), 3).tolist()} mA, "
        f"max|u_raw| {np.round(1e3 * np.max(np.abs(traj.u_raw), axis=0), 1).tolist()} mA"
    )
    print("\n" + text)
    record_property("figures", text)
    return m, pos, vel


def independent_loop(builds, duration):
    """The A2 loop from equations.md §3.3/§4 alone: closed-form plant, NumPy observer and law, clip."""
    data = ref.read_yaml(builds.path(NAME))
    leg = ref.Leg(ref.params_from_file(data))
    J, B, E = (np.array([float(j["actuator"][k]) for j in data["joints"]]) for k in "JBE")
    f = ref.plant_rhs(leg, J, B, E)
    ctl = builds.controller(NAME)
    ctl.init()
    obs = robs.ReferenceObserver(data, ctl.params.as_dict())
    lo, hi = ctl.params.u_min.copy(), ctl.params.u_max.copy()
    x = np.concatenate([np.zeros(4), leg.G(np.zeros(2))])
    xhat, u = XHAT0.copy(), np.zeros(N)
    ref_fn = Sine(AMPLITUDE, OMEGA)
    qs, us, xs = [], [], []
    for k in range(int(round(duration / 1e-3)) + 1):
        y = x[:2]
        if k > 0:
            xhat = obs.advance(xhat, y, u)  # over [t_(k-1), t_k] with y_k and u_(k-1) held
        r = np.concatenate([np.broadcast_to(v, (2,)) for v in ref_fn(k * 1e-3)])
        u = np.clip(obs.law(xhat, r)[0], lo, hi)
        qs.append(x[:2].copy())
        us.append(u)
        xs.append(xhat.copy())
        x = solve_ivp(lambda _t, z: f(z, u), (0, 1e-3), x, method="DOP853", rtol=1e-10, atol=1e-12).y[:, -1]
    return np.array(qs), np.array(us), np.array(xs)


def test_simulate_equals_independent_loop(builds):
    """0.3 s from rest with the estimate 0.02 rad off, start-up saturation included."""
    traj = run_a2(builds, duration=0.3)
    q, u, xhat = independent_loop(builds, 0.3)
    assert traj.t.shape == (301,)
    assert np.max(np.abs(traj.q - q)) <= 1e-9
    assert np.max(np.abs(traj.xhat[:, :N] - xhat[:, :N])) <= 1e-9
    assert np.all(np.max(np.abs(traj.u - u), axis=0) <= 1e-6 * np.max(np.abs(u), axis=0))
    assert np.any(np.abs(traj.u) == 0.02)  # the start-up saturates, so the clip is exercised


@pytest.mark.slow
@pytest.mark.parametrize("name", [NAME, f"{NAME}-substep"])
def test_scenario_A2(builds, record_property, name):
    """Prototype: 1.4 % / 1.3 %; observer <= 0.17 % and <= 1.5 %; mean |di| 0.008 / 0.006 mA.
    Both places of f4-hat (observer.f4): held over the sample (the default) and at every sub-step."""
    traj = run_a2(builds, name=name)
    m, pos, vel = figures(f"A2 ({builds.controller(name).observer['f4']})", traj, record_property)
    assert np.all(m.max_error <= 0.02 * AMPLITUDE)
    assert np.all(pos <= 0.005 * AMPLITUDE)
    assert np.all(vel <= 0.03 * PEAK_VELOCITY)
    assert np.all(np.abs(traj.u) <= 0.02)  # the command, at every sample
    assert np.all(traj.status & 6 == 0)
    assert np.all(m.chattering <= 5e-5)  # smooth, as in A1
    # The estimate starts 0.02 rad off and converges: the error at 0.25 s is a small part of it.
    assert abs(traj.xhat[0, 0] - traj.q[0, 0]) == pytest.approx(0.02, abs=1e-15)


@pytest.mark.slow
def test_scenario_A2_with_measurement_noise(builds, record_property):
    """sigma = 1e-4 rad Gaussian noise on q (seeded): stable, tracking kept within the A2 bound."""
    rng = np.random.default_rng(NOISE_SEED)
    traj = run_a2(builds, sensor=lambda y: y + rng.normal(0.0, 1e-4, y.shape))
    m, pos, vel = figures("A2 + noise 1e-4 rad", traj, record_property)
    assert np.all(m.max_error <= 0.02 * AMPLITUDE)
    assert np.all(np.abs(traj.u) <= 0.02) and np.all(traj.status & 6 == 0)
    # The estimate filters the noise: its position error stays near sigma, not far above it.
    assert np.all(pos <= 0.005 * AMPLITUDE)
    assert np.all(vel <= 0.05 * PEAK_VELOCITY)


@pytest.mark.slow
def test_scenario_A2_with_quantisation(builds, record_property):
    """q quantised to 1e-4 rad: stable, tracking within the A2 bound."""
    traj = run_a2(builds, sensor=lambda y: np.round(y / 1e-4) * 1e-4)
    m, pos, vel = figures("A2 + quantisation 1e-4 rad", traj, record_property)
    assert np.all(m.max_error <= 0.02 * AMPLITUDE)
    assert np.all(np.abs(traj.u) <= 0.02) and np.all(traj.status & 6 == 0)
    assert np.all(pos <= 0.005 * AMPLITUDE)
    assert np.all(vel <= 0.03 * PEAK_VELOCITY)


@pytest.mark.slow
def test_scenario_A2_with_one_euler_sub_step(builds, record_property):
    """The A2 observer is stable and accurate enough with one Euler step per sample (T_s |lambda|max
    = 0.16): every A2 bound still holds (measured 1.37 % / 1.35 %; 0.32 % / 0.32 %; 1.47 % / 1.34 %),
    at a tenth of the observer's cost (docs/observer.md, Cost)."""
    traj = run_a2(builds, name="pneumatic_leg_observer-euler1")
    m, pos, vel = figures("A2 with 1 Euler sub-step", traj, record_property)
    assert builds.controller("pneumatic_leg_observer-euler1").observer["substeps"] == 1
    assert np.all(m.max_error <= 0.02 * AMPLITUDE)
    assert np.all(pos <= 0.005 * AMPLITUDE)
    assert np.all(vel <= 0.03 * PEAK_VELOCITY)
    assert np.all(np.abs(traj.u) <= 0.02) and np.all(traj.status & 6 == 0)


# --------------------------------------------------------------------------- A3: the reduced model

REDUCED = "pneumatic_leg_reduced"
A2_GAINS = {"lambda1": [40, 90], "lambda2": [400, 900], "Gamma1": [300, 300], "Gamma2": [3e4, 3e4],
            "Gamma3": [1e6, 1e6], "obs_lambda1": [0.001, 0.001], "obs_lambda2": [0.05, 0.05],
            "obs_lambda3": [2, 2], "obs_phi": [1e-4, 1e-4]}
# The literal reading of the chapter's gains (equations.md §5, last row): Lambda1 = diag(40, 90) and
# Lambda2 = 10 Lambda1 are the observer's sliding gains; Lambda3-o from the formula of §4, which on
# the reduced model is the constant (Q - B-hat) Lambda2-o (Q = 20 1/s); phi = Lambda1-o h for Euler.
LITERAL = {"obs_lambda1": [40, 90], "obs_lambda2": [400, 900],
           "obs_lambda3": (20 - 10 / 1.3) * np.array([400, 900]), "obs_phi": [4e-3, 9e-3]}


def run_reduced(builds, gains=None, sensor=None, duration=4.0):
    ctl = builds.controller(REDUCED)
    ctl.init()
    for key, value in (gains or {}).items():
        setattr(ctl.params, key, value)
    try:
        ctl.reset(XHAT0)
        return simulate(builds.model(REDUCED), ctl, Sine(AMPLITUDE, OMEGA), duration, reset=False,
                        sensor=sensor)
    finally:
        ctl.init()


@pytest.mark.slow
def test_A3_with_A2_gains_loses_tracking(builds, record_property):
    """The prototype's finding, reproduced: A2's gains on the reduced model saturate and lose tracking
    (measured: max|e| 41 % / 73 % of the amplitude, the current saturated on ~95 % of the samples)."""
    traj = run_reduced(builds, A2_GAINS, duration=2.0)
    m, _, _ = figures("A3 with A2's gains", traj, record_property)
    assert np.all(m.max_error >= 0.2 * AMPLITUDE)
    assert np.all(np.mean(traj.u[traj.window(1.0)] != traj.u_raw[traj.window(1.0)], axis=0) >= 0.5)


@pytest.mark.slow
def test_A3_found_gains_meet_the_A2_bounds(builds, record_property):
    """examples/pneumatic_leg_reduced.yaml (gains from studies/a3_search.py) meets every A2 bound
    without noise (measured 0.70 % / 1.03 %; observer 0.143 / 0.135 % and 1.48 / 2.53 %)."""
    traj = run_reduced(builds)
    m, pos, vel = figures("A3 (found gains)", traj, record_property)
    assert np.all(m.max_error <= 0.02 * AMPLITUDE)
    assert np.all(pos <= 0.005 * AMPLITUDE)
    assert np.all(vel <= 0.03 * PEAK_VELOCITY)
    assert np.all(np.abs(traj.u) <= 0.02) and np.all(traj.status & 6 == 0)
    assert np.all(m.chattering <= 5e-5)


@pytest.mark.slow
def test_A3_found_gains_with_noise_track_but_chatter(builds, record_property):
    """The same gains with sigma = 1e-4 rad noise: tracking stays within 2 % (measured 0.81 % / 1.30 %)
    but the command chatters (mean |di| 4.6 / 8.1 mA; the knee saturates on 3.5 % of the samples
    after 1 s) and the velocity estimate is off by up to 17 % of the peak velocity. With A2's observer
    sliding gains instead, the loop falls into a saturating cycle (tested in the next test)."""
    rng = np.random.default_rng(NOISE_SEED)
    traj = run_reduced(builds, sensor=lambda y: y + rng.normal(0.0, 1e-4, y.shape))
    m, _, _ = figures("A3 (found gains) + noise 1e-4 rad", traj, record_property)
    assert np.all(m.max_error <= 0.02 * AMPLITUDE)
    assert np.all(np.abs(traj.u) <= 0.02) and np.all(traj.status & 6 == 0)
    assert np.all(m.chattering >= 1e-3)  # the price: a noisy command


@pytest.mark.slow
def test_A3_small_observer_sliding_gains_are_not_robust_to_noise(builds, record_property):
    """A2's observer sliding gains with the found surface and Gamma: every A2 bound without noise,
    but with noise a saturating cycle (measured: 3.3 % / 5.1 % over [1, 2] s, saturated on 74 % /
    92 % of the samples after 1 s)."""
    small = {"obs_lambda1": [0.001, 0.001], "obs_lambda2": [0.05, 0.05], "obs_lambda3": [2, 2], "obs_phi": [1e-4, 1e-4]}
    rng = np.random.default_rng(NOISE_SEED)
    traj = run_reduced(builds, small, sensor=lambda y: y + rng.normal(0.0, 1e-4, y.shape), duration=2.0)
    figures("A3 with A2's observer sliding gains + noise 1e-4 rad", traj, record_property)
    late = traj.window(1.0)
    assert np.mean(traj.u[late] != traj.u_raw[late]) >= 0.3


@pytest.mark.slow
def test_A3_literal_gains_track_and_tolerate_noise(builds, record_property):
    """The literal reading (observer sliding gains 40/90, 400/900) with the found surface: tracking
    within 2 % with and without noise, no saturation after start-up, but the velocity estimate
    converges at Lambda2-o/Lambda1-o = 10 1/s: > 3 % of the peak velocity at 0.25 s, < 3 % from 1 s."""
    clean = run_reduced(builds, LITERAL)
    m, pos, vel = figures("A3 literal observer gains", clean, record_property)
    assert np.all(m.max_error <= 0.02 * AMPLITUDE)
    assert np.all(pos <= 0.005 * AMPLITUDE)
    assert np.all(vel > 0.03 * PEAK_VELOCITY)  # the slow convergence, t >= 0.25 s
    _, vel_late = observer_errors(clean, t0=1.0)
    assert np.all(vel_late <= 0.03 * PEAK_VELOCITY)
    rng = np.random.default_rng(NOISE_SEED)
    noisy = run_reduced(builds, LITERAL, sensor=lambda y: y + rng.normal(0.0, 1e-4, y.shape))
    m, _, _ = figures("A3 literal observer gains + noise 1e-4 rad", noisy, record_property)
    assert np.all(m.max_error <= 0.02 * AMPLITUDE)
    late = noisy.window(1.0)
    assert np.all(noisy.u[late] == noisy.u_raw[late])  # no saturation after start-up


# --------------------------------------------------------------------------- other builds and runners


def test_batch_simulation_runs_the_observer(builds):
    """smcgen.sim.simulate_batch (compiled plant and loop) drives a position-only controller like the reference
    simulator does: same samples to the integrators' accuracy (measured 3e-11 rad, 3e-10 A)."""
    from smcgen.sim import simulate_batch

    ctl = builds.controller(NAME)
    ctl.init()
    batch = simulate_batch(ctl, Sine(AMPLITUDE, OMEGA), 1.0, record=("q", "u", "y"))
    assert batch.y.shape[-1] == N  # the plant measures q only
    ctl.init()
    traj = simulate(builds.model(NAME), ctl, Sine(AMPLITUDE, OMEGA), 1.0)
    assert np.max(np.abs(batch.q[0] - traj.q)) <= 1e-8
    assert np.max(np.abs(batch.u[0] - traj.u)) <= 1e-7


@pytest.mark.slow
def test_scenario_A2_in_float(builds, tmp_path_factory, record_property):
    """The single-precision build of the observer meets A2's bounds too (measured: the double figures
    to three digits)."""
    from c_support import float_controller

    ctl = float_controller(builds, tmp_path_factory, NAME)
    assert ctl.precision == "float"
    ctl.init()
    ctl.reset(XHAT0)
    traj = simulate(builds.model(NAME), ctl, Sine(AMPLITUDE, OMEGA), 4.0, reset=False)
    m, pos, vel = figures("A2, float build", traj, record_property)
    assert np.all(m.max_error <= 0.02 * AMPLITUDE)
    assert np.all(pos <= 0.005 * AMPLITUDE)
    assert np.all(vel <= 0.03 * PEAK_VELOCITY)
    assert np.all(np.abs(traj.u) <= 0.02) and np.all(traj.status & 14 == 0)


# --------------------------------------------------------------------------- B1 with only q measured


def test_hydraulic_arm_with_the_observer_reaches_the_setpoint(builds, record_property):
    """Issue 5, point 5: case study B1 (hydraulic arm, regulation from q = 0 to (0.15, 0.2) rad) with
    only q measured and the A2 observer reaches within 2 % of the setpoint at t = 1.5 s
    (measured: 0.004 % / 0.0007 %; 1.1 % / 0.09 % at 1.0 s)."""
    name = "hydraulic_arm_observer"
    ctl = builds.controller(name)
    ctl.init()
    ctl.reset()
    q_d = np.array([0.15, 0.2])
    traj = simulate(builds.model(name), ctl, lambda t: (q_d, 0.0, 0.0, 0.0), 1.5)
    err = np.abs(traj.q[-1] - q_d) / q_d
    text = f"B1 with the observer: error at 1.5 s {np.round(100 * err, 4).tolist()} % of the setpoint"
    print("\n" + text)
    record_property("figures", text)
    assert traj.t[-1] == pytest.approx(1.5)
    assert np.all(err <= 0.02)
    assert np.all(np.abs(traj.u) <= 1.0) and np.all(traj.status & 14 == 0)  # the valve range is +-1 V
