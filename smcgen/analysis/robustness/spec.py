"""What every run of a robustness campaign shares, and what one sample is and gives (all picklable)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ...errors import AnalysisError
from ...rig import RigEffects, rig_of
from ...sim.references import Reference, from_section
from ..requirements import Bounds

# Runs per chunk (task): small enough to share out and report progress, large enough that the
# per-task overhead (a Dask round trip, a batch call, a compiled-plant call) stays negligible.
CHUNK = {"batch": 100, "vector": 100, "python": 2}


@dataclass(frozen=True)
class CampaignSpec:
    """What every run shares (picklable: it travels to the workers)."""

    robot_file: str
    controller_folder: str
    duration: float
    reference: Reference
    q0: tuple[float, ...]
    after: float  # start of the error window [s]
    requirement: Bounds | None
    runner: str
    chunk: int  # runs per task
    # Controller parameters every run uses instead of the robot file's, (name, values) pairs
    # (smcgen tune: the candidate gains; set at run time, so one build serves every candidate).
    params: tuple[tuple[str, tuple[float, ...]], ...] = ()
    # The test rig every run is on (smcgen.rig; the robot file's rig section), each sample's rig
    # factors (uncertainty.rig) applied to it; None: the ideal plant.
    rig: RigEffects | None = None

    def with_params(self, params: dict[str, np.ndarray]) -> "CampaignSpec":
        """The same runs with these controller parameters (name -> (size,) values)."""
        items = tuple((k, tuple(float(x) for x in np.atleast_1d(v))) for k, v in sorted(params.items()))
        return replace(self, params=items)


@dataclass(frozen=True)
class Sample:
    index: int
    factors: dict[str, np.ndarray]  # parameter -> (n,) factor on the file's value


@dataclass(frozen=True)
class SampleResult:
    """Per joint (n,): max and RMS |e| over t >= after, saturated share, chattering (smcgen.sim.metrics)."""

    index: int
    max_error: np.ndarray
    rms_error: np.ndarray
    saturated_share: np.ndarray
    chattering: np.ndarray
    finite: bool


def make_spec(robot, robot_file: str, controller_folder: str, runner: str, duration: float | None = None,
              after: float | None = None, chunk: int | None = None, rig: RigEffects | None = None) -> CampaignSpec:
    """The shared part of every run, from the robot file's scenario, requirements and rig (or `rig`)."""
    desc = robot.description
    if desc.scenario is None:
        raise AnalysisError(f"{robot_file}: robustness needs a scenario section (the run every sample makes)")
    n = robot.n
    sc, req = desc.scenario, desc.requirements
    q0 = np.array(sc.q0 if sc.q0 is not None else np.zeros(n), dtype=float)
    dur = float(duration if duration is not None else sc.duration)
    if after is None:
        after = req.after if req is not None else 0.0
    if after >= dur:
        raise AnalysisError(f"the error window starts at {after:g} s, not before the end of the run ({dur:g} s); "
                            "give --after")
    rig = rig_of(desc) if rig is None else rig
    if not rig.ideal and runner == "vector":
        raise AnalysisError(f"{robot_file}: rig: the vector runner has no rig effects; use the batch or python runner")
    return CampaignSpec(
        robot_file=str(robot_file), controller_folder=str(controller_folder), duration=dur,
        reference=from_section(sc.reference, n, q0, robot.joint_names), q0=tuple(q0), after=after,
        requirement=Bounds.of(req, n), runner=runner, chunk=int(chunk or CHUNK[runner]),
        rig=None if rig.ideal else rig,
    )
