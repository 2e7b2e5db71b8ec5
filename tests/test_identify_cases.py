"""Identification on simulated logs, generated C in the loop (issue 13, docs/identification.md).

The logs come from the batch simulator: the generated controller and the generated true plant
(compiled C, RK4), tracking the excitation of smcgen excite; noise seeded. The true plants are
the robot files' with the factors below (documented in docs/identification.md).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from identify_support import mass_and_gravity, plant_scale, true_pi, write_log
from robots import HYDRAULIC_ARM, PNEUMATIC_LEG

import smcgen
from smcgen.description import load_description
from smcgen.description.roundtrip import update_yaml
from smcgen.errors import IdentificationError
from smcgen.identify.output import changes
from smcgen.identify.excite import optimise, table
from smcgen.identify.run import Options, identify
from smcgen.sim import Sine, simulate_batch

pytestmark = pytest.mark.slow

DURATION = 20.0
BASE_FREQUENCY = 0.2  # Hz: 4 periods in 20 s
NOISE_Q = 1e-4  # rad
# The leg's true plant: centres of mass, inertias, friction, B, E off by up to 30 % (masses weighed).
LEG_TRUE = {"com": [1.2, 0.8], "inertia": [1.25, 0.75], "viscous": [1.3, 0.7], "B": [1.2, 0.8], "E": [0.75, 1.25]}
LEG_J = {"J": [1.2, 0.8]}  # case (b): the current gain off too
LEG_JOINTS = ["hip", "knee"]


@pytest.fixture(scope="module")
def leg(builds):
    model, ctl = builds.model("pneumatic_leg"), builds.controller("pneumatic_leg")
    exc = optimise(model, harmonics=5, base_frequency=BASE_FREQUENCY, seed=0)
    _, rows = table(exc, DURATION, 1e-3, LEG_JOINTS)
    return model, ctl, rows


def _simulate(model, ctl, rows, factors):
    n = model.n
    res = simulate_batch(ctl, rows[:, 1:], DURATION, plant_scale=plant_scale(model.plant.layout, factors),
                         q0=rows[0, 1 : 1 + n], record=("q", "u", "x"))
    return rows[:, 0], res.q[0], res.u[0], res.x[0]


def _leg_log(tmp: Path, model, ctl, rows, factors, torque: bool, seed: int) -> Path:
    t, q, u, x = _simulate(model, ctl, rows, factors)
    rng = np.random.default_rng(seed)
    signals = {"q": q + rng.normal(0.0, NOISE_Q, q.shape), "u": u}
    if torque:
        signals["tau"] = x[:, 4:6] + rng.normal(0.0, 1e-3, (len(t), 2))  # the pneumatic state: tau, 1e-3 N m noise
    return write_log(tmp / f"leg_{seed}.csv", t, LEG_JOINTS, **signals)


def _value(ident, name: str) -> float:
    return next(e.value for e in ident.estimates if e.name == name)


def _model_errors(ident, factors) -> tuple[float, float]:
    """max |M - M_true| / max |M_true| and the same for G over the joint box."""
    robot = ident.model.description
    m_t, g_t = mass_and_gravity(ident.reg, true_pi(robot, factors), robot)
    m_i, g_i = mass_and_gravity(ident.reg, ident.pi, robot)
    return float(np.abs(m_i - m_t).max() / np.abs(m_t).max()), float(np.abs(g_i - g_t).max() / np.abs(g_t).max())


def test_leg_a_known_gain(leg, tmp_path) -> None:
    """(a) q and u logged, J known: B, E within 3 %, M and G within 3 %."""
    model, ctl, rows = leg
    log = _leg_log(tmp_path, model, ctl, rows, LEG_TRUE, torque=False, seed=1)
    ident = identify(model, [log], Options(known=frozenset({"J"}), base_frequency=BASE_FREQUENCY))
    plain = identify(model, [log], Options(known=frozenset({"J"}), base_frequency=BASE_FREQUENCY, output_error=False))
    assert ident.output_error is not None and ident.output_error.kept == "output-error", ident.output_error
    assert plain.output_error is None
    for k, joint in enumerate(model.description.joints):
        act = joint.actuator
        for key in ("B", "E"):
            true = getattr(act, key) * LEG_TRUE[key][k]
            err = abs(_value(ident, f"{joint.name}.{key}") / true - 1)
            assert err < 0.03, (joint.name, key)
            # The output-error refinement does not make them worse than the equation-error estimate.
            assert err <= abs(_value(plain, f"{joint.name}.{key}") / true - 1), (joint.name, key)
    m_err, g_err = _model_errors(ident, LEG_TRUE)
    assert m_err < 0.03 and g_err < 0.03, (m_err, g_err)
    m_plain, g_plain = _model_errors(plain, LEG_TRUE)
    assert m_err <= m_plain and g_err <= g_plain, (m_err, m_plain, g_err, g_plain)
    # The controller built from the identified file tracks A1's reference on the true plant
    # within 0.5 % of the amplitude (after A1's 1 s start-up). A1's deliberate nominal errors
    # (controller.nominal.scale J 1.3, B 1/1.3, E 1.3) are taken out: the identified values are the nominal.
    out = tmp_path / "identified.yaml"
    edits = changes(ident, load_description(PNEUMATIC_LEG))
    edits[("controller", "nominal", "scale")] = {"J": 1.0, "B": 1.0, "E": 1.0}
    update_yaml(PNEUMATIC_LEG, out, edits)
    ctl = smcgen.load_controller(smcgen.build(out, out=tmp_path / "identified"))
    res = simulate_batch(ctl, Sine(0.2, np.pi), 4.0, plant_scale=plant_scale(model.plant.layout, LEG_TRUE))
    after = int(1.0 / 1e-3)
    q_d = 0.2 * np.sin(np.pi * np.arange(res.q.shape[1]) * 1e-3)
    assert np.max(np.abs(res.q[0, after:, :] - q_d[after:, None])) < 0.005 * 0.2


def test_leg_b_torque_logged(leg, tmp_path) -> None:
    """(b) tau logged too, nothing known, J off as well: J, B, E within 1 %, M and G within 1 %."""
    model, ctl, rows = leg
    factors = {**LEG_TRUE, **LEG_J}
    log = _leg_log(tmp_path, model, ctl, rows, factors, torque=True, seed=2)
    ident = identify(model, [log], Options(base_frequency=BASE_FREQUENCY))
    for k, joint in enumerate(model.description.joints):
        for key in ("J", "B", "E"):
            true = getattr(joint.actuator, key) * factors[key][k]
            assert abs(_value(ident, f"{joint.name}.{key}") / true - 1) < 0.01, (joint.name, key)
    m_err, g_err = _model_errors(ident, factors)
    assert m_err < 0.01 and g_err < 0.01, (m_err, g_err)


def test_leg_c_scale_is_unobservable(leg, tmp_path) -> None:
    """(c) only q and u, nothing known: the common scale is detected and the fix named."""
    model, ctl, rows = leg
    log = _leg_log(tmp_path, model, ctl, rows, LEG_TRUE, torque=False, seed=3)
    with pytest.raises(IdentificationError, match="one unobservable scale.*--known J"):
        identify(model, [log], Options(base_frequency=BASE_FREQUENCY))


# The hydraulic arm's true plant: bulk modulus 20 % low (air in the oil), valve gain 5 % low,
# centres of mass and friction off (case B1's controller loses the excitation beyond about that).
# Pressure sensors with 1e4 Pa noise. The flows nearly balance (the oil is stiff), so the bulk
# modulus rests on small flow differences: the filter's cut-off is 4 Hz, ten times the
# excitation's highest harmonic (0.4 Hz), where 8 Hz lets the q noise bias it by 6 %.
ARM_TRUE = {"bulk_modulus": [0.8, 0.8], "valve_gain": [0.95, 0.95], "com": [1.1, 0.9], "viscous": [1.2, 0.8]}
ARM_BASE_FREQUENCY, ARM_HARMONICS, ARM_CUTOFF = 0.1, 4, 4.0
ARM_JOINTS = ["shoulder", "elbow"]
NOISE_P = 1e4  # Pa


@pytest.fixture(scope="module")
def arm(builds):
    model, ctl = builds.model("hydraulic_arm"), builds.controller("hydraulic_arm")
    exc = optimise(model, harmonics=ARM_HARMONICS, base_frequency=ARM_BASE_FREQUENCY, seed=0)
    _, rows = table(exc, DURATION, 1e-3, ARM_JOINTS)
    return model, ctl, rows


def _arm_fit(arm, tmp_path, factors, seed):
    model, ctl, rows = arm
    t, q, u, x = _simulate(model, ctl, rows, factors)
    rng = np.random.default_rng(seed)
    log = write_log(tmp_path / f"arm_{seed}.csv", t, ARM_JOINTS, q=q + rng.normal(0.0, NOISE_Q, q.shape), u=u,
                    P=x[:, 4:6] + rng.normal(0.0, NOISE_P, (len(t), 2)))
    return model, identify(model, [log], Options(base_frequency=ARM_BASE_FREQUENCY, cutoff=ARM_CUTOFF))


def _estimate(ident, name):
    return next(e for e in ident.estimates if e.name == name)


def test_arm_valve_gain_and_bulk_modulus(arm, tmp_path) -> None:
    """q, u and P logged: valve gain and bulk modulus within 3 %; the leakage at case B's value
    (its flow about 1 % of the motion's) gets the interval the data support."""
    model, ident = _arm_fit(arm, tmp_path, ARM_TRUE, seed=4)
    for k, joint in enumerate(model.description.joints):
        act = joint.actuator
        for key in ("valve_gain", "bulk_modulus"):
            true = getattr(act, key) * ARM_TRUE[key][k]
            assert abs(_estimate(ident, f"{joint.name}.{key}").value / true - 1) < 0.03, (joint.name, key)
        leak = _estimate(ident, f"{joint.name}.leakage")
        width = 3 * leak.sigma
        # either honest about it (the interval contains zero: not identifiable), or the interval holds the truth
        assert (not leak.identifiable and abs(leak.value) <= width) or abs(leak.value - act.leakage) <= width, leak


def test_arm_large_leakage_within_20_percent(arm, tmp_path) -> None:
    """With 100 times case B's leakage it is identifiable, within 20 %."""
    factors = {**ARM_TRUE, "leakage": [100.0, 100.0]}
    model, ident = _arm_fit(arm, tmp_path, factors, seed=5)
    for joint in model.description.joints:
        leak = _estimate(ident, f"{joint.name}.leakage")
        assert leak.identifiable and abs(leak.value / (100 * joint.actuator.leakage) - 1) < 0.2, leak


def test_ur5_torque_base_parameters_against_pinocchio(builds, tmp_path) -> None:
    """The UR5 with torque actuators (u is the torque) tracking smcgen excite's trajectory with the
    generated controller on the generated plant, noise-free: q, qd from the plant state, qdd from
    Pinocchio's ABA of (q, qd, u). The identified base parameters equal the least-squares solution
    on Pinocchio's computeJointTorqueRegressor over the same samples (1e-6 relative)."""
    pin = pytest.importorskip("pinocchio")
    from test_identify import pin_regressor

    model, ctl = builds.model("ur5_torque"), builds.controller("ur5_torque")
    names = list(model.joint_names)
    exc = optimise(model, harmonics=3, base_frequency=0.2, seed=0)
    _, rows = table(exc, 10.0, 1e-3, names)
    res = simulate_batch(ctl, rows[:, 1:], 10.0, q0=rows[0, 1:7], record=("u", "x"))
    x, u = res.x[0], res.u[0]
    q, qd = x[:, :6], x[:, 6:12]
    pmodel = pin.buildModelFromUrdf(str(Path(model.description.source.urdf)))
    data = pmodel.createData()
    qdd = np.array([pin.aba(pmodel, data, a, b, c) for a, b, c in zip(q, qd, u)])
    log = write_log(tmp_path / "ur5.csv", rows[:, 0], names, q=q, qd=qd, qdd=qdd, u=u)
    ident = identify(model, [log], Options(base_frequency=0.2))
    fit = ident.fit
    eps = model.kinematics.coulomb_eps
    ref_rows = np.vstack([pin_regressor(pmodel, data, *s, eps) for s in zip(q[::5], qd[::5], qdd[::5])])
    cols = fit.free[fit.base.independent]
    beta_ref, *_ = np.linalg.lstsq(ref_rows[:, cols], u[::5].reshape(-1), rcond=None)
    assert fit.base.rank == np.linalg.matrix_rank(ref_rows) == 52
    assert np.max(np.abs(fit.beta - beta_ref)) < 1e-6 * np.abs(beta_ref).max()
