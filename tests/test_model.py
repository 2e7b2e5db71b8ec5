"""smcgen's true model (smcgen.load) against the independent closed form and physics.

At 200 seeded random states: M, C, G, Fv, their time derivatives and forward dynamics equal the
closed form of tests/reference/leg.py to 1e-12 (norm-wise relative); the time derivatives agree
with central finite differences of smcgen's own M, C, G, Fv; Mdot - 2C is skew; and the energy
balance (0.2.5)-(0.2.6) holds along a DOP853 trajectory of smcgen's dynamics.

Besides the shipped legs, a "rich" leg switches on every term the examples leave at zero
(Coulomb friction, armature, gravity with x and y parts, off-axis inertia products and offsets
along the joint axis, which the planar closed form says must not matter).
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from scipy.integrate import solve_ivp

import smcgen
from reference import leg as ref
from robots import LEGS, PNEUMATIC_LEG

SEED = 7
N_STATES = 200


def rich_leg_data() -> dict:
    data = yaml.safe_load(PNEUMATIC_LEG.read_text())
    data["name"] = "rich_leg"
    data["gravity"] = [1.5, 0.4, -9.7]
    j1, j2 = data["joints"]
    j1["friction"] = {"viscous": 0.05, "coulomb": 0.2, "coulomb_eps": 0.05}
    j2["friction"] = {"viscous": 0.03, "coulomb": 0.1, "coulomb_eps": 0.02}
    j1["armature"], j2["armature"] = 0.01, 0.02
    j1["body"]["com"] = [0, 0.02, -0.14]
    j2["xyz"] = [0, 0.05, -0.30]
    j2["body"]["inertia"] = {"ixx": 0.0052, "iyy": 0.0061, "izz": 0.0012, "ixy": 1e-4, "iyz": -2e-4}
    return data


@pytest.fixture(scope="module", params=[*LEGS, "rich_leg"])
def pair(request, builds, tmp_path_factory):
    """(smcgen model, closed form) of one robot file."""
    if request.param == "rich_leg":
        path = tmp_path_factory.mktemp("rich") / "rich_leg.yaml"
        path.write_text(yaml.safe_dump(rich_leg_data()))
        return smcgen.load(path), ref.Leg(ref.params_from_file(path))
    return builds.model(request.param), ref.Leg(ref.params_from_file(builds.path(request.param)))


def random_states(seed: int, count: int = N_STATES):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield rng.uniform(-np.pi, np.pi, 2), rng.uniform(-5, 5, 2), rng.uniform(-100, 100, 2)


def rel_err(a, b, floor: float = 1e-9) -> float:
    """‖a - b‖ / (‖b‖ + floor)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.linalg.norm(a - b) / (np.linalg.norm(b) + floor))


def test_rich_leg_is_really_richer():
    p = ref.params_from_file(rich_leg_data())
    assert p.gx != 0 and np.all(p.coulomb > 0) and np.all(p.armature > 0)


def test_terms_equal_closed_form(pair):
    model, leg = pair
    worst: dict[str, float] = {}
    for q, qd, qdd in random_states(SEED):
        tau = leg.M(q) @ qdd + leg.C(q, qd) @ qd + leg.G(q) + leg.Fv(qd)
        checks = {
            "M": (model.M(q), leg.M(q)),
            "C": (model.C(q, qd), leg.C(q, qd)),
            "G": (model.G(q), leg.G(q)),
            "Fv": (model.Fv(qd), leg.Fv(qd)),
            "Mdot": (model.Mdot(q, qd), leg.Mdot(q, qd)),
            "Cdot": (model.Cdot(q, qd, qdd), leg.Cdot(q, qd, qdd)),
            "Gdot": (model.Gdot(q, qd), leg.Gdot(q, qd)),
            "Fvdot": (model.Fvdot(qd, qdd), leg.Fvdot(qd, qdd)),
            "forward_dynamics": (model.forward_dynamics(q, qd, tau), qdd),
        }
        for name, (a, b) in checks.items():
            worst[name] = max(worst.get(name, 0.0), rel_err(a, b))
    bad = {k: v for k, v in worst.items() if not v <= 1e-12}
    assert not bad, f"relative error above 1e-12: {bad}"


def test_time_derivatives_against_central_differences(pair):
    """Along random directions: d/dt M(q(t)) etc. by central differences of smcgen's own terms."""
    model, _ = pair
    h = 1e-5
    for q, qd, qdd in random_states(SEED + 1, 50):
        fd = lambda f, *dirs: (f(*(x + h * d for x, d in dirs)) - f(*(x - h * d for x, d in dirs))) / (2 * h)  # noqa: E731
        assert rel_err(model.Mdot(q, qd), fd(model.M, (q, qd)), 1.0) <= 1e-8
        assert rel_err(model.Cdot(q, qd, qdd), fd(model.C, (q, qd), (qd, qdd)), 1.0) <= 1e-8
        assert rel_err(model.Gdot(q, qd), fd(model.G, (q, qd)), 1.0) <= 1e-8
        fdv = (model.Fv(qd + 1e-7 * qdd) - model.Fv(qd - 1e-7 * qdd)) / 2e-7  # tanh(qd/eps) is steep
        assert rel_err(model.Fvdot(qd, qdd), fdv, 1.0) <= 1e-7


def test_skew_symmetry_and_positive_mass(pair):
    model, _ = pair
    rng = np.random.default_rng(SEED + 2)
    for q, qd, _ in random_states(SEED + 2):
        M = model.M(q)
        assert np.array_equal(M, M.T) or rel_err(M, M.T) <= 1e-15
        assert np.linalg.eigvalsh(M)[0] > 0
        S = model.Mdot(q, qd) - 2 * model.C(q, qd)
        assert np.linalg.norm(S + S.T) <= 1e-13 * (np.linalg.norm(S) + 1)
        x = rng.normal(size=2)
        assert abs(x @ S @ x) <= 1e-13 * (np.linalg.norm(S) * (x @ x) + 1)


def test_energy_balance_along_trajectory(pair):
    """(0.2.5)-(0.2.6) with smcgen's dynamics only: ∫ qdᵀ(tau - G - Fv) dt = ΔKE, KE = ½ qdᵀ M qd."""
    model, _ = pair
    tau = lambda t, q: 0.6 * model.G(q) + np.array([0.8 * np.sin(3 * t), -0.5 * np.cos(5 * t)])  # noqa: E731

    def rhs(t, x):
        q, qd = x[:2], x[2:4]
        u = tau(t, q)
        return np.concatenate([qd, model.forward_dynamics(q, qd, u), [qd @ (u - model.G(q) - model.Fv(qd))]])

    ke = lambda x: 0.5 * x[2:4] @ model.M(x[:2]) @ x[2:4]  # noqa: E731
    x0 = np.array([0.3, -0.4, 1.0, -2.0, 0.0])
    sol = solve_ivp(rhs, (0, 1.5), x0, method="DOP853", rtol=1e-10, atol=1e-12, t_eval=np.linspace(0, 1.5, 16))
    assert sol.success
    scale = max(ke(x) for x in sol.y.T)
    assert scale > 0.05
    errors = [abs(x[4] - (ke(x) - ke(x0))) / scale for x in sol.y.T]
    assert max(errors) <= 1e-8, f"energy balance off by {max(errors):.3g} of the peak kinetic energy"
