"""What a campaign found: every sample's figures and verdict, the distribution, the worst samples."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from ..requirements import shortfalls
from .spec import CampaignSpec, SampleResult


@dataclass(frozen=True)
class CampaignResult:
    """All runs (sorted by sample index) and what they say against the requirement."""

    robot: str
    samples: int
    seed: int
    runner: str
    executor: str
    uncertain: tuple[str, ...]
    bounds: dict[str, np.ndarray]  # parameter -> (n,) relative half-widths
    factors: list[dict[str, np.ndarray]]  # per sample
    results: list[SampleResult]
    max_error_bound: np.ndarray | None
    success: np.ndarray  # (samples,) bool
    reasons: list[str]  # per sample, '' when it succeeded
    elapsed: float = 0.0
    joint_names: tuple[str, ...] = field(default=())
    # parameter -> (n,) bool, the joints it acts on (uncertainty.applies); absent: every joint
    applies: dict[str, np.ndarray] = field(default_factory=dict)

    def acting(self, name: str, values: np.ndarray) -> list[float | None]:
        """values (n,) of parameter `name`, None at the joints it does not act on (a torque
        joint's J in a mixed robot)."""
        mask = self.applies.get(name)
        return [float(v) if mask is None or mask[j] else None for j, v in enumerate(np.atleast_1d(values))]

    @property
    def max_errors(self) -> np.ndarray:
        return np.array([r.max_error for r in self.results])

    @property
    def success_rate(self) -> float:
        return float(np.mean(self.success))

    def worst(self, k: int = 5) -> list[int]:
        """Indices of the k samples with the largest max error relative to the requirement."""
        err = self.max_errors
        rel = err / self.max_error_bound if self.max_error_bound is not None else err
        score = np.where(np.isfinite(rel), rel, np.inf).max(axis=1)
        return [int(i) for i in np.argsort(-score, kind="stable")[:k]]

    def distribution(self) -> dict[str, Any]:
        err = self.max_errors
        finite = np.all(np.isfinite(err), axis=1)
        e = err[finite]
        pct = lambda p: np.percentile(e, p, axis=0).tolist() if len(e) else None  # noqa: E731
        return {"max_error": {"min": e.min(axis=0).tolist() if len(e) else None, "p50": pct(50), "p90": pct(90),
                              "p99": pct(99), "max": e.max(axis=0).tolist() if len(e) else None},
                "diverged": int((~finite).sum())}

    def to_dict(self, worst: int = 5) -> dict[str, Any]:
        def sample(i: int) -> dict[str, Any]:
            r = self.results[i]
            d = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in asdict(r).items()}
            d["factors"] = {k: self.acting(k, v) for k, v in self.factors[i].items()}
            d["success"] = bool(self.success[i])
            d["reason"] = self.reasons[i]
            return d

        return {
            "robot": self.robot, "samples": self.samples, "seed": self.seed, "runner": self.runner,
            "executor": self.executor, "elapsed_s": self.elapsed,
            "uncertainty": {k: self.acting(k, self.bounds[k]) for k in self.uncertain},
            "requirement_max_error": None if self.max_error_bound is None else self.max_error_bound.tolist(),
            "success_rate": self.success_rate, "distribution": self.distribution(),
            "worst": [sample(i) for i in self.worst(worst)],
        }


def verdict(spec: CampaignSpec, r: SampleResult) -> str:
    """'' when the run meets the requirement, else the reasons (e.g. 'max error, saturation')."""
    return ", ".join(what for what, _ in shortfalls(spec.requirement, r.max_error, r.rms_error, r.saturated_share,
                                                     r.finite, r.chattering))


def text_report(res: CampaignResult, worst: int = 5) -> str:
    f = lambda a: "[" + ", ".join("-" if x is None else f"{x:.4g}" for x in a) + "]"  # noqa: E731
    d = res.distribution()["max_error"]
    a = lambda x: list(np.atleast_1d(x))  # noqa: E731  (the joints every figure applies to)
    lines = [
        f"robustness {res.robot}: {res.samples} runs ({res.runner} runner, {res.executor}), seed {res.seed}, "
        f"{res.elapsed:.1f} s",
        "uncertainty: " + ", ".join(f"{k} ±{f(res.acting(k, 100 * res.bounds[k]))} %" for k in res.uncertain),
        f"success rate: {100 * res.success_rate:.1f} % ({int(res.success.sum())} of {res.samples})"
        + ("" if res.max_error_bound is None else f" against max |e| <= {f(a(res.max_error_bound))} rad"),
    ]
    if d["max"] is not None:
        lines.append(f"max |e| per joint: median {f(a(d['p50']))}, p90 {f(a(d['p90']))}, p99 {f(a(d['p99']))}, "
                     f"worst {f(a(d['max']))} rad")
    diverged = res.distribution()["diverged"]
    if diverged:
        lines.append(f"diverged: {diverged} runs")
    lines.append("worst samples:")
    for i in res.worst(worst):
        r = res.results[i]
        fac = ", ".join(f"{k} {f(res.acting(k, v))}" for k, v in res.factors[i].items())
        lines.append(f"  #{i}: max |e| {f(a(r.max_error))} rad{'' if res.success[i] else ' (' + res.reasons[i] + ')'}; {fac}")
    return "\n".join(lines)
