"""check's rig rows (docs/rig.md): the sampled loop on the rig's valves and delays (the whole loop
linearised for the sat law, rigmap.py; the scalar surface loop per joint otherwise, rigloop.py),
and what a rig can measure."""

from __future__ import annotations

import numpy as np

from ... import actuators
from ...control.law import build_law
from ...description.types import expand
from ...rig import rig_of
from . import loop, rigloop, rigmap
from .result import Check, _mapped, fmt


def rig_loop(robot, q: np.ndarray) -> Check:
    """The sampled loop on the rig: with the sat law the whole loop linearised (rigmap.py:
    plant, law, valves, delays), else the scalar surface loop per joint (rigloop.py)."""
    desc = robot.description
    name = "sampled surface loop on the rig"
    fx = rig_of(desc)
    if fx.valve is None and not fx.delayed:
        return Check(name, "n/a", "no valve or delay in the rig section (the loop above is the whole story)")
    ctl = desc.controller
    if ctl.switching == "implicit":
        return Check(name, "n/a", "implicit switching (§6.1): no explicit gain F + K/phi to destabilise; "
                     "simulate the rig (smcgen simulate) for its figures")
    if ctl.observer is not None:
        return Check(name, "n/a", "the law takes the observer's estimate (§4): its surface loop closes through the "
                     "observer's model, the rig's valve and delay only through the observer's correction; "
                     "simulate the rig (smcgen simulate) for its figures")
    if ctl.switching == "sat" and ctl.estimator is None:
        return _rig_loop_linearised(robot, fx, name)
    return _rig_loop_scalar(robot, q, fx, name)


def _rig_loop_linearised(robot, fx, name: str) -> Check:
    """Fails when the linearised loop's spectral radius at rest is 1 or more; names the joints
    whose own valve and delay (the others ideal) already make it so."""
    desc = robot.description
    law = robot.control_law if hasattr(robot, "control_law") else build_law(desc, robot.kinematics)
    q0 = _rest_position(desc)
    lmap, _ = rigmap.loop_map(robot, law, fx, q0)
    rho = lmap.radius(1.0)
    lo, hi = lmap.stable_range()
    ok = rho < 1.0
    values = {"spectral_radius": rho, "stable_gain_range": [lo, hi] if np.isfinite(hi) else None,
              "rig": fx.describe(), "at_q": q0}
    where = f"the whole sampled loop at rest at q = {fmt(q0)}"
    if ok:
        values["margin"] = hi
        return Check(name, "pass", f"{fx.describe()}: {where} is stable (spectral radius {rho:.4g}); gain margin "
                     f"{hi:.3g} (stable for F, K x [{lo:.3g}, {hi:.3g}])", values)
    culprits = [robot.joint_names[j] for j in range(fx.n) if _joint_unstable(robot, law, fx, j, q0)]
    values["margin"] = hi if hi < 1.0 else None  # no smaller gain is stable (None: JSON null)
    values["joints"] = culprits
    if len(culprits) == 1:
        said = f"joint {culprits[0]}: its valve/delay alone makes it so"
    elif culprits:
        said = f"joints {', '.join(culprits)}: each one's valve/delay alone makes it so"
    else:
        said = "no joint's valve/delay alone does: their combination"
    margin = "none below 1" if values["margin"] is None else format(values["margin"], ".3g")
    fix = (f"lower F_eff by {1 / hi:.2g}x or more (F, K, or a wider phi; stable for F, K x [{lo:.3g}, {hi:.3g}])"
           if hi < 1.0 else f"F, K x [{lo:.3g}, {hi:.3g}] is stable" if np.isfinite(hi) else
           "no gain factor in [1/16, 8] is stable")
    return Check(name, "fail", f"{fx.describe()}: {where} is unstable (spectral radius {rho:.4g}, gain margin "
                 f"{margin}); {said}: the command will limit-cycle; {fix}, or use switching: implicit", values)


def _joint_unstable(robot, law, fx, j: int, q0: np.ndarray) -> bool:
    """True when joint j's valve and delay alone (every other joint ideal) destabilise the loop."""
    alone = fx.joint(j)
    if alone.valve is None and not alone.delayed:
        return False
    return rigmap.loop_map(robot, law, alone, q0)[0].radius(1.0) >= 1.0


def _rest_position(desc) -> np.ndarray:
    """q0 of the file's scenario (zeros without one): where the loop is linearised."""
    n = len(desc.joints)
    scen = getattr(desc, "scenario", None)
    q0 = getattr(scen, "q0", None) if scen is not None else None
    return np.zeros(n) if q0 is None else np.asarray(q0, dtype=float)


def _rig_loop_scalar(robot, q: np.ndarray, fx, name: str) -> Check:
    """The scalar surface loop per joint: max ρ below each joint's a_c (sign, super-twisting, estimator)."""
    desc = robot.description
    ts = desc.controller.sample_time
    ratio, f_eff = loop.actuator_gain_ratio(desc), loop.effective_feedback(desc)
    masses = loop.loop_masses(_mapped(robot.functions["M"], q), actuators.orders(desc))  # as sampled_loop
    rho = float(max(loop.sampled_loop_radius(m, ts, ratio, f_eff) for m in masses))
    gains = rigloop.joint_critical_gains(ts, fx)
    j = int(np.argmin(gains))
    a_c = float(gains[j])
    margin = a_c / rho
    ok = margin > 1.0
    valve = None if fx.valve is None else fx.valve.joint(j)
    zeta = rigloop.damping(rho, ts, valve, float(fx.delay[j]))
    summary = (f"{fx.describe()}: stable for rho(Ts M^-1 Phi F_eff) < {a_c:.3g} (2 without the rig; joint "
               f"{robot.joint_names[j]}'s valve/delay the tightest); max rho {rho:.3g}: gain margin {margin:.3g}, "
               f"damping {zeta:.2g}")
    status = "pass" if ok else "fail"
    if ok and zeta < rigloop.LIGHT_DAMPING:
        status = "warn"
        summary += (f" (lightly damped, below {rigloop.LIGHT_DAMPING:g}: the command may still limit-cycle "
                    "once it saturates; simulate the rig)")
    if not ok:
        failing = [robot.joint_names[k] for k in range(fx.n) if gains[k] < rho]
        summary += (f": the surface loop is unstable inside the boundary layer (joints {', '.join(failing)}), the "
                    f"command will limit-cycle; lower F_eff by {1 / margin:.2g}x or more (F, K, or a wider phi), or "
                    "use switching: implicit")
    return Check(name, status, summary, {"critical_radius": a_c, "max_radius": rho, "margin": margin,
                                         "rig": fx.describe(), "damping_at_max_radius": zeta,
                                         "critical_radius_per_joint": gains})


def rig_measurements(description) -> Check:
    """What a rig measures: encoders (q) and, on fluid-power joints, pressures (τ); an observer's
    boundary layer coarser than one encoder count."""
    name = "measurements a rig has"
    ctl = description.controller
    fluid = [j.name for j, k in zip(description.joints, actuators.kinds_of(description)) if k.state is not None]
    notes = []
    direct = [b for b in ctl.measured if b in ("qd", "qdd")]
    if fluid and direct:
        notes.append(f"measured {', '.join(direct)} directly on fluid-power joints ({', '.join(fluid)}): a rig has "
                     "encoders (q) and chamber pressures (tau), not velocity or acceleration sensors; "
                     "differenced encoder counts break this law (docs/rig.md): measure [q] with the observer")
    fx = rig_of(description)
    if ctl.observer is not None and fx.encoder_step is not None:
        phi = np.array(expand(ctl.observer.phi, len(description.joints)))
        small = phi < fx.encoder_step
        if np.any(small):
            notes.append(f"observer.phi {fmt(phi)} is below one encoder count {fmt(fx.encoder_step)} "
                         "(rig.encoder): its switching term will chatter on the quantisation; widen phi")
    if not notes:
        return Check(name, "pass", "measures what a rig has" + (" (boundary layer above one encoder count)"
                                                              if fx.encoder_step is not None else ""))
    return Check(name, "warn", "; ".join(notes))
