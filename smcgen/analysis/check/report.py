"""`smcgen check`: numerical checks of a design over the joint range (sampled, seeded).

Each check gives a :class:`Check` with a status: ``pass``, ``fail`` (the design violates a
condition it needs), ``warn`` (a sufficient condition is not met: the design may still work,
see docs/analysis.md), or ``n/a`` (the robot has no such part). The report's exit code is 0
when nothing fails, 1 otherwise (``strict`` makes warnings count as failures).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np

from ... import actuators
from ...description.perjoint import hurwitz_cubic
from ...description.types import expand
from ...errors import AnalysisError
from ...sim.references import from_section, max_derivatives
from . import advice, loop
from .gainbound import LEMMA_TERMS, gain_bound, gain_bound_along, perturbation_rate
from .result import Check, _mapped, fmt
from .rigcheck import rig_loop, rig_measurements
from .sampling import Box, configurations, rng_of, symmetric, unit_directions

STATUSES = ("pass", "warn", "fail", "n/a")
SKEW_TOL = 1e-9  # relative: Ṁ - 2C is skew to rounding when C is by Christoffel symbols


@dataclass(frozen=True)
class Report:
    robot: str
    samples: int
    seed: int
    checks: tuple[Check, ...]

    def exit_code(self, strict: bool = False) -> int:
        bad = {"fail", "warn"} if strict else {"fail"}
        return 1 if any(c.status in bad for c in self.checks) else 0

    def to_dict(self) -> dict[str, Any]:
        return {"robot": self.robot, "samples": self.samples, "seed": self.seed,
                "checks": [asdict(c) for c in self.checks]}

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, default=_jsonable)

    def to_text(self) -> str:
        width = max(len(c.name) for c in self.checks)
        lines = [f"smcgen check {self.robot}: {self.samples} samples, seed {self.seed}"]
        for c in self.checks:
            lines.append(f"  {c.status.upper():4}  {c.name:<{width}}  {c.summary}")
        counts = {s: sum(c.status == s for c in self.checks) for s in STATUSES}
        lines.append("  " + ", ".join(f"{v} {k}" for k, v in counts.items() if v))
        return "\n".join(lines)


def _jsonable(x: Any) -> Any:
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


# --------------------------------------------------------------------------- model properties


def mass_bounds(robot, q: np.ndarray) -> Check:
    """α0 I < M(q) < α1 I over the sampled q (§1)."""
    eig = np.linalg.eigvalsh(_mapped(robot.functions["M"], q))
    a0, a1 = float(eig[:, 0].min()), float(eig[:, -1].max())
    ok = a0 > 0 and np.isfinite(a1)
    return Check("alpha0, alpha1 (M bounds)", "pass" if ok else "fail",
                 f"{a0:.4g} I < M(q) < {a1:.4g} I" + ("" if ok else ": M is not positive definite"),
                 {"alpha0": a0, "alpha1": a1})


def coriolis_bound(robot, q: np.ndarray, z: np.ndarray) -> Check:
    """‖C(q, z)‖ ≤ α2 ‖z‖: C is linear in z, so unit z suffice."""
    c = _mapped(robot.functions["C"], q, z)
    a2 = float(np.max(np.linalg.norm(c, ord=2, axis=(1, 2))))
    return Check("alpha2 (C bound)", "pass" if np.isfinite(a2) else "fail",
                 f"||C(q, z)|| <= {a2:.4g} ||z||", {"alpha2": a2})


def gravity_bound(robot, q: np.ndarray) -> Check:
    g = _mapped(robot.functions["G"], q)[:, :, 0]
    a3 = float(np.max(np.linalg.norm(g, axis=1)))
    return Check("alpha3 (G bound)", "pass" if np.isfinite(a3) else "fail", f"||G(q)|| <= {a3:.4g}", {"alpha3": a3})


def friction_bound(description) -> Check:
    """‖F_v‖ ≤ α4 + α5 ‖q̇‖ exactly: α4 = ‖f_c‖ (|tanh| ≤ 1), α5 = max f_v."""
    fc = np.array([j.friction.coulomb for j in description.joints])
    fv = np.array([j.friction.viscous for j in description.joints])
    a4, a5 = float(np.linalg.norm(fc)), float(fv.max())
    return Check("alpha4, alpha5 (friction bound)", "pass", f"||Fv|| <= {a4:.4g} + {a5:.4g} ||qd||",
                 {"alpha4": a4, "alpha5": a5})


def skew_symmetry(robot, q: np.ndarray, qd: np.ndarray) -> Check:
    """xᵀ(Ṁ - 2C)x = 0: the relative size of the symmetric part of N = Ṁ - 2C."""
    md = _mapped(robot.functions["Mdot"], q, qd)
    c = _mapped(robot.functions["C"], q, qd)
    nmat = md - 2 * c
    sym = np.linalg.norm(nmat + nmat.transpose(0, 2, 1), axis=(1, 2))
    scale = np.linalg.norm(md, axis=(1, 2)) + 2 * np.linalg.norm(c, axis=(1, 2)) + 1e-300
    worst = float(np.max(sym / scale))
    ok = worst <= SKEW_TOL
    return Check("skew symmetry of Mdot - 2C", "pass" if ok else "fail",
                 f"max ||N + N^T|| / scale = {worst:.2g} (tolerance {SKEW_TOL:g})", {"relative_asymmetry": worst})


# --------------------------------------------------------------------------- loop and gains


def sampled_loop(robot, q: np.ndarray, advise: bool = True) -> Check:
    """max over q of ρ(T_s M(q)⁻¹ Φ F_eff) < 2 (§3.3), Φ from the nominal actuator gain.

    A failure names the joints that limit the radius and proposes per-joint gains that pass,
    rechecked by this function (advise: whether to; not for the recheck itself).
    """
    desc = robot.description
    ts = desc.controller.sample_time
    if desc.controller.switching == "implicit":
        return Check("sampled surface loop (§3.3)", "n/a",
                     "implicit switching (§6.1): the switching term and F s are taken at the next sample of the "
                     "nominal one-step prediction, u_fb = M-hat (s~ - s) / T_s with |v| <= K, so there is no "
                     "explicit gain F + K/phi whose sampled loop could oscillate")
    ratio, f_eff = loop.actuator_gain_ratio(desc), loop.effective_feedback(desc)
    # Each surface loop with its own mass: M itself, or M_PP and the Schur complement (docs/mixed.md).
    masses = loop.loop_masses(_mapped(robot.functions["M"], q), actuators.orders(desc))
    radii = np.array([loop.sampled_loop_radius(m, ts, ratio, f_eff) for m in masses])
    worst = int(np.argmax(radii))
    rho, rho0 = float(radii[worst]), float(radii[0])
    ok = rho < loop.RADIUS_LIMIT
    where = {"sat": "inside the boundary layer (F + K/phi)", "sign": "F (sign law)",
             "super_twisting": "F (super-twisting: the linear part; k1 |s|^1/2 has no finite gain at s = 0, "
                               "its sampled effect is the O(T_s^2) chattering of §6.2)"}[desc.controller.switching]
    summary = (f"max rho(Ts M^-1 Phi F_eff) = {rho:.3g} at q = {fmt(q[worst])} (limit {loop.RADIUS_LIMIT:g}; "
               f"{rho0:.3g} at q = {fmt(q[0])}), F_eff {where}")
    values = {"max_radius": rho, "at_q": q[worst], "radius_at_first_q": rho0, "first_q": q[0],
              "limit": loop.RADIUS_LIMIT, "Phi": ratio, "F_eff": f_eff}
    if not ok and advise:
        names = list(robot.joint_names)
        adv = advice.limit_feedback(masses, ts, ratio, f_eff, advice.TARGET * loop.RADIUS_LIMIT)
        gains = _scaled_gains(desc, adv.factor)
        again = sampled_loop(SimpleNamespace(description=_with_gains(desc, gains), functions=robot.functions,
                                             joint_names=robot.joint_names), q, advise=False)
        said = ", ".join(f"{k} = {fmt(v)}" for k, v in gains.items())
        summary += (f": limited by {advice.named_shares(names, adv.limiting)} at that q; the command will flip sign "
                    f"every sample. Per-joint gains that pass: {said} ("
                    f"F_eff x {fmt(adv.factor)} per joint; rechecked: max rho {again.values['max_radius']:.3g}, {again.status})")
        values.update({"limiting_share": adv.limiting, "proposal": gains, "proposal_radius": again.values["max_radius"],
                       "proposal_status": again.status})
    return Check("sampled surface loop (§3.3)", "pass" if ok else "fail", summary, values)


def _scaled_gains(desc, factor: np.ndarray) -> dict[str, np.ndarray]:
    """The gains whose effective feedback is factor x the file's: F (and K for the sat law, so that
    F + K/phi scales and phi, the accuracy, stays)."""
    ctl, n = desc.controller, len(desc.joints)
    out = {"F": np.array(expand(ctl.F, n)) * factor}
    if ctl.switching == "sat":
        out["K"] = np.array(expand(ctl.K, n)) * factor
    return out


def _with_gains(desc, gains: dict[str, np.ndarray]):
    """The description with these controller gains (lists per joint)."""
    update = {k: [float(x) for x in v] for k, v in gains.items()}
    return desc.model_copy(update={"controller": desc.controller.model_copy(update=update)})


def spr(robot, q: np.ndarray, advise: bool = True) -> Check:
    """Per joint, (p + λ)/(m p² + f p + k) SPR with PD pre-compensation (§3.2): the second-order
    (torque) joints only.

    m = max_q M_jj, f = f_v + F_jj (the feedback on s = ė + λe adds F to the damping),
    k = min_q ∂G_j/∂q_j + F_jj λ_j (gravity stiffness, plus F's stiffness).
    """
    desc = robot.description
    second = [k for k, o in enumerate(actuators.orders(desc)) if o == 2]
    if not second:
        return Check("SPR (p + lambda)/(m p^2 + f p + k)", "n/a",
                     "relative degree 3: the surface is not of the (p + lambda) form of §3.2")
    n = robot.n
    ctl = desc.controller
    lam = np.zeros(n)
    lam[second] = expand(ctl.lambda_, len(second))  # one per torque joint (docs/mixed.md)
    F = np.array(expand(ctl.F, n))
    fv = np.array([j.friction.viscous for j in desc.joints])
    masses = _mapped(robot.functions["M"], q)
    m_max = masses[:, range(n), range(n)].max(axis=0)
    stiff = np.array([_gravity_stiffness(robot, qi) for qi in q]).min(axis=0)
    results = [loop.spr_margin(lam[j], m_max[j], fv[j] + F[j], stiff[j] + F[j] * lam[j]) for j in second]
    ok = all(h for h, _ in results)
    margins = np.array([m for _, m in results])
    sel = np.array(second)
    joints = "" if len(second) == n else f" (torque joints {', '.join(desc.joints[k].name for k in second)})"
    summary = f"lambda < (f_v + F)/max M_jj per joint{joints}: margin (f/m - lambda) = {fmt(margins)} 1/s"
    values = {"margin": margins, "m_max": m_max[sel], "damping": (fv + F)[sel], "stiffness_min": (stiff + F * lam)[sel]}
    if not ok and advise:
        bad = [j for j, (h, _) in zip(second, results) if not h]
        at = masses[:, range(n), range(n)].argmax(axis=0)
        where = "; ".join(f"{robot.joint_names[j]} (max M_jj {m_max[j]:.4g} at q = {fmt(q[at[j]])})" for j in bad)
        proposal = lam.copy()
        proposal[bad] = 0.9 * (fv[bad] + F[bad]) / m_max[bad]
        proposal = proposal[sel]
        again = spr(SimpleNamespace(description=_with_gains(desc, {"lambda_": proposal}), functions=robot.functions,
                                    joint_names=robot.joint_names, control_law=robot.control_law, n=n,
                                    G=robot.G), q, advise=False)
        summary += (f": fails on {where}. Per-joint gains that pass: lambda = {fmt(proposal)} (0.9 (f_v + F)/max M_jj "
                    f"there; or raise F there; rechecked: {again.status})")
        values.update({"failing_joints": [robot.joint_names[j] for j in bad], "proposal": {"lambda": proposal},
                       "proposal_status": again.status})
    return Check("SPR (p + lambda)/(m p^2 + f p + k)", "pass" if ok else "fail", summary, values)


def _gravity_stiffness(robot, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """diag ∂G/∂q (n,) by central differences (the diagonal only is needed)."""
    n = robot.n
    out = np.empty(n)
    for j in range(n):
        dq = np.zeros(n)
        dq[j] = h
        out[j] = (robot.G(q + dq)[j] - robot.G(q - dq)[j]) / (2 * h)
    return out


def observer_hurwitz(description) -> Check:
    """p³ + Γ1 p² + Γ2 p + Γ3 Hurwitz per joint (§4), when the file has an observer or the estimator
    of measured [q, tau] (docs/estimator.md: the same polynomial)."""
    name = "observer polynomial Hurwitz (§4)"
    obs = description.controller.observer or description.controller.estimator
    if obs is None:
        return Check(name, "n/a", "no observer (all state measured)")
    n = len(description.joints)
    g1, g2, g3 = (np.array(expand(g, n), dtype=float) for g in (obs.Gamma1, obs.Gamma2, obs.Gamma3))
    ok = [hurwitz_cubic(a, b, c) for a, b, c in zip(g1, g2, g3)]
    margin = g1 * g2 - g3
    return Check(name, "pass" if all(ok) else "fail",
                 f"Routh: Gamma1 Gamma2 - Gamma3 = {fmt(margin)} (must be > 0, all Gamma > 0)",
                 {"hurwitz": ok, "routh_margin": margin})


def lever_arms(description, samples: int = 2001) -> Check:
    """An actuator's lever arm (hydraulic: J_p(q) = l_a l_b sin(q + θ0)/ℓ) stays away from zero,
    with one sign, over the joint range (§2.2), for the joints whose kind has one."""
    name = "actuator lever arm (§2.2)"
    mins, bad = [], []
    for kind, j in zip(actuators.kinds_of(description), description.joints):
        jp = kind.lever_arm(j, np.linspace(*actuators.joint_range(j), samples))
        if jp is None:
            continue
        peak, low = float(np.max(np.abs(jp))), float(np.min(np.abs(jp)))
        mins.append(low)
        # One sign, and at least 5 % of its peak: B contains J̇_p/J_p and the gain J_p sqrt(.).
        if np.min(jp) * np.max(jp) <= 0 or low < 0.05 * peak:
            bad.append(j.name)
    if not mins:
        return Check(name, "n/a", "no actuator with a lever arm")
    return Check(name, "fail" if bad else "pass",
                 f"min |J_p| over the range = {fmt(mins)} m" + (f"; near zero on {', '.join(bad)}" if bad else ""),
                 {"min_abs_lever_arm": mins})


def linearisation(description, samples: int = 201) -> Check:
    """J, B, E of the kinds that derive them by linearising their plant (a first-principles
    pneumatic cylinder at its null point), per joint at q = 0 and their range over the joint range."""
    name = "actuator linearisation (null point)"
    per_joint: dict[str, list[Any]] = {key: [] for key in ("J", "B", "E", "J_range", "B_range", "E_range")}
    names = []
    for kind, j in zip(actuators.kinds_of(description), description.joints):
        lo, hi = actuators.joint_range(j)
        grid = np.unique(np.r_[np.linspace(lo, hi, samples), 0.0]) if lo <= 0.0 <= hi else np.linspace(lo, hi, samples)
        lin = kind.linearisation(j, grid)
        names.append(j.name)
        for key in ("J", "B", "E"):
            at0 = None if lin is None or not lo <= 0.0 <= hi else float(lin[key][np.argmin(np.abs(grid))])
            per_joint[key].append(at0)
            per_joint[f"{key}_range"].append(None if lin is None else [float(lin[key].min()), float(lin[key].max())])
    if all(v is None for v in per_joint["J_range"]):
        return Check(name, "n/a", "no actuator derives J, B, E by linearisation")
    parts = [f"{n}: J {fmt(per_joint['J'][k])}, B {fmt(per_joint['B'][k])}, E {fmt(per_joint['E'][k])} at q = 0 "
             f"(J over the range {fmt(per_joint['J_range'][k])})"
             for k, n in enumerate(names) if per_joint["J_range"][k] is not None and per_joint["J"][k] is not None]
    return Check(name, "pass", "; ".join(parts), {"joints": names, "linearisation": per_joint})


def _scenario_reference(robot):
    """(reference, duration) of the file's scenario, or None."""
    sc = robot.description.scenario
    if sc is None:
        return None
    q0 = np.array(sc.q0 if sc.q0 is not None else np.zeros(robot.n), dtype=float)
    return from_section(sc.reference, robot.n, q0, robot.joint_names), sc.duration


def gain_k(robot, count: int, rng: np.random.Generator, jerk: np.ndarray | None, motion: str = "limits",
           q: np.ndarray | None = None) -> Check:
    """Configured K against the sampled η of Lemmas 5-6 (a sufficient condition: warn, not fail).

    motion "limits": states over the joint range and the velocity/acceleration limits, |q⃛_r| up
    to `jerk` (default: the scenario reference's largest jerk, else 0); "reference": states on
    the scenario's reference (the task), see :mod:`.gainbound`. q (count, n): the configurations
    of the sampled loop, against whose limit a suggested K above the configured one is set.
    """
    desc = robot.description
    if desc.controller.switching == "super_twisting":
        return super_twisting_gains(robot, count, rng)
    name = "K against eta (Lemmas 5-6)"
    varying = [k.name for k in actuators.present(desc) if k.state_dependent_gain]
    if varying:
        return Check(name, "n/a", f"no bound for {', '.join(varying)} actuators yet (state-dependent input gain)")
    missing = [j.name for j in desc.joints if j.limits.acceleration is None]
    if missing and motion == "limits":
        where = "default_limits.acceleration (or joints.<name>.limits.acceleration)" if desc.source is not None \
            else "limits.acceleration of each joint"
        return Check(name, "n/a", f"needs |qdd| bounds, which joints {', '.join(missing)} do not give: "
                                  f"add {where}, or use --motion reference")
    law = robot.control_law
    if law.ny != law.relative_degree * robot.n:  # e.g. measured [q] with an observer
        return Check(name, "n/a", "the law takes an estimated state (observer): bound not computed")
    scen = _scenario_reference(robot)
    if motion == "reference":
        if scen is None:
            raise AnalysisError("--motion reference needs a scenario section in the robot file")
        b = gain_bound_along(robot, scen[0], scen[1], count, rng)
        where = "states on the scenario reference"
    elif motion == "limits":
        if jerk is None:
            jerk = max_derivatives(*scen)[3] if scen is not None else np.zeros(robot.n)
        b = gain_bound(robot, count, rng, jerk)
        where = "states within the joint limits"
    else:
        raise AnalysisError(f"unknown motion {motion!r} (use 'limits' or 'reference')")
    ok = bool(np.all(b.K >= b.K_needed))
    unc = "declared uncertainty" if desc.uncertainty is not None else "no uncertainty section: nominal error only"
    summary = (f"suggested K >= {fmt(b.K_needed)}, configured {fmt(b.K)} "
               f"({where}, |jerk_r| <= {fmt(b.jerk)}; {unc})")
    values = {"K_needed": b.K_needed, "K": b.K, "eta": b.eta, "jerk": b.jerk, "motion": motion,
              "kappa_terms": list(LEMMA_TERMS), "kappa": b.kappa}
    if not ok:
        short = np.where(b.K < b.K_needed)[0]
        summary += (f": short on {', '.join(robot.joint_names[k] for k in short)} "
                    "(a sufficient condition; F s and the boundary layer may still cope)")
        if q is not None and desc.controller.switching == "sat":
            text, extra = _k_within_loop(robot, q, b.K_needed)
            summary += f"; {text}"
            values.update(extra)
    return Check(name, "pass" if ok else "warn", summary, values)


def _k_within_loop(robot, q: np.ndarray, k_needed: np.ndarray) -> tuple[str, dict[str, Any]]:
    """The suggested K against the sampled loop's limit (sat law): the K it admits with the file's F
    and phi, and where the suggestion exceeds it, the phi (and F) with which both hold, rechecked."""
    desc, n = robot.description, robot.n
    ctl = desc.controller
    F, K, phi = (np.array(expand(v, n), dtype=float) for v in (ctl.F, ctl.K, ctl.phi))
    want = np.maximum(K, k_needed)
    masses = _mapped(robot.functions["M"], q)
    ratio = loop.actuator_gain_ratio(desc)
    adv = advice.limit_feedback(masses, ctl.sample_time, ratio, F + want / phi, advice.TARGET * loop.RADIUS_LIMIT)
    d = (F + want / phi) * adv.factor  # the effective feedback the loop admits, joint by joint
    k_allowed = np.maximum(d - F, 0.0) * phi
    if np.all(want <= k_allowed * (1 + 1e-9)):
        return (f"the sampled loop (§3.3) admits K up to {fmt(k_allowed)} with the file's F and phi",
                {"K_loop_limit": k_allowed})
    limited = adv.factor < 1
    admits = ", ".join(f"{robot.joint_names[j]} K <= {k_allowed[j]:.4g}" for j in np.flatnonzero(limited))
    F_new = np.where(d > F, F, 0.5 * d)  # where F alone uses up the loop's feedback, halve it there
    phi_new = np.maximum(phi, want / (d - F_new))
    gains = {"F": F_new, "K": want, "phi": phi_new}
    again = sampled_loop(SimpleNamespace(description=_with_gains(desc, gains), functions=robot.functions,
                                         joint_names=robot.joint_names), q, advise=False)
    said = ", ".join(f"{k} = {fmt(v)}" for k, v in gains.items())
    return (f"with the file's F and phi the sampled loop (§3.3) admits only {admits} "
            f"(limited by {advice.named_shares(list(robot.joint_names), adv.limiting)}); both hold with {said} "
            f"(a wider boundary layer: rechecked, max rho {again.values['max_radius']:.3g}, {again.status})",
            {"K_loop_limit": k_allowed, "proposal": gains, "proposal_radius": again.values["max_radius"],
             "proposal_status": again.status})


def super_twisting_gains(robot, count: int, rng: np.random.Generator) -> Check:
    """k1 >= 1.5 sqrt(L), k2 >= 1.1 L (Levant, docs/equations.md §6.2), L the declared bound on
    |d/dt (M^-1 δ)| or, without one, its estimate along the scenario reference from the declared
    uncertainty (:func:`.gainbound.perturbation_rate`; a sampled estimate: warn, not fail)."""
    desc = robot.description
    name = "super-twisting gains against L (§6.2)"
    ctl, n = desc.controller, robot.n
    p = robot.default_params()
    k1, k2 = p["k1"], p["k2"]
    scen = _scenario_reference(robot)
    law = robot.control_law
    estimate = None
    if scen is not None and law.ny == law.relative_degree * n:
        estimate = perturbation_rate(robot, scen[0], scen[1], count, rng)
    if ctl.L is not None:
        L, source = np.array(expand(ctl.L, n)), "declared L"
        if estimate is not None:
            source += f" (estimate from the uncertainty along the scenario: {fmt(estimate)})"
    elif estimate is not None:
        L, source = estimate, "L estimated from the declared uncertainty along the scenario reference"
    else:
        return Check(name, "n/a", "no L declared and no scenario to estimate |d/dt (M^-1 delta)| along "
                     "(or the law takes an estimated state): declare L, or a scenario section")
    need1, need2 = 1.5 * np.sqrt(L), 1.1 * L
    ok = bool(np.all(k1 >= need1 * (1 - 1e-12)) and np.all(k2 >= need2 * (1 - 1e-12)))
    summary = (f"Levant's k1 >= 1.5 sqrt(L) = {fmt(need1)}, k2 >= 1.1 L = {fmt(need2)}; configured k1 {fmt(k1)}, "
               f"k2 {fmt(k2)} (L = {fmt(L)}: {source})")
    if not ok:
        summary += ": below Levant's gains (a sufficient condition; F s may still cope)"
    return Check(name, "pass" if ok else "warn", summary,
                 {"L": L, "k1": k1, "k2": k2, "k1_needed": need1, "k2_needed": need2,
                  "L_estimate": estimate, "L_declared": ctl.L is not None})


# --------------------------------------------------------------------------- the report


def run_checks(robot, samples: int = 1000, seed: int = 0, jerk: np.ndarray | None = None,
               motion: str = "limits") -> Report:
    """Every check, over `samples` seeded configurations and motion states (samples >= 1)."""
    if samples < 1:
        raise AnalysisError(f"--samples must be at least 1 (got {samples})")
    desc = robot.description
    rng = rng_of(seed)
    box = Box.of(desc)
    q = configurations(box, samples, rng)
    qd = symmetric(box.qd_max, samples, rng)
    z = unit_directions(robot.n, samples, rng)
    checks = (
        mass_bounds(robot, q),
        coriolis_bound(robot, q, z),
        gravity_bound(robot, q),
        friction_bound(desc),
        skew_symmetry(robot, q, qd),
        sampled_loop(robot, q),
        rig_loop(robot, q),
        spr(robot, q),
        observer_hurwitz(desc),
        lever_arms(desc),
        linearisation(desc),
        gain_k(robot, samples, rng, jerk, motion, q),
        rig_measurements(desc),
    )
    return Report(desc.name, samples, seed, checks)
