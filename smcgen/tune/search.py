"""The optimiser of `smcgen tune`: CMA-ES (the `cma` package) over the log-gain box.

Why CMA-ES: few parameters (5-10 per law on the shipped robots), an objective that is noisy in
the gains' neighbourhood but deterministic under common random numbers (smcgen.tune.objective),
non-smooth (a success rate is a step function), box constraints handled natively (`bounds`),
rank-based (so the lexicographic objective needs no tuned weights), and `cma` is the maintained
reference implementation (N. Hansen). SciPy's global optimisers were the alternative:
differential evolution needs many more evaluations for the same dimension, and dual annealing
or SHGO assume a smoother objective.

The search starts from the file's gains (z = 0, always evaluated first, so the result is never
worse than the file on the search samples; when a rig's valve or delay puts them past the radius
limit, CMA-ES's mean starts instead at the file's gains with F_eff lowered to the limit,
Space.loop_start), stops at the budget (seconds or evaluations), when
the target success rate is reached with the worst error within `stop_margin` of its bound, or
when CMA-ES converges; Ctrl-C stops it cleanly with the best found so far (interrupted = True).
Candidates are rounded to 4 significant digits before they are evaluated: the gains written to the
file are exactly the gains that were judged.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import AnalysisError
from .objective import Objective, Score

DIGITS = 4


@dataclass(frozen=True)
class Budget:
    """Stop after `seconds` of wall time or `evaluations` campaigns (one of them)."""

    seconds: float | None = None
    evaluations: int | None = None

    @classmethod
    def parse(cls, text: str) -> "Budget":
        """'120' or '120s': seconds; '300e' or '300evals': evaluations (campaigns)."""
        m = re.fullmatch(r"\s*([-+]?[0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*(s|e|evals)?\s*", str(text))
        if m is None:
            raise AnalysisError(f"--budget: {text!r} is not SECONDS (e.g. 120, 120s) or EVALUATIONS (e.g. 300e)")
        number, unit = float(m.group(1)), m.group(2) or "s"
        if not number > 0 or not np.isfinite(number):
            raise AnalysisError(f"--budget must be positive (got {text})")
        if unit == "s":
            return cls(seconds=number)
        if number != int(number):
            raise AnalysisError(f"--budget: a number of evaluations is a whole number (got {text})")
        return cls(evaluations=int(number))

    def spent(self, elapsed: float, evaluations: int) -> bool:
        if self.seconds is not None and elapsed >= self.seconds:
            return True
        return self.evaluations is not None and evaluations >= self.evaluations


@dataclass(frozen=True)
class Progress:
    """Passed to the progress callback after every candidate."""

    evaluations: int
    rejected: int
    best: Score
    elapsed: float


@dataclass
class SearchResult:
    best_values: dict[str, np.ndarray]
    best: Score
    start: Score  # the file's gains on the search samples
    evaluations: int
    rejected: int
    generations: int
    elapsed: float
    sim_seconds: float
    interrupted: bool
    stop: str  # why it stopped
    history: list[tuple[int, float]] = field(default_factory=list)  # (evaluations, best value)
    stopped_early: int = 0  # evaluations stopped after part of their runs (smcgen.tune.objective)


def rounded(values: dict[str, np.ndarray], digits: int = DIGITS) -> dict[str, np.ndarray]:
    """Every gain to `digits` significant digits (what the robot file will say)."""
    def one(x: float) -> float:
        return float(f"{x:.{digits}g}")

    return {k: np.array([one(x) for x in np.atleast_1d(v)]) for k, v in values.items()}


def search(objective: Objective, budget: Budget, seed: int, target: float = 1.0, stop_margin: float = 0.8,
           sigma0: float | None = None, popsize: int | None = None,
           progress: Callable[[Progress], None] | None = None) -> SearchResult:
    """CMA-ES from the file's gains; see the module doc. target: the success rate to reach."""
    import cma

    space = objective.space
    start_t = time.perf_counter()
    history: list[tuple[int, float]] = []
    report = progress or (lambda p: None)
    best_values = rounded(space.start_values())
    start = objective.score(best_values)
    best = start
    history.append((objective.evaluations, best.value))
    elapsed = lambda: time.perf_counter() - start_t  # noqa: E731
    report(Progress(objective.evaluations, objective.rejected, best, elapsed()))

    def done(s: Score) -> bool:
        return s.feasible and s.success_rate >= target and s.worst <= stop_margin

    opts = {"bounds": [list(space.lower()), list(space.upper())], "seed": int(seed) + 1, "verbose": -9,
            "tolfun": 1e-9, "tolx": 1e-4}
    if popsize:
        opts["popsize"] = int(popsize)
    # Past the rig's radius limit the file's gains are rejected; the mean starts where the surface
    # loop's bandwidth is lowered to the limit (Space.loop_start), evaluated too.
    z0 = space.loop_start()
    if np.any(z0 != 0):
        lowered = rounded(space.values(z0))
        s0 = objective.score(lowered)
        if s0.value < best.value:
            best, best_values = s0, lowered
            history.append((objective.evaluations, best.value))
        report(Progress(objective.evaluations, objective.rejected, best, elapsed()))
    es = cma.CMAEvolutionStrategy(z0, sigma0 or 0.25 * space.log_range, opts)
    stop, interrupted, generations = "", False, 0
    try:
        while not stop:
            if done(best):
                stop = "target reached"
                break
            if es.stop():
                stop = "converged (" + ", ".join(es.stop()) + ")"
                break
            zs = es.ask()
            values = []
            for z in zs:
                if budget.spent(elapsed(), objective.evaluations):
                    stop = "budget spent"
                    break
                cand = rounded(space.values(z))
                s = objective.score(cand)
                values.append(s.value)
                if s.value < best.value:
                    best, best_values = s, cand
                    history.append((objective.evaluations, best.value))
                report(Progress(objective.evaluations, objective.rejected, best, elapsed()))
            if len(values) == len(zs):
                es.tell(zs, values)
                generations += 1
            if not stop and budget.spent(elapsed(), objective.evaluations):
                stop = "budget spent"
    except KeyboardInterrupt:
        interrupted, stop = True, "interrupted"
    return SearchResult(best_values, best, start, objective.evaluations, objective.rejected, generations, elapsed(),
                        objective.sim_seconds, interrupted, stop, history, objective.stopped_early)
