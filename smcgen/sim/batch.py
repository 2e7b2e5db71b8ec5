"""Many closed-loop simulations in compiled code: the generated controller around the true plant.

Every run is the sampled loop of docs/equations.md §3.3, as in :mod:`smcgen.sim.closed_loop`, but entirely in
C (`<robot>_batch.c` of the generated folder, compiled into its Python extension): at t_k = k T_s
the plant's measurement y_k and the reference go through the generated `<robot>_step`, the command
(clipped to the plant's actuator range) is held on [t_k, t_{k+1}), and the plant
(`<robot>_plant.c`, double precision: smcgen.model.plant's functions printed) is integrated by
`substeps` classical RK4 steps of T_s/substeps.
Runs are independent; they are shared out between threads, which run the C without the GIL.

Per run, optionally: controller parameters (any field of the params struct), plant parameters
(absolute values or scale factors on the robot file's values: masses, inertias, friction, the
actuators' physical parameters, range), initial state (at rest at q0, or a full state x0) and
reference. The figures of the runs: smcgen.sim.metrics(res).

    from smcgen.sim import Sine, metrics, simulate_batch
    res = simulate_batch("generated/pneumatic_leg", Sine(0.2, np.pi), 4.0, runs=1000,
                         plant_scale={"mass": rng.uniform(0.8, 1.2, (1000, 2))})
    res.q  # (1000, 4001, 2)
    metrics(res, after=1.0).max_error  # (1000, 2)
"""

from __future__ import annotations

import ctypes
import os
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .. import naming
from ..bind.runtime import Controller, load_controller
from ..errors import BatchError
from ..rig import RigEffects
from ..rig.effects import ROW as RIG_ROW, rig_row
from ..rig.jitter import SENSOR_STREAM, offsets as jitter_offsets
from .references import sample

Array = np.ndarray

# RK4 steps per sample: with T_s = 1 ms on case A1 the trajectories agree with the reference
# integrator (DOP853, rtol 1e-10) to about 2e-10 rad already at 1 (tests/test_c_batch.py); 2 leaves
# margin for stiffer plants at little cost (the controller step dominates).
DEFAULT_SUBSTEPS = 2
RECORDABLE = ("q", "u", "x", "y", "u_raw", "s", "status")


class _Batch(ctypes.Structure):
    """Mirror of `<robot>_batch_t` (checked against the C sizeof when loaded)."""

    _fields_ = [
        ("n_samples", ctypes.c_long),
        ("substeps", ctypes.c_int),
        ("enforce_limits", ctypes.c_int),
        ("sample_time", ctypes.c_double),
        ("params", ctypes.c_void_p),
        ("plant", ctypes.c_void_p),
        ("q0", ctypes.c_void_p),
        ("x0", ctypes.c_void_p),
        ("ref", ctypes.c_void_p),
        ("ref_run_stride", ctypes.c_long),
        ("q", ctypes.c_void_p),
        ("u", ctypes.c_void_p),
        ("x", ctypes.c_void_p),
        ("y", ctypes.c_void_p),
        ("u_raw", ctypes.c_void_p),
        ("s", ctypes.c_void_p),
        ("status", ctypes.c_void_p),
        ("failed_at", ctypes.c_void_p),
        ("rig", ctypes.c_void_p),
        ("sample_offset", ctypes.c_void_p),
        ("sensor", ctypes.c_void_p),
        ("sensor_noise", ctypes.c_void_p),
    ]


@dataclass(frozen=True)
class BatchResult:
    """R runs of N samples (t_k = k T_s), n joints.

    q, u (R, N, n): joint positions at t_k and the command applied on [t_k, t_{k+1});
    x (R, N, nx), y (R, N, ny) (the controller's measurement), u_raw, s (R, N, n), status (R, N):
    when recorded, else None; u_min, u_max (R, n): every run's actuator range;
    q_d (N, n) or (R, N, n): the reference positions; failed_at (R,): first sample whose plant
    state was not finite (that run's later samples are NaN, status -1), or -1.
    """

    t: Array
    q: Array | None
    u: Array | None
    q_d: Array
    failed_at: Array
    sample_time: float
    substeps: int
    elapsed: float  # wall-clock seconds of the C loop
    u_min: Array
    u_max: Array
    x: Array | None = None
    y: Array | None = None
    u_raw: Array | None = None
    s: Array | None = None
    status: Array | None = None

    @property
    def runs(self) -> int:
        return int(self.failed_at.shape[0])

    @property
    def ok(self) -> Array:
        """(R,) True where the run finished with a finite state throughout."""
        return self.failed_at < 0

    @property
    def e(self) -> Array:
        """Tracking error q - q_d (R, N, n)."""
        if self.q is None:
            raise BatchError("q was not recorded")
        return self.q - self.q_d


_CDLL: dict[str, ctypes.CDLL] = {}


class _Library:
    """The batch entry points of one compiled folder (the Python extension's own binary)."""

    def __init__(self, ctl: Controller) -> None:
        man = ctl.manifest
        if not man.get("plant"):
            raise BatchError(f"{ctl.folder}: this robot has no plant model for batch simulation")
        self.ctl, self.manifest, self.plant = ctl, man, man["plant"]
        robot = man["robot"]
        path = str(Path(ctl.module.__file__).resolve())
        if path not in _CDLL:
            _CDLL[path] = ctypes.CDLL(path)
        lib = _CDLL[path]
        self.run = getattr(lib, naming.symbol(robot, "batch_run"))
        self.run.argtypes = [ctypes.POINTER(_Batch), ctypes.c_long, ctypes.c_long]
        self.run.restype = None
        size = getattr(lib, naming.symbol(robot, "batch_size"))
        size.restype = ctypes.c_size_t
        if size() != ctypes.sizeof(_Batch):
            raise BatchError(f"{ctl.folder}: {naming.symbol(robot, 'batch_t')} has {size()} bytes, the binding expects "
                             f"{ctypes.sizeof(_Batch)}")


def _library(controller: str | Path | Controller) -> _Library:
    return _Library(controller if isinstance(controller, Controller) else load_controller(controller))


def _per_run(value: Any, size: int, runs: int, what: str) -> Array:
    """A scalar, (size,) or (R, size) array as a C-contiguous (R, size) float64 array."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim <= 1:
        arr = np.broadcast_to(arr, (size,))
        return np.ascontiguousarray(np.broadcast_to(arr, (runs, size)))
    if arr.shape == (runs, size) or (arr.ndim == 2 and arr.shape[1] == size and arr.shape[0] == 1):
        return np.ascontiguousarray(np.broadcast_to(arr, (runs, size)))
    raise BatchError(f"{what} must be a scalar, ({size},) or ({runs}, {size}); got shape {arr.shape}")


def _leading(value: Any, ndim_single: int) -> int | None:
    if value is None:
        return None
    arr = np.asarray(value)
    return int(arr.shape[0]) if arr.ndim > ndim_single else None


def _fields(layout: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    return {f["name"]: f for f in layout}


def _matrix(base: Array, layout: list[dict[str, Any]], runs: int, values: Mapping[str, Any] | None,
            scales: Mapping[str, Any] | None, what: str) -> Array:
    """(R, size) parameter rows: base, then absolute values, then scale factors, field by field."""
    out = np.tile(np.asarray(base, dtype=np.float64), (runs, 1))
    fields = _fields(layout)
    for kind, given in (("values", values or {}), ("scales", scales or {})):
        for name, v in given.items():
            if name not in fields:
                raise BatchError(f"{what}: no field {name!r}; fields are {list(fields)}")
            f = fields[name]
            a, s = f["offset"], f["size"]
            block = _per_run(v, s, runs, f"{what}[{name!r}]")
            if kind == "values":
                out[:, a : a + s] = block
            else:
                out[:, a : a + s] *= block
    return out


def _reference(reference: Any, n: int, n_samples: int, Ts: float, runs: int) -> tuple[Array, int]:
    """(N, 4n) shared or (R, N, 4n) per run, C-contiguous, and the run stride in doubles."""
    if callable(reference):
        ref = np.ascontiguousarray(sample(reference, np.arange(n_samples) * Ts, n), dtype=np.float64)
    else:
        ref = np.ascontiguousarray(np.asarray(reference, dtype=np.float64))
    if ref.shape == (n_samples, 4 * n):
        return ref, 0
    if ref.shape == (runs, n_samples, 4 * n):
        return ref, n_samples * 4 * n
    raise BatchError(f"reference must be a callable, ({n_samples}, {4 * n}) or ({runs}, {n_samples}, {4 * n}); "
                     f"got shape {ref.shape}")


# Commands in flight at most in the C delay line (<robot>_BATCH_QUEUE in the batch header).
DELAY_QUEUE = 64


@dataclass(frozen=True)
class _RigArrays:
    """What the C batch reads of the runs' rigs (None: not there)."""

    rows: Array | None = None  # (R, 7 n)
    offsets: Array | None = None  # (R, N) jitter
    sensor: Array | None = None  # (R, 3 n) σ, r, o of the sensor on a measured τ
    noise: Array | None = None  # (R, N, n) its standard normal draws


def _sensor_arrays(rigs: Sequence[RigEffects], n: int, n_samples: int) -> tuple[Array | None, Array | None]:
    """The sensor rows and noise draws of the runs' rigs: run r's draws are its rig's seeded
    stream (seed, SENSOR_STREAM), n per sample in sample order, as the reference integrator draws
    them (runs that share a rig share its sequence). A rig without a sensor reads τ exactly."""
    if all(r.sensor is None for r in rigs):
        return None, None
    sensor = np.zeros((len(rigs), 3 * n))
    noise = np.zeros((len(rigs), n_samples, n))
    cache: dict[int, Array] = {}
    for k, r in enumerate(rigs):
        if r.sensor is None:
            continue
        sensor[k] = np.concatenate([r.sensor.noise, r.sensor.resolution, r.sensor.offset])
        if r.seed not in cache:
            cache[r.seed] = np.random.default_rng([r.seed, SENSOR_STREAM]).standard_normal((n_samples, n))
        noise[k] = cache[r.seed]
    return sensor, noise


def _rig_rows(rig: RigEffects | Sequence[RigEffects] | None, runs: int, n: int, n_samples: int, Ts: float,
              plant_rows: Array, layout: list[dict[str, Any]], measures_tau: bool = False) -> _RigArrays:
    """The rig rows, sample offsets and sensor of the runs for the C batch; the rig friction is
    written into plant_rows (R, np) in place."""
    if rig is None:
        return _RigArrays()
    rigs = [rig] * runs if isinstance(rig, RigEffects) else list(rig)
    if len(rigs) != runs:
        raise BatchError(f"rig: {len(rigs)} rigs for {runs} runs (give one, or one per run)")
    if all(r.ideal for r in rigs):
        return _RigArrays()
    fields = _fields(layout)
    rows = np.zeros((runs, RIG_ROW * n))
    offsets = np.zeros((runs, n_samples))
    for k, r in enumerate(rigs):
        if r.n != n:
            raise BatchError(f"rig: made for {r.n} joints, the robot has {n}")
        if np.max(r.delay) > (DELAY_QUEUE - 2) * Ts:
            raise BatchError(f"rig: the delay {np.max(r.delay):g} s is beyond the C batch's {DELAY_QUEUE - 2} "
                             "samples (use the reference integrator, smcgen.sim.simulate)")
        rows[k] = rig_row(r)
        for name, value in r.plant_values().items():
            f = fields[name]
            plant_rows[k, f["offset"] : f["offset"] + f["size"]] = value
        offsets[k] = jitter_offsets(r.jitter, n_samples, r.seed)
    sensor, noise = _sensor_arrays(rigs, n, n_samples) if measures_tau else (None, None)
    return _RigArrays(rows, offsets if np.any(offsets) else None, sensor, noise)


def _cores() -> int:
    """CPUs this process may run on (the affinity mask, which containers restrict), else all."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except AttributeError:  # not on every platform
        return os.cpu_count() or 1


def _ptr(arr: Array | None) -> int | None:
    """The address of a C-contiguous array's data (the C side indexes it densely), or None."""
    if arr is None:
        return None
    if not arr.flags["C_CONTIGUOUS"] or arr.dtype not in (np.float64, np.intc, np.dtype(ctypes.c_long)):
        raise BatchError(f"internal: array of dtype {arr.dtype}, flags {arr.flags} cannot go to C")
    return arr.ctypes.data


def simulate_batch(
    controller: str | Path | Controller,
    reference: Callable[[float], Any] | Array,
    duration: float,
    runs: int | None = None,
    *,
    params: Mapping[str, Any] | None = None,
    plant: Mapping[str, Any] | None = None,
    plant_scale: Mapping[str, Any] | None = None,
    q0: Any = None,
    x0: Any = None,
    substeps: int = DEFAULT_SUBSTEPS,
    sample_time: float | None = None,
    threads: int | None = None,
    record: Sequence[str] = ("q", "u"),
    enforce_limits: bool = True,
    rig: RigEffects | Sequence[RigEffects] | None = None,
) -> BatchResult:
    """Simulate R closed-loop runs of `duration` seconds in compiled code.

    controller: a generated folder (compiled if needed) or a loaded Controller; its current
        parameters are every run's defaults.
    reference: t -> (q_d, qd_d, qdd_d, qddd_d) (e.g. smcgen.sim.Sine), sampled at
        t_k; or an array (N, 4n) for all runs or (R, N, 4n) per run.
    runs: R; default the leading size of any per-run argument, else 1.
    params: controller parameters to override, name -> (size,) or (R, size) (see ctl.params).
    plant: plant parameters to set, name -> value (size,) or (R, size); plant_scale: factors on
        them (scalar, (size,) or (R, size)) applied after `plant`. Names and layout:
        manifest["plant"]["params"], smcgen.model.plant's layout (mass, com, inertia, viscous,
        coulomb, armature, gravity, the actuators' physical parameters (J, B, E for pneumatic
        joints, supply_pressure, ... for hydraulic ones), u_min, u_max: the actuator range the
        command is clipped to).
    q0: (n,) or (R, n), start at rest there (pneumatic torque balancing gravity); default zeros.
    x0: (nx,) or (R, nx), full initial plant states instead of q0.
    substeps: RK4 steps per sample; sample_time: default the controller's.
    threads: worker threads (default: the machine's cores, at most R).
    record: among "q", "u", "x", "y", "u_raw", "s", "status".
    enforce_limits: clip the applied command to the plant's u_min, u_max (what hardware does).
    rig: the test rig's effects (smcgen.rig.RigEffects), one for every run or one per run: the
        valve's states, the delay's events (each interval split at the arrivals, steps of at most
        T_s/substeps), the encoder, the friction (set into the plant parameters rig_*, after
        `plant` and `plant_scale`), the jitter and, on a measured τ (`measured: [q, tau]`), the
        pressure/torque sensor, as smcgen.sim.simulate has them: the sensor's noise is the rig's
        seeded stream (the reference integrator's very draws, passed to the C; runs that share a
        rig share it: give runs their own rig, seed, for independent noise). Memory: R N n
        doubles for the draws.
    """
    lib = _library(controller)
    ctl, man, pm = lib.ctl, lib.manifest, lib.plant
    n, nx = int(man["n"]), int(pm["nx"])
    unknown = set(record) - set(RECORDABLE)
    if unknown:
        raise BatchError(f"record: unknown {sorted(unknown)}; choose among {RECORDABLE}")
    if substeps < 1:
        raise BatchError(f"substeps must be >= 1, got {substeps}")
    Ts = float(sample_time if sample_time is not None else ctl.sample_time)
    n_samples = int(round(duration / Ts)) + 1

    # How many runs: explicit, or the leading size of any per-run input.
    sizes = {_leading(q0, 1), _leading(x0, 1)}
    for group in (params, plant, plant_scale):
        sizes |= {_leading(v, 1) for v in (group or {}).values()}
    if not callable(reference):
        sizes.add(_leading(reference, 2))
    if rig is not None and not isinstance(rig, RigEffects):
        sizes.add(len(rig))  # one rig per run
    sizes.discard(None)
    if len(sizes) > 1:
        sizes.discard(1)  # a leading size of 1 broadcasts
    if runs is None:
        if len(sizes) > 1:
            raise BatchError(f"per-run arguments disagree on the number of runs: {sorted(sizes)}")
        runs = sizes.pop() if sizes else 1
    runs = int(runs)
    if runs < 1:
        raise BatchError("runs must be >= 1")

    ctl_base = np.array(ctl.params._flat, dtype=np.float64)  # the controller's current parameters
    ctl_rows = _matrix(ctl_base, man["params"], runs, params, None, "params")
    plant_base = np.concatenate([np.asarray(f["default"], dtype=np.float64) for f in pm["params"]])
    plant_rows = _matrix(plant_base, pm["params"], runs, plant, plant_scale, "plant")
    q0_rows = _per_run(np.zeros(n) if q0 is None else q0, n, runs, "q0")
    x0_rows = None if x0 is None else _per_run(x0, nx, runs, "x0")
    ref, stride = _reference(reference, n, n_samples, Ts, runs)
    rig_arrays = _rig_rows(rig, runs, n, n_samples, Ts, plant_rows, pm["params"], "tau" in pm.get("measured", ()))

    shapes = {"q": (runs, n_samples, n), "u": (runs, n_samples, n), "x": (runs, n_samples, nx),
              "y": (runs, n_samples, int(man["ny"])),
              "u_raw": (runs, n_samples, n), "s": (runs, n_samples, n)}
    out: dict[str, Array | None] = {k: (np.empty(v) if k in record else None) for k, v in shapes.items()}
    status = np.empty((runs, n_samples), dtype=np.intc) if "status" in record else None
    failed_at = np.empty(runs, dtype=np.dtype(ctypes.c_long))

    spec = _Batch(
        n_samples=n_samples, substeps=int(substeps), enforce_limits=int(bool(enforce_limits)), sample_time=Ts,
        params=_ptr(ctl_rows), plant=_ptr(plant_rows), q0=_ptr(q0_rows), x0=_ptr(x0_rows), ref=_ptr(ref),
        ref_run_stride=stride, q=_ptr(out["q"]), u=_ptr(out["u"]), x=_ptr(out["x"]), y=_ptr(out["y"]),
        u_raw=_ptr(out["u_raw"]), s=_ptr(out["s"]), status=_ptr(status), failed_at=_ptr(failed_at),
        rig=_ptr(rig_arrays.rows), sample_offset=_ptr(rig_arrays.offsets), sensor=_ptr(rig_arrays.sensor),
        sensor_noise=_ptr(rig_arrays.noise),
    )
    workers = max(1, min(runs, threads or _cores()))
    bounds = np.linspace(0, runs, workers + 1).round().astype(int)
    start = time.perf_counter()
    if workers == 1:
        lib.run(ctypes.byref(spec), 0, runs)
    else:  # ctypes releases the GIL for the call: the chunks run in parallel
        with ThreadPoolExecutor(max_workers=workers) as pool:
            futures = [pool.submit(lib.run, ctypes.byref(spec), int(a), int(b)) for a, b in zip(bounds, bounds[1:])]
            for fut in futures:
                fut.result()
    elapsed = time.perf_counter() - start
    q_d = ref[..., :n]
    lo, hi = ({f["name"]: f["offset"] for f in pm["params"]}[k] for k in ("u_min", "u_max"))
    return BatchResult(
        t=np.arange(n_samples) * Ts, q=out["q"], u=out["u"], q_d=q_d, failed_at=failed_at.astype(np.int64),
        sample_time=Ts, substeps=int(substeps), elapsed=elapsed,
        u_min=plant_rows[:, lo : lo + n], u_max=plant_rows[:, hi : hi + n],
        x=out["x"], y=out["y"], u_raw=out["u_raw"], s=out["s"],
        status=status,
    )
