"""Mixed actuator kinds in one robot (docs/mixed.md): third-order (pneumatic) and second-order
(direct torque) joints, each joint's surface of its own order.

The oracle is independent of smcgen: a 3-joint spatial chain written as URDF text for Pinocchio,
the plant integrated here (RK4), and the mixed law written here with matrices (Pinocchio's M, C,
RNEA derivatives) instead of smcgen's directional derivatives of the recursive model. Joint 2
is torque driven between two pneumatic joints, so the two groups interleave in q.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

import smcgen

pin = pytest.importorskip("pinocchio")

# Pneumatic (J, B, E) per third-order joint; the torque joint in the middle.
ACT = {"j1": (4000.0, 10.0, 17.0), "j3": (3000.0, 12.0, 9.0)}
P, T = (0, 2), (1,)
VISCOUS = (0.05, 0.03, 0.02)
LAM1, LAM2, LAM = (40.0, 30.0), (400.0, 300.0), (20.0,)
F, K, PHI = np.array([10.0, 4.0, 3.0]), np.array([5.0, 1.0, 2.0]), np.array([1.0, 0.5, 1.0])
SCALE_J = 1.3  # J-hat = 1.3 J: the nominal model's error, on the pneumatic joints only
# Case study A2's observer (examples/pneumatic_leg_observer.yaml): a triple pole at -100 1/s.
OBSERVER = {"Gamma1": 300, "Gamma2": 30000, "Gamma3": 1000000, "lambda1": 0.001, "lambda2": 0.05, "lambda3": 2,
            "beta02": 0, "switching": "sat", "phi": 1.0e-4, "method": "euler"}

URDF = """<?xml version="1.0"?>
<robot name="chain3">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.02 0 -0.15"/><mass value="1.5"/>
    <inertia ixx="0.012" ixy="0.001" ixz="0" iyy="0.011" iyz="0" izz="0.004"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0 0.01 -0.12"/><mass value="1.0"/>
    <inertia ixx="0.006" ixy="0" ixz="0.0005" iyy="0.005" iyz="0" izz="0.002"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0 0 -0.08"/><mass value="0.6"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0.0002" izz="0.0005"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="50" velocity="5"/><dynamics damping="0.05"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 -0.3"/>
    <axis xyz="1 0 0"/><limit lower="-2" upper="2" effort="15" velocity="5"/><dynamics damping="0.03"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0 0 -0.25" rpy="0 0 0.3"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="5"/><dynamics damping="0.02"/></joint>
</robot>
"""


def robot_file(urdf: Path, **controller) -> dict:
    act = {name: {"actuator": {"type": "pneumatic", "J": j, "B": b, "E": e, "current": {"min": -0.02, "max": 0.02}}}
           for name, (j, b, e) in ACT.items()}
    act["j2"] = {"actuator": {"type": "torque", "torque": {"min": -15, "max": 15}}}
    return {
        "version": 1, "name": "chain3", "urdf": str(urdf),
        "default_limits": {"acceleration": 100.0},
        "joints": act,
        "controller": {
            "lambda1": list(LAM1), "lambda2": list(LAM2), "lambda": list(LAM),
            "F": F.tolist(), "K": K.tolist(), "phi": PHI.tolist(), "switching": "sat",
            "sample_time": 0.001, "measured": ["q", "qd", "qdd"],
            "nominal": {"scale": {"J": SCALE_J}}, **controller,
        },
    }


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("mixed")
    urdf = root / "chain3.urdf"
    urdf.write_text(URDF)
    out = {"urdf": urdf}
    variants = {
        "sat": {}, "sign": {"switching": "sign"}, "implicit": {"switching": "implicit"},
        "super_twisting": {"switching": "super_twisting", "k1": [20.0, 5.0, 10.0], "k2": [400.0, 50.0, 100.0]},
    }
    for name, extra in variants.items():
        data = robot_file(urdf, **extra)
        for key in ("phi", "K") if name == "super_twisting" else ("phi",) if name != "sat" else ():
            data["controller"].pop(key)
        path = root / f"chain3_{name}.yaml"
        path.write_text(yaml.safe_dump(data, sort_keys=False))
        out[name] = path
    # The observer's f4-hat takes the nominal J: exact here, or A2's gains leave j3 10 % off (as they
    # do with j2 pneumatic too: the observer's robustness is not what this file tests).
    observed = robot_file(urdf, measured=["q"], observer=OBSERVER, nominal={"scale": {"J": 1.0}})
    out["observer"] = root / "chain3_observer.yaml"
    out["observer"].write_text(yaml.safe_dump(observed, sort_keys=False))
    tune = robot_file(urdf)
    tune["scenario"] = {"duration": 1.0, "reference": {"type": "sine", "amplitude": 0.1, "omega": 3.0}}
    tune["requirements"] = {"after": 0.1, "max_error": 0.05, "max_saturated_share": 1.0}
    tune["uncertainty"] = {"mass": 0.1, "J": 0.1}
    out["tune"] = root / "chain3_tune.yaml"
    out["tune"].write_text(yaml.safe_dump(tune, sort_keys=False))
    return out


@pytest.fixture(scope="module")
def pmodel(files):
    model = pin.buildModelFromUrdf(str(files["urdf"]))
    return model, model.createData()


@pytest.fixture(scope="module")
def robot(files):
    return smcgen.load(files["sat"])


@pytest.fixture(scope="module")
def folder(files, tmp_path_factory) -> Path:
    return smcgen.build(files["sat"], out=tmp_path_factory.mktemp("mixed_build") / "chain3")


# --------------------------------------------------------------------------- the independent loop


def independent_law(pm, y: np.ndarray, ref: np.ndarray, switching: str = "sat",
                    gains: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """u (3,), s (3,) of the mixed law (docs/mixed.md), from Pinocchio's matrices.

    Third-order rows: J-hat u = [M c + C d + M-dot qdd + C-dot qd + G-dot + Fv-dot + B (tau + Fv) + E qd]_P
    + u_fb,P; torque rows: u = [M z + C qd + G + Fv]_T + u_fb,T. sat, sign: u_fb = -F s - K sat(s/phi);
    implicit, super_twisting: u_fb = -F s + the loop mass times an acceleration a added to z_T and
    c_P (implicit: a = (s~ - s)/T_s with s~ of each loop's problem solved exactly here, F s inside
    it; super-twisting: a = nu, explicit, with w from `gains`).
    """
    model, data = pm
    n = 3
    q, qd, qdd = y[:n], y[n:2 * n], y[2 * n:]
    r0, r1, r2, r3 = ref.reshape(4, n)
    e, ed, edd = q - r0, qd - r1, qdd - r2
    fv = np.array(VISCOUS)
    s, d, c, z = np.zeros(n), qdd.copy(), np.zeros(n), np.zeros(n)
    for i, k in enumerate(P):
        s[k] = edd[k] + LAM1[i] * ed[k] + LAM2[i] * e[k]
        d[k] = r2[k] - LAM1[i] * ed[k] - LAM2[i] * e[k]
        c[k] = r3[k] - LAM1[i] * edd[k] - LAM2[i] * ed[k]
    for i, k in enumerate(T):
        s[k] = ed[k] + LAM[i] * e[k]
        c[k] = r3[k] - LAM[i] * edd[k]
        z[k] = r2[k] - LAM[i] * ed[k]
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    C = pin.computeCoriolisMatrix(model, data, q, qd).copy()
    p, t = list(P), list(T)
    accel = np.zeros(n)
    if switching == "implicit":
        schur = M[np.ix_(t, t)] - M[np.ix_(t, p)] @ np.linalg.solve(M[np.ix_(p, p)], M[np.ix_(p, t)])
        for idx, mass in ((p, M[np.ix_(p, p)]), (t, schur)):
            nxt = implicit_exact(mass, s[idx], F[idx], K[idx], 0.001)
            accel[idx] = (nxt - s[idx]) / 0.001
    elif switching == "super_twisting":
        accel = -gains["k1"] * np.sqrt(np.abs(s)) * np.sign(s) + gains["w"]
    c[p] += accel[p]
    z[t] += accel[t]
    # d tau / dq at (q, qd, qdd): (d tau/dq) qd = M-dot qdd + C-dot qd - C qdd + G-dot (equations.md §2.4).
    pin.computeRNEADerivatives(model, data, q, qd, qdd)
    dtau_dq = data.dtau_dq.copy()
    tau = pin.rnea(model, data, q, qd, qdd)
    z[p] = qdd[p] - np.linalg.solve(M[np.ix_(p, p)], M[np.ix_(p, t)] @ (z[t] - qdd[t]))
    torque = pin.rnea(model, data, q, qd, z) + fv * qd
    rate = M @ c + C @ d + dtau_dq @ qd + C @ qdd + fv * qdd
    fb = {"sat": F * s + K * np.clip(s / PHI, -1, 1), "sign": F * s + K * np.sign(s), "implicit": np.zeros(n),
          "super_twisting": F * s}[switching]
    u = np.zeros(n)
    for k in P:
        j, b, e_ = ACT[f"j{k + 1}"]
        u[k] = (rate[k] + b * (tau[k] + fv[k] * qd[k]) + e_ * qd[k] - fb[k]) / (SCALE_J * j)
    u[t] = torque[t] - fb[t]
    return u, s


def implicit_exact(mass: np.ndarray, s: np.ndarray, f: np.ndarray, k: np.ndarray, ts: float) -> np.ndarray:
    """s~ minimising 1/2 x' W x - x' mass s + ts sum k |x|, W = mass + ts diag(f) (equations.md §6.1),
    by trying every sign pattern of x (3^m for m entries): the optimality conditions are linear on
    each, and exactly one pattern satisfies them (the problem is strictly convex)."""
    import itertools

    m = s.size
    W, b = mass + ts * np.diag(f), mass @ s
    for sigma in itertools.product((-1, 0, 1), repeat=m):
        sg = np.array(sigma, dtype=float)
        on = sg != 0
        x = np.zeros(m)
        if on.any():
            x[on] = np.linalg.solve(W[np.ix_(on, on)], b[on] - ts * k[on] * sg[on])
        r = b - W @ x
        if np.all(np.sign(x[on]) == sg[on]) and np.all(np.abs(r[~on]) <= ts * k[~on] * (1 + 1e-12)):
            return x
    raise AssertionError("no sign pattern satisfies the optimality conditions")


def independent_plant_rate(pm, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """x = (q, qd, tau_P) (8,): Pinocchio's forward dynamics and the pneumatic torque equations."""
    model, data = pm
    q, qd, taup = x[:3], x[3:6], x[6:]
    tau = np.zeros(3)
    tau[list(P)] = taup
    tau[list(T)] = u[list(T)]
    qdd = pin.aba(model, data, q, qd, tau - np.array(VISCOUS) * qd)
    rates = [ACT[f"j{k + 1}"][0] * u[k] - ACT[f"j{k + 1}"][1] * taup[i] - ACT[f"j{k + 1}"][2] * qd[k]
             for i, k in enumerate(P)]
    return np.concatenate([qd, qdd, rates])


def reference(t: float) -> np.ndarray:
    """(q_d, qd_d, qdd_d, qddd_d) (12,): a different sine per joint."""
    a, w = np.array([0.2, 0.3, 0.25]), np.array([np.pi, 2.0, 2.5])
    return np.concatenate([a * np.sin(w * t), a * w * np.cos(w * t), -a * w**2 * np.sin(w * t),
                           -a * w**3 * np.cos(w * t)])


def independent_loop(pm, law, duration: float, ts: float = 0.001, substeps: int = 20):
    """q (N, 3), u (N, 3) of the sampled loop: the plant at rest at q = 0 (pneumatic torques balancing
    gravity), y_k under the held command, u_k clipped to the ranges and held (RK4 sub-steps)."""
    model, data = pm
    g0 = pin.computeGeneralizedGravity(model, data, np.zeros(3))
    x = np.concatenate([np.zeros(6), g0[list(P)]])
    lo, hi = np.array([-0.02, -15, -0.02]), np.array([0.02, 15, 0.02])
    held = np.zeros(3)
    qs, us = [], []
    h = ts / substeps
    for k in range(int(round(duration / ts)) + 1):
        qdd = independent_plant_rate(pm, x, held)[3:6]
        y = np.concatenate([x[:6], qdd])
        u = np.clip(law(y, reference(k * ts)), lo, hi)
        qs.append(x[:3].copy())
        us.append(u)
        for _ in range(substeps):
            k1 = independent_plant_rate(pm, x, u)
            k2 = independent_plant_rate(pm, x + 0.5 * h * k1, u)
            k3 = independent_plant_rate(pm, x + 0.5 * h * k2, u)
            k4 = independent_plant_rate(pm, x + h * k3, u)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        held = u
    return np.array(qs), np.array(us)


# --------------------------------------------------------------------------- tests


def test_orders_and_layout(robot):
    law = robot.control_law
    assert law.orders == (3, 2, 3)
    assert law.ny == 9 and law.nref == 12
    sizes = {f.name: f.size for f in law.layout.fields}
    assert sizes["lambda1"] == sizes["lambda2"] == 2 and sizes["lambda"] == 1
    # The plant holds an actuator state only for the pneumatic joints.
    assert robot.plant.nx == 8
    assert [name for name, _ in robot.plant.state[6:]] == ["tau[j1]", "tau[j3]"]


@pytest.mark.parametrize("switching", ["sat", "sign"])
def test_symbolic_law_matches_independent_law(files, pmodel, switching):
    """The CasADi law against the matrix law written here, at seeded random states."""
    robot = smcgen.load(files[switching])
    rng = np.random.default_rng(21)
    for _ in range(20):
        y = np.concatenate([rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 3), rng.uniform(-30, 30, 3)])
        ref = rng.uniform(-1, 1, 12) * np.repeat([1.0, 3.0, 30.0, 300.0], 3)
        u, s = robot.law(y, ref)
        u_ref, s_ref = independent_law(pmodel, y, ref, switching)
        np.testing.assert_allclose(s, s_ref, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(u, u_ref, rtol=1e-10, atol=1e-12 * np.max(np.abs(u_ref)))


def test_compiled_law_matches_symbolic(robot, folder):
    """The C through the binding against the CasADi law, unsaturated, at seeded random states."""
    ctl = smcgen.load_controller(folder)
    rng = np.random.default_rng(7)
    for _ in range(50):
        y = np.concatenate([rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 3), rng.uniform(-30, 30, 3)])
        ref = rng.uniform(-1, 1, 12) * np.repeat([1.0, 3.0, 30.0, 300.0], 3)
        ctl.reset()
        ctl.step(y, ref)
        u, s = robot.law(y, ref)
        np.testing.assert_allclose(ctl.u_raw, u, rtol=1e-11, atol=1e-13 * np.max(np.abs(u)))
        np.testing.assert_allclose(ctl.s, s, rtol=1e-11, atol=1e-13)


def test_closed_loop_matches_independent_loop(robot, folder, pmodel):
    """smcgen's simulator with the compiled controller against the loop written here (Pinocchio
    plant, matrix law): the same trajectory, and both track (the pneumatic joints third order)."""
    from smcgen.sim import simulate

    ctl = smcgen.load_controller(folder)
    duration = 1.5
    traj = simulate(robot, ctl, lambda t: reference(t).reshape(4, 3), duration)
    q_ind, u_ind = independent_loop(pmodel, lambda y, ref: independent_law(pmodel, y, ref)[0], duration)
    assert traj.q.shape == q_ind.shape
    np.testing.assert_allclose(traj.q, q_ind, atol=1e-7)
    np.testing.assert_allclose(traj.u / [0.02, 15, 0.02], u_ind / [0.02, 15, 0.02], atol=1e-5)
    q_d = np.array([reference(t)[:3] for t in traj.t])
    late = traj.t >= 1.0
    err = np.max(np.abs(q_ind[late] - q_d[late]), axis=0)
    assert np.all(err < 0.01 * np.array([0.2, 0.3, 0.25])), err  # within 1 % of each amplitude


def _random_state(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    y = np.concatenate([rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 3), rng.uniform(-30, 30, 3)])
    return y, rng.uniform(-1, 1, 12) * np.repeat([1.0, 3.0, 30.0, 300.0], 3)


@pytest.mark.parametrize("switching", ["implicit", "super_twisting"])
def test_chattering_free_laws_per_loop(files, pmodel, switching, tmp_path):
    """equations.md §6 on a mixed robot: the switching acceleration enters each loop through its own
    mass (M_PP, the Schur complement of the torque rows). The CasADi law against the law written
    here (the implicit problems solved exactly, by sign patterns), and the C against the CasADi law."""
    robot = smcgen.load(files[switching])
    ctl = smcgen.load_controller(smcgen.build(files[switching], out=tmp_path / "c"))
    params = robot.default_params()
    rng = np.random.default_rng(5)
    for _ in range(12):
        y, ref = _random_state(rng)
        y[6:] /= 10  # near the surfaces, where the implicit law's sets matter (|s| ~ T_s K / m)
        ref[6:9] = y[6:] + rng.normal(0, 0.05, 3)
        ref[:6] = y[:6] + rng.normal(0, 1e-3, 6)
        w = rng.normal(0, 0.5, 3)
        gains = {"k1": params.get("k1"), "k2": params.get("k2"), "w": w}
        if switching == "super_twisting":
            # (u_raw, s, w_next, pivot_ok): M-hat_PP's pivots checked last (control/pivots.py)
            u, s, w_next = robot.control_law.function(y, ref, w, *[params[f.name] for f in robot.control_law.layout.fields])[:3]
            u, s = np.asarray(u).ravel(), np.asarray(s).ravel()
            np.testing.assert_allclose(np.asarray(w_next).ravel(), w - 0.001 * params["k2"] * np.sign(s), rtol=1e-14)
        else:
            u, s = robot.law(y, ref)
        u_ref, s_ref = independent_law(pmodel, y, ref, switching, gains)
        np.testing.assert_allclose(s, s_ref, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(u, u_ref, rtol=1e-9, atol=1e-11 * np.max(np.abs(u_ref)))
        if switching == "implicit":
            ctl.reset()
            ctl.step(y, ref)
            np.testing.assert_allclose(ctl.u_raw, u, rtol=1e-11, atol=1e-13 * np.max(np.abs(u)))
    if switching == "super_twisting":  # the C carries w: two steps from reset against the CasADi law
        y, ref = _random_state(rng)
        ctl.reset()
        # Limits out of reach: the C freezes w while a command is clipped (anti-windup, §6.2).
        ctl.params.u_min, ctl.params.u_max = [-1e9] * 3, [1e9] * 3
        w = np.zeros(3)
        for _ in range(2):
            ctl.step(y, ref)
            u, _, w = (np.asarray(v).ravel() for v in robot.control_law.function(
                y, ref, w, *[params[f.name] for f in robot.control_law.layout.fields])[:3])
            np.testing.assert_allclose(ctl.u_raw, u, rtol=1e-11, atol=1e-13 * np.max(np.abs(u)))


def _invoke(*args: str):
    from click.testing import CliRunner

    from smcgen.cli import main

    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def test_check_takes_each_loop_with_its_mass(files, pmodel):
    """smcgen check on a mixed file: the §3.3 radius at its worst q against the two loops' masses
    computed here (M_PP; ((M^-1)_TT)^-1), SPR on the torque joint only, and the K bound: the
    torque row's model error is zero (the nominal model is exact but for the pneumatic J)."""
    import json

    res = _invoke("check", str(files["sat"]), "--samples", "40", "--json")
    assert res.exit_code == 0, res.output
    checks = {c["name"]: c for c in json.loads(res.stdout)["checks"]}
    loop = checks["sampled surface loop (§3.3)"]
    assert loop["status"] == "pass"
    model, data = pmodel
    M = pin.crba(model, data, np.array(loop["values"]["at_q"]))
    M = np.triu(M) + np.triu(M, 1).T
    p, t = list(P), list(T)
    inv = np.zeros((3, 3))
    inv[np.ix_(p, p)] = np.linalg.inv(M[np.ix_(p, p)])
    inv[np.ix_(t, t)] = np.linalg.inv(M)[np.ix_(t, t)]
    phi = np.array([1 / SCALE_J, 1.0, 1 / SCALE_J])
    rho = np.max(np.abs(np.linalg.eigvals(0.001 * inv @ np.diag(phi * (F + K / PHI)))))
    assert loop["values"]["max_radius"] == pytest.approx(rho, rel=1e-10)
    spr = checks["SPR (p + lambda)/(m p^2 + f p + k)"]
    assert spr["status"] == "pass" and "torque joints j2" in spr["summary"] and len(spr["values"]["margin"]) == 1
    bound = checks["K against eta (Lemmas 5-6)"]["values"]
    assert bound["eta"][1] < 1e-9 * max(bound["eta"]) and min(bound["eta"][0], bound["eta"][2]) > 0


def test_tune_writes_the_gains_of_each_order(files, folder, tmp_path):
    """smcgen tune on a mixed file: lambda1, lambda2 one per pneumatic joint and lambda one per
    torque joint in the search and in the written file, which loads again."""
    import json

    out = tmp_path / "tuned.yaml"
    res = _invoke("tune", str(files["tune"]), "--controller", str(folder), "--duration", "0.3", "--after", "0.1",
                  "--work", str(tmp_path / "w"), "--samples", "4", "--validate", "4", "--budget", "2e",
                  "--out", str(out), "--json")
    assert res.exit_code == 0, res.output
    rep = json.loads(res.stdout)
    gains = rep["validation"]["after"]["gains"]
    assert len(gains["lambda1"]) == len(gains["lambda2"]) == 2 and len(gains["lambda"]) == 1
    tuned = smcgen.load_description(out)
    assert tuned.controller.lambda1 == gains["lambda1"] and tuned.controller.lambda_ == gains["lambda"]


def test_identify_mixed_actuators(robot, tmp_path):
    """smcgen identify on a mixed robot's exact log: the pneumatic joints' J, B, E from their
    torque equation, the torque joint's torque from its command."""
    from identify_support import write_log

    from smcgen.identify.run import Options, identify

    dt = 1e-3
    t = np.arange(0.0, 4.0, dt)
    rng = np.random.default_rng(3)
    w = 2 * np.pi * 0.5 * np.arange(1, 4)
    a, ph = rng.normal(0, 0.4 / 3, (3, 3)), rng.uniform(0, 2 * np.pi, (3, 3))
    arg = w[None, :, None] * t[:, None, None] + ph[None]
    q, qd, qdd = ((a[None] * w[None, :, None] ** k * f(arg)).sum(1)
                  for k, f in ((0, np.sin), (1, np.cos), (2, lambda x: -np.sin(x))))
    tau = np.array([robot.tau(*x) for x in zip(q, qd, qdd)])
    # A command held over each sample interval (as a controller's): the pneumatic u_k gives the
    # interval's mean torque rate at its midpoint state (tau_dot = J u - B tau - E qd, equations.md §2.1).
    mid = lambda v: 0.5 * (v[1:] + v[:-1])  # noqa: E731
    u = tau.copy()
    for k in P:
        j, b, e = ACT[f"j{k + 1}"]
        held = (np.diff(tau[:, k]) / dt + b * mid(tau[:, k]) + e * mid(qd[:, k])) / j
        u[:, k] = np.append(held, held[-1])
    names = list(robot.joint_names)
    log = write_log(tmp_path / "mixed.csv", t, names, q=q, qd=qd, qdd=qdd, tau=tau, u=u)
    ident = identify(robot, [log], Options(base_frequency=0.5))
    for k in P:
        for i, key in enumerate("JBE"):
            est = next(e for e in ident.estimates if e.name == f"j{k + 1}.{key}")
            assert abs(est.value / ACT[f"j{k + 1}"][i] - 1) < 1e-3, est


def test_observer_follows_the_torque_commands_jump(files, pmodel, tmp_path):
    """Position-only measurement on a mixed robot (docs/equations.md §4, docs/mixed.md): after the
    law, the estimate's qdd jumps by M^-1 (0, du_T), the fluid-power torques held (M from Pinocchio
    here: the nominal rigid body is exact); and the loop tracks with the estimate alone."""
    from smcgen.sim import simulate

    robot = smcgen.load(files["observer"])
    ctl = smcgen.load_controller(smcgen.build(files["observer"], out=tmp_path / "c"))
    model, data = pmodel
    rng = np.random.default_rng(11)
    for _ in range(10):
        xhat0 = np.concatenate([rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3), rng.uniform(-5, 5, 3)])
        ctl.reset(xhat0)
        u_prev = ctl.u.copy()
        ctl.step(xhat0[:3], np.concatenate([xhat0, np.zeros(3)]) + rng.normal(0, 0.01, 12))
        assert ctl.status & ~1 == 0 and np.all(ctl.u[list(T)] != u_prev[list(T)])  # saturated (1) allowed: u is clipped
        M = pin.crba(model, data, xhat0[:3])
        M = np.triu(M) + np.triu(M, 1).T
        du = np.zeros(3)
        du[list(T)] = (ctl.u - u_prev)[list(T)]
        expect = xhat0.copy()
        expect[6:] += np.linalg.solve(M, du)
        np.testing.assert_allclose(ctl.xhat, expect, rtol=1e-12, atol=1e-12)
    traj = simulate(robot, ctl, lambda t: reference(t).reshape(4, 3), 1.5)
    q_d = np.array([reference(t)[:3] for t in traj.t])
    late = traj.t >= 1.0
    err = np.max(np.abs(traj.q[late] - q_d[late]), axis=0)
    assert np.all(err < 0.0025 * np.array([0.2, 0.3, 0.25])), err  # within 0.25 % of each amplitude
