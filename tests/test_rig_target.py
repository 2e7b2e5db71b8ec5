"""Issue 20's headline target: A2's leg measuring [q, tau], tuned for the combined rig (docs/tune.md).

examples/pneumatic_leg_rig.yaml (the design `smcgen tune` produced, the project's C through
load_controller) runs against an independent plant written here: the closed-form leg
(tests/reference/leg.py), on each joint the first-principles cylinder of
examples/pneumatic_leg_cylinder.yaml (tests/reference/cylinder.py: adiabatic chambers, Sanville
orifices; sized to linearise to A1's J, B, E), and the file's rig from its definitions (docs/rig.md):
a second-order valve i_v'' = w^2 (i - i_v) - 2 zeta w i_v' starting at rest, the command computed at
t_k acting from t_k + T_s (one sample; 0 before), Coulomb + Stribeck friction
(F_c + (F_s - F_c) exp(-(qd/v_s)^2)) tanh(qd/1e-3) on the plant, a 2^14-count encoder on the
measured q, and the measured tau = D (P_p - P_n). DOP853 at rtol 1e-9 between samples. A1's
scenario: 0.2 sin(pi t) from rest at q = 0, 3 s, metrics over t >= 1 s. Targets: max|e| <= 1 % of
the peak on both joints, chatter (mean |u_k - u_k-1|) <= 0.5 mA, <= 5 % of the samples saturated;
the same at a corner of the file's uncertainty. Then the rig's effects one at a time and 100 plants of
the file's uncertainty on the C batch simulator (whose rig tests/test_rig.py checks against the
reference integrator), and the C step against the CasADi law on its own estimate.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pytest
import yaml
from scipy.integrate import solve_ivp

from reference import leg as ref
from reference.cylinder import Cylinder
from robots import PNEUMATIC_LEG_CYLINDER, PNEUMATIC_LEG_RIG

AMPLITUDE, OMEGA, TS, DURATION, AFTER = 0.2, np.pi, 1e-3, 3.0, 1.0
N = 2
DATA = yaml.safe_load(PNEUMATIC_LEG_RIG.read_text(encoding="utf-8"))
RIG = DATA["rig"]
CYLINDERS = [Cylinder.of(j["actuator"]) for j in yaml.safe_load(PNEUMATIC_LEG_CYLINDER.read_text(encoding="utf-8"))["joints"]]


def reference(t: float) -> np.ndarray:
    s, c = np.sin(OMEGA * t), np.cos(OMEGA * t)
    blocks = (AMPLITUDE * s, AMPLITUDE * OMEGA * c, -AMPLITUDE * OMEGA**2 * s, -AMPLITUDE * OMEGA**3 * c)
    return np.concatenate([np.full(N, b) for b in blocks])


def rig_friction(qd: np.ndarray, scale: float = 1.0) -> np.ndarray:
    fr = RIG["friction"]
    fc, fs, vs = np.asarray(fr["coulomb"]), np.asarray(fr["stribeck"]), float(fr["stribeck_velocity"])
    return scale * (fc + (fs - fc) * np.exp(-((qd / vs) ** 2))) * np.tanh(qd / 1e-3)


@dataclass(frozen=True)
class Vertex:
    """A plant of the uncertainty box: factors on the links' masses and inertias, on the valve's
    area gain (the cylinder's J), on the valve's frequency and damping, and on the friction."""

    links: float = 1.0
    area_gain: float = 1.0
    frequency: float = 1.0
    damping: float = 1.0
    friction: float = 1.0


EFFECT_NAMES = frozenset({"valve", "delay", "encoder", "friction"})


def plant(leg: ref.Leg, cylinders: list[Cylinder], v: Vertex, effects: frozenset = EFFECT_NAMES):
    """f(x, i) for x = (q, qd, P_p, P_n, i_v, i_v') (12,), i the current reaching the valve (n,);
    without the valve among the effects the orifices see i itself (i_v stays at rest), without
    friction none."""
    w = 2 * np.pi * float(RIG["valve"]["frequency"]) * v.frequency
    zeta = float(RIG["valve"]["damping"]) * v.damping
    valve, friction = "valve" in effects, v.friction if "friction" in effects else 0.0

    def f(x: np.ndarray, i: np.ndarray) -> np.ndarray:
        q, qd, pp, pn, iv, ivd = (x[k * N : (k + 1) * N] for k in range(6))
        tau = np.array([c.D * (pp[j] - pn[j]) for j, c in enumerate(cylinders)])
        qdd = leg.forward_dynamics(q, qd, tau - rig_friction(qd, friction))
        at = iv if valve else i
        rates = [c.pressure_rates(q[j], qd[j], pp[j], pn[j], at[j]) for j, c in enumerate(cylinders)]
        ivdd = w * w * (i - iv) - 2 * zeta * w * ivd if valve else np.zeros(N)
        return np.concatenate([qd, qdd, [r[0] for r in rates], [r[1] for r in rates], ivd if valve else ivdd, ivdd])

    return f


def figures(e: np.ndarray, u: np.ndarray, saturated: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """(max|e| % of peak (n,), chatter mA (n,), saturated share %) over t >= AFTER."""
    late = slice(int(round(AFTER / TS)), None)
    err = 100 * np.max(np.abs(e[late]), axis=0) / AMPLITUDE
    chatter = 1e3 * np.mean(np.abs(np.diff(u[late], axis=0)), axis=0)
    return err, chatter, 100 * float(np.mean(saturated[late]))


def cylinder_loop(ctl, v: Vertex, effects: frozenset = EFFECT_NAMES) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(e (K, n), u (K, n), saturated (K,)) of the controller on the independent cylinder rig with
    the chosen rig effects (all: the combined rig; none: the cylinders alone)."""
    p = ref.params_from_file(DATA)
    leg = ref.Leg(replace(p, m1=p.m1 * v.links, m2=p.m2 * v.links, Ic1=p.Ic1 * v.links, Ic2=p.Ic2 * v.links))
    cylinders = [replace(c, k=c.k * v.area_gain) for c in CYLINDERS]
    f = plant(leg, cylinders, v, effects)
    delta = 2 * np.pi / float(RIG["encoder"]["counts"]) if "encoder" in effects else 0.0
    assert float(RIG["delay"]) == TS  # the plant below delays by exactly one sample
    ctl.init()
    ctl.reset()
    p0 = np.array([c.null_pressure() for c in cylinders])
    x = np.concatenate([np.zeros(2 * N), p0, p0, np.zeros(2 * N)])  # at rest hanging: tau = 0 = G(0)
    acting = np.zeros(N)  # the command that reaches the valve over the coming interval
    es, us, sat = [], [], []
    for k in range(int(round(DURATION / TS)) + 1):
        t = k * TS
        q_m = np.round(x[:N] / delta) * delta if delta else x[:N].copy()
        tau_m = np.array([c.D * (x[2 * N + j] - x[3 * N + j]) for j, c in enumerate(cylinders)])
        r = reference(t)
        u = np.array(ctl.step(np.concatenate([q_m, tau_m]), r), dtype=float)
        assert ctl.status & 6 == 0, (t, ctl.status)
        assert not ctl.status & 16, (t, ctl.xhat)  # ESTIMATE_CLAMPED: the box never binds a real estimate
        es.append(x[:N] - r[:N])
        us.append(u)
        sat.append(bool(ctl.status & 1))
        if "delay" not in effects:
            acting = u
        x = solve_ivp(lambda _, z: f(z, acting), (t, t + TS), x, method="DOP853", rtol=1e-9, atol=1e-9).y[:, -1]
        acting = u  # computed at t_k, acts from t_k + T_s (with the delay)
    return np.array(es), np.array(us), np.array(sat)


@pytest.fixture(scope="module")
def cylinder_run(builds):
    return cylinder_loop(builds.controller("pneumatic_leg_rig"), Vertex())


def test_tuned_design_meets_the_targets_on_the_first_principles_cylinder_rig(cylinder_run, record_property):
    err, chatter, saturated = figures(*cylinder_run)
    text = (f"combined rig, first-principles cylinders, t >= 1 s: max|e| {np.round(err, 3).tolist()} % of peak, "
            f"chatter {np.round(chatter, 4).tolist()} mA, saturated {saturated:.1f} %")
    print("\n" + text)
    record_property("figures", text)
    assert np.all(err <= 1.0), err
    assert np.all(chatter <= 0.5), chatter
    assert saturated <= 5.0
    assert np.max(np.abs(cylinder_run[1])) <= 0.02 + 1e-12


def test_a_corner_of_the_uncertainty_on_the_cylinder_rig(builds, record_property):
    """The independent cylinder rig at the corner the rig's loop likes least: links 10 % heavier, the
    valve's area gain (the cylinder's J) 10 % down, the valve 10 % slower and less damped, friction
    ×1.5 (the file's uncertainty). No divergence, and the targets still hold."""
    e, u, sat = cylinder_loop(builds.controller("pneumatic_leg_rig"),
                              Vertex(links=1.1, area_gain=0.9, frequency=0.9, damping=0.9, friction=1.5))
    err, chatter, saturated = figures(e, u, sat)
    text = (f"corner of the uncertainty, first-principles cylinders: max|e| {np.round(err, 3).tolist()} %, "
            f"chatter {np.round(chatter, 4).tolist()} mA, saturated {saturated:.1f} %")
    print("\n" + text)
    record_property("figures", text)
    assert np.all(np.isfinite(e)) and np.all(err <= 1.0) and np.all(chatter <= 0.5) and saturated <= 5.0, text


# --------------------------------------------------------------------------- C batch: per effect, uncertainty


def batch_figures(builds, rig_section, runs=1, plant_scale=None, draws=None):
    from smcgen.rig import effects_of
    from smcgen.sim import Sine, metrics, simulate_batch

    desc = builds.model("pneumatic_leg_rig").description
    fx = effects_of(rig_section, desc) if rig_section is not None else None
    rig = fx if draws is None else draws
    res = simulate_batch(builds.controller("pneumatic_leg_rig"), Sine(AMPLITUDE, OMEGA), DURATION, runs,
                         rig=rig, plant_scale=plant_scale, record=("q", "u", "u_raw"))
    return res, metrics(res, after=AFTER)


# Each effect alone (the file's values), against the same controller without a rig. Issue 20's
# table has, per row, its best law's figures (max|e| % hip / knee): 10 ms first-order lag 0.07 / 0.09 %
# at 0.2 / 0.3 mA (implicit), valve 100 Hz 0.26 / 0.16 % (implicit), delay: unaffected, friction:
# harmless, encoder 1.42 / 1.34 % (observer), first-principles pneumatics: harmless; and it asks
# chatter <= 0.05 mA for the valve and the delay. Its columns are A1 designs on the exact model; this
# file keeps A2's 30 % nominal-model errors. docs/tune.md gives the figures; all of them are asserted.
EFFECTS = {
    "lag 10 ms": {"valve": {"time_constant": 0.01}},
    "valve": {"valve": RIG["valve"]},
    "delay": {"delay": RIG["delay"]},
    "encoder": {"encoder": RIG["encoder"]},
    "friction": {"friction": RIG["friction"]},
}


@pytest.fixture(scope="module")
def ideal(builds):
    _, m = batch_figures(builds, None)
    return 100 * m.max_error[0] / AMPLITUDE, 1e3 * m.chattering[0]


@pytest.mark.parametrize("name", EFFECTS)
def test_each_rig_effect_alone(builds, ideal, name, record_property):
    from smcgen.description.rig import Rig

    _, m = batch_figures(builds, Rig.model_validate(EFFECTS[name]))
    err, chatter = 100 * m.max_error[0] / AMPLITUDE, 1e3 * m.chattering[0]
    text = (f"{name} alone: max|e| {np.round(err, 3).tolist()} %, chatter {np.round(chatter, 4).tolist()} mA "
            f"(no rig: {np.round(ideal[0], 3).tolist()} %, {np.round(ideal[1], 4).tolist()} mA)")
    print("\n" + text)
    record_property("figures", text)
    assert np.all(err <= 1.0) and np.all(chatter <= 0.5) and np.all(m.saturated_share[0] <= 0.05), text
    if name in ("valve", "delay"):
        # no worse than the ideal plant by more than a tenth, nor than the implicit law (0.26 / 0.16 %)
        assert np.all(err <= 1.1 * ideal[0] + 0.01) and np.all(err <= np.array([0.26, 0.16])), text
        assert np.all(chatter <= 0.05), text  # issue 20: chatter <= 0.05 mA for the valve and the delay
    if name == "encoder":
        assert np.all(err <= np.array([1.42, 1.34])), text
    if name == "lag 10 ms":
        assert np.all(err <= np.array([0.07, 0.09])), text  # the best column's (implicit) error
        assert np.all(chatter <= np.array([0.2, 0.3])), text  # and below its chatter


def test_first_principles_cylinders_alone_are_harmless(builds, ideal, record_property):
    """Issue 20's first-principles row: the independent cylinder plant with no other rig effect (exact
    q and tau, the command acting at once) tracks as the C batch's linear plant without a rig does,
    to a tenth (measured 0.010 / 0.012 % and 0.034 / 0.015 mA on both). Both are far under the
    0.157 % that half a sample of lag in the estimate costs at the peak velocity (0.2 pi rad/s x
    0.5 ms: the floor before the estimator's half-sample innovation, docs/estimator.md)."""
    err, chatter, saturated = figures(*cylinder_loop(builds.controller("pneumatic_leg_rig"), Vertex(), frozenset()))
    text = (f"first-principles cylinders alone: max|e| {np.round(err, 3).tolist()} %, chatter "
            f"{np.round(chatter, 4).tolist()} mA, saturated {saturated:.1f} % (C batch, linear plant, no rig: "
            f"{np.round(ideal[0], 3).tolist()} %, {np.round(ideal[1], 4).tolist()} mA)")
    print("\n" + text)
    record_property("figures", text)
    assert np.all(err <= 1.1 * ideal[0] + 0.01) and np.all(chatter <= 1.1 * ideal[1] + 0.005), text
    assert saturated == 0.0, text
    assert np.all(err <= 0.05) and np.all(ideal[0] <= 0.05), text


def test_no_divergence_and_the_requirements_over_the_uncertainty(builds, record_property):
    """100 seeded plants within the file's uncertainty (rig values too), on the file's rig: every run
    finite, within the requirements (error, saturation, chatter)."""
    from smcgen.analysis.robustness import run_campaign
    from smcgen.analysis.robustness.spec import make_spec

    robot = builds.model("pneumatic_leg_rig")
    ctl = builds.controller("pneumatic_leg_rig")
    spec = make_spec(robot, str(PNEUMATIC_LEG_RIG), str(ctl.folder), "batch")
    res = run_campaign(robot, spec, 100, seed=20)
    worst = max(float(np.max(r.max_error)) for r in res.results)
    text = f"uncertainty, 100 plants (seed 20): success {100 * np.mean(res.success):.0f} %, worst max|e| {100 * worst / AMPLITUDE:.3f} %"
    print("\n" + text)
    record_property("figures", text)
    assert all(r.finite and np.all(np.isfinite(r.max_error)) for r in res.results)
    assert np.all(res.success), [w for w in res.reasons if w]


def test_c_step_is_the_casadi_law_on_the_estimate_with_w(builds):
    """Super-twisting on the [q, tau] estimator (a combination first shipped here): at every sample the
    C's u_raw and s are the CasADi law evaluated on the C's own estimate (q, qd, qdd)-hat and its w
    before the step, and w follows the law's rule (unclipped commands), on a seeded closed-loop-like run."""
    model, ctl = builds.model("pneumatic_leg_rig"), builds.controller("pneumatic_leg_rig")
    ctl.init()
    rng = np.random.default_rng(21)
    for k in range(300):
        t = k * TS
        y = np.concatenate([reference(t)[:N] + rng.normal(0, 1e-3, N), rng.normal(0, 0.5, N)])
        r = reference(t)
        w = ctl.w.copy()
        ctl.step(y, r)
        assert ctl.status & 6 == 0
        u, s, w_next = model.law_step(ctl.xhat[: 3 * N], r, w=w)
        np.testing.assert_allclose(ctl.u_raw, u, rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(ctl.s, s, rtol=1e-10, atol=1e-10)
        if np.all(np.abs(u) < 0.02):
            np.testing.assert_allclose(ctl.w, w_next, rtol=1e-12, atol=1e-12)
