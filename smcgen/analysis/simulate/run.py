"""One closed-loop run: the generated controller against the reference simulator (smcgen.sim.simulate)."""

from __future__ import annotations

from typing import Callable

import numpy as np

from ...sim import Trajectory, simulate
from .scenario import NoisySensor, Run


class _Progress:
    """The reference, reporting t/duration: simulate() asks for it once per sample, in order."""

    def __init__(self, reference, duration: float, report: Callable[[float], None], every: int = 100) -> None:
        self.reference, self.duration, self.report, self.every, self.k = reference, duration, report, every, 0

    def __call__(self, t: float):
        self.k += 1
        if self.k % self.every == 0:
            self.report(min(t / self.duration, 1.0))
        return self.reference(t)


def run_closed_loop(robot, controller, run: Run, progress: Callable[[float], None] | None = None,
                    **simulate_options) -> Trajectory:
    """Simulate `run` with `controller` (a smcgen Controller) on `robot`'s plant.

    The plant has the run's parameter factors and rig effects (smcgen.rig); the measurement the
    rig's encoder and the run's noise (traj.y holds it as the controller got it). progress(f) is
    called with the completed fraction f in [0, 1] every 100 samples.
    """
    desc = robot.description
    if run.noise:  # a sensor, so that the trajectory's y is what the controller measured
        simulate_options.setdefault(
            "sensor", NoisySensor(list(desc.controller.measured), run.noise, run.noise_seed, robot.n)
        )
    reference = run.reference if progress is None else _Progress(run.reference, run.duration, progress)
    traj = simulate(robot, controller, reference, run.duration, q0=np.asarray(run.q0),
                    params=run.plant_params(robot.plant), rig=run.rig, **simulate_options)
    if progress is not None:
        progress(1.0)
    return traj
