"""A suggested lower bound for K from the declared uncertainty (Lemmas 5-6, docs/equations.md §3.1).

On the surface (s = 0) the closed loop is M ṡ + C s = -Φ F s - Φ K sat(s/φ) + δ with

    relative degree 3:  δ = Φ (M̂ q⃛_r + Ĉ q̈_r + Ĥ) - (M q⃛_r + C q̈_r + H)
    relative degree 2:  δ = (M̂ - M) q̈_r + (Ĉ - C) q̇_r + Ĝ - G + F̂_v - F_v

and V̇ < 0 outside the boundary layer needs Φ_jj K_jj ≥ |δ_j|. Lemmas 5-6 bound |δ| by
η = κ0 + κ1‖q̇‖ + κ2‖q̇‖² + κ3‖q̈‖ + α2‖q̇‖‖q̈_r‖ + α1‖q⃛_r‖ over the motion limits; here η is
estimated by sampling instead of by the κ's: motion states uniform in the joint range and
the velocity/acceleration limits (q̈_r = q̈ on the surface, |q⃛_r| up to the reference's jerk), each
paired with a plant drawn in the declared uncertainty box (half of them at its vertices).

Both sides are evaluated with the controller's own law (CasADi): the nominal one as generated,
and the same law built with the true structure and given the drawn plant parameters, with the
reference set to the state itself so that e = ė = ë = 0 and the law returns exactly the model
terms (F s and K sat(s/φ) vanish).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ... import actuators
from ...control.law import Law, build_law
from ...description.schema import Nominal
from ..uncertainty import draw_factors, plant_factors
from .sampling import Box, configurations, symmetric

Params = dict[str, np.ndarray]  # law field name -> value


@dataclass(frozen=True)
class GainBound:
    """Per joint (n,): eta = max sampled |δ_j|, K_needed = max |δ_j| / Φ_jj, K the configured gain."""

    eta: np.ndarray
    K_needed: np.ndarray
    K: np.ndarray
    jerk: np.ndarray  # the |q⃛_r| bound used (n,)
    samples: int
    kappa: np.ndarray | None = None  # (n, 6) coefficients of LEMMA_TERMS fitted over the samples


# The terms of η in Lemmas 5-6 (q̈_r = q̈ on the surface, so the α2 term is ‖q̇‖‖q̈‖).
LEMMA_TERMS = ("1", "|qd|", "|qd|^2", "|qdd|", "|qd| |qdd_r|", "|qddd_r|")


def lemma_features(qd: np.ndarray, qdd: np.ndarray, jerk: np.ndarray) -> np.ndarray:
    """(count, 6): the LEMMA_TERMS at each sample (Euclidean norms of (count, n) rows)."""
    v, a, j = (np.linalg.norm(x, axis=1) for x in (qd, qdd, jerk))
    return np.column_stack([np.ones_like(v), v, v**2, a, v * a, j])


def fit_kappa(features: np.ndarray, bound: np.ndarray) -> np.ndarray:
    """Non-negative κ (6,) with features @ κ >= bound at every sample, smallest on average:
    the Lemma's form η = κ0 + κ1‖q̇‖ + ... fitted as an envelope of the sampled |δ_j| (a linear
    programme). NaN when the solver fails."""
    from scipy.optimize import linprog

    scale = np.maximum(features.max(axis=0), 1e-12)  # conditioning: every column in [0, 1]
    f = features / scale
    res = linprog(f.mean(axis=0), A_ub=-f, b_ub=-bound, bounds=[(0, None)] * f.shape[1], method="highs")
    return res.x / scale if res.success else np.full(f.shape[1], np.nan)


def truth_law(robot) -> Law:
    """The law built with the true model's structure (no reduced nominal options)."""
    desc = robot.description
    full = desc.model_copy(update={"controller": desc.controller.model_copy(update={"nominal": Nominal()})})
    return build_law(full, robot.kinematics)


def _evaluate(law: Law, y: np.ndarray, ref: np.ndarray, params: list[Params]) -> np.ndarray:
    """u_raw (count, n) of `law` at y (count, ny), ref (count, nref), one parameter set per row."""
    count = y.shape[0]
    mapped = law.function.map(count)
    args = [np.column_stack([np.asarray(p[f.name], dtype=float).reshape(f.size) for p in params])
            for f in law.layout.fields]
    # A law with state (super-twisting's w) is evaluated at w = 0: on the surface its switching
    # term is then zero, like every other law's, and u_raw is the model terms alone.
    state = [np.zeros((law.state, count))] if law.state else []
    u = mapped(y.T, ref.T, *state, *args)[0]
    return np.asarray(ca.DM(u).full()).T


def _law_params(law: Law, values: Params) -> Params:
    """The law's field values: defaults (gains, limits) overridden by `values` where named."""
    out = {f.name: np.array(f.default, dtype=float) for f in law.layout.fields}
    out.update({k: v for k, v in values.items() if k in out})
    return out


def truth_values(robot, p: np.ndarray) -> Params:
    """The truth law's field values for the plant parameter vector p (np,) (smcgen.model.plant):
    the rigid body by name, the actuators' nominal parameters from their physical ones."""
    desc = robot.description
    fields = {name: p[a : a + s] for name, (a, s) in robot.plant.layout.offsets().items()}
    physical = actuators.per_joint(desc, fields, "physical")
    nominal = actuators.fields_of(desc, actuators.nominal_of(desc, physical), "nominal")
    return {**fields, **{k: np.array(v, dtype=float) for k, v in nominal.items()}}


def model_error(robot, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, jerk: np.ndarray,
                plants: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """δ and Φ (count, n) each, on the surface at states q, qd, qdd (count, n), q⃛_r = jerk
    (count, n), against one true plant parameter vector (np,) per state (see the module doc)."""
    count = q.shape[0]
    nominal, truth = robot.control_law, truth_law(robot)
    y = np.hstack([q, qd, qdd][: nominal.ny // q.shape[1]])  # (q, qd[, qdd]): what the law measures
    ref = np.hstack([q, qd, qdd, jerk])  # e = ė = ë = 0: s = 0, q̈_r = q̈, q⃛_r = jerk (RD3)
    nominal_params = _law_params(nominal, {})
    true_params = [truth_values(robot, p) for p in plants]
    u_nom = _evaluate(nominal, y, ref, [nominal_params] * count)
    u_true = _evaluate(truth, y, ref, [_law_params(truth, v) for v in true_params])
    # The law divides its model terms by the constant input gain g (1 for direct torque), so
    # δ = Φ (ĝ u_nom) - g u_true = g (u_nom - u_true), with Φ = g / ĝ.
    g_true, g_nom = np.ones_like(u_nom), np.ones_like(u_nom)
    desc = robot.description
    groups = {par.name: idx for par, idx in actuators.grouped(desc, "nominal")}
    for k, kind in enumerate(actuators.kinds_of(desc)):
        gain = kind.gain_parameter
        if gain is not None:
            i = groups[gain].index(k)
            g_true[:, k] = [v[gain][i] for v in true_params]
            g_nom[:, k] = nominal_params[gain][i]
    return g_true * (u_nom - u_true), g_true / g_nom


def gain_bound(robot, count: int, rng: np.random.Generator, jerk: np.ndarray) -> GainBound:
    """Sampled estimate of η and of the K it needs (see the module doc); jerk (n,) bounds |q⃛_r|."""
    desc, n = robot.description, robot.n
    box = Box.of(desc)
    q = configurations(box, count, rng)
    qd = symmetric(box.qd_max, count, rng)
    qdd = symmetric(box.qdd_max, count, rng)
    jerk = np.asarray(jerk, dtype=float)
    j = symmetric(jerk, count, rng) if np.any(jerk > 0) else np.zeros((count, n))
    half = count // 2
    factors = draw_factors(desc, half, rng, vertices=True) + draw_factors(desc, count - half, rng)
    delta, gain_ratio = model_error(robot, q, qd, qdd, j, [robot.plant.params(factors=plant_factors(f)) for f in factors])
    feats = lemma_features(qd, qdd, j)
    return GainBound(
        eta=np.max(np.abs(delta), axis=0),
        K_needed=np.max(np.abs(delta) / gain_ratio, axis=0),
        K=_configured_k(robot),
        jerk=jerk,
        samples=count,
        kappa=np.array([fit_kappa(feats, np.abs(delta[:, k])) for k in range(n)]),
    )


def _configured_k(robot) -> np.ndarray:
    """K (n,) as configured; NaN for super-twisting, which has no K (its gains are k1, k2)."""
    if "K" not in robot.control_law.layout.offsets():
        return np.full(robot.n, np.nan)
    return np.array(robot.control_law.layout.vector({})[_offset(robot, "K")], dtype=float)


def perturbation_rate(robot, reference, duration: float, count: int, rng: np.random.Generator,
                      h: float = 1e-4) -> np.ndarray:
    """Sampled max |d/dt (M^-1 δ)_j| (n,) along the reference: super-twisting's L (docs/equations.md §6.2).

    On the surface the loop tracks the reference, so δ(t) is taken at the reference state x_d(t)
    (as :func:`gain_bound_along`) for a plant drawn in the declared uncertainty box (half at its
    vertices), and differentiated in time by central differences of step h with the same plant;
    M is the robot file's M(q_d(t)).
    """
    desc = robot.description
    ts = rng.uniform(h, duration - h, size=count)
    both = np.concatenate([ts - h, ts + h])
    n = robot.n
    states = np.array([np.stack([np.broadcast_to(v, (n,)) for v in reference(float(t))]) for t in both])  # (2 count, 4, n)
    half = count // 2
    factors = draw_factors(desc, half, rng, vertices=True) + draw_factors(desc, count - half, rng)
    plants = [robot.plant.params(factors=plant_factors(f)) for f in factors]
    delta, _ = model_error(robot, states[:, 0], states[:, 1], states[:, 2], states[:, 3], plants + plants)
    mass = np.asarray(ca.DM(robot.functions["M"].map(2 * count)(states[:, 0].T)).full())  # (n, 2 count n)
    masses = mass.reshape(n, 2 * count, n).transpose(1, 0, 2)
    d = np.linalg.solve(masses, delta[..., None])[..., 0]
    return np.max(np.abs(d[count:] - d[:count]) / (2 * h), axis=0)


def _offset(robot, name: str) -> slice:
    a, size = robot.control_law.layout.offsets()[name]
    return slice(a, a + size)


def gain_bound_along(robot, reference, duration: float, count: int, rng: np.random.Generator) -> GainBound:
    """As :func:`gain_bound`, with the states on the reference itself at uniform random times:
    the K that the declared task needs when tracking it, rather than the whole motion box."""
    desc, n = robot.description, robot.n
    ts = rng.uniform(0.0, duration, size=count)
    states = np.array([np.stack(reference(float(t))) for t in ts])  # (count, 4, n)
    half = count // 2
    factors = draw_factors(desc, half, rng, vertices=True) + draw_factors(desc, count - half, rng)
    delta, gain_ratio = model_error(robot, states[:, 0], states[:, 1], states[:, 2], states[:, 3],
                                    [robot.plant.params(factors=plant_factors(f)) for f in factors])
    feats = lemma_features(states[:, 1], states[:, 2], states[:, 3])
    return GainBound(
        kappa=np.array([fit_kappa(feats, np.abs(delta[:, k])) for k in range(n)]),
        eta=np.max(np.abs(delta), axis=0),
        K_needed=np.max(np.abs(delta) / gain_ratio, axis=0),
        K=_configured_k(robot),
        jerk=np.max(np.abs(states[:, 3]), axis=0),
        samples=count,
    )
