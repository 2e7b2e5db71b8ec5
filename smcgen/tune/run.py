"""`smcgen tune` as a library call: load, build once, search, validate; the CLI writes the file.

    from smcgen.tune import tune, Budget
    rep = tune("leg.yaml", work="/tmp/tune-leg", samples=200, budget=Budget(seconds=120), seed=0)
    rep.changes  # {("controller", "K"): [...], ...}: for smcgen.description.roundtrip.update_yaml
"""

from __future__ import annotations

import os
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from ..errors import AnalysisError
from .objective import Objective
from .report import TuneReport, Validation
from .search import Budget, Progress, SearchResult, search
from .space import make_space

# The validation campaign's seed: a new one (the search never saw its plants).
VALIDATION_SEED_OFFSET = 1


def switching_laws() -> tuple[str, ...]:
    """The switching laws the robot format accepts (from its schema: a new law appears here)."""
    from ..description.schema import Controller

    return tuple(typing.get_args(Controller.model_fields["switching"].annotation))


@dataclass(frozen=True)
class Outcome:
    """What tune() found; `report` is None when the search was interrupted (no validation ran)."""

    search: SearchResult
    report: TuneReport | None
    changes: dict[tuple[str | int, ...], Any]  # key path -> value, for update_yaml
    target: float

    @property
    def met(self) -> bool:
        """The best gains reached the target success rate on the search samples and on the validation."""
        ok = self.search.best.success_rate >= self.target
        return ok and (self.report is None or self.report.after.campaign.success_rate >= self.target)


def check_inputs(desc: Any, robot_file: Path, switching: str | None = None) -> None:
    """AnalysisError unless the file has what tune needs and the law asked for exists."""
    if desc.controller is None:
        raise AnalysisError(f"{robot_file}: controller: the file has no controller section (model only); tune "
                            "designs a controller's gains, add one (docs/robot-format.md#controller)")
    if desc.requirements is None:
        raise AnalysisError(f"{robot_file}: requirements: missing; tune needs what the gains must achieve "
                            "(a 'requirements' section)")
    if desc.uncertainty is None:
        raise AnalysisError(f"{robot_file}: uncertainty: missing; tune designs the gains over the declared "
                            "uncertainty (an 'uncertainty' section)")
    if desc.scenario is None:
        raise AnalysisError(f"{robot_file}: scenario: missing; tune needs the run every sample makes")
    laws = switching_laws()
    if switching is not None and switching not in laws:
        raise AnalysisError(f"--switching: unknown law {switching!r}; laws are {', '.join(laws)}")
    if switching is not None and switching != desc.controller.switching:
        law_changes(desc, robot_file, switching)


def law_changes(desc: Any, robot_file: Path, law: str) -> dict[tuple[str | int, ...], Any]:
    """The controller keys to write for switching to `law`: the law, and the removal of the keys it
    refuses (description.checks.SWITCHING_KEYS: a phi left from the sat law under implicit, say).
    The new law's own gains must be in the file already (its starting point): AnalysisError if not."""
    from ..description.checks import SWITCHING_KEYS
    from ..description.roundtrip import REMOVE

    ctl = desc.controller
    given = set(ctl.model_fields_set)
    every = {k for keys in SWITCHING_KEYS.values() for k in keys}
    changes: dict[tuple[str | int, ...], Any] = {("controller", "switching"): law}
    changes.update({("controller", k): REMOVE for k in sorted(given & every - set(SWITCHING_KEYS[law]))})
    needs = [("k1", "k2"), ("L",)] if law == "super_twisting" else [("K",)]
    if not any(all(getattr(ctl, k) is not None for k in option) for option in needs):
        want = " and ".join(needs[0]) + (" (or L)" if law == "super_twisting" else "")
        raise AnalysisError(f"{robot_file}: controller: --switching {law} starts from the file's gains, and it "
                            f"has no {want}: add them")
    return changes


def _law_variant(robot_file: Path, changes: dict[tuple[str | int, ...], Any]) -> Path:
    """The robot file with another switching law, written beside it (relative paths in it keep
    working, and Dask workers read it at the same path); the caller removes it."""
    from ..description.roundtrip import update_yaml

    variant = robot_file.parent / f".{robot_file.stem}.tune-{os.getpid()}.yaml"
    update_yaml(robot_file, variant, changes)
    return variant


def tune(robot_file: str | Path, work: str | Path, samples: int = 200, budget: Budget = Budget(seconds=120.0),
         seed: int = 0, scheduler: str | None = None, workers: int | None = None, switching: str | None = None,
         validation_samples: int = 1000, log_range: float = 2.302585092994046, margin: float = 0.25,
         target: float = 1.0, stop_margin: float = 0.8, progress: Callable[[Progress], None] | None = None,
         validation_progress: Callable[[int], None] | None = None, controller: str | Path | None = None,
         duration: float | None = None, after: float | None = None, vertex_share: float = 0.25) -> Outcome:
    """Design the law's gains for the file's requirements over its uncertainty (see smcgen.tune).

    work: folder for the controller build; samples: runs per evaluation; validation_samples: runs of
    the fresh validation campaign (before and after); log_range: ln of the box's factor around the
    file's gains; margin: on the §3.3 radius; target: the success rate the gains must reach;
    controller: an existing generated folder of this description (else built into work);
    duration, after: the scenario's run and error window, shortened or lengthened; vertex_share: of
    the search's plants at vertices of the uncertainty box (smcgen.tune.objective).
    """
    from ..analysis.controllers import controller_for
    from ..analysis.robustness import batch_available, make_spec
    from ..description import load_description
    from ..pipeline import load

    robot_file = Path(robot_file).resolve()
    if samples < 1 or validation_samples < 1:
        raise AnalysisError(f"--samples and --validate must be at least 1 (got {samples}, {validation_samples})")
    if not 0 <= vertex_share <= 1:
        raise AnalysisError(f"--vertices must be in [0, 1] (got {vertex_share:g})")
    if not 0 < target <= 1:
        raise AnalysisError(f"--target must be in (0, 1] (got {target:g})")
    desc = load_description(robot_file)
    check_inputs(desc, robot_file, switching)
    source = robot_file
    variant = None
    law_keys: dict[tuple[str | int, ...], Any] = {}
    if switching is not None and switching != desc.controller.switching:
        law_keys = law_changes(desc, robot_file, switching)
        variant = source = _law_variant(robot_file, law_keys)
    try:
        robot = load(source)
        work = Path(work).resolve()
        ctl = controller_for(source, robot, None if controller is None else Path(controller), work / "controller")
        folder = str(Path(ctl.folder).resolve())
        runner = "batch" if batch_available(folder) else "vector"
        spec = make_spec(robot, str(source), folder, runner, duration, after)
        space = make_space(robot, log_range=log_range, margin=margin, seed=seed)
        objective = Objective(robot, spec, space, samples, seed, scheduler, workers, vertex_share=vertex_share,
                              target=target)
        found = search(objective, budget, seed, target=target, stop_margin=stop_margin, progress=progress)
        law = robot.description.controller.switching
        changes: dict[tuple[str | int, ...], Any] = {("controller", g.key): found.best_values[g.name].tolist()
                                                     for g in space.gains}
        changes.update(law_keys)
        if found.interrupted or found.best.success_rate < target:
            return Outcome(found, None, changes, target)
        vseed = seed + VALIDATION_SEED_OFFSET
        checks = []
        try:
            for values in (space.start_values(), found.best_values):
                res = objective.campaign(values, validation_samples, vseed, validation_progress)
                checks.append(Validation(values, res, space.feasible(values)[1]))
        except KeyboardInterrupt:  # Ctrl-C during the validation: as during the search
            found.interrupted, found.stop = True, "interrupted during the validation"
            return Outcome(found, None, changes, target)
        from ..actuators import command_unit_label

        req = robot.description.requirements
        rep = TuneReport(
            robot=robot.name, law=law, search=found, before=checks[0], after=checks[1],
            radius_limit=space.radius_max, samples=samples, validation_samples=validation_samples,
            search_seed=seed, validation_seed=vseed, requirement=req.model_dump(mode="json"),
            chattering_unit=command_unit_label(robot.description), written=None,
            whole_loop=None if not space.whole_loops else {
                "factor": space.loop_factor, "before": space.whole_loop_radius(space.start_values()),
                "after": space.whole_loop_radius(found.best_values)},
        )
        return Outcome(found, rep, changes, target)
    finally:
        if variant is not None:
            variant.unlink(missing_ok=True)

