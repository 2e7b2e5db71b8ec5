"""`smcgen robustness`: Monte-Carlo over the declared plant uncertainty, each sample a closed-loop run.

Samples are drawn in the calling process (uniform within the bounds of the robot file's
`uncertainty`; sample i from its own stream (seed, i), so it does not depend on the campaign's
size), cut into chunks and handed to an executor; each chunk is run by a
*runner* (a function of (CampaignSpec, chunk) -> results, picklable, deterministic), so where
it runs (this process, local processes, a Dask cluster) cannot change the results:

- runner "batch": smcgen.batch (the generated C closed loop, many runs per call, threads);
- runner "vector": the generated controller (one binding instance per run) around a chunk of
  plants advanced together by one compiled call per sample (fixed RK4, like the batch);
- runner "python": smcgen.simulate (the reference integrator, one run at a time; slow).

Executors: "local" (a process pool on this machine's cores for the python runner; the batch
runner is threaded in C already and runs in this process), or "dask" (a dask.distributed
Client for a scheduler address; the workers must see the robot file and the generated folder).
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from typing import Any, Callable

import numpy as np

from .. import actuators
from ..description.types import expand
from ..errors import AnalysisError
from .parameters import campaign_factors, half_widths, true_parameters, uncertain_names
from .references import Reference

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
    after: float
    max_error: tuple[float, ...] | None
    rms_error: tuple[float, ...] | None
    max_saturated_share: float | None
    runner: str
    chunk: int  # runs per task


@dataclass(frozen=True)
class Sample:
    index: int
    factors: dict[str, np.ndarray]  # parameter -> (n,) factor on the file's value


@dataclass(frozen=True)
class SampleResult:
    """Per joint (n,): max and RMS |e| over t >= after, saturated share, mean |Δu|; finite run."""

    index: int
    max_error: np.ndarray
    rms_error: np.ndarray
    saturated_share: np.ndarray
    chattering: np.ndarray
    finite: bool


# --------------------------------------------------------------------------- figures of the runs


def summarize(t: np.ndarray, q: np.ndarray, q_d: np.ndarray, u: np.ndarray, u_raw: np.ndarray | None,
              u_min: np.ndarray, u_max: np.ndarray, after: float) -> dict[str, np.ndarray]:
    """Figures of R runs: q, u, u_raw (R, N, n), q_d (N, n) or (R, N, n) -> name -> (R, n)."""
    mask = t >= after - 1e-9 * (t[1] - t[0] if t.size > 1 else 1.0)
    e = (q - q_d)[:, mask]
    if u_raw is not None:
        sat = np.abs(u - u_raw) > 1e-12 * np.maximum(1.0, np.abs(u_raw))
    else:
        sat = (u <= u_min) | (u >= u_max)
    pairs = mask[1:] & mask[:-1]
    du = np.abs(np.diff(u, axis=1))[:, pairs]
    with np.errstate(invalid="ignore"):
        return {
            "max_error": np.max(np.abs(e), axis=1),
            "rms_error": np.sqrt(np.mean(e**2, axis=1)),
            "saturated_share": sat.mean(axis=1),
            "chattering": du.mean(axis=1),
            "finite": np.all(np.isfinite(q.reshape(q.shape[0], -1)), axis=1),
        }


def _results(indices: list[int], figs: dict[str, np.ndarray]) -> list[SampleResult]:
    out = []
    for r, idx in enumerate(indices):
        finite = bool(figs["finite"][r])
        pick = lambda k: figs[k][r] if finite else np.full(figs[k].shape[1], np.inf)  # noqa: E731
        out.append(SampleResult(idx, pick("max_error"), pick("rms_error"), pick("saturated_share"),
                                pick("chattering"), finite))
    return out


# --------------------------------------------------------------------------- runners

_CACHE: dict[tuple[str, str], Any] = {}


def _loaded(spec: CampaignSpec) -> tuple[Any, Any]:
    """(robot model, controller) of a spec, loaded once per process."""
    key = (spec.robot_file, spec.controller_folder)
    if key not in _CACHE:
        from ..bind.runtime import load_controller
        from ..pipeline import load

        _CACHE[key] = (load(spec.robot_file), load_controller(spec.controller_folder))
    return _CACHE[key]


def _range(robot) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = actuators.command_ranges(robot.description)
    return np.array(lo), np.array(hi)


def run_python(spec: CampaignSpec, chunk: list[Sample]) -> list[SampleResult]:
    """Each sample with the reference simulator (smcgen.simulate), one after the other."""
    from ..simulate import SimulationError, simulate
    from .parameters import apply_factors
    from .plantmodel import plant_with

    robot, ctl = _loaded(spec)
    n = robot.n
    base = true_parameters(robot.description)
    lo, hi = _range(robot)
    out = []
    for s in chunk:
        plant = plant_with(robot, apply_factors(base, s.factors, n))
        try:
            tr = simulate(robot, ctl, spec.reference, spec.duration, q0=np.array(spec.q0), plant=plant)
            figs = summarize(tr.t, tr.q[None], tr.q_d, tr.u[None], tr.u_raw[None] if tr.u_raw is not None else None,
                             lo, hi, spec.after)
        except SimulationError:
            figs = {k: np.full((1, n), np.inf) for k in ("max_error", "rms_error", "saturated_share", "chattering")}
            figs["finite"] = np.array([False])
        out += _results([s.index], figs)
    return out


def run_batch(spec: CampaignSpec, chunk: list[Sample]) -> list[SampleResult]:
    """The chunk in one call of the generated C batch simulator (smcgen.batch)."""
    from ..batch import simulate_batch

    robot, ctl = _loaded(spec)
    n = robot.n
    names = sorted({k for s in chunk for k in s.factors})
    widths = {f["name"]: f["size"] // n for f in ctl.manifest["plant"]["params"]}
    scale = {k: np.array([np.repeat(s.factors.get(k, np.ones(n)), widths[k]) for s in chunk]) for k in names}
    res = simulate_batch(ctl, spec.reference, spec.duration, runs=len(chunk), plant_scale=scale,
                         q0=np.array(spec.q0), record=("q", "u", "u_raw"))
    lo, hi = _range(robot)
    figs = summarize(res.t, res.q, res.q_d, res.u, res.u_raw, lo, hi, spec.after)
    figs["finite"] = figs["finite"] & (res.failed_at < 0)
    return _results([s.index for s in chunk], figs)


# RK4 steps per sample for the vector runner: as the C batch simulator's default (smcgen.batch).
SUBSTEPS = 2


def run_vector(spec: CampaignSpec, chunk: list[Sample]) -> list[SampleResult]:
    """The chunk's runs side by side: one compiled call advances every plant by a held sample
    (fixed RK4, as the C batch simulator), and one generated controller per run steps in turn.

    The chunk is padded to spec.chunk runs (copies of its first sample) so that one compiled
    plant serves every chunk.
    """
    from .compiled import MappedC, column_block
    from .parameters import apply_factors
    from .plantmodel import plant_vectors, sampled_functions

    robot, ctl = _loaded(spec)
    n, used = robot.n, len(chunk)
    runs = max(spec.chunk, used)
    ts = ctl.sample_time
    fns = sampled_functions(robot, ts, SUBSTEPS)
    key = (id(robot), runs)
    if key not in _COMPILED:
        _COMPILED[key] = tuple(MappedC(f, runs, robot.name) for f in fns)
    step, measure, rest = _COMPILED[key]
    base = true_parameters(robot.description)
    padded = chunk + [chunk[0]] * (runs - used)
    P = column_block(plant_vectors(robot, [apply_factors(base, s.factors, n) for s in padded]).T, step.shapes_in[2])
    X = np.empty(step.shapes_out[0])
    rest([X], column_block(np.tile(np.array(spec.q0), (runs, 1)), rest.shapes_in[0]), P)
    X_next = np.empty_like(X)
    Y = np.empty(measure.shapes_out[0])
    U = np.empty((runs, n))
    controllers = [ctl.module.Controller() for _ in range(used)]  # each init'ed from the robot file
    n_samples = int(round(spec.duration / ts)) + 1
    lo, hi = _range(robot)
    q = np.empty((used, n_samples, n))
    u = np.empty((used, n_samples, n))
    u_raw = np.empty((used, n_samples, n))
    q_d = np.empty((n_samples, n))
    U[used:] = 0.0
    for k in range(n_samples):
        ref = np.concatenate([np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in spec.reference(k * ts)])
        q_d[k] = ref[:n]
        measure([Y], X, P)
        for r, c in enumerate(controllers):
            U[r] = c.step(Y[r], ref)
            u_raw[r, k] = c.u_raw
        np.clip(U, lo, hi, out=U)
        q[:, k] = X[:used, :n]
        u[:, k] = U[:used]
        if k < n_samples - 1:
            step([X_next], X, U, P)
            X, X_next = X_next, X
    alive = np.all(np.isfinite(q.reshape(used, -1)), axis=1)
    figs = summarize(np.arange(n_samples) * ts, q, q_d, u, u_raw, lo, hi, spec.after)
    figs["finite"] = figs["finite"] & alive
    return _results([s.index for s in chunk], figs)


_COMPILED: dict[tuple[int, int], tuple] = {}


RUNNERS: dict[str, Callable[[CampaignSpec, list[Sample]], list[SampleResult]]] = {
    "batch": run_batch, "vector": run_vector, "python": run_python,
}


def run_chunk(spec: CampaignSpec, chunk: list[Sample]) -> list[SampleResult]:
    """The task every executor runs (a module-level function, so it pickles by name)."""
    return RUNNERS[spec.runner](spec, chunk)


def batch_available(controller_folder: str) -> bool:
    """True when smcgen.batch exists and the generated folder has a plant for it."""
    import json
    from pathlib import Path

    import smcgen

    try:
        import smcgen.batch
    except ImportError:
        return False
    # An editable install elsewhere can extend the package path; only this tree's batch counts.
    if Path(smcgen.batch.__file__).resolve().parent != Path(smcgen.__file__).resolve().parent:
        return False
    manifest = json.loads((Path(controller_folder) / "manifest.json").read_text())
    return bool(manifest.get("plant"))


# --------------------------------------------------------------------------- executors


def chunks(samples: list[Sample], size: int) -> list[list[Sample]]:
    return [samples[i : i + size] for i in range(0, len(samples), size)]


def execute_local(spec: CampaignSpec, parts: list[list[Sample]], workers: int | None,
                  progress: Callable[[int], None]) -> list[SampleResult]:
    """The batch runner in this process (it threads in C); the python runner on a process pool."""
    out: list[SampleResult] = []
    workers = workers or os.cpu_count() or 1
    if spec.runner == "batch" or workers == 1 or len(parts) == 1:
        for part in parts:
            out += run_chunk(spec, part)
            progress(len(part))
        return out
    import multiprocessing as mp

    with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
        for part, res in zip(parts, pool.map(run_chunk, [spec] * len(parts), parts)):
            out += res
            progress(len(part))
    return out


def connect(address: str, timeout: float = 10.0):
    """A dask.distributed Client of the scheduler at `address` (AnalysisError if unreachable)."""
    try:
        from distributed import Client
    except ImportError:
        raise AnalysisError("--scheduler needs dask.distributed: pip install 'smcgen[dask]'") from None
    try:
        return Client(address, timeout=f"{timeout}s")
    except (OSError, TimeoutError, ValueError) as err:
        raise AnalysisError(f"cannot reach the Dask scheduler at {address}: {err}") from None


def execute_dask(spec: CampaignSpec, parts: list[list[Sample]], address: str,
                 progress: Callable[[int], None]) -> list[SampleResult]:
    """Chunks as tasks of a dask.distributed cluster at `address` (e.g. tcp://127.0.0.1:8786)."""
    from distributed import as_completed

    client = connect(address)
    try:
        futures = [client.submit(run_chunk, spec, part, pure=False) for part in parts]
        sizes = {f.key: len(p) for f, p in zip(futures, parts)}
        out: list[SampleResult] = []
        for fut in as_completed(futures):
            out += fut.result()
            progress(sizes[fut.key])
        return out
    finally:
        client.close()


# --------------------------------------------------------------------------- the campaign


@dataclass(frozen=True)
class CampaignResult:
    """All runs (sorted by sample index) and what they say against the requirement."""

    robot: str
    samples: int
    seed: int
    runner: str
    executor: str
    uncertain: tuple[str, ...]
    bounds: dict[str, np.ndarray]  # parameter -> (n,) relative half-widths
    factors: list[dict[str, np.ndarray]]  # per sample
    results: list[SampleResult]
    max_error_bound: np.ndarray | None
    success: np.ndarray  # (samples,) bool
    reasons: list[str]  # per sample, '' when it succeeded
    elapsed: float = 0.0
    joint_names: tuple[str, ...] = field(default=())

    @property
    def max_errors(self) -> np.ndarray:
        return np.array([r.max_error for r in self.results])

    @property
    def success_rate(self) -> float:
        return float(np.mean(self.success))

    def worst(self, k: int = 5) -> list[int]:
        """Indices of the k samples with the largest max error relative to the requirement."""
        err = self.max_errors
        rel = err / self.max_error_bound if self.max_error_bound is not None else err
        score = np.where(np.isfinite(rel), rel, np.inf).max(axis=1)
        return [int(i) for i in np.argsort(-score, kind="stable")[:k]]

    def distribution(self) -> dict[str, Any]:
        err = self.max_errors
        finite = np.all(np.isfinite(err), axis=1)
        e = err[finite]
        pct = lambda p: np.percentile(e, p, axis=0).tolist() if len(e) else None  # noqa: E731
        return {"max_error": {"min": e.min(axis=0).tolist() if len(e) else None, "p50": pct(50), "p90": pct(90),
                              "p99": pct(99), "max": e.max(axis=0).tolist() if len(e) else None},
                "diverged": int((~finite).sum())}

    def to_dict(self, worst: int = 5) -> dict[str, Any]:
        def sample(i: int) -> dict[str, Any]:
            r = self.results[i]
            d = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in asdict(r).items()}
            d["factors"] = {k: v.tolist() for k, v in self.factors[i].items()}
            d["success"] = bool(self.success[i])
            d["reason"] = self.reasons[i]
            return d

        return {
            "robot": self.robot, "samples": self.samples, "seed": self.seed, "runner": self.runner,
            "executor": self.executor, "elapsed_s": self.elapsed,
            "uncertainty": {k: self.bounds[k].tolist() for k in self.uncertain},
            "requirement_max_error": None if self.max_error_bound is None else self.max_error_bound.tolist(),
            "success_rate": self.success_rate, "distribution": self.distribution(),
            "worst": [sample(i) for i in self.worst(worst)],
        }


def make_spec(robot, robot_file: str, controller_folder: str, runner: str, duration: float | None = None,
              after: float | None = None, chunk: int | None = None) -> CampaignSpec:
    """The shared part of every run, from the robot file's scenario and requirements."""
    from .references import from_section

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
    return CampaignSpec(
        robot_file=str(robot_file), controller_folder=str(controller_folder), duration=dur,
        reference=from_section(sc.reference, n, q0), q0=tuple(q0), after=after,
        max_error=tuple(expand(req.max_error, n)) if req else None,
        rms_error=tuple(expand(req.rms_error, n)) if req and req.rms_error is not None else None,
        max_saturated_share=req.max_saturated_share if req else None, runner=runner,
        chunk=int(chunk or CHUNK[runner]),
    )


def verdict(spec: CampaignSpec, r: SampleResult) -> str:
    """'' when the run meets the requirement, else the reason."""
    if not r.finite:
        return "diverged"
    why = []
    if spec.max_error is not None and np.any(r.max_error > np.array(spec.max_error)):
        why.append("max error")
    if spec.rms_error is not None and np.any(r.rms_error > np.array(spec.rms_error)):
        why.append("rms error")
    if spec.max_saturated_share is not None and np.any(r.saturated_share > spec.max_saturated_share):
        why.append("saturation")
    return ", ".join(why)


def run_campaign(robot, spec: CampaignSpec, samples: int, seed: int, scheduler: str | None = None,
                 workers: int | None = None, progress: Callable[[int], None] | None = None) -> CampaignResult:
    """`samples` runs with plants drawn uniformly within the declared uncertainty (seeded)."""
    import time

    if samples < 1:
        raise AnalysisError(f"--samples must be at least 1 (got {samples})")
    desc = robot.description
    if not uncertain_names(desc):
        raise AnalysisError(f"{spec.robot_file}: no uncertainty declared (add an 'uncertainty' section)")
    factors = campaign_factors(desc, seed, samples)
    todo = [Sample(i, f) for i, f in enumerate(factors)]
    parts = chunks(todo, spec.chunk)
    report = progress or (lambda k: None)
    start = time.perf_counter()
    if scheduler:
        results = execute_dask(spec, parts, scheduler, report)
    else:
        results = execute_local(spec, parts, workers, report)
    elapsed = time.perf_counter() - start
    results = sorted(results, key=lambda r: r.index)
    reasons = [verdict(spec, r) for r in results]
    return CampaignResult(
        robot=desc.name, samples=samples, seed=seed, runner=spec.runner, executor="dask" if scheduler else "local",
        uncertain=uncertain_names(desc), bounds=half_widths(desc), factors=factors, results=results,
        max_error_bound=None if spec.max_error is None else np.array(spec.max_error),
        success=np.array([not w for w in reasons]), reasons=reasons, elapsed=elapsed,
        joint_names=tuple(robot.joint_names),
    )


def text_report(res: CampaignResult, worst: int = 5) -> str:
    f = lambda a: "[" + ", ".join(f"{x:.4g}" for x in np.atleast_1d(a)) + "]"  # noqa: E731
    d = res.distribution()["max_error"]
    lines = [
        f"robustness {res.robot}: {res.samples} runs ({res.runner} runner, {res.executor}), seed {res.seed}, "
        f"{res.elapsed:.1f} s",
        "uncertainty: " + ", ".join(f"{k} ±{f(100 * res.bounds[k])} %" for k in res.uncertain),
        f"success rate: {100 * res.success_rate:.1f} % ({int(res.success.sum())} of {res.samples})"
        + ("" if res.max_error_bound is None else f" against max |e| <= {f(res.max_error_bound)} rad"),
    ]
    if d["max"] is not None:
        lines.append(f"max |e| per joint: median {f(d['p50'])}, p90 {f(d['p90'])}, p99 {f(d['p99'])}, worst {f(d['max'])} rad")
    diverged = res.distribution()["diverged"]
    if diverged:
        lines.append(f"diverged: {diverged} runs")
    lines.append("worst samples:")
    for i in res.worst(worst):
        r = res.results[i]
        fac = ", ".join(f"{k} {f(v)}" for k, v in res.factors[i].items())
        lines.append(f"  #{i}: max |e| {f(r.max_error)} rad{'' if res.success[i] else ' (' + res.reasons[i] + ')'}; {fac}")
    return "\n".join(lines)
