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
value = 2 + how far it is outside (Space.excess: the §3.3 radius past its limit, the rig's whole
loop's spectral radius past 1). A candidate's runs go part by part (a campaign chunk each, the
box's vertices first); once more of them failed than the best
candidate's in all, it cannot rank above it, so it stops there, its success rate estimated from
the runs made (1 − failed/runs: still below the best's) and its worst error counted infinite
(racing: most candidates of a search are worse than the best, and this halves their cost).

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
from typing import Any, Callable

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


def relative_figures(max_errors: np.ndarray, chattering: np.ndarray, bound: np.ndarray | None,
                     chatter_ref: np.ndarray, target: float = 1.0) -> tuple[float, float]:
    """(worst error relative to the bound, worst chattering relative to chatter_ref (n,)) of runs'
    figures (R, n) each: the largest over the joints of a run, then over the runs (the `target`
    quantile; 1: the maximum)."""
    bound = bound if bound is not None else np.ones(max_errors.shape[1])
    rel = np.where(np.isfinite(max_errors), max_errors / bound, np.inf).max(axis=1)
    rel_c = np.where(np.isfinite(chattering), chattering / chatter_ref, np.inf).max(axis=1)
    pick = lambda a: float(np.quantile(a, target, method="higher"))  # noqa: E731  (inf stays inf)
    return pick(rel), pick(rel_c)


def failures(reasons: list[str]) -> str:
    """The reasons of the failing samples with their counts, most frequent first."""
    count = Counter(w for r in reasons for w in r.split(", ") if w)
    return ", ".join(f"{w} {k}" for w, k in count.most_common())


def combine(success_rate: float, worst: float, chattering: float, samples: int) -> float:
    c = worst + max(0.0, chattering - 1.0)
    secondary = 1.0 if not np.isfinite(c) else c / (1.0 + c)
    return (1.0 - success_rate) + 0.999 * secondary / samples


@dataclass
class Objective:
    """Candidate gains -> Score, by a campaign of `samples` runs with seed `seed` (the same for all)."""

    robot: Any  # smcgen.pipeline.LoadedRobot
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
    vertex_share: float = 0.25  # of the search's plants at vertices of the box
    target: float = 1.0  # the success rate sought: the worst error is taken at this quantile
    factors: list[dict[str, np.ndarray]] = field(default_factory=list)  # the search's plants (set below)
    best_failed: int | None = None  # failing runs of the best candidate so far (for stopping early)
    stopped_early: int = 0  # candidates stopped after a part of their runs

    def __post_init__(self) -> None:
        req = self.spec.requirement
        if self.chatter_ref is None and req is not None and req.max_chattering is not None:
            self.chatter_ref = np.array(req.max_chattering, dtype=float)
        desc = self.robot.description
        corners = int(round(self.vertex_share * self.samples))
        # The vertices from their own stream, so the uniform part is robustness's samples 0..k-1;
        # vertices first: the likeliest failures come first, and a candidate can stop early.
        rng = np.random.default_rng([self.seed, VERTEX_STREAM])
        self.factors = draw_factors(desc, corners, rng, vertices=True) + campaign_factors(
            desc, self.seed, self.samples - corners)

    def campaign(self, values: dict[str, np.ndarray], samples: int | None = None, seed: int | None = None,
                 progress: Callable[[int], None] | None = None,
                 factors: list[dict[str, np.ndarray]] | None = None) -> CampaignResult:
        """A campaign of the spec's runs with these gains: the given plants (factors), else `samples`
        fresh draws of `seed` (the validation), else the search's plants."""
        start = time.perf_counter()
        if factors is None and samples is None and seed is None:
            factors = self.factors
        try:
            return run_campaign(self.robot, self.spec.with_params(values), samples or self.samples,
                                self.seed if seed is None else seed, self.scheduler, self.workers, progress,
                                factors=factors)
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
        ok, rho = self.space.feasible(values)
        if not ok:
            self.rejected += 1
            excess = self.space.excess(values, rho)
            return Score(2.0 + excess, 0.0, float("inf"), float("inf"), rho, False, "outside the constraints")
        ref = self.reference_chattering()
        # Part by part (a campaign chunk each): once more runs failed than the best candidate's in
        # all, this one cannot rank above it, and the rest of its runs would change nothing.
        size = self.spec.chunk
        errs, chats, reasons = [], [], []
        for at in range(0, self.samples, size):
            res = self.campaign(values, factors=self.factors[at : at + size])
            errs.append(res.max_errors)
            chats.append(np.array([r.chattering for r in res.results]))
            reasons += res.reasons
            failed = sum(1 for r in reasons if r)
            if self.best_failed is not None and failed > self.best_failed and at + size < self.samples:
                self.evaluations += 1
                self.stopped_early += 1
                # Its success rate estimated from the runs made (>= failed/samples, so still
                # ranked below the best; the estimate keeps the order among the stopped ones).
                estimate = 1.0 - failed / len(reasons)
                return Score(combine(estimate, np.inf, np.inf, self.samples), estimate, np.inf, np.inf, rho, True,
                             f"stopped after {len(reasons)} runs: " + failures(reasons))
        self.evaluations += 1
        if self.best_failed is None or failed < self.best_failed:
            self.best_failed = failed
        success = 1.0 - failed / self.samples
        worst, chat = relative_figures(np.concatenate(errs), np.concatenate(chats), res.max_error_bound, ref,
                                       self.target)
        return Score(combine(success, worst, chat, self.samples), success, worst, chat, rho, True, failures(reasons))
