"""smcgen tune: gains designed against the declared uncertainty and verified by Monte-Carlo.

space.py: the law's gains as a box in log space and the §3.3 constraint; objective.py: a
candidate judged by a seeded campaign (common random numbers); search.py: CMA-ES with a budget;
report.py: before and after on a fresh validation campaign; run.py: the whole call.
"""

from .objective import Objective, Score
from .report import TuneReport, Validation, text_report
from .run import Outcome, switching_laws, tune
from .search import Budget, Progress, SearchResult, search
from .space import Space, law_gains, make_space

__all__ = ["Budget", "Objective", "Outcome", "Progress", "Score", "SearchResult", "Space", "TuneReport", "Validation",
           "law_gains", "make_space", "search", "switching_laws", "text_report", "tune"]
