"""A closed-loop run to simulate: from the robot file's scenario, overridden by options.

Options (the CLI's) are parsed here so that the library can be used the same way:
    reference  "sine:AMPLITUDE,OMEGA" | "step:TARGET[,AT]" | "p2p:TARGET,TIME[,START]"
               | "multisine:A,OMEGA[,PHASE]+A,OMEGA[,PHASE]+..." (one term per '+')
               | "file:PATH" (a CSV table, smcgen.sim.references.read_csv)
               (scalars for every joint, or per joint separated by '/': "sine:0.2/0.1,3.14")
    q0         "0.1/-0.2" (per joint) | "file:PATH" (the first row's q_d[j] of a reference CSV, e.g.
               smcgen excite's: the excitation's start)
    noise      "q=1e-4,qd=1e-3"  (standard deviations, per measured signal)
    error      "mass=1.1,J=0.9"  (factors on the plant parameters, scalars or a/b per joint)
    rig        "valve.frequency=100,valve.damping=0.7,delay=0.001" (the rig section's keys,
               smcgen.rig.options; replaces the file's rig section, "none" for the ideal plant)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...description import Robot
from ...description.types import expand
from ...errors import AnalysisError
from ...model.plant import Plant
from ...sim.references import MultiSine, PointToPoint, Reference, Sine, Step, from_section, read_csv
from ...rig import RigEffects, effects_of, parse_rig
from ..uncertainty import factors_of, parameter_names


@dataclass(frozen=True)
class Run:
    """Everything one closed-loop run needs besides the robot and its controller."""

    duration: float
    reference: Reference
    reference_text: str
    q0: np.ndarray  # (n,)
    noise: dict[str, np.ndarray]  # measured signal -> std (n,)
    noise_seed: int
    factors: dict[str, np.ndarray] = field(default_factory=dict)  # plant parameter -> (n,) factors
    rig: RigEffects | None = None  # the test rig's effects (smcgen.rig), None: the ideal plant

    def plant_params(self, plant: Plant) -> np.ndarray:
        """The plant's parameter vector p (np,): the robot file's values with the run's factors."""
        return plant.params(factors=self.factors)

    @property
    def has_errors(self) -> bool:
        return any(np.any(f != 1.0) for f in self.factors.values())


def _numbers(text: str, n: int, what: str) -> np.ndarray:
    """'0.2' -> (n,) of 0.2; '0.2/0.1' -> per joint."""
    try:
        vals = [float(v) for v in text.split("/")]
    except ValueError:
        raise AnalysisError(f"{what}: {text!r} is not a number (or numbers separated by '/')") from None
    if len(vals) == 1:
        return np.full(n, vals[0])
    if len(vals) != n:
        raise AnalysisError(f"{what}: {len(vals)} values for {n} joints")
    if not np.all(np.isfinite(vals)):
        raise AnalysisError(f"{what}: values must be finite")
    return np.array(vals)


REFERENCE_FORMS = ("sine:A,OMEGA | step:TARGET[,AT] | p2p:TARGET,TIME[,START] | "
                   "multisine:A,OMEGA[,PHASE]+A,OMEGA[,PHASE]... | file:PATH")


def _terms(kind: str, spec: str, args: str, n: int, lo: int, hi: int) -> list[np.ndarray]:
    """The comma-separated values of one reference term, each scalar or per joint."""
    parts = [a for a in args.split(",") if a] if args else []
    if not lo <= len(parts) <= hi:
        raise AnalysisError(f"--reference {spec!r}: {kind} takes {lo}{'' if lo == hi else f' to {hi}'} comma-separated values")
    return [_numbers(p, n, f"--reference {kind}") for p in parts]


def parse_reference(spec: str, joint_names: tuple[str, ...] | list[str], q0: np.ndarray) -> Reference:
    """A --reference option (see the module doc) for the joints `joint_names`, starting at q0."""
    kind, _, args = spec.partition(":")
    n = len(joint_names)
    need = {"sine": (2, 2), "step": (1, 2), "p2p": (2, 3), "multisine": (2, 3)}
    if kind == "file":
        if not args:
            raise AnalysisError("--reference file: give the CSV file, file:PATH")
        return read_csv(args, joint_names)
    if kind not in need:
        raise AnalysisError(f"--reference: unknown kind {kind!r} ({REFERENCE_FORMS})")
    lo, hi = need[kind]
    if kind == "multisine":
        terms = [_terms(kind, spec, term, n, lo, hi) for term in args.split("+")]
        if any(np.any(t[1] <= 0) for t in terms):
            raise AnalysisError("--reference multisine: every OMEGA must be > 0")
        phase = [t[2] if len(t) > 2 else np.zeros(n) for t in terms]
        return MultiSine(np.array([t[0] for t in terms]), np.array([t[1] for t in terms]), np.array(phase), np.zeros(n))
    vals = _terms(kind, spec, args, n, lo, hi)
    if kind == "sine":
        if np.any(vals[1] <= 0):
            raise AnalysisError("--reference sine: OMEGA must be > 0")
        return Sine(vals[0], vals[1])
    if kind == "step":
        return Step(q0.copy(), vals[0], float(vals[1][0]) if len(vals) > 1 else 0.0)
    if np.any(vals[1] <= 0):
        raise AnalysisError("--reference p2p: TIME must be > 0")
    return PointToPoint(q0.copy(), vals[0], float(vals[2][0]) if len(vals) > 2 else 0.0, float(vals[1][0]))


def _pairs(spec: str, what: str) -> dict[str, str]:
    out = {}
    for item in filter(None, (s.strip() for s in spec.split(","))):
        key, eq, value = item.partition("=")
        if not eq:
            raise AnalysisError(f"{what}: {item!r} is not NAME=VALUE")
        out[key.strip()] = value.strip()
    return out


def parse_noise(spec: str, n: int, measured: list[str]) -> dict[str, np.ndarray]:
    out = {}
    for key, value in _pairs(spec, "--noise").items():
        if key not in measured:
            raise AnalysisError(f"--noise: {key!r} is not a measured signal (measured: {', '.join(measured)})")
        std = _numbers(value, n, f"--noise {key}")
        if np.any(std < 0):
            raise AnalysisError(f"--noise {key}: a standard deviation must be >= 0")
        out[key] = std
    return out


def parse_errors(spec: str, robot: Robot) -> dict[str, np.ndarray]:
    names, n = parameter_names(robot), len(robot.joints)
    out = {}
    for key, value in _pairs(spec, "--error").items():
        if key not in names:
            raise AnalysisError(f"--error: unknown parameter {key!r} (known: {', '.join(names)})")
        f = _numbers(value, n, f"--error {key}")
        if np.any(f <= 0):
            raise AnalysisError(f"--error {key}: a factor must be > 0")
        out[key] = f
    return out


def _start(spec: str, names: tuple[str, ...] | list[str]) -> np.ndarray:
    """A --q0 option: per-joint numbers, or file:PATH, the first q_d row of a reference CSV (n,)."""
    kind, _, path = spec.partition(":")
    if kind != "file":
        return _numbers(spec, len(names), "--q0")
    if not path:
        raise AnalysisError("--q0 file: give the CSV file, file:PATH (a reference such as smcgen excite writes)")
    table = read_csv(path, names)
    return np.array(table.values[0, 0], dtype=float)


def resolve(robot: Robot, duration: float | None = None, reference: str | None = None,
            noise: str | None = None, error: str | None = None, q0: str | None = None,
            rig: str | None = None) -> Run:
    """The run: the file's scenario (if any) with each given option replacing its part; the
    file's rig section, or the --rig option's."""
    n = len(robot.joints)
    sc = robot.scenario
    measured = list(robot.controller.measured)
    names = robot.joint_names
    start = _start(q0, names) if q0 else np.array(sc.q0 if sc and sc.q0 else np.zeros(n), dtype=float)
    if reference:
        ref, text = parse_reference(reference, names, start), reference
    elif sc is not None:
        ref, text = from_section(sc.reference, n, start, names), sc.reference.type
    else:
        raise AnalysisError(f"{robot.name}: no scenario in the robot file; give --reference (and --duration)")
    dur = duration if duration is not None else (sc.duration if sc else None)
    if dur is None:
        raise AnalysisError("give --duration (the robot file has no scenario)")
    if dur <= 0:
        raise AnalysisError(f"--duration must be > 0 (got {dur:g})")
    if noise is not None:
        noise_std, seed = parse_noise(noise, n, measured), 0
    elif sc is not None:
        noise_std = {k: np.array(expand(getattr(sc.noise, k), n)) for k in measured}
        seed = sc.noise.seed
    else:
        noise_std, seed = {}, 0
    noise_std = {k: v for k, v in noise_std.items() if np.any(v > 0)}
    if error is not None:
        factors = parse_errors(error, robot)
    elif sc is not None:
        factors = {k: v for k, v in factors_of(sc.parameter_error, robot).items() if np.any(v != 1.0)}
    else:
        factors = {}
    section = robot.rig if rig is None else parse_rig(rig, robot)
    effects = effects_of(section, robot)
    return Run(float(dur), ref, text, start, noise_std, seed, factors, None if effects.ideal else effects)


class NoisySensor:
    """The measurement as the controller gets it: y (ny,) plus seeded Gaussian noise per measured signal.

    Passed as simulate()'s ``sensor``, so the trajectory's y is what the controller measured.
    One sensor per run: its draws continue from call to call (seeded at construction).
    """

    def __init__(self, measured: list[str], noise: dict[str, np.ndarray], seed: int, n: int) -> None:
        self._std = np.concatenate([noise.get(k, np.zeros(n)) for k in measured])
        self._rng = np.random.default_rng(seed)

    def __call__(self, y: np.ndarray) -> np.ndarray:
        return y + self._std * self._rng.standard_normal(self._std.size)
