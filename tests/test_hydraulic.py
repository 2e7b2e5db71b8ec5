"""Hydraulic joints (equations.md §2.2, §2.4, §3.1 (0.3.13)) and case study B.

Judged by tests/reference/hydraulic.py (NumPy, written from the specification, lever-arm
derivatives by complex step) and by smcgen's physical plant (orifice and continuity equations,
integrated in (q, qd, P)), which is independent of the torque form the law is derived from:

- geometry: J_p = dl/dq, its slope, max J_p over a range;
- the torque form (0.5.6) with the corrected B, E equals the differentiated chain;
- the third-order form J k_o i = M qddd + C qdd + H along the plant's own flow;
- the law three ways (compiled C, CasADi, NumPy) for B1, B2 and the other options;
- validation that needs the model (supply pressure against gravity), mixed pneumatic/hydraulic;
- case study B in closed loop (generated C, reference integrator): B1 bounds, B2 figures.
"""

from __future__ import annotations

import contextlib
import copy
import json
import math
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import yaml

import smcgen
from smcgen import naming
from reference import hydraulic as href
from reference import leg as legref
from robots import HYDRAULIC, HYDRAULIC_ARM, HYDRAULIC_ARM_B2, HYQ_STAND, PNEUMATIC_LEG, UR5_PNEUMATIC
from smcgen.description.jsonschema import json_schema
from smcgen import actuators
from smcgen.actuators import hydraulic as act
from smcgen.sim import simulate

SEED = 7
REL = 1e-12
FLOOR = 1e-9
Q_D = np.array([0.15, 0.2])  # case study B: regulation from q = 0 to q_d


def data_of(path: Path) -> dict:
    return yaml.safe_load(path.read_text(encoding="utf-8"))


def err(a, b, scale=0.0) -> float:
    """‖a - b‖ / (‖b‖ + scale + FLOOR): scale is the size of the terms that cancel in b."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.linalg.norm(a - b) / (np.linalg.norm(b) + scale + FLOOR))


# name -> (base file, changes to its controller section); built at most once per session.
VARIANTS = {
    "hydraulic_arm-sign": (HYDRAULIC_ARM, {"switching": "sign"}),
    "hydraulic_arm-constant_gain": (HYDRAULIC_ARM, {"nominal": {"gain": "constant"}}),
    "hydraulic_arm-H_zero_median": (HYDRAULIC_ARM, {"nominal": {"H": "zero", "M": "median", "C": "median"}}),
    "hydraulic_arm-median_full_H": (HYDRAULIC_ARM, {"nominal": {"M": "median", "C": "median"}}),
    "hydraulic_arm-scaled": (
        HYDRAULIC_ARM,
        {"nominal": {"scale": {"supply_pressure": 0.9, "piston_area": [1.1, 0.95], "mass": 1.2, "viscous": 0.5}}},
    ),
}


def _merge(base: dict, changes: dict) -> None:
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            _merge(base[key], value)
        else:
            base[key] = copy.deepcopy(value)


class HydraulicBuilds:
    """Robot files (shipped or variants), models and compiled controllers, each made once."""

    def __init__(self, builds, factory) -> None:
        self.builds, self.factory, self.paths, self.models, self.controllers = builds, factory, {}, {}, {}

    def path(self, name: str) -> Path:
        if name in HYDRAULIC:
            return self.builds.path(name)
        if name not in self.paths:
            base, changes = VARIANTS[name]
            data = data_of(base)
            _merge(data["controller"], changes)
            path = self.factory.mktemp(name) / f"{name}.yaml"
            path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
            self.paths[name] = path
        return self.paths[name]

    def model(self, name: str):
        if name in HYDRAULIC:
            return self.builds.model(name)
        if name not in self.models:
            self.models[name] = smcgen.load(self.path(name))
        return self.models[name]

    def controller(self, name: str):
        if name in HYDRAULIC:
            return self.builds.controller(name)
        if name not in self.controllers:
            out = self.factory.mktemp(f"build-{name}") / name
            self.controllers[name] = smcgen.load_controller(smcgen.build(self.path(name), out=out))
        return self.controllers[name]


@pytest.fixture(scope="session")
def hyd(builds, tmp_path_factory) -> HydraulicBuilds:
    return HydraulicBuilds(builds, tmp_path_factory)


@pytest.fixture(scope="session")
def arm(builds):
    """smcgen.load('examples/hydraulic_arm.yaml')."""
    return builds.model("hydraulic_arm")


def random_states(data: dict, rng: np.random.Generator, count: int):
    """(q, qd, P, i) with q inside the limits, |P| < 0.95 P_s, i over the valve range."""
    lim = [j["limits"] for j in data["joints"]]
    lo, hi = (np.array([float(x["position"][k]) for x in lim]) for k in (0, 1))
    vmax = np.array([float(x["velocity"]) for x in lim])
    ps = np.array([float(j["actuator"]["supply_pressure"]) for j in data["joints"]])
    for _ in range(count):
        yield rng.uniform(lo, hi), rng.uniform(-vmax, vmax), rng.uniform(-0.95, 0.95, 2) * ps, rng.uniform(-1, 1, 2)


# --------------------------------------------------------------------------- the files


@pytest.mark.parametrize("path", [HYDRAULIC_ARM, HYDRAULIC_ARM_B2], ids=lambda p: p.name)
def test_examples_load_and_satisfy_the_json_schema(path):
    robot = smcgen.load_description(path)
    assert [j.actuator.type for j in robot.joints] == ["hydraulic", "hydraulic"]
    a0, a1 = (j.actuator for j in robot.joints)
    assert (a0.piston_area, a1.piston_area, a0.oil_volume, a1.oil_volume) == (8e-4, 5e-4, 3e-4, 2e-4)
    assert (a1.l_a, a1.l_b, a1.theta0, a1.supply_pressure, a1.input.max) == (0.30, 0.07, 1.3, 175e5, 1.0)
    jsonschema = pytest.importorskip("jsonschema")
    jsonschema.validate(data_of(path), json_schema())


def test_b1_and_b2_differ_only_in_the_controller():
    b1, b2 = data_of(HYDRAULIC_ARM), data_of(HYDRAULIC_ARM_B2)
    assert b1["joints"] == b2["joints"] and b1["gravity"] == b2["gravity"]
    nom = b2["controller"]["nominal"]
    assert (nom["H"], nom["M"], nom["C"], nom["gain"], b2["controller"]["switching"]) == (
        "zero", "median", "median", "constant", "sign")


# --------------------------------------------------------------------------- geometry and chain


def test_lever_arm_is_the_derivative_of_the_length():
    rng = np.random.default_rng(SEED)
    for j in data_of(HYDRAULIC_ARM)["joints"]:
        ref = href.Actuator.from_mapping(j["actuator"])
        cyl = act.Cylinder(ref.la, ref.lb, ref.theta0)
        q = ca.SX.sym("q")
        f = ca.Function("f", [q], [cyl.length(q), cyl.lever_arm(q), cyl.lever_arm_slope(q)])
        for qv in rng.uniform(*j["limits"]["position"], 200):
            length, jp, slope = (float(v) for v in f(qv))
            assert abs(length - float(ref.length(qv))) <= REL * length
            assert abs(jp - ref.dlength_dq(qv)) <= REL * abs(jp), qv
            assert abs(slope - ref.dJp_dq(qv)) <= REL * (abs(slope) + abs(jp)), qv


@pytest.mark.parametrize("path", [HYDRAULIC_ARM, HYQ_STAND])
def test_law_geometry_guards_act_only_past_the_declared_range(path):
    """The law's cylinder (act.law_cylinder_of) floors sin theta and l^2: over the declared range
    (dense samples and both ends) its length and lever arm are the closed form's, computed here
    with math.sin/cos; past the range, towards theta = 0 or pi, the closed form's J_p vanishes and
    changes sign while the law's stays positive (docs/hydraulic.md, guards of the lever geometry)."""
    with pytest.warns(Warning) if path == HYQ_STAND else contextlib.nullcontext():
        robot = smcgen.load_description(path)
    q = ca.SX.sym("q")
    cylinders = [j for j in robot.joints if j.actuator.type == "hydraulic"]
    assert cylinders
    for joint in cylinders:
        a = joint.actuator
        law = act.law_cylinder_of(joint)
        f = ca.Function("f", [q], [law.length(q), law.lever_arm(q)])
        lo, hi = joint.limits.position

        def closed(qv: float) -> tuple[float, float]:
            th = qv + a.theta0
            ln = math.sqrt(a.l_a**2 + a.l_b**2 - 2 * a.l_a * a.l_b * math.cos(th))
            return ln, a.l_a * a.l_b * math.sin(th) / ln

        for qv in np.concatenate([np.linspace(lo, hi, 501), [lo, hi]]):
            length, jp = (float(v) for v in f(qv))
            ln, jp_ref = closed(float(qv))
            assert abs(length - ln) <= REL * ln and abs(jp - jp_ref) <= REL * jp_ref, (joint.name, qv)
        # past the range, at and beyond theta = 0 and pi: the closed form's J_p vanishes, then
        # reverses; the law's keeps at least l_a l_b sin_floor / (l_a + l_b) (l <= l_a + l_b)
        floor = a.l_a * a.l_b * law.sin_floor / (a.l_a + a.l_b)
        for qv in (-a.theta0 + 1e-3, -a.theta0, -a.theta0 - 0.3, np.pi - a.theta0, np.pi - a.theta0 + 0.3):
            jp, jp_ref = float(f(qv)[1]), closed(qv)[1]
            assert jp >= floor > jp_ref, (joint.name, qv)
        assert closed(-a.theta0 - 0.3)[1] < 0.0 and closed(np.pi - a.theta0 + 0.3)[1] < 0.0


@pytest.mark.parametrize("lo, hi", [(-1.0, 1.0), (-1.2, -0.5), (0.2, 1.5), (-0.05, 0.05)])
def test_max_lever_arm_over_a_range(lo, hi):
    for j in data_of(HYDRAULIC_ARM)["joints"]:
        ref = href.Actuator.from_mapping(j["actuator"])
        got = act.Cylinder(ref.la, ref.lb, ref.theta0).max_lever_arm(lo, hi)
        assert abs(got - ref.Jp_max(lo, hi)) <= REL * got, (lo, hi)


def _torque_rate_function(joint) -> ca.Function:
    """smcgen's torque form (0.5.6) of one joint: (q, qd, tau, i) -> tau_dot."""
    q, qd, tau, i = (ca.SX.sym(n) for n in ("q", "qd", "tau", "i"))
    cyl, consts = act.cylinder_of(joint), act.hydraulic_constants(joint.actuator)
    return ca.Function("taudot", [q, qd, tau, i], [act.torque_rate(cyl, consts, q, qd, tau, i)])


def test_torque_form_equals_the_differentiated_chain(record_property):
    """tau = J_p A_2 P differentiated with the continuity and orifice equations = (0.5.6)."""
    robot = smcgen.load_description(HYDRAULIC_ARM)
    data = data_of(HYDRAULIC_ARM)
    rng = np.random.default_rng(SEED)
    worst = [0.0, 0.0]
    for k, joint in enumerate(robot.joints):
        ref = href.Actuator.from_mapping(data["joints"][k]["actuator"])
        taudot = _torque_rate_function(joint)
        for q, qd, p, i in random_states(data, rng, 1000):
            q, qd, p, i = q[k], qd[k], p[k], i[k]
            tau = ref.tau(q, p)
            chain = ref.tau_dot_chain(q, qd, p, i)
            lump = ref.lumped()
            # The terms of the torque form, whose sum may cancel: the error is relative to them.
            scale = (abs(href.valve_J(ref, lump, q, tau, np.sign(i), False) * lump["k_o"] * i)
                     + abs(href.B(ref, lump, q, qd) * tau) + abs(href.E(ref, lump, q) * qd))
            e_smcgen = err(float(taudot(q, qd, tau, i)), chain, scale)
            e_spec = err(href.torque_form(ref, q, qd, tau, i), chain, scale)
            worst = [max(worst[0], e_smcgen), max(worst[1], e_spec)]
    record_property("figures", f"torque form vs chain: smcgen {worst[0]:.1e}, spec formula {worst[1]:.1e}")
    assert worst[0] <= REL and worst[1] <= REL, worst


def test_chapter_printed_B_and_E_are_not_the_chain():
    """The typos of equations.md §5 matter: the printed E (J_p, not J_p^2) misses the chain."""
    data = data_of(HYDRAULIC_ARM)
    ref = href.Actuator.from_mapping(data["joints"][0]["actuator"])
    lump = ref.lumped()
    q, qd, p, i = 0.3, 1.0, 2e6, 0.2
    tau = ref.tau(q, p)
    printed = (href.valve_J(ref, lump, q, tau, 1.0, False) * lump["k_o"] * i
               - lump["B_leak"] * tau - lump["E0"] * ref.Jp(q) * qd)
    assert err(printed, ref.tau_dot_chain(q, qd, p, i)) > 1e-3


def test_plant_is_the_physical_chain(arm):
    """The plant of a hydraulic robot (smcgen.model.plant, state (q, qd, P)): closed-form rigid body
    + NumPy chain."""
    data = data_of(HYDRAULIC_ARM)
    plant, p0 = arm.plant, arm.plant.defaults
    assert plant.nx == 6 and [u for _, u in plant.state][4:] == ["Pa", "Pa"]
    leg = legref.Leg(legref.params_from_file(data))
    refs = href.actuators(data)
    rng = np.random.default_rng(SEED)
    ps = np.array([a.Ps for a in refs])
    states = list(random_states(data, rng, 300))
    # Beyond the clamp (P past P_s in the commanded direction, as an integrator may overshoot:
    # no flow) and at the relief bound (P = P_s, rising: held).
    states += [(np.array([0.1, -0.2]), np.array([0.5, -0.5]), np.array([1.02, -1.02]) * ps, np.array([0.5, -0.5]))]
    states += [(np.array([0.1, -0.2]), np.array([-0.5, 0.5]), np.array([1.0, -1.0]) * ps, np.array([0.5, -0.5]))]
    for q, qd, p, i in states:
        x = np.concatenate([q, qd, p])
        tau = np.array([a.tau(q[k], p[k]) for k, a in enumerate(refs)])
        p_dot = np.array([a.P_dot(q[k], qd[k], p[k], i[k]) for k, a in enumerate(refs)])
        p_dot = np.where((p >= ps) & (p_dot > 0) | (p <= -ps) & (p_dot < 0), 0.0, p_dot)  # relief
        expect = np.concatenate([qd, leg.forward_dynamics(q, qd, tau), p_dot])
        got = plant.rhs(x, i, p0).full()[:, 0]
        scale = np.concatenate([np.zeros(4), 4 * np.array([a.beta0 / a.Vt * a.Kv * a.Ki for a in refs]) * np.sqrt(ps)])
        assert np.all(np.abs(got - expect) <= REL * (np.abs(expect) + scale) + 1e-300), (x, i, got, expect)
        assert np.allclose(plant.signals(x, i, p0)[3].full()[:, 0], tau, rtol=REL, atol=0)
    q0 = np.array([0.3, -0.2])
    x0 = plant.rest(q0, p0).full()[:, 0]
    tau0 = np.array([a.tau(q0[k], x0[4 + k]) for k, a in enumerate(refs)])
    np.testing.assert_allclose(tau0, leg.G(q0), rtol=1e-13)
    np.testing.assert_array_equal(x0[:4], [0.3, -0.2, 0, 0])


def test_third_order_form_along_the_plant(arm, record_property):
    """J k_o i = M qddd + C qdd + H (§2.4) with B(q, qd), E(q): qddd from the physical plant by AD."""
    data = data_of(HYDRAULIC_ARM)
    plant, p0 = arm.plant, arm.plant.defaults
    x, u = ca.SX.sym("x", 6), ca.SX.sym("u", 2)
    qdd = plant.signals(x, u, p0)[2]
    qddd = ca.Function("qddd", [x, u], [ca.jtimes(qdd, x, plant.rhs(x, u, p0))])
    leg = legref.Leg(legref.params_from_file(data))
    refs = href.actuators(data)
    rng = np.random.default_rng(SEED)
    worst = 0.0
    for q, qd, p, i in random_states(data, rng, 500):
        xv = np.concatenate([q, qd, p])
        qdd_v = plant.signals(xv, np.zeros(2), p0)[2].full()[:, 0]
        qddd_v = qddd(xv, i).full()[:, 0]
        tau = np.array([a.tau(q[k], p[k]) for k, a in enumerate(refs)])
        lumps = [a.lumped() for a in refs]
        Bd = np.diag([href.B(a, lumps[k], q[k], qd[k]) for k, a in enumerate(refs)])
        Ed = np.diag([href.E(a, lumps[k], q[k]) for k, a in enumerate(refs)])
        M, C = leg.M(q), leg.C(q, qd)
        H = ((leg.Mdot(q, qd) + Bd @ M) @ qdd_v + (leg.Cdot(q, qd, qdd_v) + Bd @ C + Ed) @ qd
             + leg.Gdot(q, qd) + leg.Fvdot(qd, qdd_v) + Bd @ leg.G(q) + Bd @ leg.Fv(qd))
        gain = np.array([href.valve_J(a, lumps[k], q[k], tau[k], np.sign(i[k]), False) * lumps[k]["k_o"]
                         for k, a in enumerate(refs)])
        lhs, rhs = gain * i, M @ qddd_v + C @ qdd_v + H
        scale = np.linalg.norm(M @ qddd_v) + np.linalg.norm(H) + np.linalg.norm(gain * i)
        worst = max(worst, err(rhs, lhs, scale))
    record_property("figures", f"third-order form vs physical plant: worst relative error {worst:.1e}")
    assert worst <= 1e-11, worst  # qddd passes through M^-1 twice (the plant's and M qddd)


def test_smcgen_b_and_e_are_the_reference(arm):
    """actuators.third_order_be and input_gain (what the law is built from) at true values."""
    data = data_of(HYDRAULIC_ARM)
    refs = href.actuators(data)
    q, qd, tau, sg = (ca.SX.sym(n, 2) for n in ("q", "qd", "tau", "sg"))
    vals = actuators.true_nominal(arm.description)
    b, e = actuators.third_order_be(arm.description, vals, q, qd)
    g = actuators.input_gain(arm.description, vals, q, tau, sg)
    f = ca.Function("f", [q, qd, tau, sg], [b, e, g])
    rng = np.random.default_rng(SEED)
    for qv, qdv, p, i in random_states(data, rng, 300):
        tv = np.array([a.tau(qv[k], p[k]) for k, a in enumerate(refs)])
        bv, ev, gv = (o.full()[:, 0] for o in f(qv, qdv, tv, np.sign(i)))
        lumps = [a.lumped() for a in refs]
        for k, a in enumerate(refs):
            assert abs(bv[k] - href.B(a, lumps[k], qv[k], qdv[k])) <= REL * (abs(bv[k]) + lumps[k]["B_leak"])
            assert abs(ev[k] - href.E(a, lumps[k], qv[k])) <= REL * ev[k]
            expect = href.valve_J(a, lumps[k], qv[k], tv[k], np.sign(i[k]), True) * lumps[k]["k_o"]
            assert abs(gv[k] - expect) <= REL * expect


# --------------------------------------------------------------------------- the law


def random_inputs(law: href.HydraulicReferenceLaw, rng: np.random.Generator, count: int):
    """(y, ref) inside the limits; odd ones with |s| within 1.5 phi of the surface."""
    data, p = law.data, law.params
    lim = [j["limits"] for j in data["joints"]]
    lo, hi = (np.array([float(x["position"][k]) for x in lim]) for k in (0, 1))
    vmax = np.array([float(x["velocity"]) for x in lim])
    amax = np.array([float(x["acceleration"]) for x in lim])
    made = 0
    while made < count:
        q_d = rng.uniform(lo, hi) * 0.9
        r = np.concatenate([q_d, rng.uniform(-1, 1, 2) * vmax * 0.9, rng.uniform(-1, 1, 2) * amax * 0.9,
                            rng.uniform(-1, 1, 2) * amax * 10])
        if made % 2 == 0:
            q, qd, qdd = rng.uniform(lo, hi) * 0.9, rng.uniform(-1, 1, 2) * vmax * 0.9, rng.uniform(-1, 1, 2) * amax * 0.9
        else:
            s_target = rng.uniform(-1.5, 1.5, 2) * p["phi"]
            q = q_d + rng.normal(scale=0.01, size=2)
            qd = r[2:4] + rng.normal(scale=0.1, size=2)
            qdd = r[4:6] - p["lambda1"] * (qd - r[2:4]) - p["lambda2"] * (q - q_d) + s_target
            if np.any(q < 0.95 * lo) or np.any(q > 0.95 * hi) or np.any(abs(qdd) > 0.95 * amax):
                continue
        made += 1
        yield np.concatenate([q, qd, qdd]), r


LAW_ROBOTS = [*HYDRAULIC, *VARIANTS]


@pytest.mark.parametrize("name", LAW_ROBOTS)
def test_default_params_are_the_physics_times_scale(hyd, name):
    model = hyd.model(name)
    expect = href.default_params(hyd.path(name))
    got = model.default_params()
    assert sorted(got) == sorted(expect)
    for key in expect:
        np.testing.assert_allclose(got[key], expect[key], rtol=1e-15, atol=0, err_msg=key)


@pytest.mark.parametrize("name", LAW_ROBOTS)
def test_c_casadi_numpy_agree(hyd, name, record_property):
    path = hyd.path(name)
    model, ctl, law = hyd.model(name), hyd.controller(name), href.HydraulicReferenceLaw(path)
    rng = np.random.default_rng(SEED)
    worst = dict.fromkeys(("C-casadi u", "C-numpy u", "casadi-numpy u", "C-numpy s"), 0.0)
    floored = 0
    count = 1000 if name in HYDRAULIC else 400  # the variants share most of their code with B1
    for y, r in random_inputs(law, rng, count):
        u = np.array(ctl.step(y, r))
        u_raw, s, status = np.array(ctl.u_raw), np.array(ctl.s), int(ctl.status)
        cu, _ = model.law(y, r)
        nu, ns = law(y, r)
        for key, a, b in (("C-casadi u", u_raw, cu), ("C-numpy u", u_raw, nu), ("casadi-numpy u", cu, nu),
                          ("C-numpy s", s, ns)):
            worst[key] = max(worst[key], err(a, b))
        assert status & (smcgen.STATUS_BAD_INPUT | smcgen.STATUS_NUMERIC) == 0, (status, y, r)
        np.testing.assert_array_equal(u, np.clip(u_raw, -1.0, 1.0))
        floored += int(np.any(np.abs(u_raw) > 1.0))
    record_property("figures", f"{name}: worst relative errors " + ", ".join(f"{k} {v:.1e}" for k, v in worst.items())
                    + f"; {floored} of {count} commands saturate")
    assert all(v <= REL for v in worst.values()), worst


def test_run_time_hydraulic_params_act_as_the_reference_says(hyd):
    """The nominal hydraulic constants are run-time parameters of the generated C."""
    ctl = hyd.controller("hydraulic_arm")
    saved = ctl.params.as_dict()
    try:
        law = href.HydraulicReferenceLaw(hyd.path("hydraulic_arm"))
        new = {"k_o": law.params["k_o"] * 0.8, "B_leak": [3.0, 40.0], "E0": law.params["E0"] * 1.5,
               "P_s": [150e5, 160e5], "A_2": [9e-4, 4e-4]}
        for key, value in new.items():
            setattr(ctl.params, key, value)
        changed = href.HydraulicReferenceLaw(hyd.path("hydraulic_arm"), {**law.params, **new})
        rng = np.random.default_rng(SEED + 1)
        for y, r in random_inputs(changed, rng, 200):
            ctl.step(y, r)
            assert err(ctl.u_raw, changed(y, r)[0]) <= REL
    finally:
        for key, value in saved.items():
            setattr(ctl.params, key, value)


def test_header_and_manifest_say_volts(hyd):
    folder = hyd.controller("hydraulic_arm").folder
    header = (folder / "hydraulic_arm.h").read_text()
    assert "u[0] u[shoulder] [V]" in header and "u[1] u[elbow] [V]" in header
    manifest = json.loads((folder / naming.MANIFEST).read_text())
    assert [s["unit"] for s in manifest["signals"]["u"]] == ["V", "V"]
    fields = {f["name"]: f for f in manifest["params"]}
    assert {"k_o", "B_leak", "E0", "P_s", "A_2"} <= set(fields) and not {"J", "B", "E"} & set(fields)


# --------------------------------------------------------------------------- validation with the model


def test_supply_pressure_too_low_for_gravity(tmp_path):
    text = HYDRAULIC_ARM.read_text(encoding="utf-8").replace("supply_pressure: 175.0e+5", "supply_pressure: 2.0e+5")
    path = tmp_path / "weak.yaml"
    path.write_text(text, encoding="utf-8")
    smcgen.load_description(path)  # the file itself is well formed ...
    with pytest.raises(smcgen.DescriptionError) as info:  # ... but the arm cannot be held up
        smcgen.load(path)
    e = info.value
    assert e.key == "joints[0].actuator.supply_pressure" and "\n" not in str(e)
    assert "too low to hold the robot against gravity" in e.reason and "J_p A_2 P_s" in e.reason
    proc = subprocess.run([sys.executable, "-m", "smcgen.cli", "build", str(path), "--out", str(tmp_path / "out")],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "supply_pressure" in proc.stderr
    assert not (tmp_path / "out").exists()


def test_supply_pressure_error_names_the_joint_of_the_file_when_fixed_joints_merge(tmp_path):
    """A fixed joint listed before the shoulder: the merged robot's joint 0 is the file's joints[1]."""
    data = data_of(HYDRAULIC_ARM)
    data["joints"].insert(0, {"name": "mount", "type": "fixed", "xyz": [0.0, 0.0, 0.0]})
    for j in data["joints"][1:]:
        j["actuator"]["supply_pressure"] = 2.0e5
    path = tmp_path / "mounted.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    assert smcgen.load_description(path).joint_names == ("shoulder", "elbow")
    with pytest.raises(smcgen.DescriptionError) as info:
        smcgen.load(path)
    assert info.value.key == "joints[1].actuator.supply_pressure", info.value.key
    assert "too low to hold the robot against gravity" in info.value.reason


def test_actuator_keys_of_a_urdf_robot():
    """Messages about a URDF robot's actuator name its own joints entry, or default_actuator."""
    robot = smcgen.load_description(UR5_PNEUMATIC)
    assert robot.actuator_key("wrist_3_joint") == "joints.wrist_3_joint.actuator"
    assert robot.actuator_key("shoulder_pan_joint") == "default_actuator"


def test_supply_pressure_shortfall_is_located(tmp_path):
    """At 40 bar the shoulder cannot hold the arm: the message gives the worst configuration of the
    documented grid (41 points per joint over the joint box) and the pressure it needs."""
    text = HYDRAULIC_ARM.read_text(encoding="utf-8").replace("supply_pressure: 175.0e+5", "supply_pressure: 40.0e+5")
    path = tmp_path / "short.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(smcgen.DescriptionError) as info:
        smcgen.load(path)
    data = data_of(HYDRAULIC_ARM)
    leg = legref.Leg(legref.params_from_file(data))
    shoulder = href.Actuator.from_mapping(data["joints"][0]["actuator"])
    axis = np.linspace(-1.0, 1.0, 41)
    grid = [np.array([a, b]) for a in axis for b in axis]
    needs = [abs(leg.G(q)[0]) / (shoulder.Jp(q[0]) * shoulder.A2) for q in grid]
    worst = grid[int(np.argmax(needs))]
    assert info.value.key == "joints[0].actuator.supply_pressure"
    assert f"at q = [{worst[0]:.4g}, {worst[1]:.4g}] " in info.value.reason, info.value.reason
    assert f"needs {max(needs):.4g} Pa" in info.value.reason, info.value.reason


def test_supply_pressure_that_holds_the_arm_passes(tmp_path):
    # 60 bar holds the arm over the whole joint box [-1, 1]^2 (40 bar does not: at q = (-1, -0.55)
    # the shoulder needs 43 bar for its 103.5 N m).
    text = HYDRAULIC_ARM.read_text(encoding="utf-8").replace("supply_pressure: 175.0e+5", "supply_pressure: 60.0e+5")
    path = tmp_path / "ok.yaml"
    path.write_text(text, encoding="utf-8")
    assert smcgen.load(path).n == 2


def _mixed_file(tmp_path: Path) -> Path:
    """Pneumatic shoulder (the leg's hip actuator) and hydraulic elbow on the arm."""
    data = data_of(HYDRAULIC_ARM)
    leg = data_of(PNEUMATIC_LEG)
    data["name"] = "mixed_arm"
    data["joints"][0]["actuator"] = {**leg["joints"][0]["actuator"], "J": 400000.0}
    data["controller"]["nominal"]["scale"] = {"J": 1.2, "B": 0.9, "k_o": 1.3, "E": [1.1, 1.3]}
    path = tmp_path / "mixed_arm.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def test_pneumatic_and_hydraulic_joints_mix(tmp_path):
    path = _mixed_file(tmp_path)
    model = smcgen.load(path)
    fields = {f.name: f for f in model.control_law.layout.fields}
    assert fields["J"].size == 1 and fields["k_o"].size == 1 and "(joints elbow)" in fields["k_o"].doc
    assert fields["J"].default == (400000.0 * 1.2,) and fields["E"].default == (17.0 * 1.1,)
    ref_e0 = href.Actuator.from_mapping(data_of(path)["joints"][1]["actuator"]).lumped()["E0"]
    assert fields["E0"].default == pytest.approx((ref_e0 * 1.3,), rel=1e-15)
    ctl = smcgen.load_controller(smcgen.build(path, out=tmp_path / "out"))
    units = [s["unit"] for s in ctl.manifest["signals"]["u"]]
    assert units == ["A", "V"]
    rng = np.random.default_rng(SEED)
    for _ in range(200):
        y = np.concatenate([rng.uniform(-0.9, 0.9, 2), rng.uniform(-2, 2, 2), rng.uniform(-50, 50, 2)])
        r = np.concatenate([rng.uniform(-0.9, 0.9, 2), rng.uniform(-2, 2, 6)])
        ctl.step(y, r)
        assert err(ctl.u_raw, model.law(y, r)[0]) <= REL
    # Its plant integrates tau (pneumatic) and P (hydraulic) side by side.
    plant, p0 = model.plant, model.plant.defaults
    assert [name for name, _ in plant.state][4:] == ["tau[shoulder]", "P[elbow]"]
    x0 = plant.rest(np.array([0.2, 0.1]), p0).full()[:, 0]
    np.testing.assert_allclose(plant.signals(x0, np.zeros(2), p0)[3].full()[:, 0], model.G(np.array([0.2, 0.1])),
                               rtol=1e-13)
    assert np.all(np.isfinite(plant.rhs(x0, np.array([0.01, 0.1]), p0).full()))
    # ... and so does its generated C plant, in the batch simulator (the reference integrator agrees).
    from smcgen.sim import simulate_batch

    assert ctl.manifest["plant"]["actuator"] == "pneumatic and hydraulic"
    hold = lambda t: (np.array([0.1, 0.15]), 0.0, 0.0, 0.0)  # noqa: E731
    traj, res = simulate(model, ctl, hold, 0.2), simulate_batch(ctl, hold, 0.2)
    assert np.max(np.abs(traj.q[-1])) > 1e-3 and np.max(np.abs(res.q[0] - traj.q)) <= 1e-6


# --------------------------------------------------------------------------- case study B


def _figures(traj, T: float) -> dict[str, np.ndarray]:
    k1 = int(round(1.0 / traj.sample_time))
    last = traj.window(T - 0.5, T)
    return {
        "err1": np.abs(traj.q[k1] - Q_D) / Q_D,
        "errT": np.abs(traj.q[-1] - Q_D) / Q_D,
        "max_i": np.max(np.abs(traj.u), axis=0),
        "max_i_raw": np.max(np.abs(traj.u_raw), axis=0),
        "std_last": np.std(traj.u[last], axis=0),
        "mean_du_last": np.mean(np.abs(np.diff(traj.u[last], axis=0)), axis=0),
    }


def _fmt(name: str, f: dict[str, np.ndarray], T: float) -> str:
    v = lambda a, s="{:.3g}": "[" + ", ".join(s.format(x) for x in a) + "]"  # noqa: E731
    return (f"{name}: error at 1.0 s {v(100 * f['err1'])} % of the setpoint, at {T:g} s {v(100 * f['errT'], '{:.2g}')} %; "
            f"max|i| {v(f['max_i'])} V (unsaturated {v(f['max_i_raw'])}); std i over the last 0.5 s "
            f"{v(f['std_last'], '{:.2g}')} V; mean|di| {v(f['mean_du_last'], '{:.2g}')} V")


@pytest.mark.slow
def test_case_study_b1(builds, record_property):
    """B1: within 1 % of the setpoint at 1.0 s, |i| in the valve range at every sample, no chatter."""
    robot, ctl = builds.model("hydraulic_arm"), builds.controller("hydraulic_arm")
    T = 2.0
    traj = simulate(robot, ctl, lambda t: (Q_D, 0.0, 0.0, 0.0), T)
    f = _figures(traj, T)
    record_property("figures", _fmt("B1", f, T))
    assert np.all(f["err1"] <= 0.01), f["err1"]
    assert np.all(np.abs(traj.u_raw) <= 1.0), "the law asked for more than the valve range"
    assert not np.any(traj.status & smcgen.STATUS_SATURATED)
    assert np.all(f["std_last"] <= 1e-4), f["std_last"]
    assert np.all(f["errT"] < f["err1"])  # still converging, not drifting


@pytest.mark.slow
def test_case_study_b2_runs(builds, record_property):
    """B2 (the chapter's reduced controller): runs; its figures are reported in docs/hydraulic.md."""
    robot, ctl = builds.model("hydraulic_arm_b2"), builds.controller("hydraulic_arm_b2")
    T = 3.0
    traj = simulate(robot, ctl, lambda t: (Q_D, 0.0, 0.0, 0.0), T)
    f = _figures(traj, T)
    record_property("figures", _fmt("B2", f, T))
    assert np.all(np.isfinite(traj.q)) and np.all(np.abs(traj.u) <= 1.0)
    assert np.all(f["errT"] < 1.0)  # it moves toward the setpoint (no figure is promised)


def test_c_plant_batch_agrees_with_the_reference_integrator(builds, record_property):
    """The generated C plant (hydraulic_arm_plant.c, state (q, qd, P)) under smcgen.sim.batch's RK4
    follows the reference integrator's B1 run, and its plant parameters act as the physics says."""
    from smcgen.sim import simulate_batch
    from smcgen.sim.batch import DEFAULT_SUBSTEPS

    robot, ctl = builds.model("hydraulic_arm"), builds.controller("hydraulic_arm")
    plant = ctl.manifest["plant"]
    assert plant["actuator"] == "hydraulic" and [s["unit"] for s in plant["state"]][4:] == ["Pa", "Pa"]
    ref = lambda t: (Q_D, 0.0 * Q_D, 0.0 * Q_D, 0.0 * Q_D)  # noqa: E731
    traj = simulate(robot, ctl, ref, 2.0)
    res = simulate_batch(ctl, ref, 2.0, substeps=DEFAULT_SUBSTEPS, record=("q", "u"))
    dq, du = np.max(np.abs(res.q[0] - traj.q)), np.max(np.abs(res.u[0] - traj.u))
    record_property("figures", f"B1 batch (RK4, {DEFAULT_SUBSTEPS} substeps) vs simulate: max|dq| {dq:.2g} rad, "
                    f"max|du| {du:.2g} V")
    assert dq <= 1e-6 and du <= 1e-6
    # A stiffer oil in the C plant equals a stiffer oil in the reference integrator's robot file.
    data = data_of(HYDRAULIC_ARM)
    for j in data["joints"]:
        j["actuator"]["bulk_modulus"] *= 1.25
    stiff = smcgen.pipeline.LoadedRobot(smcgen.description.parse(data))
    traj2 = simulate(stiff, ctl, ref, 0.5)
    res2 = simulate_batch(ctl, ref, 0.5, substeps=DEFAULT_SUBSTEPS, plant_scale={"bulk_modulus": 1.25})
    assert np.max(np.abs(res2.q[0] - traj2.q)) <= 1e-6
    assert np.max(np.abs(res2.q[0] - res.q[0, :501])) > 1e-4  # the change is visible
