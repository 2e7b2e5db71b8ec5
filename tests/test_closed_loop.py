"""Closed loops of the compiled C controllers with smcgen.sim.simulate (the reference simulator).

First the simulator itself is checked against independent code: its plant right-hand side
equals the closed-form plant of tests/reference/leg.py, and a short run equals a hand-written
zero-order-hold loop of the closed-form plant and the NumPy law. Then the scenarios:
case study A1 (case-studies.md) with its bounds, the torque leg, and the sampled-loop limit of
equations.md §3.3 (φ = 0.5 makes the current of joint 2 flip every sample).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from reference import leg as ref
from robots import LEGS
from smcgen.sim import Sine, metrics, simulate

AMPLITUDE, OMEGA = 0.2, np.pi  # q_d = 0.2 sin(pi t) rad on both joints (case study A)


def closed_form_plant(data):
    """(closed form, f(x, u)) of a robot file with its TRUE parameters."""
    leg = ref.Leg(ref.params_from_file(data))
    if ref.kind(data) != "pneumatic":
        return leg, ref.plant_rhs(leg, None, None, None)
    J, B, E = (np.array([float(j["actuator"][k]) for j in data["joints"]]) for k in "JBE")
    return leg, ref.plant_rhs(leg, J, B, E)


@pytest.mark.parametrize("name", sorted(LEGS))
def test_plant_equals_closed_form(builds, name):
    data = ref.read_yaml(builds.path(name))
    plant, (leg, f) = builds.model(name).plant, closed_form_plant(data)
    p0 = plant.defaults
    rng = np.random.default_rng(3)
    nx = 6 if ref.kind(data) == "pneumatic" else 4
    assert plant.nx == nx
    for _ in range(200):
        x = np.concatenate([rng.uniform(-np.pi, np.pi, 2), rng.uniform(-5, 5, 2), rng.uniform(-5, 5, nx - 4)])
        u = rng.uniform(-0.02, 0.02, 2) if nx == 6 else rng.uniform(-15, 15, 2)
        a, b = plant.rhs(x, u, p0).full()[:, 0], f(x, u)
        assert np.linalg.norm(a - b) <= 1e-12 * (np.linalg.norm(b) + 1e-9), (x, u, a, b)
    q0 = np.array([0.3, -0.2])
    expect = np.concatenate([q0, [0, 0], leg.G(q0)]) if nx == 6 else np.concatenate([q0, [0, 0]])
    np.testing.assert_allclose(plant.rest(q0, p0).full()[:, 0], expect, rtol=1e-13, atol=1e-15)


def independent_loop(data, duration):
    """Zero-order-hold loop written from §3.3 alone: closed-form plant, NumPy law, clip."""
    leg, f = closed_form_plant(data)
    law = ref.ReferenceLaw(data)
    Ts = float(data["controller"]["sample_time"])
    rd3 = law.kind == "pneumatic"
    x = np.concatenate([np.zeros(4), leg.G(np.zeros(2))]) if rd3 else np.zeros(4)
    ref_fn = Sine(AMPLITUDE, OMEGA)
    qs, us = [], []
    for k in range(int(round(duration / Ts)) + 1):
        t = k * Ts
        y = x[:4]
        if rd3:
            y = np.concatenate([y, leg.forward_dynamics(x[:2], x[2:4], x[4:])])
        r = np.concatenate([np.broadcast_to(v, (2,)) for v in ref_fn(t)])
        u = law.saturate(law(y, r)[0])
        qs.append(x[:2].copy())
        us.append(u)
        x = solve_ivp(lambda _t, z: f(z, u), (t, t + Ts), x, method="DOP853", rtol=1e-10, atol=1e-12).y[:, -1]
    return np.array(qs), np.array(us)


@pytest.mark.parametrize("name", sorted(LEGS))
def test_simulate_equals_independent_loop(builds, name):
    """0.3 s from rest, including the start-up saturation: same samples, commands and motion."""
    traj = simulate(builds.model(name), builds.controller(name), Sine(AMPLITUDE, OMEGA), 0.3)
    q, u = independent_loop(ref.read_yaml(builds.path(name)), 0.3)
    assert traj.t.shape == (301,) and np.allclose(traj.t, np.arange(301) * 1e-3, rtol=0, atol=1e-15)
    assert np.max(np.abs(traj.q - q)) <= 1e-10  # the integrators' rtol
    u_scale = np.max(np.abs(u), axis=0)
    assert np.all(np.max(np.abs(traj.u - u), axis=0) <= 1e-7 * u_scale)
    assert np.max(np.abs(traj.q)) > 0.01  # the leg did move


def run(builds, name, record_property, duration=4.0):
    """Simulate `name` on the sine reference; returns (trajectory, metrics over t >= 1 s), figures recorded."""
    traj = simulate(builds.model(name), builds.controller(name), Sine(AMPLITUDE, OMEGA), duration)
    m = metrics(traj, after=1.0)
    unit = "A" if ref.kind(ref.read_yaml(builds.path(name))) == "pneumatic" else "N m"
    text = f"{name}: " + m.summary(amplitude=AMPLITUDE, unit=unit)
    print("\n" + text)
    record_property("figures", text)
    return traj, m


@pytest.mark.slow
def test_scenario_A1(builds, record_property):
    """case-studies.md A1: max|e| over [1, 4] s <= 1 % of the amplitude, current saturated on
    <= 3 % of the samples, mean |i_k - i_(k-1)| over t >= 1 s <= 0.05 mA.
    (Prototype: 0.41 % / 0.09 %, 1.2 % / 0.15 %, 0.008 / 0.006 mA.)"""
    traj, m = run(builds, "pneumatic_leg", record_property)
    assert np.all(m.max_error <= 0.01 * AMPLITUDE)
    assert np.all(m.saturated_share <= 0.03)
    assert np.all(m.chattering <= 5e-5)
    saturated_any = np.mean(traj.status & 1 != 0)
    assert saturated_any == pytest.approx(np.mean(np.any(traj.u != traj.u_raw, axis=1)), abs=0)
    assert np.all(traj.status & 6 == 0)


@pytest.mark.slow
def test_torque_leg_tracking(builds, record_property):
    """examples/torque_leg.yaml on the same reference, with bounds of the same kind as A1:
    max|e| over [1, 4] s <= 1 % of the amplitude (measured 0.58 % and 0.40 %); no saturation
    (measured 0: the start-up peak is 12 N m of the +-15 N m range); mean |tau_k - tau_(k-1)|
    over t >= 1 s <= 0.005 N m (measured 0.0019 and 0.00065 N m,
    the rate of the smooth torque the sine itself needs; a chattering command at K = 1 N m would
    jump by about 1 N m per sample)."""
    traj, m = run(builds, "torque_leg", record_property)
    assert np.all(m.max_error <= 0.01 * AMPLITUDE)
    assert np.all(m.saturated_share == 0)
    assert np.all(m.chattering <= 0.005)
    assert np.all(traj.status == 0)


@pytest.mark.slow
def test_A1_boundary_layer_past_the_sampling_limit(builds, record_property):
    """equations.md §3.3: φ = 0.5 gives a spectral radius 2.06 > 2, so tracking stays good but the
    current of joint 2 flips sign every sample (prototype: 0.31 % / 0.07 %, mean |Δi| 3.7 mA)."""
    ctl = builds.controller("pneumatic_leg")
    saved = ctl.params.phi.copy()
    ctl.params.phi = [0.5, 0.5]
    try:
        traj, m = run(builds, "pneumatic_leg", record_property)
    finally:
        ctl.params.phi = saved
    assert np.all(m.max_error <= 0.01 * AMPLITUDE)
    assert m.chattering[1] >= 1e-3  # chattering, at least 20x the A1 bound
    du = np.diff(traj.u[traj.window(1.0)][:, 1])
    assert np.mean(du[1:] * du[:-1] < 0) >= 0.9  # the increments alternate in sign: a 2-sample cycle
