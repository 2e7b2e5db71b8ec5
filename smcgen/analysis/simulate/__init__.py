"""smcgen simulate: scenario.py (the run: the file's scenario or options), run.py (smcgen.sim.simulate
with parameter errors and noise), report.py (figures against the requirements), outputs.py (files)."""

from .run import run_closed_loop
from .scenario import Run, resolve

__all__ = ["Run", "resolve", "run_closed_loop"]
