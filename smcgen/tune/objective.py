"""The objective of `smcgen tune`: a candidate's gains judged by a seeded Monte-Carlo campaign.

Stated objective (minimised), lexicographic in three parts:

1. maximise the success rate against the file's `requirements` (smcgen robustness's verdict per
   sample: max and RMS error, saturated share, chattering index when bounded, a finite run);
2. then minimise the worst error: the largest max |e| over samples and joints, relative to the
   requirement's bound (with a target success rate below 1, the error of the sample at that
   quantile: the runs the target lets fail do not count);
3. with the chattering index as a penalty: its largest value over samples and joints relative to
   the requirement's `max_chattering`, or (without one) to the file's own gains' chattering,
   counts only above 1 and adds to 2.

value = (1 − success rate) + 0.999 · c / (1 + c) / samples, c = worst + penalty: one more failing
sample always weighs more than any improvement of c, so a rank-based optimiser (CMA-ES) sees the
lexicographic order. A candidate outside the constraints (smcgen.tune.space) is not simulated:
value = 2 + how far its §3.3 radius is past the limit.

Common random numbers: every candidate runs the same plants, drawn once: a share `vertex_share`
of them at random vertices of the uncertainty box (where the worst plants of a box usually are:
the lightest links with the strongest actuator make the stiffest sampled loop), the others
uniform in the box as smcgen robustness draws them (sample i from the stream (seed, i)).
The gains are run-time parameters of the compiled controller (CampaignSpec.params): one build
serves every candidate, on the robustness runners and executors (local or Dask).
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from ..analysis.robustness import CampaignResult, CampaignSpec, run_campaign
from ..analysis.uncertainty import campaign_factors, draw_factors
from .space import Space

VERTEX_STREAM = 2**32 - 1  # second key of the vertices' random stream (the uniform draws use (seed, i))


@dataclass(frozen=True)
class Score:
    """What one candidate got; value is what the search minimises (see the module doc)."""

    value: float
    success_rate: float
    worst: float  # largest max |e| / bound over samples and joints (inf: a run diverged)
    chattering: float  # largest chattering / its reference over samples and joints
    radius: float  # §3.3
    feasible: bool
    why: str = ""  # what the failing samples missed, most frequent first ("max error 12, saturation 3")


def relative_figures(res: CampaignResult, chatter_ref: np.ndarray, target: float = 1.0) -> tuple[float, float]:
    """(worst error relative to the bound, worst chattering relative to chatter_ref (n,)), each the
    largest over the joints of a run, then over the runs (the `target` quantile, 1: the maximum)."""
    err = res.max_errors
    bound = res.max_error_bound if res.max_error_bound is not None else np.ones(err.shape[1])
    rel = np.where(np.isfinite(err), err / bound, np.inf).max(axis=1)
    chat = np.array([r.chattering for r in res.results])
    rel_c = np.where(np.isfinite(chat), chat / chatter_ref, np.inf).max(axis=1)
    pick = lambda a: float(np.quantile(a, target, method="higher"))  # noqa: E731  (inf stays inf)
    return pick(rel), pick(rel_c)


def failures(res: CampaignResult) -> str:
    """The reasons of the failing samples with their counts, most frequent first."""
    count = Counter(w for r in res.reasons for w in r.split(", ") if w)
    return ", ".join(f"{w} {k}" for w, k in count.most_common())


def combine(success_rate: float, worst: float, chattering: float, samples: int) -> float:
    c = worst + max(0.0, chattering - 1.0)
    secondary = 1.0 if not np.isfinite(c) else c / (1.0 + c)
    return (1.0 - success_rate) + 0.999 * secondary / samples


@dataclass
class Objective:
    """Candidate gains -> Score, by a campaign of `samples` runs with seed `seed` (the same for all)."""

    robot: object
    spec: CampaignSpec
    space: Space
    samples: int
    seed: int
    scheduler: str | None = None
    workers: int | None = None
    chatter_ref: np.ndarray | None = None  # (n,); None: measured on the file's gains at the first call
    evaluations: int = 0  # campaigns run
    rejected: int = 0  # candidates outside the constraints (not simulated)
    sim_seconds: float = 0.0  # wall time inside the campaigns
    fixed: dict[str, np.ndarray] = field(default_factory=dict)  # gains not tuned (the file's)
    vertex_share: float = 0.25  # of the search's plants at vertices of the box
    target: float = 1.0  # the success rate sought: the worst error is taken at this quantile
    factors: list[dict[str, np.ndarray]] = field(default_factory=list)  # the search's plants (set below)

    def __post_init__(self) -> None:
        req = self.spec.requirement
        if self.chatter_ref is None and req is not None and req.max_chattering is not None:
            self.chatter_ref = np.array(req.max_chattering, dtype=float)
        desc = self.robot.description
        corners = int(round(self.vertex_share * self.samples))
        # The vertices from their own stream, so the uniform part is robustness's samples 0..k-1.
        rng = np.random.default_rng([self.seed, VERTEX_STREAM])
        self.factors = campaign_factors(desc, self.seed, self.samples - corners) + draw_factors(
            desc, corners, rng, vertices=True)

    def campaign(self, values: dict[str, np.ndarray], samples: int | None = None, seed: int | None = None,
                 progress=None) -> CampaignResult:
        """A campaign of the spec's runs with these gains (default: the search's samples and seed)."""
        start = time.perf_counter()
        search = samples is None and seed is None
        try:
            return run_campaign(self.robot, self.spec.with_params(values), samples or self.samples,
                                self.seed if seed is None else seed, self.scheduler, self.workers, progress,
                                factors=self.factors if search else None)
        finally:
            self.sim_seconds += time.perf_counter() - start

    def reference_chattering(self) -> np.ndarray:
        """The chattering each joint may have: the requirement's, else the file's gains' worst run's."""
        if self.chatter_ref is None:
            res = self.campaign(self.space.start_values())
            self.evaluations += 1
            chat = np.array([r.chattering for r in res.results])
            chat = np.where(np.isfinite(chat), chat, np.nan)
            ref = np.nanmax(chat, axis=0) if np.any(np.isfinite(chat)) else np.ones(chat.shape[1])
            # A joint whose command does not move at all would forbid any chattering: a floor.
            self.chatter_ref = np.maximum(np.nan_to_num(ref, nan=1.0), 1e-12)
        return self.chatter_ref

    def score(self, values: dict[str, np.ndarray]) -> Score:
        ok, rho = self.space.feasible(values, self.fixed)
        if not ok:
            self.rejected += 1
            excess = rho - self.space.radius_max if np.isfinite(rho) else 1e6
            return Score(2.0 + excess, 0.0, float("inf"), float("inf"), rho, False, "outside the constraints")
        ref = self.reference_chattering()
        res = self.campaign(values)
        self.evaluations += 1
        worst, chat = relative_figures(res, ref, self.target)
        return Score(combine(res.success_rate, worst, chat, self.samples), res.success_rate, worst, chat, rho, True,
                     failures(res))
