"""What `smcgen tune` found: the gains before and after, proved on a fresh validation campaign.

The validation campaign uses a new seed (the search's + 1) and more samples than the search, so
the result is judged on plants the search never saw: success rate, the distribution of the
per-run worst error (relative to the requirement) and of the chattering index, before (the file's
gains) and after; the §3.3 radius of both; the time spent and the evaluation rate.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.robustness import CampaignResult
from .search import SearchResult


@dataclass(frozen=True)
class Validation:
    """One gain set on the validation campaign."""

    gains: dict[str, np.ndarray]
    campaign: CampaignResult
    radius: float

    def relative_errors(self) -> np.ndarray:
        """(samples,) each run's largest max |e| / bound over the joints (inf: diverged)."""
        err = self.campaign.max_errors
        bound = self.campaign.max_error_bound
        rel = err / (bound if bound is not None else 1.0)
        return np.where(np.isfinite(rel), rel, np.inf).max(axis=1)

    def chattering(self) -> np.ndarray:
        """(samples, n) every run's chattering index."""
        return np.array([r.chattering for r in self.campaign.results])

    def to_dict(self) -> dict[str, Any]:
        rel = self.relative_errors()
        fin = rel[np.isfinite(rel)]
        chat = self.chattering()
        pct = lambda p: float(np.percentile(fin, p)) if fin.size else None  # noqa: E731
        return {
            "gains": {k: v.tolist() for k, v in self.gains.items()},
            "success_rate": self.campaign.success_rate,
            "radius": self.radius if np.isfinite(self.radius) else None,  # None: implicit law (n/a)
            "relative_error": {"p50": pct(50), "p90": pct(90), "p99": pct(99),
                               "max": float(rel.max()) if rel.size else None},
            "max_error": self.campaign.distribution()["max_error"],
            "diverged": self.campaign.distribution()["diverged"],
            "chattering": {"mean": np.nanmean(np.where(np.isfinite(chat), chat, np.nan), axis=0).tolist(),
                           "max": np.nanmax(np.where(np.isfinite(chat), chat, np.nan), axis=0).tolist()},
        }


@dataclass(frozen=True)
class TuneReport:
    robot: str
    law: str
    search: SearchResult
    before: Validation
    after: Validation
    radius_limit: float
    samples: int  # per search evaluation
    validation_samples: int
    search_seed: int
    validation_seed: int
    requirement: dict[str, Any]
    chattering_unit: str
    written: str | None  # the output file, when written
    # The rig's whole sampled loop (sat law, docs/rig.md): {"factor", "before", "after"}, the largest
    # spectral radius over the rigs judged with F, K × factor; None when tune does not judge it.
    whole_loop: dict[str, float] | None = None

    def to_dict(self) -> dict[str, Any]:
        s = self.search
        return {
            "robot": self.robot, "switching": self.law, "written": self.written,
            "search": {"samples": self.samples, "seed": self.search_seed, "evaluations": s.evaluations,
                       "rejected": s.rejected, "stopped_early": s.stopped_early, "generations": s.generations,
                       "elapsed_s": s.elapsed,
                       "simulation_s": s.sim_seconds, "evaluations_per_s": s.evaluations / max(s.elapsed, 1e-9),
                       "stop": s.stop, "interrupted": s.interrupted,
                       "history": [[k, v] for k, v in s.history],  # (evaluations, best objective) at each improvement
                       "best": {"value": s.best.value, "success_rate": s.best.success_rate,
                                "worst_relative_error": s.best.worst, "relative_chattering": s.best.chattering},
                       "start": {"value": s.start.value, "success_rate": s.start.success_rate,
                                 "worst_relative_error": s.start.worst}},
            "validation": {"samples": self.validation_samples, "seed": self.validation_seed,
                           "before": self.before.to_dict(), "after": self.after.to_dict()},
            "radius_limit": self.radius_limit, "whole_loop": self.whole_loop, "requirement": self.requirement,
            "chattering_unit": self.chattering_unit,
        }


def _v(a: Any) -> str:
    return "[" + ", ".join(f"{x:.4g}" for x in np.atleast_1d(a)) + "]"


def text_report(rep: TuneReport) -> str:
    s = rep.search
    lines = [
        f"tune {rep.robot} ({rep.law} law): {s.evaluations} evaluations of {rep.samples} runs "
        f"({s.stopped_early} stopped early, {s.rejected} more candidates rejected by the constraints), "
        f"{s.elapsed:.1f} s "
        f"({s.evaluations / max(s.elapsed, 1e-9):.2f} evaluations/s, "
        f"{100 * s.sim_seconds / max(s.elapsed, 1e-9):.0f} % "
        f"in the campaigns); stopped: {s.stop}",
        f"search (seed {rep.search_seed}): success {100 * s.start.success_rate:.1f} % -> "
        f"{100 * s.best.success_rate:.1f} %, worst error {s.start.worst:.3g} -> {s.best.worst:.3g} of the bound",
        "gains:",
    ]
    for k in rep.after.gains:
        lines.append(f"  {k}: {_v(rep.before.gains[k])} -> {_v(rep.after.gains[k])}")
    if np.isfinite(rep.after.radius):
        lines.append(f"sampled loop radius (§3.3): {rep.before.radius:.3g} -> {rep.after.radius:.3g} "
                     f"(limit with margin {rep.radius_limit:.3g})")
    else:
        lines.append("sampled loop radius (§3.3): n/a (the implicit law has no explicit gain to limit)")
    if rep.whole_loop is not None:
        w = rep.whole_loop
        lines.append(f"whole sampled loop on the rig (F, K x {w['factor']:.3g}): spectral radius {w['before']:.4g} -> "
                     f"{w['after']:.4g} (stable below 1)")
    lines.append(f"validation: {rep.validation_samples} new samples (seed {rep.validation_seed})")
    for name, v in (("before", rep.before), ("after", rep.after)):
        d = v.to_dict()
        r = d["relative_error"]
        fmt = lambda x: "n/a" if x is None else f"{x:.3g}"  # noqa: E731
        lines.append(f"  {name}: success {100 * d['success_rate']:.1f} %, error / bound median {fmt(r['p50'])}, "
                     f"p99 {fmt(r['p99'])}, worst {fmt(r['max'])}; chattering mean {_v(d['chattering']['mean'])}, "
                     f"max {_v(d['chattering']['max'])} {rep.chattering_unit}"
                     + (f"; {d['diverged']} diverged" if d["diverged"] else ""))
    return "\n".join(lines)


def figure(rep: TuneReport, path: Path) -> Path:
    """Histograms of every validation run's worst error (relative to the bound), before and after."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.6))
    data = {k: v.relative_errors() for k, v in (("before (file's gains)", rep.before), ("after (tuned)", rep.after))}
    finite = np.concatenate([d[np.isfinite(d) & (d > 0)] for d in data.values()])
    lo, hi = (finite.min(), finite.max()) if finite.size else (1e-3, 1.0)
    bins = np.geomspace(min(lo, 0.5), max(hi, 1.5), 50)
    for (label, d), color in zip(data.items(), ("tab:gray", "tab:blue")):
        ax.hist(d[np.isfinite(d)], bins=bins, alpha=0.7, label=label, color=color)
    ax.axvline(1.0, color="tab:red", label="requirement")
    ax.set_xscale("log")
    ax.set_xlabel("worst max |e| over the joints / requirement")
    ax.set_ylabel("runs")
    ax.legend(fontsize=8)
    ax.set_title(f"tune {rep.robot}: {rep.validation_samples} validation runs", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
