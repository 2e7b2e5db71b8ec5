"""Analysis for users, one subpackage per command (docs/analysis.md):

- ``smcgen check``: :mod:`.check` (model properties, sampled loop, SPR, observer, lever arms, K bound);
- ``smcgen simulate``: :mod:`.simulate` (scenario, run, report, files) on smcgen.sim;
- ``smcgen robustness``: :mod:`.robustness` (spec, runners, executors, campaign, report);
- ``smcgen equations``: :mod:`.equations` (SymPy closed forms);

and what they share: :mod:`.uncertainty` (parameter factors and draws), :mod:`.requirements`
(a run against the file's requirements), :mod:`.controllers` (which compiled controller a run
uses), :mod:`.plots` (figures), :mod:`.commands` (the click commands).

Library code raises :class:`smcgen.errors.AnalysisError`; only :mod:`.commands` prints and exits.
"""
