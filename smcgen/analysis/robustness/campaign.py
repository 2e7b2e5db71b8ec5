"""`smcgen robustness`: Monte-Carlo over the declared plant uncertainty, each sample a closed-loop run.

Samples are drawn in the calling process (uniform within the bounds of the robot file's
`uncertainty`; sample i from its own stream (seed, i), so it does not depend on the campaign's
size), cut into chunks and handed to an executor (executors.py: local processes or a Dask
cluster); each chunk is run by a runner (runners.py: batch, vector or python), deterministic,
so where it runs cannot change the results. report.py says what the runs found.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from ...errors import AnalysisError
from ..uncertainty import applies, campaign_factors, half_widths, uncertain_names
from .executors import chunks, execute_dask, execute_local
from .report import CampaignResult, verdict
from .spec import CampaignSpec, Sample


def run_campaign(robot, spec: CampaignSpec, samples: int, seed: int, scheduler: str | None = None,
                 workers: int | None = None, progress: Callable[[int], None] | None = None,
                 factors: list[dict[str, np.ndarray]] | None = None) -> CampaignResult:
    """`samples` runs with plants drawn uniformly within the declared uncertainty (seeded).

    factors: the plants' factor sets instead of the draws (smcgen tune adds the box's vertices);
    then `samples` is len(factors) and `seed` only labels the result."""
    if samples < 1:
        raise AnalysisError(f"--samples must be at least 1 (got {samples})")
    desc = robot.description
    if not uncertain_names(desc):
        raise AnalysisError(f"{spec.robot_file}: no uncertainty declared (add an 'uncertainty' section)")
    factors = campaign_factors(desc, seed, samples) if factors is None else list(factors)
    samples = len(factors)
    todo = [Sample(i, f) for i, f in enumerate(factors)]
    parts = chunks(todo, spec.chunk)
    report = progress or (lambda k: None)
    start = time.perf_counter()
    if scheduler:
        results = execute_dask(spec, parts, scheduler, report)
    else:
        results = execute_local(spec, parts, workers, report)
    elapsed = time.perf_counter() - start
    results = sorted(results, key=lambda r: r.index)
    reasons = [verdict(spec, r) for r in results]
    return CampaignResult(
        robot=desc.name, samples=samples, seed=seed, runner=spec.runner, executor="dask" if scheduler else "local",
        uncertain=uncertain_names(desc), bounds=half_widths(desc), factors=factors, results=results,
        max_error_bound=None if spec.requirement is None else np.array(spec.requirement.max_error),
        success=np.array([not w for w in reasons]), reasons=reasons, elapsed=elapsed,
        joint_names=tuple(robot.joint_names), applies=applies(desc),
    )
