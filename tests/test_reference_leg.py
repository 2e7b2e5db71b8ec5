"""The independent reference (tests/reference/leg.py) checked against itself and the spec.

It must be proven before it judges smcgen: the hand-written derivatives against central finite
differences, C against Christoffel symbols of M, M and G against the kinematics of the file,
skew symmetry, and energy balance along an integrated trajectory.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from reference import leg as ref
from robots import PNEUMATIC_LEG

SEED = 20240611


def random_params(rng: np.random.Generator) -> ref.LegParams:
    """A leg with every term switched on (armature, Coulomb, gravity with an x part)."""
    return ref.LegParams(
        m1=rng.uniform(0.5, 3), m2=rng.uniform(0.5, 3), l1=rng.uniform(0.05, 0.3), l2=rng.uniform(0.05, 0.3),
        L1=rng.uniform(0.2, 0.6), Ic1=rng.uniform(1e-3, 2e-2), Ic2=rng.uniform(1e-3, 2e-2),
        g=rng.uniform(5, 12), gx=rng.uniform(-3, 3), viscous=rng.uniform(0, 0.5, 2),
        coulomb=rng.uniform(0, 0.3, 2), eps=rng.uniform(0.01, 0.2, 2), armature=rng.uniform(0, 0.05, 2),
    )


LEGS = {
    "file": lambda rng: ref.params_from_file(PNEUMATIC_LEG),
    "nominal": lambda rng: ref.params_from_controller(ref.default_params(PNEUMATIC_LEG), PNEUMATIC_LEG),
    "random": random_params,
}


@pytest.fixture(params=sorted(LEGS))
def leg(request) -> ref.Leg:
    return ref.Leg(LEGS[request.param](np.random.default_rng(SEED)))


def states(rng: np.random.Generator, count: int):
    for _ in range(count):
        yield rng.uniform(-np.pi, np.pi, 2), rng.uniform(-5, 5, 2), rng.uniform(-100, 100, 2)


def central(f, x, dx, h=1e-5):
    """Central difference of f along dx: (f(x + h dx) - f(x - h dx)) / 2h, error O(h²)."""
    return (f(x + h * dx) - f(x - h * dx)) / (2 * h)


def close(a, b, rel, floor=1.0):
    return np.linalg.norm(np.asarray(a) - np.asarray(b)) <= rel * (np.linalg.norm(b) + floor)


def test_file_parameters_match_case_study_a():
    """case-studies.md table A: I_i about the joint = m (2l)²/3; the spec's §3.3 spectral radii."""
    p = ref.params_from_file(PNEUMATIC_LEG)
    assert (p.m1, p.m2, p.l1, p.l2, p.L1) == (1.5, 1.0, 0.15, 0.125, 0.30)
    assert p.I1 == pytest.approx(0.045, rel=1e-14) and p.I2 == pytest.approx(0.0208333333333333, rel=1e-14)
    Minv = np.linalg.inv(ref.Leg(p).M(np.zeros(2)))
    for phi, radius in ((0.5, 2.06), (1.0, 1.39)):
        F_eff = np.diag([10.0, 5.0]) + np.diag([5.0, 5.0]) / phi
        rho = max(abs(np.linalg.eigvals(1e-3 * Minv @ F_eff / 1.3)))
        assert rho == pytest.approx(radius, abs=0.005)


def test_time_derivatives_against_central_differences(leg):
    rng = np.random.default_rng(SEED + 1)
    for q, qd, qdd in states(rng, 100):
        x, dx = np.concatenate([q, qd]), np.concatenate([qd, qdd])
        assert close(leg.Mdot(q, qd), central(leg.M, q, qd), 1e-8)
        assert close(leg.Cdot(q, qd, qdd), central(lambda z: leg.C(z[:2], z[2:]), x, dx), 1e-8)
        assert close(leg.Gdot(q, qd), central(leg.G, q, qd), 1e-8)
        # Coulomb tanh(qd/eps) is steep: a smaller step keeps the O(h²) error down.
        assert close(leg.Fvdot(qd, qdd), central(leg.Fv, qd, qdd, h=1e-7), 1e-7)


def test_coriolis_is_christoffel_and_skew(leg):
    """C_kj = Σ_i c_ijk qd_i with dM/dq by complex step (exact to rounding); xᵀ(Mdot - 2C)x = 0."""
    rng = np.random.default_rng(SEED + 2)
    for q, qd, _ in states(rng, 100):
        dM = [leg.M(q + 1e-30j * np.eye(2)[i]).imag / 1e-30 for i in range(2)]  # dM[i] = ∂M/∂q_i
        c = np.array([[[0.5 * (dM[i][k, j] + dM[j][k, i] - dM[k][i, j]) for k in range(2)] for j in range(2)] for i in range(2)])
        C = np.einsum("ijk,i->kj", c, qd)
        assert close(leg.C(q, qd), C, 1e-13)
        assert close(leg.Mdot(q, qd), dM[0] * qd[0] + dM[1] * qd[1], 1e-13)
        N = leg.Mdot(q, qd) - 2 * leg.C(q, qd)
        assert np.linalg.norm(N + N.T) <= 1e-14 * (np.linalg.norm(N) + 1)
        for x in rng.normal(size=(5, 2)):
            assert abs(x @ N @ x) <= 1e-14 * (np.linalg.norm(N) * (x @ x) + 1)


def positions(p: ref.LegParams, q):
    """Centres of mass in (x, z) from the file's kinematics: R_y(q) maps (0, -l) to -l (sin q, cos q)."""
    down = lambda a: -np.array([np.sin(a), np.cos(a)])  # noqa: E731
    knee = p.L1 * down(q[0])
    return p.l1 * down(q[0]), knee + p.l2 * down(q[0] + q[1])


def test_closed_form_against_kinematics(leg):
    """M from m Jᵀ J + Ic Jωᵀ Jω (+ armature) and G from V = -Σ m gᵀ p, Jacobians by complex step."""
    p, rng = leg.p, np.random.default_rng(SEED + 3)
    for q, _, _ in states(rng, 50):
        Jv = [np.stack([positions(p, q + 1e-30j * e)[k].imag / 1e-30 for e in np.eye(2)], axis=1) for k in range(2)]
        Jw = [np.array([[1.0, 0.0]]), np.array([[1.0, 1.0]])]
        M = p.m1 * Jv[0].T @ Jv[0] + p.m2 * Jv[1].T @ Jv[1] + p.Ic1 * Jw[0].T @ Jw[0] + p.Ic2 * Jw[1].T @ Jw[1]
        assert close(leg.M(q), M + np.diag(p.armature), 1e-14)
        gvec = np.array([p.gx, -p.g])  # gravity in (x, z)
        V = lambda z: -sum(m * gvec @ pc for m, pc in zip((p.m1, p.m2), positions(p, z)))  # noqa: E731
        G = np.array([V(q + 1e-30j * e).imag / 1e-30 for e in np.eye(2)])
        assert close(leg.G(q), G, 1e-14)
        assert leg.potential_energy(q) - leg.potential_energy(np.zeros(2)) == pytest.approx(V(q) - V(np.zeros(2)), abs=1e-13)
        assert np.all(np.linalg.eigvalsh(leg.M(q)) > 0)


def test_energy_balance_along_trajectory(leg):
    """(0.2.5)-(0.2.6): ∫ qdᵀ(tau - G - Fv) dt = ΔKE and ∫ qdᵀ(tau - Fv) dt = Δ(KE + V)."""
    tau = lambda t, q: 0.6 * leg.G(q) + np.array([0.8 * np.sin(3 * t), -0.5 * np.cos(5 * t)])  # noqa: E731

    def rhs(t, x):
        q, qd = x[:2], x[2:4]
        u = tau(t, q)
        qdd = leg.forward_dynamics(q, qd, u)
        return np.concatenate([qd, qdd, [qd @ (u - leg.G(q) - leg.Fv(qd)), qd @ (u - leg.Fv(qd))]])

    x0 = np.array([0.3, -0.4, 1.0, -2.0, 0.0, 0.0])
    sol = solve_ivp(rhs, (0, 2.0), x0, method="DOP853", rtol=1e-10, atol=1e-12, dense_output=True)
    assert sol.success
    ke0, v0 = leg.kinetic_energy(x0[:2], x0[2:4]), leg.potential_energy(x0[:2])
    scale = max(leg.kinetic_energy(x[:2], x[2:4]) for x in sol.y.T)
    assert scale > 0.05  # the test moves the leg for real
    for t in np.linspace(0.1, 2.0, 20):
        x = sol.sol(t)
        ke = leg.kinetic_energy(x[:2], x[2:4])
        assert abs(x[4] - (ke - ke0)) <= 1e-8 * scale
        assert abs(x[5] - (ke + leg.potential_energy(x[:2]) - ke0 - v0)) <= 1e-8 * scale


def test_law_rd3_closed_loop_identity():
    """With the nominal model equal to the plant, the law makes the true third-order dynamics give
    s_dot = M⁻¹(-F s - K sat(s/φ) - C s) (0.3.6 with δ = 0): checked through tau_dot."""
    data = ref.read_yaml(PNEUMATIC_LEG)
    params = ref.default_params(data)
    for key in ("J", "B", "E"):  # nominal = true actuator, so that Φ = I and δ = 0
        params[key] = np.array([float(j["actuator"][key]) for j in data["joints"]])
    law = ref.ReferenceLaw(data, params)
    leg_, J, B, E = law.model, params["J"], params["B"], params["E"]
    rng = np.random.default_rng(SEED + 4)
    for q, qd, qdd in states(rng, 50):
        r = rng.normal(size=8)
        u, s = law(np.concatenate([q, qd, qdd]), r)
        tau = leg_.M(q) @ qdd + leg_.C(q, qd) @ qd + leg_.G(q) + leg_.Fv(qd)
        taudot = J * u - B * tau - E * qd
        # tau_dot = M qddd + Mdot qdd + C qdd + Cdot qd + Gdot + Fvdot (§2.4), solved for qddd
        qddd = np.linalg.solve(
            leg_.M(q),
            taudot - leg_.Mdot(q, qd) @ qdd - leg_.C(q, qd) @ qdd - leg_.Cdot(q, qd, qdd) @ qd
            - leg_.Gdot(q, qd) - leg_.Fvdot(qd, qdd),
        )
        L1, L2 = params["lambda1"], params["lambda2"]
        sdot = (qddd - r[6:]) + L1 * (qdd - r[4:6]) + L2 * (qd - r[2:4])
        sat = np.clip(s / params["phi"], -1, 1)
        expect = np.linalg.solve(leg_.M(q), -params["F"] * s - params["K"] * sat - leg_.C(q, qd) @ s)
        assert close(sdot, expect, 1e-9, floor=np.linalg.norm(L2 * (qd - r[2:4])))


def test_law_options_reduce_as_specified():
    """H zero drops exactly Ĥ/J; C zero and constant-diagonal M change the terms they name."""
    data = ref.read_yaml(PNEUMATIC_LEG)
    params = ref.default_params(data)
    leg_ = ref.Leg(ref.params_from_controller(params, data))
    rng = np.random.default_rng(SEED + 5)
    q, qd, qdd = next(states(rng, 1))
    y, r = np.concatenate([q, qd, qdd]), rng.normal(size=8)
    full, s = ref.law_rd3(leg_, params, ref.Options(), y, r)
    no_h, s2 = ref.law_rd3(leg_, params, ref.Options(H="zero"), y, r)
    H = (leg_.Mdot(q, qd) + np.diag(params["B"]) @ leg_.M(q)) @ qdd + (
        leg_.Cdot(q, qd, qdd) + np.diag(params["B"]) @ leg_.C(q, qd) + np.diag(params["E"])
    ) @ qd + leg_.Gdot(q, qd) + leg_.Fvdot(qd, qdd) + params["B"] * (leg_.G(q) + leg_.Fv(qd))
    assert close(full - no_h, H / params["J"], 1e-13) and np.array_equal(s, s2)
    diag = ref.law_rd3(leg_, params, ref.Options(M="constant_diagonal", C="zero", H="zero"), y, r)[0]
    Md = np.diag(np.diag(leg_.M(np.zeros(2))))
    L1, L2 = params["lambda1"], params["lambda2"]
    qddd_r = r[6:] - L1 * (qdd - r[4:6]) - L2 * (qd - r[2:4])
    sat = np.clip(s / params["phi"], -1, 1)
    assert close(diag, (Md @ qddd_r - params["F"] * s - params["K"] * sat) / params["J"], 1e-13)
    sign = ref.law_rd3(leg_, params, ref.Options(switching="sign"), y, r)[0]
    assert close(sign - full, -params["K"] * (np.sign(s) - sat) / params["J"], 1e-12, floor=1e-9)
