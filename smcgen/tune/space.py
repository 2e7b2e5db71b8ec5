"""The search space of `smcgen tune`: the law's gains as a box in log space, and the theory's constraints.

The gains are found generically: every run-time parameter field of the law
(smcgen.control.params) that is also a key of the file's `controller` section and that the law's
outputs (the command, or a state it carries: super-twisting's w) actually depend on, checked on
the CasADi law (the `sign` and `implicit` laws never read `phi`). So Λ1, Λ2 (or Λ), F, K, φ for
sat, k1, k2 for super-twisting, and any gain a new law adds to the layout and the section, without
a change here. The observer's gains (a section of
their own) and the command range u_min, u_max (the hardware's) are not tuned.

A candidate is z (d,), one entry per gain entry: gain = file value × exp(z), z in
[−ln range, ln range]. Log space keeps every gain positive, which with diagonal gains is also
what makes the surface Hurwitz (s = ë + Λ1 ė + Λ2 e: p² + λ1 p + λ2 per joint; s = ė + Λ e: p + λ).
The sampled-loop condition of docs/equations.md §3.3 is the constraint for the explicit laws: max over
sampled q of ρ(T_s M(q)⁻¹ Φ F_eff) ≤ (1 − margin) × 2, F_eff as smcgen check takes it (F + K/φ for
the sat law, F for sign and super-twisting); the implicit law has none (§6.1). With a rig whose
valve or delay is in the loop, the limit 2 becomes the rig loop's critical gain (docs/rig.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..analysis.check.loop import RADIUS_LIMIT, actuator_gain_ratio, effective_feedback, loop_masses
from ..analysis.check.rigloop import joint_critical_gains
from ..analysis.check.sampling import Box, configurations
from ..analysis.uncertainty import RIG_PREFIX, half_widths
from ..rig import rig_of
from ..description.types import expand
from ..errors import AnalysisError

# The gains the §3.3 radius is proportional to when scaled together (F_eff = F + K/φ, or F).
LOOP_GAINS = ("F", "K")

# Joint configurations the §3.3 radius is maximised over (seeded: the same for every candidate).
RADIUS_SAMPLES = 200


@dataclass(frozen=True)
class Gain:
    """One tuned parameter field: its name in the params layout and the controller section, (size,) start."""

    name: str
    key: str  # the key in the robot file's controller section ('lambda' for the layout's 'lambda')
    start: np.ndarray  # (size,) the file's values


def controller_keys(controller) -> dict[str, str]:
    """YAML key -> attribute of the controller section (pydantic aliases: 'lambda' -> 'lambda_')."""
    return {(f.alias or name): name for name, f in type(controller).model_fields.items()}


def law_gains(robot) -> list[Gain]:
    """The law's tunable gains, in layout order (see the module doc)."""
    ctl = robot.description.controller
    keys = controller_keys(ctl)
    law = robot.control_law
    fn = law.function
    out = []
    for fld in law.layout.fields:
        if fld.name not in keys or getattr(ctl, keys[fld.name]) is None:
            continue
        if all(fn.sparsity_jac(fn.index_in(fld.name), k).nnz() == 0 for k in range(fn.n_out())):
            continue  # the law never reads it (phi under the sign law); any output counts (k2 moves w)
        # fld.size: n, or the joints of one order for a mixed robot's surface gains (docs/mixed.md).
        out.append(Gain(fld.name, fld.name, np.array(expand(getattr(ctl, keys[fld.name]), fld.size), dtype=float)))
    return out


@dataclass(frozen=True)
class Space:
    """The box of log-factors on the gains, and the sampled-loop constraint."""

    gains: tuple[Gain, ...]
    log_range: float  # z in [-log_range, log_range]
    radius_max: float  # the §3.3 limit with margin
    description: Any  # the robot description (its law and the gains not tuned)
    sample_time: float
    gain_ratio: np.ndarray  # (n,) Φ
    minv: np.ndarray  # (count, n, n) M(q)⁻¹ at the sampled q

    @property
    def dim(self) -> int:
        return sum(g.start.size for g in self.gains)

    def lower(self) -> np.ndarray:
        return np.full(self.dim, -self.log_range)

    def upper(self) -> np.ndarray:
        return np.full(self.dim, self.log_range)

    def values(self, z: np.ndarray) -> dict[str, np.ndarray]:
        """The gains (name -> (size,)) of a candidate z (d,)."""
        z = np.clip(np.asarray(z, dtype=float), -self.log_range, self.log_range)
        out, at = {}, 0
        for g in self.gains:
            out[g.name] = g.start * np.exp(z[at : at + g.start.size])
            at += g.start.size
        return out

    def start_values(self) -> dict[str, np.ndarray]:
        return {g.name: g.start.copy() for g in self.gains}

    def point(self, values: dict[str, np.ndarray]) -> np.ndarray:
        """z (d,) of given gains (the inverse of values)."""
        return np.concatenate([np.log(np.asarray(values[g.name], dtype=float) / g.start) for g in self.gains])

    def radius(self, values: dict[str, np.ndarray]) -> float:
        """max over the sampled q of ρ(T_s M⁻¹ Φ F_eff) (§3.3) for these gains, F_eff as smcgen check
        takes it for the file's law (loop.effective_feedback); gains not in values are the file's."""
        ctl = self.description.controller
        keys = controller_keys(ctl)
        update = {keys[k]: [float(x) for x in np.atleast_1d(v)] for k, v in values.items()}
        desc = self.description.model_copy(update={"controller": ctl.model_copy(update=update)})
        f_eff = effective_feedback(desc)
        a = self.sample_time * self.minv * (self.gain_ratio * f_eff)[None, None, :]
        return float(np.max(np.abs(np.linalg.eigvals(a))))

    @property
    def explicit(self) -> bool:
        """Whether the §3.3 condition applies: not to the implicit law (smcgen check says n/a: F s
        and the switching term are taken at the next sample of the nominal prediction, §6.1)."""
        return self.description.controller.switching != "implicit"

    def loop_start(self) -> np.ndarray:
        """z (d,) where the search's mean starts: 0 (the file's gains), unless their §3.3 radius is past
        the limit (a rig's valve or delay lowered it below the file's design, docs/rig.md); then the
        gains F_eff is linear in (F, and K for sat: F + K/φ) scaled down by the common factor that
        brings the radius to the limit, the lower surface-loop bandwidth the rig loop's critical gain
        asks for (`smcgen check`'s "lower F_eff by ...x"). Other gains, and φ, stay the file's."""
        z = np.zeros(self.dim)
        if not self.explicit:
            return z
        rho = self.radius(self.start_values())
        if not rho > self.radius_max:
            return z
        shrink = max(float(np.log(0.999 * self.radius_max / rho)), -self.log_range)  # 0.999: room for rounding
        at = 0
        for g in self.gains:
            if g.name in LOOP_GAINS:
                z[at : at + g.start.size] = shrink
            at += g.start.size
        return z

    def feasible(self, values: dict[str, np.ndarray]) -> tuple[bool, float]:
        """(within the constraints, radius): gains positive and finite, radius ≤ radius_max (explicit
        laws; the radius is nan for the implicit law)."""
        if not all(np.all(np.isfinite(v) & (v > 0)) for v in values.values()):
            return False, float("inf")
        if not self.explicit:
            return True, float("nan")
        rho = self.radius(values)
        return rho <= self.radius_max, rho


def rig_radius_limit(description) -> float:
    """The §3.3 radius limit with the file's rig in the loop (smcgen.analysis.check.rigloop): 2
    without valve or delay (or with an observer law); with them their critical gain, at the slowest
    valve and the longest delay that `uncertainty.rig` allows."""
    fx = rig_of(description)
    if (fx.valve is None and not fx.delayed) or description.controller.observer is not None:
        return RADIUS_LIMIT  # an observer law's surface loop closes through its model (smcgen check: n/a)
    r = half_widths(description)
    worst = lambda key: float(np.max(r.get(RIG_PREFIX + key, np.zeros(1))))  # noqa: E731  the widest joint's
    ts = float(description.controller.sample_time)
    limits = []
    orders = np.array(fx.valve.order if fx.valve is not None else (0,) * fx.n)
    # The slowest valves: a longer T on first-order joints, a lower f on second-order ones.
    for slow, joints in ((1.0 + worst("valve"), orders != 2), (1.0 - worst("valve"), orders == 2)):
        scaled = fx.scaled(valve=slow, damping=1.0 - worst("damping"), delay=1.0 + worst("delay"))
        limits.extend(joint_critical_gains(ts, scaled)[joints])
    return min(RADIUS_LIMIT, float(min(limits)))


def make_space(robot, log_range: float = float(np.log(10.0)), margin: float = 0.25, seed: int = 0) -> Space:
    """The space of the file's law (gains around the file's values) with the §3.3 constraint.

    log_range: half-width of the box in ln units (ln 10: each gain within ×/÷ 10 of the file's);
    margin: the radius must stay below (1 − margin) × the limit: 2, or with the file's valve and
    delay their critical gain (:func:`rig_radius_limit`).
    """
    if not log_range > 0:
        raise AnalysisError(f"--range must be above 1 (got a log half-width of {log_range:g})")
    if not 0 <= margin < 1:
        raise AnalysisError(f"--radius-margin must be in [0, 1) (got {margin:g})")
    desc = robot.description
    gains = tuple(law_gains(robot))
    limit = rig_radius_limit(desc)
    if not gains:
        raise AnalysisError(f"{desc.name}: the law has no tunable gains")
    q = configurations(Box.of(desc), RADIUS_SAMPLES, np.random.default_rng(seed))
    mfun = robot.functions["M"]
    masses = np.asarray(mfun.map(q.shape[0])(q.T).full())  # (n, count n)
    n = robot.n
    masses = masses.reshape(n, q.shape[0], n).transpose(1, 0, 2)
    return Space(gains=gains, log_range=float(log_range), radius_max=(1.0 - margin) * limit,
                 description=desc, sample_time=float(desc.controller.sample_time),
                 gain_ratio=actuator_gain_ratio(desc), minv=np.linalg.inv(loop_masses(masses, robot.control_law.orders)))
