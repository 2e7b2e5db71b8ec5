"""The whole path: robot file -> model -> law -> plan -> files -> compiled folder."""

from __future__ import annotations

import hashlib
import json
from functools import cached_property
from pathlib import Path

import numpy as np

from . import naming
from .actuators import load_problem
from .bind.compile import compile_folder
from .control.law import Law, build_law
from .control.estimator import build_estimator
from .control.observer import ObserverFunctions, build_observer
from .description import Robot, load_description
from .description.load import child_path
from .emit.cexpr import DOUBLE, PRECISIONS, Precision
from .emit.plan import EmitPlan, ModelPlan, make_model_plan, make_plan
from .emit.render import render
from .emit.write import staged, write_files
from .errors import AnalysisError, BuildError, DescriptionError
from .model import massmatrix
from .model.robot import RobotModel


from .description.checks import SWITCHING_KEYS

ANALYSIS_KEYS = {"uncertainty", "scenario", "requirements", "rig"}


def input_hash(description: Robot) -> str:
    """Hash of the validated description: formatting and comments of the file do not count."""
    # The analysis sections (uncertainty, scenario, requirements, rig) do not change the code. Values at
    # their defaults are left out, so that a key added later with a default that changes nothing
    # (a new actuator kind's scale factors of 1, an absent observer) keeps the existing hashes;
    # likewise the keys of the other switching laws (refused when given).
    skip: dict = {key: True for key in ANALYSIS_KEYS}
    ctl = description.controller
    if ctl is not None:
        unused = {key for keys in SWITCHING_KEYS.values() for key in keys} - set(SWITCHING_KEYS[ctl.switching])
        skip["controller"] = unused | ({"observer"} if ctl.observer is None else set())
    canonical = description.model_dump_json(by_alias=True, exclude=skip, exclude_defaults=True)
    source = description.source
    if source is not None and (source.renamed or source.warnings):  # in the manifest and header
        canonical += json.dumps([source.renamed, source.warnings])
    return "sha256:" + hashlib.sha256(canonical.encode()).hexdigest()


class LoadedRobot(RobotModel):
    """A robot's true model together with its controller's law (symbolic, CasADi).

    A robot file without a controller section is model only: the model, its derivatives and the
    plant are all there (RobotModel); the law and the observer are not (``model_only``).
    """

    @property
    def model_only(self) -> bool:
        """True when the robot file has no controller section."""
        return self.description.controller is None

    @cached_property
    def control_law(self) -> Law:
        if self.model_only:
            raise AnalysisError(f"robot {self.name!r} has no controller section (a model-only robot file): no law")
        return build_law(self.description, self.kinematics)

    @cached_property
    def observer(self) -> ObserverFunctions | None:
        """The sliding-mode observer (docs/equations.md §4), or the estimator of measured [q, tau]
        (docs/estimator.md, the same functions' shapes), when the controller has one."""
        if self.model_only:
            return None
        if self.description.controller.estimator is not None:
            return build_estimator(self.description, self.kinematics)
        if self.description.controller.observer is None:
            return None
        return build_observer(self.description, self.kinematics)

    def default_params(self) -> dict[str, np.ndarray]:
        """The controller's run-time parameters as in the robot file: name -> (size,)."""
        return {f.name: np.array(f.default) for f in self.control_law.layout.fields}

    def law(
        self, y: np.ndarray, ref: np.ndarray, params: dict[str, np.ndarray] | None = None,
        w: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Evaluate the law: y (ny,), ref (nref,) -> (u_raw (n,), s (n,)), unsaturated.

        params: fields to override (others at their defaults). w (n,): super-twisting's integral
        state (default zero; ignored by the laws without state); its update is :meth:`law_step`'s.
        """
        u, s, _ = self.law_step(y, ref, params, w)
        return u, s

    def law_step(
        self, y: np.ndarray, ref: np.ndarray, params: dict[str, np.ndarray] | None = None,
        w: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """(u_raw (n,), s (n,), w_next (n,) or None): :meth:`law` with the law's next state."""
        law = self.control_law
        values = {**self.default_params(), **(params or {})}
        args = [np.asarray(values[f.name], dtype=float).reshape(f.size) for f in law.layout.fields]
        state = [np.zeros(law.n) if w is None else np.asarray(w, dtype=float)] if law.state else []
        out = law.function(np.asarray(y, dtype=float), np.asarray(ref, dtype=float), *state, *args)
        w_next = out[2].full()[:, 0] if law.state else None
        return out[0].full()[:, 0], out[1].full()[:, 0], w_next


def check_model(robot: RobotModel, file: str, description: Robot) -> None:
    """Description checks that need the rigid-body model: M(q) positive definite over sampled
    positions (model/massmatrix.py), hydraulic supply against gravity.

    description: the file as loaded, for the key path of the message.
    Raises DescriptionError naming the file, the key and the reason, like the loader.
    """
    singular = massmatrix.problem(robot.description, robot.functions["M"])
    if singular is not None:
        name, reason = singular
        raise DescriptionError(file, description.joint_key(name, "armature"), reason)
    gravity = robot.functions["G"]
    problem = load_problem(robot.description, lambda qs: gravity.map(len(qs))(qs.T).full().T)
    if problem is not None:
        k, key, reason = problem
        raise DescriptionError(file, f"{description.actuator_key(robot.description.joints[k].name)}.{key}", reason)


def load(path: str | Path) -> LoadedRobot:
    """Read a robot file and give its model and law (see RobotModel for the evaluations)."""
    description = load_description(path)
    robot = LoadedRobot(description)
    check_model(robot, str(path), description)
    return robot


def plan_of(robot: LoadedRobot, prec: Precision = DOUBLE) -> EmitPlan | ModelPlan:
    """What to emit: the controller's folder, or a model-only one for a file without a controller."""
    if robot.model_only:
        return make_model_plan(robot, input_hash(robot.description), prec)
    return make_plan(robot, robot.control_law, input_hash(robot.description), prec, robot.observer)


def default_out(robot: RobotModel) -> Path:
    return Path(naming.GENERATED) / robot.name


def precision_of(name: str) -> Precision:
    try:
        return PRECISIONS[name]
    except KeyError:
        raise BuildError(f"precision {name!r} is not one of {sorted(PRECISIONS)}") from None


def build(
    path: str | Path, out: str | Path | None = None, python: bool = True, precision: str = "double"
) -> Path:
    """Generate, write and compile the controller of a robot file into `out`.

    A robot file without a controller section gives a model-only folder: the model functions,
    the plant and their binding, no step (load it with smcgen.load_model).
    `out` defaults to generated/<name>/. The folder is replaced only when everything
    succeeded; on any error the previous content is left exactly as it was.
    precision: "double", or "float" for targets with a single-precision FPU (every real of
    the controller's API and code is then float; the plant model for simulation stays double).
    Returns the output folder.
    """
    prec = precision_of(precision)
    robot = load(path)
    try:
        plan = plan_of(robot, prec)
        files = render(plan)
    except BuildError as err:  # e.g. a constant outside the range of float
        raise BuildError(f"{path}: {err}") from None
    out_dir = Path(out) if out is not None else default_out(robot)
    with staged(out_dir) as stage:
        write_files(files, stage)
        compile_folder(stage, robot.name, python=python)
    return out_dir
