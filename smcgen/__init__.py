"""smcgen: robot description to verified, real-time sliding-mode controller.

>>> robot = smcgen.load("examples/pneumatic_leg.yaml")     # model and law
>>> folder = smcgen.build("examples/pneumatic_leg.yaml")   # generated C + binding
>>> ctl = smcgen.load_controller(folder)
>>> u = ctl.step(y, ref)
>>> traj = smcgen.simulate(robot, ctl, smcgen.sim.Sine(0.2, 3.14), 4.0)   # smcgen.sim
"""

from __future__ import annotations

from .bind.runtime import Controller, Model, load_controller, load_model
from .description import Robot, load_description
from .errors import (
    AnalysisError,
    BatchError,
    BindingError,
    BuildError,
    DescriptionError,
    SimulationError,
    SmcgenError,
)
from .model.robot import RobotModel
from .pipeline import LoadedRobot, build, load
from .status import (
    STATUS_BAD_INPUT,
    STATUS_BAD_PARAM,
    STATUS_ERROR_MASK,
    STATUS_ESTIMATE_CLAMPED,
    STATUS_NUMERIC,
    STATUS_OK,
    STATUS_SATURATED,
)
from .version import __version__

__all__ = [
    "STATUS_BAD_INPUT",
    "STATUS_BAD_PARAM",
    "STATUS_ERROR_MASK",
    "STATUS_ESTIMATE_CLAMPED",
    "STATUS_NUMERIC",
    "STATUS_OK",
    "STATUS_SATURATED",
    "AnalysisError",
    "BatchError",
    "BindingError",
    "BuildError",
    "Controller",
    "DescriptionError",
    "LoadedRobot",
    "Model",
    "Robot",
    "RobotModel",
    "SimulationError",
    "SmcgenError",
    "__version__",
    "build",
    "load",
    "load_controller",
    "load_model",
    "load_description",
    "simulate",
    "simulate_batch",
]


def __getattr__(name: str):
    """smcgen.simulate and smcgen.simulate_batch (smcgen.sim), imported on first use (SciPy is slow to load)."""
    if name in ("simulate", "simulate_batch"):
        from . import sim

        return getattr(sim, name)
    raise AttributeError(f"module 'smcgen' has no attribute {name!r}")
