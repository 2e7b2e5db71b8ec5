"""The runners of a campaign: (CampaignSpec, chunk of samples) -> results, deterministic.

Where a chunk runs (this process, local processes, a Dask cluster) cannot change its results:

- "batch": smcgen.sim.simulate_batch (the generated C closed loop, many runs per call, threads);
- "vector": the generated controller (one binding instance per run) around the chunk's plants
  advanced together by one compiled call per sample (smcgen.model.plant's rhs, fixed RK4, like
  the batch);
- "python": smcgen.sim.simulate (the reference integrator, one run at a time; slow).

Every sample's plant is the robot's one plant with the sample's factors on its parameters
(``plant.params(factors=...)``), and its figures are smcgen.sim.metrics.
"""

from __future__ import annotations

import hashlib
import json
import pickle
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Callable

import numpy as np

from ... import naming
from ...sim.metrics import metrics
from ...sim.references import sample
from ..uncertainty import plant_factors, rig_for
from .spec import CampaignSpec, Sample, SampleResult

# RK4 steps per sample for the vector runner: as the C batch simulator's default (smcgen.sim.batch).
SUBSTEPS = 2

_CACHE: dict[tuple[str, str], Any] = {}
_COMPILED: dict[tuple[int, int], tuple] = {}
_SAMPLED: dict[tuple[Any, ...], np.ndarray] = {}


def _loaded(spec: CampaignSpec) -> tuple[Any, Any]:
    """(robot model, controller) of a spec, loaded once per process."""
    key = (spec.robot_file, spec.controller_folder)
    if key not in _CACHE:
        from ...bind.runtime import load_controller
        from ...pipeline import load

        _CACHE[key] = (load(spec.robot_file), load_controller(spec.controller_folder))
    return _CACHE[key]


def _set_params(params: Any, spec: CampaignSpec) -> None:
    """The spec's controller parameters written into one controller's params views."""
    for name, values in spec.params:
        setattr(params, name, values)


def _results(indices: list[int], run: Any, spec: CampaignSpec, alive: np.ndarray | None = None) -> list[SampleResult]:
    """The figures of R runs (smcgen.sim.metrics over t >= after) as results; a run that diverged
    (or, `alive` (R,), failed) gets infinite figures."""
    m = metrics(run, after=spec.after)
    finite = np.atleast_1d(m.finite) & (True if alive is None else alive)
    out = []
    for r, idx in enumerate(indices):
        ok = bool(finite[r])
        pick = lambda a: np.atleast_2d(a)[r] if ok else np.full(np.atleast_2d(a).shape[1], np.inf)  # noqa: E731
        out.append(SampleResult(idx, pick(m.max_error), pick(m.rms_error), pick(m.saturated_share),
                                pick(m.chattering), ok))
    return out


def _rows(robot, chunk: list[Sample]) -> np.ndarray:
    """(R, np): every sample's plant parameter vector."""
    return np.array([robot.plant.params(factors=plant_factors(s.factors)) for s in chunk])


def _rigs(spec: CampaignSpec, chunk: list[Sample]) -> list | None:
    """Every sample's rig (the spec's with the sample's rig factors), or None on the ideal plant."""
    return None if spec.rig is None else [rig_for(spec.rig, s.factors) for s in chunk]


def run_python(spec: CampaignSpec, chunk: list[Sample]) -> list[SampleResult]:
    """Each sample with the reference simulator (smcgen.sim.simulate), one after the other."""
    from ...errors import SimulationError
    from ...sim.closed_loop import simulate

    robot, ctl = _loaded(spec)
    n = robot.n
    out = []
    ctl.init()  # the robot file's parameters, then the spec's: nothing left from an earlier chunk
    _set_params(ctl.params, spec)
    try:
        rigs = _rigs(spec, chunk) or [None] * len(chunk)
        for s, p, rig in zip(chunk, _rows(robot, chunk), rigs):
            try:
                tr = simulate(robot, ctl, spec.reference, spec.duration, q0=np.array(spec.q0), params=p, rig=rig)
                out += _results([s.index], tr, spec)
            except SimulationError:
                inf = np.full(n, np.inf)
                out.append(SampleResult(s.index, inf, inf, inf, inf, False))
    finally:
        ctl.init()  # the cached controller back to the file's parameters for the other runners
    return out


def _sampled_reference(spec: CampaignSpec, ctl: Any, n: int) -> np.ndarray:
    """The spec's reference at every sample (N, 4n), computed once per process and run: sampling a
    reference is a Python loop over the samples, as long as the C runs of a small chunk."""
    key = (spec.controller_folder, spec.duration, hashlib.sha256(pickle.dumps(spec.reference)).hexdigest())
    if key not in _SAMPLED:
        ts = ctl.sample_time
        t = np.arange(int(round(spec.duration / ts)) + 1) * ts
        _SAMPLED[key] = np.ascontiguousarray(sample(spec.reference, t, n))
    return _SAMPLED[key]


def run_batch(spec: CampaignSpec, chunk: list[Sample]) -> list[SampleResult]:
    """The chunk in one call of the generated C batch simulator (smcgen.sim.simulate_batch)."""
    from ...sim.batch import simulate_batch

    robot, ctl = _loaded(spec)
    rows = _rows(robot, chunk)
    plant = {name: rows[:, a : a + s] for name, (a, s) in robot.plant.layout.offsets().items()}
    res = simulate_batch(ctl, _sampled_reference(spec, ctl, robot.n), spec.duration, runs=len(chunk), plant=plant,
                         params={k: np.array(v) for k, v in spec.params}, q0=np.array(spec.q0),
                         record=("q", "u", "u_raw"), rig=_rigs(spec, chunk))
    return _results([s.index for s in chunk], res, spec, alive=res.ok)


def run_vector(spec: CampaignSpec, chunk: list[Sample]) -> list[SampleResult]:
    """The chunk's runs side by side: one compiled call advances every plant by a held sample
    (fixed RK4, as the C batch simulator), and one generated controller per run steps in turn.

    The chunk is padded to spec.chunk runs (copies of its first sample) so that one compiled
    plant serves every chunk.
    """
    from ...bind.runtime import DTYPES, Params
    from .vector import MappedC, column_block, held_sample

    robot, ctl = _loaded(spec)
    plant = robot.plant
    n, used = robot.n, len(chunk)
    runs = max(spec.chunk, used)
    ts = ctl.sample_time
    key = (id(robot), runs)
    if key not in _COMPILED:
        fns = (held_sample(plant, ts, SUBSTEPS), plant.y, plant.rest)
        _COMPILED[key] = tuple(MappedC(f, runs, robot.name) for f in fns)
    step, measure, rest = _COMPILED[key]
    padded = chunk + [chunk[0]] * (runs - used)
    P = column_block(_rows(robot, padded), step.shapes_in[2])
    X = np.empty(step.shapes_out[0])
    rest([X], column_block(np.tile(np.array(spec.q0), (runs, 1)), rest.shapes_in[0]), P)
    X_next = np.empty_like(X)
    Y = np.empty(measure.shapes_out[0])
    U = np.zeros((runs, n))
    controllers = [ctl.module.Controller() for _ in range(used)]  # each init'ed from the robot file
    for c in controllers:
        _set_params(Params(c, ctl.manifest["params"], DTYPES[ctl.precision]), spec)
    n_samples = int(round(spec.duration / ts)) + 1
    offsets = plant.layout.offsets()
    lo, hi = (P[:, offsets[k][0] : offsets[k][0] + n] for k in ("u_min", "u_max"))
    q = np.empty((used, n_samples, n))
    u = np.empty((used, n_samples, n))
    u_raw = np.empty((used, n_samples, n))
    t = np.arange(n_samples) * ts
    refs = sample(spec.reference, t, n)
    q_d = refs[:, :n]
    for k in range(n_samples):
        measure([Y], X, U, P)  # under the command held (a torque joint's qdd depends on it)
        for r, c in enumerate(controllers):
            U[r] = c.step(Y[r], refs[k])
            u_raw[r, k] = c.u_raw
        np.clip(U, lo, hi, out=U)
        q[:, k] = X[:used, :n]
        u[:, k] = U[:used]
        if k < n_samples - 1:
            step([X_next], X, U, P)
            X, X_next = X_next, X
    # The chunk's signals side by side, as smcgen.sim.metrics reads a batch.
    signals = SimpleNamespace(t=t, q=q, q_d=q_d, u=u, u_raw=u_raw, u_min=lo[:used], u_max=hi[:used], sample_time=ts)
    return _results([s.index for s in chunk], signals, spec)


RUNNERS: dict[str, Callable[[CampaignSpec, list[Sample]], list[SampleResult]]] = {
    "batch": run_batch, "vector": run_vector, "python": run_python,
}


def run_chunk(spec: CampaignSpec, chunk: list[Sample]) -> list[SampleResult]:
    """The task every executor runs (a module-level function, so it pickles by name)."""
    return RUNNERS[spec.runner](spec, chunk)


def batch_available(controller_folder: str) -> bool:
    """True when the generated folder has a plant for the C batch simulator."""
    manifest = json.loads((Path(controller_folder) / naming.MANIFEST).read_text())
    return bool(manifest.get("plant"))
