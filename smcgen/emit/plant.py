"""The true plant in C, for closed-loop simulation: smcgen.model.plant's functions, printed.

The controller's model functions carry the robot's own parameter values as constants; the plant
here takes them as one run-time vector instead (`<robot>_plant_params` layout), so that a batch
of simulations can perturb masses, friction or the actuators per run. Emitted always in double
precision (the plant is the truth the controller is measured against).
"""

from __future__ import annotations

from dataclasses import dataclass

from .. import naming
from ..model.layout import ParamLayout
from ..model.plant import Plant
from ..model.robot import RobotModel
from .cexpr import DOUBLE, CFunction, emit_function


@dataclass(frozen=True)
class PlantPlan:
    """What the plant files hold: sizes, layouts and the three C functions."""

    actuator: str
    nx: int
    ny: int
    state: tuple[tuple[str, str], ...]  # (name, unit) per state entry
    measured: tuple[str, ...]  # blocks of y, e.g. ("q", "qd", "qdd")
    params: ParamLayout  # the plant parameter vector; defaults = the robot file's values
    rhs: CFunction  # (x, u, p) -> xdot
    y: CFunction  # (x, u, p) -> y, the controller's measurement
    rest: CFunction  # (q0, p) -> x0, at rest at q0 (the actuators balancing gravity)
    doc: str  # the plant's equations
    rest_doc: str  # what the rest state holds


def make_plant(robot: RobotModel, ny: int) -> PlantPlan | None:
    """The C plant of a robot, or None when its measurement is not the plant's y."""
    plant: Plant = robot.plant
    if plant.y.size1_out(0) != ny:
        return None
    sym = lambda q_: naming.symbol(robot.name, q_)  # noqa: E731
    emit = lambda fn, name, ins, outs: emit_function(fn, sym(name), ins, outs, DOUBLE, static=False,  # noqa: E731
                                                     real="double", trig=sym("sincos4"),
                                                     select=robot.name)
    return PlantPlan(
        plant.actuator, plant.nx, ny, plant.state, plant.measured, plant.layout,
        rhs=emit(plant.rhs, "plant_rhs", ["x", "u", "p"], ["xdot"]),
        y=emit(plant.y, "plant_y", ["x", "u", "p"], ["y"]),
        rest=emit(plant.rest, "plant_rest", ["q0", "p"], ["x0"]),
        doc=plant.doc, rest_doc=plant.rest_doc,
    )
