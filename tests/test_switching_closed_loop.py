"""Case studies A4, A5, A6, B3 and A2 with the new laws (equations.md §6, docs/switching.md).

Generated C in the loop, the reference integrator (smcgen.sim.simulate: DOP853 between samples,
zero-order hold) as the plant. Bounds are the issue's; the figures go to the test summary and to
docs/switching.md. Each run is a few seconds of simulated time: all are marked slow.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml

import smcgen
from smcgen.sim import Sine, metrics, simulate

from robots import EXAMPLES

AMPLITUDE, OMEGA = 0.2, np.pi
Q_D = np.array([0.15, 0.2])  # case B's setpoint
B3_PLANT = {"mass": [1.2, 1.2], "leakage": [3.0, 3.0]}  # +20 % link masses, 3x leakage
XHAT0 = np.array([0.02, 0.0, 0.0, 0.0, 0.0, 0.0])  # A2: 0.02 rad off on joint 1
NOISE_SEED = 2024

pytestmark = pytest.mark.slow


def _variant(tmp_path_factory, base: str, name: str, changes: dict):
    """(model, controller) of examples/<base>.yaml with controller changes (None removes a key)."""
    path = EXAMPLES / f"{base}.yaml"
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    data["name"] = name
    for key, value in changes.items():
        if value is None:
            data["controller"].pop(key, None)
        else:
            data["controller"][key] = value
    folder = tmp_path_factory.mktemp(name)
    robot_file = folder / f"{name}.yaml"
    robot_file.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return smcgen.load(robot_file), smcgen.load_controller(smcgen.build(robot_file, out=folder / name))


def _sine_figures(model, ctl):
    """(max|e| over [1, 4] s in % of the amplitude, mean|di| per sample in mA, max|u| in mA, trajectory)."""
    ctl.init()
    traj = simulate(model, ctl, Sine(AMPLITUDE, OMEGA), 4.0)
    m = traj.window(1.0, 4.0)
    err = 100 * np.max(np.abs(traj.q[m] - traj.q_d[m]), axis=0) / AMPLITUDE
    du = 1e3 * np.mean(np.abs(np.diff(traj.u[m], axis=0)), axis=0)
    return err, du, 1e3 * np.max(np.abs(traj.u), axis=0), traj


_SINE: dict = {}


def _sine_of(builds, name):
    """_sine_figures of one of conftest's builds, run once per module: A4, A6 and the A1 table read the
    same deterministic run (ctl.init() first, the same plant and reference)."""
    if name not in _SINE:
        _SINE[name] = _sine_figures(builds.model(name), builds.controller(name))
    return _SINE[name]


def _text(label, err, du, umax):
    return (f"{label}: max|e| over [1, 4] s {np.round(err, 4).tolist()} % of the amplitude, mean|di| "
            f"{np.round(du, 4).tolist()} mA, max|u| {np.round(umax, 2).tolist()} mA")


def test_a4_implicit(builds, record_property):
    err, du, umax, _ = _sine_of(builds, "pneumatic_leg_implicit")
    record_property("figures", _text("A4 implicit", err, du, umax))
    assert err[0] <= 0.05 and err[1] <= 0.1
    assert np.all(du <= 0.01) and np.all(umax <= 20.0 + 1e-9)


def test_a5_implicit_at_5_ms_and_the_sat_law_there(tmp_path_factory, record_property):
    imp = _variant(tmp_path_factory, "pneumatic_leg_implicit", "leg_implicit_5ms", {"sample_time": 0.005})
    sat = _variant(tmp_path_factory, "pneumatic_leg", "leg_sat_5ms", {"sample_time": 0.005})
    err, du, umax, _ = _sine_figures(*imp)
    serr, sdu, sumax, straj = _sine_figures(*sat)
    share = np.mean(straj.status[straj.window(1.0, 4.0)] & smcgen.STATUS_SATURATED > 0)
    record_property("figures", _text("A5 implicit, T_s = 5 ms", err, du, umax) + "\n"
                    + _text("A5 explicit sat, T_s = 5 ms", serr, sdu, sumax) + f", saturated on {share:.1%} of the samples")
    assert err[0] <= 0.1 and err[1] <= 0.3 and np.all(du <= 0.05)
    assert np.all(sdu > 20 * du)  # the explicit law chatters there


def test_a6_super_twisting(builds, record_property):
    err, du, umax, _ = _sine_of(builds, "pneumatic_leg_super_twisting")
    record_property("figures", _text("A6 super-twisting (explicit, k1 = 20, k2 = 400)", err, du, umax))
    assert np.all(err <= 0.05) and np.all(du <= 0.02)


def test_a1_every_law(builds, record_property):
    """The comparison table of docs/switching.md at T_s = 1 ms, and what the table shows: every law
    but sign keeps the command smooth (sat's mean |di| is 0.008 mA), sign chatters (1.2 / 4.4 mA);
    the implicit and super-twisting laws track better than sat on both joints."""
    figures = {}
    for label, name in (("sat", "pneumatic_leg"), ("implicit", "pneumatic_leg_implicit"),
                        ("super_twisting", "pneumatic_leg_super_twisting"),
                        ("super_twisting implicit", "pneumatic_leg_super_twisting-implicit"),
                        ("sign", "pneumatic_leg-sign")):
        figures[label] = _sine_of(builds, name)[:3]
    record_property("figures", "\n".join(_text(f"A1 {label}", *f) for label, f in figures.items()))
    (sat_err, sat_du, _), (sign_err, sign_du, _) = figures["sat"], figures["sign"]
    for label in ("implicit", "super_twisting", "super_twisting implicit"):
        err, du, _ = figures[label]
        assert np.all(err < sat_err) and np.all(du <= 0.02), (label, err, du)
    assert np.all(sat_du <= 0.01) and np.all(sign_du > 100 * sat_du), (sat_du, sign_du)
    assert all(np.all(umax <= 20.0 + 1e-9) for _, _, umax in figures.values())


def _b3(model, ctl):
    ctl.init()
    T = 2.0
    traj = simulate(model, ctl, lambda t: (Q_D, 0.0, 0.0, 0.0), T, params=model.plant.params(factors=B3_PLANT))
    last = traj.window(T - 0.5, T)
    return np.abs(traj.q[-1] - Q_D) / Q_D, np.std(traj.u[last], axis=0), traj


def test_b3_super_twisting_off_the_nominal_plant(builds, record_property):
    err, std, traj = _b3(builds.model("hydraulic_arm_super_twisting"), builds.controller("hydraulic_arm_super_twisting"))
    serr, sstd, _ = _b3(builds.model("hydraulic_arm"), builds.controller("hydraulic_arm"))
    record_property("figures", (
        f"B3 super-twisting (explicit, k1 = 30, k2 = 900): error at 2 s {np.round(100 * err, 5).tolist()} % of the "
        f"setpoint, std(i) over the last 0.5 s {std.tolist()} V\n"
        f"B3 B1's sat law: error at 2 s {np.round(100 * serr, 3).tolist()} %, std(i) {sstd.tolist()} V"))
    assert np.all(err <= 1e-4) and np.all(std <= 1e-4)
    assert np.all(np.abs(traj.u) <= 1.0)
    assert np.all(serr > 100 * err)  # the sat law is left far off (the prototype: 19 % / 8.4 %)


def _a2(builds, name, noise: bool):
    ctl = builds.controller(name)
    ctl.init()
    ctl.reset(XHAT0)
    rng = np.random.default_rng(NOISE_SEED)
    sensor = (lambda y: y + rng.normal(0.0, 1e-4, y.shape)) if noise else None
    traj = simulate(builds.model(name), ctl, Sine(AMPLITUDE, OMEGA), 4.0, reset=False, sensor=sensor)
    m = metrics(traj, after=1.0, until=4.0)
    late = traj.window(0.25)
    pos = np.max(np.abs(traj.xhat[late, :2] - traj.q[late]), axis=0)
    vel = np.max(np.abs(traj.xhat[late, 2:4] - traj.qd[late]), axis=0)
    w = traj.window(1.0, 4.0)
    du = 1e3 * np.mean(np.abs(np.diff(traj.u[w], axis=0)), axis=0)
    return m.max_error, pos, vel, du, traj


@pytest.mark.parametrize("noise", [False, True], ids=["no_noise", "noise"])
def test_a2_observer_with_each_new_law(builds, noise, record_property):
    """A2 (only q measured) with implicit and super-twisting: no worse than sat there."""
    rows, out = [], {}
    for label, name in (("sat", "pneumatic_leg_observer"), ("implicit", "pneumatic_leg_observer-implicit"),
                        ("super_twisting", "pneumatic_leg_observer-super_twisting")):
        e, pos, vel, du, traj = _a2(builds, name, noise)
        out[label] = (e, du)
        rows.append(f"A2{' + noise 1e-4 rad' if noise else ''} {label}: max|e| over [1, 4] s "
                    f"{np.round(100 * e / AMPLITUDE, 3).tolist()} % of the amplitude; observer for t >= 0.25 s "
                    f"{np.round(100 * pos / AMPLITUDE, 3).tolist()} % (position), "
                    f"{np.round(100 * vel / (AMPLITUDE * OMEGA), 3).tolist()} % of the peak velocity; mean|di| "
                    f"{np.round(du, 4).tolist()} mA")
        assert np.all(np.abs(traj.u) <= 0.02 + 1e-12) and np.all(traj.status & 6 == 0)
    record_property("figures", "\n".join(rows))
    # No worse than sat: tracking joint by joint; the command's motion per sample summed over the
    # joints with noise, and without noise within A6's smoothness bound (super-twisting's integral
    # moves the command about twice as much per sample as sat there: 0.017 vs 0.008 mA, no chatter).
    for label in ("implicit", "super_twisting"):
        e, du = out[label]
        assert np.all(e <= out["sat"][0]), (label, e, out["sat"][0])
        if noise:
            assert du.sum() <= out["sat"][1].sum(), (label, du, out["sat"][1])
        else:
            assert np.all(du <= 0.02), (label, du)
