"""Closed-loop simulation of a generated controller around the robot's one plant (smcgen.model.plant).

- :func:`simulate` (closed_loop.py): the reference simulator, SciPy DOP853 between samples;
- :func:`simulate_batch` (batch.py): many runs in the generated C (RK4), per-run parameters;
- references.py: q_d(t) and its derivatives (sine, multi-sine, step, point-to-point, CSV file);
- :func:`metrics` (metrics.py): the figures of a run or of a batch, one vocabulary.
"""

from .batch import BatchError, BatchResult, simulate_batch
from .closed_loop import SimulationError, Trajectory, simulate
from .metrics import Metrics, metrics
from .references import FromFile, MultiSine, PointToPoint, Reference, ReferenceFileError, Sine, Step, read_csv

__all__ = [
    "BatchError", "BatchResult", "FromFile", "Metrics", "MultiSine", "PointToPoint", "Reference", "ReferenceFileError",
    "SimulationError", "Sine", "Step", "Trajectory", "metrics", "read_csv", "simulate", "simulate_batch",
]
