"""The bias of the fit's own processing, added to every estimate's interval (docs/identification.md).

The equation-error fit's sigma covers the noise of the residuals, not the bias that the
filtering and differentiation of the logged ``q`` leave in the equations: with only ``q`` and
``u`` logged, a fluid-power joint's actuator equation needs the third derivative of the
(quantised, noisy) position, whose filtered noise enters the regressor itself (errors in the
variables: the least-squares estimate is biased, by an amount sigma does not show) and whose
filter also bends the excited band's top. Both change with the cut-off: the noise that passes
grows with it, the band's distortion shrinks. So the fit is repeated on the same logs prepared
at CUTOFF_FACTORS times the cut-off (same base parameters, same weights' rule), and the larger
change Δ of each estimate is taken as the half-width of that bias, added to the interval as
run.propagate_known adds a held value's (widen); identifiability is re-evaluated. On the leg's
noise-free log this widens the intervals by 1.07-1.35x; on the Panda's quantised q, u log the
refits move the estimates by little (tests/test_identify_bias.py, docs/identification.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from ..errors import LogError
from .data import prepare
from .fit import K_SIGMA, fit, values

if TYPE_CHECKING:
    from ..description.log import Log
    from .run import Identified, Options

CUTOFF_FACTORS = (0.75, 1.25)  # the refits' cut-offs, relative to the fit's


def processing_spread(ident: Identified, logs: Sequence[Log], options: Options) -> tuple[np.ndarray, list[float]]:
    """Per estimate (in ident.estimates' order) the largest change over the refits (E,), and the cut-offs used [Hz].

    A cut-off whose preparation fails (a log too short for its filter edges) or that reaches the
    logs' Nyquist frequency (nothing filtered there: not the same processing) is left out."""
    robot = ident.model.description
    fit0 = ident.fit
    before = values(fit0)
    rank = fit0.base.rank if fit0.base is not None else 0
    keys = [f"beta{i}" for i in range(rank)] + [e.name for e in fit0.estimates[rank:]]
    worst = np.zeros(len(keys))
    used = []
    nyquist = min(0.5 / log.sample_time for log in logs)
    for factor in CUTOFF_FACTORS:
        cutoff = options.cutoff * factor
        if cutoff >= nyquist:
            continue
        try:
            data = [prepare(log, robot, ident.reg, cutoff, options.base_frequency) for log in logs]
        except LogError:
            continue
        moved = values(fit(robot, ident.reg, data, ident.pi0, set(options.groups), set(options.known), None, cutoff,
                           base=fit0.base))
        worst = np.maximum(worst, [abs(moved[k] - before[k]) if k in moved else 0.0 for k in keys])
        used.append(cutoff)
    return worst, used


def widen(ident: Identified, spread: np.ndarray) -> None:
    """Add a systematic half-width spread (E,) to the estimates' intervals (ident in place):
    K_SIGMA sigma -> K_SIGMA sigma + spread, identifiability re-evaluated.

    Linearly, not in quadrature: the spread is how far the estimate moves over the whole range of
    a systematic error (a held value anywhere in its declared box, the filter's cut-off), a bound
    and not a random error independent of the noise, so both add up in the worst case. On the
    Panda's q, u log the quadrature sum missed: a base parameter's noise error (0.86 of its
    3 sigma) and its shift from the held J (0.87 of the spread) had the same sign
    (docs/identification.md)."""
    for i, e in enumerate(ident.fit.estimates):
        if e.reason.startswith("held") or spread[i] == 0:
            continue
        sigma = float(e.sigma + spread[i] / K_SIGMA)
        ok = abs(e.value) > K_SIGMA * sigma and not e.reason  # an inseparable one stays unwritten
        ident.fit.estimates[i] = replace(e, sigma=sigma, identifiable=bool(ok))


def propagate_processing(ident: Identified, logs: Sequence[Log], options: Options) -> list[str]:
    """Widen the estimates' sigma by the processing bias (module docstring; ident in place); the notes."""
    if ident.fit.problem is None or not ident.fit.estimates:
        return []
    spread, used = processing_spread(ident, logs, options)
    if not used:
        return [f"the fit's sensitivity to its filter was not measured (no cut-off of "
                f"{', '.join(f'{f:g}' for f in CUTOFF_FACTORS)} x {options.cutoff:g} Hz fits these logs); "
                "the intervals cover the noise only"]
    widen(ident, spread)
    cutoffs = " and ".join(f"{c:g}" for c in used)
    return [f"each interval includes how far the estimate moves when the logs are refiltered at {cutoffs} Hz "
            f"(the fit's {options.cutoff:g} Hz: the bias of filtering and differentiating q)"]
