"""Analysis for users: property checks, closed-loop simulation, robustness campaigns, equations.

- :mod:`.checks`: ``smcgen check`` (model properties, sampled-loop and gain conditions)
- :mod:`.scenario`, :mod:`.metrics`, :mod:`.plots`, :mod:`.runs`: ``smcgen simulate``
- :mod:`.campaign`: ``smcgen robustness`` (Monte-Carlo over the declared uncertainty)
- :mod:`.symbolic`: ``smcgen equations`` (M, C, G in closed form with SymPy)

Library code raises :class:`smcgen.errors.AnalysisError`; only the CLI prints and exits.
"""
