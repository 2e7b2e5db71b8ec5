"""smcgen tune: gains designed against the declared uncertainty and verified by Monte-Carlo.

space.py: the law's gains as a box in log space and the §3.3 constraint; objective.py: a
candidate judged by a seeded campaign (common random numbers); search.py: CMA-ES with a budget;
report.py: before and after on a fresh validation campaign; run.py: the whole call; command.py:
the command line.

The names below are imported on first use, so that the command line (which imports command.py,
hence this package) does not pay for NumPy, CasADi and the campaign code at start-up.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

_WHERE = {
    "Objective": "objective", "Score": "objective",
    "TuneReport": "report", "Validation": "report", "text_report": "report",
    "Outcome": "run", "switching_laws": "run", "tune": "run",
    "Budget": "search", "Progress": "search", "SearchResult": "search",  # search(): smcgen.tune.search
    "Space": "space", "law_gains": "space", "make_space": "space",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'smcgen.tune' has no attribute {name!r}")
    return getattr(import_module(f".{_WHERE[name]}", __name__), name)
