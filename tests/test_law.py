"""The control law three ways: compiled C step, smcgen's CasADi law, the independent NumPy law.

At 1,000 seeded random states per robot (half of them near the sliding surface, so that the
linear part of sat(s/φ) is exercised as well as its saturated part), for both examples and for the
reduced nominal options (build-time variants, see conftest.VARIANTS): u_raw and s agree norm-wise,
‖a - b‖ <= 1e-12 (‖b‖ + 1e-9). Also: the default parameters are the file's values times the
nominal scale factors; parameters written at run time (ctl.params) act as the NumPy law says;
the command is clip(u_raw, u_min, u_max) and status bit 1 is set iff a joint was clipped.
"""

from __future__ import annotations

import numpy as np
import pytest

import smcgen
from conftest import VARIANTS
from reference import leg as ref
from robots import LEGS

SEED = 11
N_STATES = 1000
REL = 1e-12
FLOOR = 1e-9


@pytest.fixture(scope="module", params=[*LEGS, *VARIANTS])
def robot(request, builds):
    """(name, smcgen model, compiled controller, NumPy reference law) of one build."""
    name = request.param
    return name, builds.model(name), builds.controller(name), ref.ReferenceLaw(builds.path(name))


def err(a, b) -> float:
    """‖a - b‖ / (‖b‖ + FLOOR); the check is err <= REL."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.linalg.norm(a - b) / (np.linalg.norm(b) + FLOOR))


def random_inputs(law: ref.ReferenceLaw, seed: int, count: int = N_STATES):
    """(y, ref) pairs inside the joint limits; odd ones with |s| within 1.5 φ of the surface."""
    data, p = law.data, law.params
    lim = [j["limits"] for j in data["joints"]]
    lo, hi = (np.array([float(x["position"][k]) for x in lim]) for k in (0, 1))
    vmax = np.array([float(x["velocity"]) for x in lim])
    amax = np.array([float(x["acceleration"]) for x in lim])
    rd3 = law.kind == "pneumatic"
    rng = np.random.default_rng(seed)
    made = 0
    while made < count:
        q_d = rng.uniform(lo, hi) * 0.9
        r = np.concatenate([q_d, rng.uniform(-1, 1, 2) * vmax * 0.9, rng.uniform(-1, 1, 2) * amax * 0.9,
                            rng.uniform(-1, 1, 2) * amax * 10])
        if made % 2 == 0:  # anywhere in the limits
            q, qd, qdd = rng.uniform(lo, hi) * 0.9, rng.uniform(-1, 1, 2) * vmax * 0.9, rng.uniform(-1, 1, 2) * amax * 0.9
        else:  # near s = 0: pick e (and ė), then the last derivative so that s = s_target
            s_target = rng.uniform(-1.5, 1.5, 2) * p["phi"]
            q = q_d + rng.normal(scale=0.01, size=2)
            if rd3:
                qd = r[2:4] + rng.normal(scale=0.1, size=2)
                qdd = r[4:6] - p["lambda1"] * (qd - r[2:4]) - p["lambda2"] * (q - q_d) + s_target
            else:
                qd = r[2:4] - p["lambda"] * (q - q_d) + s_target
                qdd = np.zeros(2)
            if np.any(q < 0.95 * lo) or np.any(q > 0.95 * hi) or np.any(abs(qd) > 0.95 * vmax) or np.any(abs(qdd) > 0.95 * amax):
                continue
        made += 1
        yield (np.concatenate([q, qd, qdd]) if rd3 else np.concatenate([q, qd])), r


def c_step(ctl, y, r):
    """One C step; returns (u, u_raw, s, status) copied out of the controller."""
    u = np.array(ctl.step(y, r))
    return u, np.array(ctl.u_raw), np.array(ctl.s), int(ctl.status)


def three_way(model, ctl, law, seed: int, params=None, count: int = N_STATES) -> dict[str, float]:
    """Worst err of each pair over `count` states; also checks saturation and status on the way."""
    worst = dict.fromkeys(("C-casadi u", "C-casadi s", "C-numpy u", "C-numpy s", "casadi-numpy u", "casadi-numpy s"), 0.0)
    inside = 0
    for y, r in random_inputs(law, seed, count):
        u, u_raw, s, status = c_step(ctl, y, r)
        cu, cs = model.law(y, r, params)
        nu, ns = law(y, r)
        for key, a, b in (("C-casadi", u_raw, cu), ("C-numpy", u_raw, nu), ("casadi-numpy", cu, nu)):
            worst[key + " u"] = max(worst[key + " u"], err(a, b))
        for key, a, b in (("C-casadi", s, cs), ("C-numpy", s, ns), ("casadi-numpy", cs, ns)):
            worst[key + " s"] = max(worst[key + " s"], err(a, b))
        assert status & smcgen.STATUS_BAD_INPUT == 0 and status & smcgen.STATUS_NUMERIC == 0, (status, y, r)
        expect = np.clip(u_raw, law.params["u_min"], law.params["u_max"])
        assert np.array_equal(u, expect), (u, expect)
        assert bool(status & smcgen.STATUS_SATURATED) == bool(np.any(expect != u_raw)), (status, u_raw)
        inside += np.all(np.abs(ns) < law.params["phi"])
    assert inside >= count // 10, f"only {inside} states inside the boundary layer"
    return worst


def test_default_params_are_file_values_times_scale(robot):
    name, model, ctl, law = robot
    expect = ref.default_params(law.data)
    got = model.default_params()
    assert sorted(got) == sorted(expect)
    for key in expect:
        np.testing.assert_allclose(got[key], expect[key], rtol=1e-15, atol=0, err_msg=key)
        np.testing.assert_array_equal(getattr(ctl.params, key), got[key], err_msg=key)
    rd = 3 if law.kind == "pneumatic" else 2
    assert (ctl.n, ctl.ny, ctl.nref) == (2, rd * 2, 8)
    assert ctl.sample_time == law.data["controller"]["sample_time"]


def test_c_casadi_numpy_agree(robot, record_property):
    name, model, ctl, law = robot
    worst = three_way(model, ctl, law, SEED)
    record_property("figures", f"{name}: worst relative errors " + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))
    bad = {k: v for k, v in worst.items() if not v <= REL}
    assert not bad, f"{name}: relative error above {REL}: {bad}"


@pytest.fixture
def restore_params(robot):
    """Put the controller's parameters back after a test writes them (the build is shared)."""
    ctl = robot[2]
    saved = ctl.params.as_dict()
    yield
    for key, value in saved.items():
        setattr(ctl.params, key, value)


def test_switching_gain_written_at_run_time(robot, restore_params):
    name, model, ctl, law = robot
    K = law.params["K"] * np.array([3.0, 0.25])
    ctl.params.K = K
    assert np.array_equal(ctl.params.K, K)
    changed = ref.ReferenceLaw(law.data, {**law.params, "K": K})
    for y, r in random_inputs(law, SEED + 1, 200):
        _, u_raw, s, _ = c_step(ctl, y, r)
        u_new, s_new = changed(y, r)
        u_old, _ = law(y, r)
        assert err(u_raw, u_new) <= REL and err(s, s_new) <= REL
        assert err(model.law(y, r, {"K": K})[0], u_new) <= REL
        assert np.all(u_new != u_old)  # the change is visible: K acts on every joint


def test_every_parameter_written_at_run_time(robot, restore_params):
    """All fields perturbed at once (inertia and centre of mass included) act as the NumPy law says."""
    name, model, ctl, law = robot
    rng = np.random.default_rng(SEED + 2)
    params = {k: v * rng.uniform(0.7, 1.3, v.shape) for k, v in law.params.items()}
    params["u_min"], params["u_max"] = law.params["u_min"] * 0.5, law.params["u_max"] * 0.8
    com = params["com"].reshape(2, 3)
    com[:, 0] = 0.0  # the closed form is planar with centres on -z: keep x at 0, move y and z
    com[:, 1] = rng.uniform(-0.05, 0.05, 2)
    params["gravity"] = np.array([rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-11, -8)])
    params["coulomb"] = rng.uniform(0.05, 0.3, 2)  # the examples have none: switch it on
    params["armature"] = rng.uniform(0.001, 0.02, 2)
    for key, value in params.items():
        setattr(ctl.params, key, value)
    changed = ref.ReferenceLaw(law.data, params)
    worst = three_way(model, ctl, changed, SEED + 3, params=params, count=300)
    bad = {k: v for k, v in worst.items() if not v <= REL}
    assert not bad, f"{name}: relative error above {REL} with perturbed params: {bad}"


def test_reset_keeps_params_and_init_restores(robot, restore_params):
    name, model, ctl, law = robot
    ctl.params.F = law.params["F"] * 2
    ctl.reset()
    assert np.array_equal(ctl.params.F, law.params["F"] * 2)
    ctl.init()
    assert np.array_equal(ctl.params.F, law.params["F"])
