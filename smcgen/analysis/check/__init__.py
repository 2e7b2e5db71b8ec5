"""smcgen check: report.py (the checks and the report) on loop.py (sampled loop, SPR), gainbound.py
(the K of Lemmas 5-6) and sampling.py (seeded states inside the limits); rigcheck.py the rig's
rows (rigmap.py the whole sampled loop linearised, rigloop.py the scalar surface loop);
result.py the Check they all return."""

from .report import Check, Report, run_checks

__all__ = ["Check", "Report", "run_checks"]
