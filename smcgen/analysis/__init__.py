"""Analysis for users: property checks, closed-loop simulation, robustness campaigns, equations.

One module per concern:

- ``smcgen check``: :mod:`.checks` (the report) on :mod:`.loop` (sampled-loop radius, SPR,
  Hurwitz, lever arm), :mod:`.gainbound` (K from Lemmas 5-6) and :mod:`.sampling`;
- ``smcgen simulate``: :mod:`.scenario` (the run: file section or options), :mod:`.references`,
  :mod:`.runs` (smcgen.simulate with parameter errors and noise), :mod:`.metrics`,
  :mod:`.plots`, :mod:`.outputs`;
- ``smcgen robustness``: :mod:`.campaign` (draws, runners, executors, report), with
  :mod:`.parameters`, :mod:`.plantmodel` and :mod:`.compiled` (the vector runner's C plant);
- ``smcgen equations``: :mod:`.symbolic` (SymPy closed forms);
- :mod:`.commands`: the click commands; :mod:`.controllers`: which compiled controller a run uses.

Library code raises :class:`smcgen.errors.AnalysisError`; only :mod:`.commands` prints and exits.
See docs/analysis.md.
"""
