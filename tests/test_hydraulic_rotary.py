"""Rotary hydraulic joints (type: hydraulic_rotary, equations.md §8), one actuator module.

Judged by tests/reference/rotary.py (NumPy, from the specification) and, for the cylinder joint
of the mixed arm, by tests/reference/hydraulic.py; the rigid part by the planar 2-link closed
form of tests/reference/leg.py. The test robot is case study B's arm with its shoulder cylinder
replaced by a motor (the elbow keeps its cylinder, so the kinds also mix), and a variant with
two motors:

- the plant is the physical chain (orifice, continuity, tau = D P, relief), rest state;
- the torque form and the law's pieces (B, E, valve gain full and constant) equal the chain's;
- the third-order form J k_o i = M qddd + C qdd + H along the plant's own flow;
- the run-time layout: shared parameters one entry per joint, the motor's own D;
- the compiled C law equals the CasADi law; the loop regulates (reference integrator);
- validation: prismatic joints, cylinder keys, supply pressure against gravity, scale keys.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import yaml

import smcgen
from reference import hydraulic as href
from reference import leg as legref
from reference import rotary as rref
from robots import HYDRAULIC_ARM, PNEUMATIC_LEG
from test_hydraulic import random_states as _states  # (q, qd, P, i) inside the limits
from smcgen import actuators
from smcgen.sim import simulate

SEED = 11
REL = 1e-12
DISPLACEMENT = 6.4e-5  # m^3/rad: the shoulder cylinder's A_2 l_b (8e-4 m^2 x 0.08 m), 1120 N m at 175 bar
CYLINDER_KEYS = ("piston_area", "l_a", "l_b", "theta0")


def _rotary(actuator: dict, displacement: float) -> dict:
    out = {k: v for k, v in actuator.items() if k not in CYLINDER_KEYS}
    return {**out, "type": "hydraulic_rotary", "displacement": displacement}


def _arm(both: bool = False) -> dict:
    """The arm with a rotary shoulder (and elbow when `both`)."""
    data = yaml.safe_load(HYDRAULIC_ARM.read_text(encoding="utf-8"))
    data["name"] = "rotary_arm2" if both else "rotary_arm"
    joints = data["joints"]
    joints[0]["actuator"] = _rotary(joints[0]["actuator"], DISPLACEMENT)
    if both:
        joints[1]["actuator"] = _rotary({**joints[0]["actuator"], **joints[1]["actuator"]}, 3.5e-5)
    data["controller"]["nominal"]["scale"] = {"leakage": 1.3, "E": 1.3, "k_o": 1.3}
    return data


def _write(data: dict, folder: Path) -> Path:
    path = folder / f"{data['name']}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


@pytest.fixture(scope="session")
def mixed(tmp_path_factory):
    """(data, model, controller) of the arm with a rotary shoulder and a cylinder elbow."""
    folder = tmp_path_factory.mktemp("rotary")
    data = _arm()
    path = _write(data, folder)
    return data, smcgen.load(path), smcgen.load_controller(smcgen.build(path, out=folder / "out"))


def _refs(data: dict) -> list:
    """The NumPy reference actuator of every joint (motor or cylinder)."""
    return [rref.Motor.from_mapping(j["actuator"]) if j["actuator"]["type"] == "hydraulic_rotary"
            else href.Actuator.from_mapping(j["actuator"]) for j in data["joints"]]


def _tau(a, q: float, p: float) -> float:
    return a.tau(p) if isinstance(a, rref.Motor) else a.tau(q, p)


def _p_dot(a, q: float, qd: float, p: float, i: float) -> float:
    return a.P_dot(qd, p, i) if isinstance(a, rref.Motor) else a.P_dot(q, qd, p, i)


def _b_e_g(a, q: float, qd: float, tau: float, sign: float, floor: bool) -> tuple[float, float, float]:
    """(B, E, J k_o) of the reference's torque form."""
    k = a.lumped()
    if isinstance(a, rref.Motor):
        return k["B"], k["E"], rref.valve_J(k, tau, sign, floor) * k["k_o"]
    return href.B(a, k, q, qd), href.E(a, k, q), href.valve_J(a, k, q, tau, sign, floor) * k["k_o"]


# --------------------------------------------------------------------------- the kind's physics


def test_torque_form_of_the_motor_is_the_differentiated_chain():
    """d/dt (D P) with the continuity and orifice equations = J k_o i - B tau - E qd (§8)."""
    motor = rref.Motor.from_mapping(_arm()["joints"][0]["actuator"])
    kind = actuators.KINDS["hydraulic_rotary"]
    joint = None  # the motor's pieces need no joint (no lever geometry)
    nom = actuators.Values(**kind.nominal_values(joint, actuators.Values(**{
        p.name: float(_arm()["joints"][0]["actuator"][p.name]) for p in kind.physical})))
    rng = np.random.default_rng(SEED)
    for _ in range(500):
        qd, p, i = rng.uniform(-3, 3), rng.uniform(-0.95, 0.95) * motor.Ps, rng.uniform(-1, 1)
        tau = motor.tau(p)
        chain = motor.tau_dot_chain(qd, p, i)
        b, e = kind.b_e(joint, nom, 0.0, qd)
        g = float(kind.input_gain(joint, nom, 0.0, tau, np.sign(i)))
        form = g * i - b * tau - e * qd
        scale = abs(g * i) + abs(b * tau) + abs(e * qd)
        assert abs(form - chain) <= REL * scale, (qd, p, i)
        assert abs(rref.torque_form(motor, qd, tau, i) - chain) <= REL * scale


def test_plant_is_the_physical_chain(mixed):
    data, model, _ = mixed
    plant, p0 = model.plant, model.plant.defaults
    assert plant.nx == 6 and [name for name, _ in plant.state][4:] == ["P[shoulder]", "P[elbow]"]
    leg = legref.Leg(legref.params_from_file(data))
    refs = _refs(data)
    ps = np.array([a.Ps for a in refs])
    rng = np.random.default_rng(SEED)
    states = list(_states(data, rng, 300))
    # Beyond the clamp (no flow) and at the relief bound (held), as in test_hydraulic.
    states += [(np.array([0.1, -0.2]), np.array([0.5, -0.5]), np.array([1.02, -1.02]) * ps, np.array([0.5, -0.5]))]
    states += [(np.array([0.1, -0.2]), np.array([-0.5, 0.5]), np.array([1.0, -1.0]) * ps, np.array([0.5, -0.5]))]
    for q, qd, p, i in states:
        tau = np.array([_tau(a, q[k], p[k]) for k, a in enumerate(refs)])
        p_dot = np.array([_p_dot(a, q[k], qd[k], p[k], i[k]) for k, a in enumerate(refs)])
        p_dot = np.where((p >= ps) & (p_dot > 0) | (p <= -ps) & (p_dot < 0), 0.0, p_dot)
        expect = np.concatenate([qd, leg.forward_dynamics(q, qd, tau), p_dot])
        got = plant.rhs(np.concatenate([q, qd, p]), i, p0).full()[:, 0]
        # The flow term's size at full opening: P_dot is a difference of terms that may cancel.
        flow = [4 * a.beta0 / a.Vt * a.Cd * np.pi * a.d1 / np.sqrt(a.rho) * a.Ki * np.sqrt(a.Ps) for a in refs]
        scale = np.concatenate([np.zeros(4), flow])
        assert np.all(np.abs(got - expect) <= REL * (np.abs(expect) + scale) + 1e-300), (q, qd, p, i, got, expect)
    q0 = np.array([0.3, -0.2])
    x0 = plant.rest(q0, p0).full()[:, 0]
    np.testing.assert_allclose([_tau(a, q0[k], x0[4 + k]) for k, a in enumerate(refs)], leg.G(q0), rtol=1e-13)


def test_law_pieces_are_the_reference(mixed):
    """third_order_be, input_gain and constant_gain at the true values, both kinds side by side."""
    data, model, _ = mixed
    desc = model.description
    refs = _refs(data)
    q, qd, tau, sg = (ca.SX.sym(n, 2) for n in ("q", "qd", "tau", "sg"))
    vals = actuators.true_nominal(desc)
    b, e = actuators.third_order_be(desc, vals, q, qd)
    f = ca.Function("f", [q, qd, tau, sg], [b, e, actuators.input_gain(desc, vals, q, tau, sg)])
    const = np.array(ca.evalf(actuators.constant_gain(desc, vals))).reshape(-1)
    k0 = refs[0].lumped()
    assert const[0] == pytest.approx(np.sqrt(k0["P_s"]) * k0["k_o"], rel=REL)  # J_o = sqrt(P_s), no lever
    rng = np.random.default_rng(SEED)
    for qv, qdv, p, i in _states(data, rng, 300):
        tv = np.array([_tau(a, qv[k], p[k]) for k, a in enumerate(refs)])
        got = [o.full()[:, 0] for o in f(qv, qdv, tv, np.sign(i))]
        for k, a in enumerate(refs):
            expect = _b_e_g(a, qv[k], qdv[k], tv[k], np.sign(i[k]), True)
            for g, x in zip(got, expect):
                assert abs(g[k] - x) <= REL * (abs(x) + a.lumped().get("B_leak", a.lumped().get("B", 0.0))), (k, g, x)
    # Where the load pressure reaches the supply the root is floored (the command stays finite).
    hi = np.array([1.2 * refs[0].Ps * DISPLACEMENT, 0.0])
    g = f(np.zeros(2), np.zeros(2), hi, np.ones(2))[2].full()[0, 0]
    assert g == pytest.approx(np.sqrt(1e-3 * k0["P_s"]) * k0["k_o"], rel=REL)


def test_third_order_form_along_the_plant(mixed, record_property):
    """J k_o i = M qddd + C qdd + H (§2.4): qddd from the physical plant by AD, B and E the motor's."""
    data, model, _ = mixed
    plant, p0 = model.plant, model.plant.defaults
    x, u = ca.SX.sym("x", 6), ca.SX.sym("u", 2)
    qdd = plant.signals(x, u, p0)[2]
    qddd = ca.Function("qddd", [x, u], [ca.jtimes(qdd, x, plant.rhs(x, u, p0))])
    leg = legref.Leg(legref.params_from_file(data))
    refs = _refs(data)
    rng = np.random.default_rng(SEED)
    worst = 0.0
    for q, qd, p, i in _states(data, rng, 300):
        xv = np.concatenate([q, qd, p])
        qdd_v = plant.signals(xv, np.zeros(2), p0)[2].full()[:, 0]
        qddd_v = qddd(xv, i).full()[:, 0]
        tau = np.array([_tau(a, q[k], p[k]) for k, a in enumerate(refs)])
        parts = [_b_e_g(a, q[k], qd[k], tau[k], np.sign(i[k]), False) for k, a in enumerate(refs)]
        Bd, Ed, gain = np.diag([b for b, _, _ in parts]), np.diag([e for _, e, _ in parts]), np.array([g for *_, g in parts])
        M, C = leg.M(q), leg.C(q, qd)
        H = ((leg.Mdot(q, qd) + Bd @ M) @ qdd_v + (leg.Cdot(q, qd, qdd_v) + Bd @ C + Ed) @ qd
             + leg.Gdot(q, qd) + leg.Fvdot(qd, qdd_v) + Bd @ leg.G(q) + Bd @ leg.Fv(qd))
        lhs, rhs = gain * i, M @ qddd_v + C @ qdd_v + H
        scale = np.linalg.norm(M @ qddd_v) + np.linalg.norm(H) + np.linalg.norm(gain * i)
        worst = max(worst, float(np.linalg.norm(rhs - lhs) / scale))
    record_property("figures", f"rotary third-order form vs physical plant: worst relative error {worst:.1e}")
    assert worst <= 1e-11, worst


# --------------------------------------------------------------------------- layouts, C, loop


def test_layout_shares_the_hydraulic_parameters(mixed):
    data, model, ctl = mixed
    fields = {f.name: f for f in model.control_law.layout.fields}
    refs = _refs(data)
    assert fields["k_o"].size == 2 and fields["D"].size == 1 and "(joints shoulder)" in fields["D"].doc
    assert fields["P_s"].size == 2 and "A_2" in fields and fields["A_2"].size == 1
    assert fields["k_o"].default == pytest.approx([1.3 * a.lumped()["k_o"] for a in refs], rel=1e-15)
    assert fields["E0"].default[0] == pytest.approx(1.3 * refs[0].lumped()["E"], rel=1e-15)
    assert "m^3 Pa^0.5/(V s)" in fields["k_o"].unit or "m^3 Pa^0.5/(V s)" in fields["k_o"].doc
    assert [s["unit"] for s in ctl.manifest["signals"]["u"]] == ["V", "V"]
    assert ctl.manifest["plant"]["actuator"] == "hydraulic and hydraulic_rotary"


def test_c_law_is_the_casadi_law(mixed):
    _, model, ctl = mixed
    rng = np.random.default_rng(SEED)
    for _ in range(200):
        y = np.concatenate([rng.uniform(-0.9, 0.9, 2), rng.uniform(-2, 2, 2), rng.uniform(-50, 50, 2)])
        r = np.concatenate([rng.uniform(-0.9, 0.9, 2), rng.uniform(-2, 2, 6)])
        ctl.step(y, r)
        u = model.law(y, r)[0]
        assert np.linalg.norm(ctl.u_raw - u) <= REL * (np.linalg.norm(u) + 1e-9)


def test_closed_loop_regulates(mixed, record_property):
    """Case study B1's setpoint with the rotary shoulder: within 1 % at 1 s, inside the valve range."""
    _, model, ctl = mixed
    q_d = np.array([0.15, 0.2])
    traj = simulate(model, ctl, lambda t: (q_d, 0.0, 0.0, 0.0), 1.0)
    err = np.abs(traj.q[-1] - q_d) / q_d
    record_property("figures", f"rotary arm: error at 1 s {100 * err} % of the setpoint, max|i| "
                               f"{np.max(np.abs(traj.u_raw), axis=0)} V")
    assert np.all(err <= 0.01), err
    assert np.all(np.abs(traj.u_raw) <= 1.0) and not np.any(traj.status & smcgen.STATUS_SATURATED)


def test_two_motors_and_constant_gain(tmp_path):
    """A robot of motors only: the law takes gain: constant; its rest state balances gravity."""
    data = _arm(both=True)
    data["controller"]["nominal"]["gain"] = "constant"
    model = smcgen.load(_write(data, tmp_path))
    assert model.control_law.relative_degree == 3
    q0 = np.array([0.2, -0.3])
    x0 = model.plant.rest(q0, model.plant.defaults).full()[:, 0]
    np.testing.assert_allclose(x0[4:] * np.array([DISPLACEMENT, 3.5e-5]), model.G(q0), rtol=1e-13)
    assert "D P = G(q0)" in model.plant.rest_doc


# --------------------------------------------------------------------------- validation


def _error(data: dict, tmp_path: Path, full: bool = False) -> smcgen.DescriptionError:
    path = _write(data, tmp_path)
    with pytest.raises(smcgen.DescriptionError) as info:
        (smcgen.load if full else smcgen.load_description)(path)
    assert "\n" not in str(info.value)
    return info.value


def test_prismatic_motor_is_rejected(tmp_path):
    data = _arm()
    data["joints"][0]["type"] = "prismatic"
    e = _error(data, tmp_path)
    assert e.key == "joints[0].actuator.type" and "prismatic joints are not supported" in e.reason


def test_cylinder_keys_on_a_motor_are_unknown(tmp_path):
    data = _arm()
    data["joints"][0]["actuator"]["l_a"] = 0.3
    assert _error(data, tmp_path).key == "joints[0].actuator.l_a"
    del data["joints"][0]["actuator"]["l_a"], data["joints"][0]["actuator"]["displacement"]
    e = _error(data, tmp_path)
    assert e.key == "joints[0].actuator.displacement" and "required key is missing" in e.reason


def test_supply_pressure_against_gravity(tmp_path):
    """|G_shoulder| peaks at 103.5 N m on the grid (test_hydraulic): D P_s must exceed it."""
    data = _arm()
    data["joints"][0]["actuator"]["supply_pressure"] = 15.0e5  # D P_s = 96 N m
    e = _error(data, tmp_path, full=True)
    assert e.key == "joints[0].actuator.supply_pressure" and "D P_s = 96 N m" in e.reason
    leg = legref.Leg(legref.params_from_file(data))
    axis = np.linspace(-1.0, 1.0, 41)
    worst = max(abs(leg.G(np.array([a, b]))[0]) for a in axis for b in axis)
    assert f"needs {worst / DISPLACEMENT:.4g} Pa" in e.reason, e.reason
    proc = subprocess.run([sys.executable, "-m", "smcgen.cli", "build", str(tmp_path / "rotary_arm.yaml"),
                           "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "supply_pressure" in proc.stderr
    assert not (tmp_path / "out").exists()
    data["joints"][0]["actuator"]["supply_pressure"] = 17.0e5  # 109 N m holds it
    assert smcgen.load(_write(data, tmp_path)).n == 2


def test_scale_keys_follow_the_kinds(tmp_path):
    cylinders = yaml.safe_load(HYDRAULIC_ARM.read_text(encoding="utf-8"))
    cylinders["controller"]["nominal"]["scale"]["displacement"] = 1.1
    e = _error(cylinders, tmp_path)
    assert e.key == "controller.nominal.scale.displacement" and "hydraulic joints have no parameter" in e.reason
    data = _arm(both=True)
    data["controller"]["nominal"]["scale"]["piston_area"] = 1.1
    e = _error(data, tmp_path)
    assert e.key == "controller.nominal.scale.piston_area"
    data["controller"]["nominal"]["scale"] = {"displacement": 1.1, "k_o": 1.2}
    model = smcgen.load(_write(data, tmp_path))
    fields = {f.name: f for f in model.control_law.layout.fields}
    assert fields["D"].default == pytest.approx((1.1 * DISPLACEMENT, 1.1 * 3.5e-5), rel=1e-15)
    # The valve gain option belongs to both hydraulic kinds, not to pneumatic joints.
    leg = yaml.safe_load(PNEUMATIC_LEG.read_text(encoding="utf-8"))
    leg["controller"]["nominal"]["gain"] = "constant"
    e = _error(leg, tmp_path)
    assert "only hydraulic and hydraulic_rotary joints have a valve gain option" in e.reason
