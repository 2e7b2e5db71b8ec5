"""smcgen replay: a log's commands fed open-loop through the model, the simulated against the logged q.

run.py: :func:`~smcgen.analysis.replay.run.replay_log` and the fit; command.py: the command line
(imports nothing heavy until it runs).
"""
