"""The identification report: a table on stdout, the same as JSON, figures of measured against predicted."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .fit import K_SIGMA


def rows(ident) -> list[dict]:
    """parameter, prior, identified, sigma, change %, identifiable: one dict per estimate."""
    return [{"parameter": e.name, "prior": e.prior, "identified": e.value, "sigma": e.sigma,
             "change_percent": None if math.isnan(e.change) else e.change, "identifiable": bool(e.identifiable),
             "not_written_because": e.why_not or None}
            for e in ident.estimates]


def as_json(ident) -> str:
    return json.dumps({"parameters": rows(ident), "condition_number": ident.fit.condition,
                       "k_sigma": K_SIGMA, "covariance_correlation_factor": ident.fit.correlation,
                       "validation_relative_rms": ident.validation,
                       "output_error": None if ident.output_error is None else ident.output_error.as_dict(),
                       "notes": ident.notes}, indent=2)


def table(ident) -> str:
    """The report as text: one row per parameter, the condition number, the validation error."""
    lines = [f"{'parameter':<48} {'prior':>12} {'identified':>12} {'sigma':>10} {'change %':>9}  identifiable"]
    for r in rows(ident):
        name = r["parameter"] if len(r["parameter"]) <= 48 else r["parameter"][:45] + "..."
        change = "" if r["change_percent"] is None else f"{r['change_percent']:+.2f}"
        ok = "yes" if r["identifiable"] else f"no, not written: {r['not_written_because']}"
        lines.append(f"{name:<48} {r['prior']:>12.6g} {r['identified']:>12.6g} {r['sigma']:>10.3g} {change:>9}  {ok}")
    if not math.isnan(ident.fit.condition):
        lines.append(f"condition number of the base regressor (unit-norm columns): {ident.fit.condition:.4g}")
    oe = ident.output_error
    if oe is not None:
        lines.append(f"output-error refinement ({oe.windows} windows): RMS q error {oe.before:.4g} rad with the "
                     f"equation-error estimate, {oe.after:.4g} rad refined; kept: {oe.kept} estimate ({oe.reason})")
    for sig, err in ident.validation.items():
        lines.append(f"validation: relative RMS prediction error of {sig}: {100 * err:.3g} %")
    lines += [f"note: {text}" for text in ident.notes]
    return "\n".join(lines)


def plots(ident, data, folder: Path) -> list[Path]:
    """Measured against predicted torque per joint (first log) and the residuals, one PNG each."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    d = data[0]
    pred = d.Y @ ident.pi
    t = np.arange(d.q.shape[0]) * d.dt
    out = []
    for j, joint in enumerate(ident.model.description.joints):
        if not d.torque_known(j):
            continue
        fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(8, 5))
        a.plot(t, d.tau[:, j], label="measured")
        a.plot(t, pred[:, j], "--", label="predicted")
        unit = "N" if joint.type == "prismatic" else "N m"
        a.set_ylabel(f"joint torque [{unit}]")
        a.legend()
        b.plot(t, d.tau[:, j] - pred[:, j])
        b.set_ylabel(f"residual [{unit}]")
        b.set_xlabel("t [s]")
        fig.suptitle(f"joint {joint.name}")
        path = folder / f"torque_{joint.name}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        out.append(path)
    return out
