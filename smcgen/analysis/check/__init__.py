"""smcgen check: report.py (the checks and the report) on loop.py (sampled loop, SPR), gainbound.py
(the K of Lemmas 5-6) and sampling.py (seeded states inside the limits)."""

from .report import Check, Report, run_checks

__all__ = ["Check", "Report", "run_checks"]
