"""Case study A3: the chapter's reduced nominal model (C-hat = 0, M-hat = diag(M(0))) on case A2.

Builds examples/pneumatic_leg_reduced.yaml (and the A2 file for comparison) once, then tries
gain sets at run time (ctl.params: no rebuild per trial) in the A2 closed loop of smcgen.sim.simulate
(generated C in the loop, estimate started 0.02 rad off). Prints one line per trial: max|e| over
[1, T] s in % of the amplitude (hip/knee), observer errors for t >= 0.25 s (position in % of the
amplitude, velocity in % of the peak velocity), share of saturated samples (all, and t >= 1 s),
mean |di| over t >= 1 s. A run whose tracking error passes 0.5 rad is stopped: LOST.

    python studies/a3_search.py [--duration 4] [--only NAME] [--noise 1e-4]   # about 10 s per trial
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import smcgen  # noqa: E402
from smcgen.sim import Sine, SimulationError, metrics, simulate  # noqa: E402

AMPLITUDE, OMEGA = 0.2, np.pi
XHAT0 = np.array([0.02, 0.0, 0.0, 0.0, 0.0, 0.0])
NOISE_SEED = 2024  # as tests/test_observer_closed_loop.py


class Diverged(Exception):
    pass


class Guard:
    """The controller, stopping the run once the tracking error passes `limit` rad (lost)."""

    def __init__(self, ctl: Any, limit: float = 0.5) -> None:
        self._ctl, self._limit, self._k = ctl, limit, 0
        self.sample_time = ctl.sample_time

    def step(self, y: np.ndarray, ref: np.ndarray) -> np.ndarray:
        if np.max(np.abs(y - ref[: len(y)])) > self._limit:
            raise Diverged(f"|e| > {self._limit} rad at sample {self._k}")
        self._k += 1
        return self._ctl.step(y, ref)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._ctl, name)


def trial(robot: Any, ctl: Any, gains: dict[str, Any], duration: float, noise: float = 0.0) -> dict[str, Any]:
    """One A2 run with `gains` set at run time; noise > 0 adds seeded Gaussian noise [rad] to q."""
    rng = np.random.default_rng(NOISE_SEED)
    sensor = (lambda y: y + rng.normal(0.0, noise, y.shape)) if noise > 0 else None
    ctl.init()
    for key, value in gains.items():
        setattr(ctl.params, key, value)
    ctl.reset(XHAT0)
    guard = Guard(ctl)
    try:
        tr = simulate(robot, guard, Sine(AMPLITUDE, OMEGA), duration, reset=False, sensor=sensor)
    except (Diverged, SimulationError) as err:
        return {"ok": False, "why": str(err)}
    m = metrics(tr, after=1.0, until=duration)
    late = tr.t >= 0.25
    n = robot.n
    pos = np.max(np.abs(tr.xhat[late, :n] - tr.q[late]), axis=0)
    vel = np.max(np.abs(tr.xhat[late, n : 2 * n] - tr.qd[late]), axis=0)
    sat_late = np.mean(tr.u[tr.t >= 1.0] != tr.u_raw[tr.t >= 1.0], axis=0)
    return {
        "ok": True,
        "e": 100 * m.max_error / AMPLITUDE,
        "pos": 100 * pos / AMPLITUDE,
        "vel": 100 * vel / (AMPLITUDE * OMEGA),
        "sat": 100 * m.saturated_share,
        "sat_late": 100 * sat_late,
        "du": 1e3 * m.chattering,
    }


def fmt(r: dict[str, Any]) -> str:
    if not r["ok"]:
        return f"LOST ({r['why']})"
    f = lambda a: "/".join(f"{v:.3g}" for v in a)  # noqa: E731
    return (f"e {f(r['e'])} %  obs pos {f(r['pos'])} %  vel {f(r['vel'])} %  sat {f(r['sat'])} % "
            f"(t>=1: {f(r['sat_late'])} %)  mean|di| {f(r['du'])} mA")


B_HAT = 10 / 1.3  # nominal B (A1's 30 % error)


def og(w0: Any) -> dict[str, np.ndarray]:
    """Gamma1..3 of the triple pole (p + w0)^3, per joint."""
    w = np.asarray(w0, dtype=float)
    return {"Gamma1": 3 * w, "Gamma2": 3 * w**2, "Gamma3": w**3}


# Every gain of case study A2 (controller and observer), so a trial never inherits the file's.
A2 = {"lambda1": [40, 90], "lambda2": [400, 900], "F": [10, 5], "K": [5, 5], "phi": [1, 1], **og(100),
      "obs_lambda1": [0.001, 0.001], "obs_lambda2": [0.05, 0.05], "obs_lambda3": [2, 2], "obs_phi": [1e-4, 1e-4],
      "beta02": 0.0}


# The literal reading of §0.4.4 (docs/equations.md §5, last row): Lambda1 = diag(40, 90), Lambda2 = 10 Lambda1
# are the OBSERVER's sliding gains (Lambda2-o / Lambda1-o = 10 1/s in (0.4.6)). The chapter gives no
# Lambda3-o: it is taken from the formula of §4, which on the reduced model (dM/dt = 0, C = 0, M
# diagonal) is the constant (Q - B-hat) Lambda2-o; Q = 20 1/s. Explicit Euler needs a boundary layer
# phi >= Lambda1-o h / 2 (h = 0.1 ms: 2e-3 / 4.5e-3 rad): phi = Lambda1-o h is used (h Lambda1-o / phi = 1).
LITERAL = {
    "obs_lambda1": [40, 90], "obs_lambda2": [400, 900],
    "obs_lambda3": (20 - B_HAT) * np.array([400, 900]), "obs_phi": [4e-3, 9e-3],
}
# What the search found for the reduced model (see docs/observer.md): a faster observer (the model
# error is large) but not too fast for the held measurement, a stiffer surface on the hip.
FAST = {**A2, **og([200, 300]), "lambda1": [60, 120], "lambda2": [900, 1600]}  # A2's sliding gains
# ... and larger observer sliding gains with a thicker layer: as good without noise, keeps tracking
# with noise. These are the gains of examples/pneumatic_leg_reduced.yaml.
FOUND = {**FAST, "obs_lambda1": [0.5, 0.5], "obs_lambda2": [25, 25], "obs_lambda3": [500, 500], "obs_phi": [1e-3, 1e-3]}

# name -> (robot file relative to the repository, gains set at run time)
RED, FULL = "examples/pneumatic_leg_reduced.yaml", "examples/pneumatic_leg_observer.yaml"
TRIALS: dict[str, tuple[str, dict[str, Any]]] = {
    "A2 gains, full model (A2 itself)": (FULL, {}),
    "A2 gains": (RED, A2),
    "A2 gains, F and K x 0.1": (RED, {**A2, "F": [1, 0.5], "K": [0.5, 0.5]}),
    "A2 gains, F and K x 0.03": (RED, {**A2, "F": [0.3, 0.15], "K": [0.15, 0.15]}),
    "w0 200": (RED, {**A2, **og(200)}),
    "w0 300": (RED, {**A2, **og(300)}),
    "w0 300, Lambda3-o 1000": (RED, {**A2, **og(300), "obs_lambda3": [1000, 1000]}),
    "w0 400": (RED, {**A2, **og(400)}),
    "w0 500": (RED, {**A2, **og(500)}),
    "w0 300, surface x 2": (RED, {**A2, **og(300), "lambda1": [80, 180], "lambda2": [1600, 3600]}),
    "w0 300, F1 = 20": (RED, {**A2, **og(300), "F": [20, 5]}),
    "w0 (250, 300), hip surface (60, 900)": (RED, {**A2, **og([250, 300]), "lambda1": [60, 90], "lambda2": [900, 900]}),
    "w0 (250, 275), hip surface (60, 900)": (RED, {**A2, **og([250, 275]), "lambda1": [60, 90], "lambda2": [900, 900]}),
    "w0 (200, 300), hip surface (60, 900)": (RED, {**A2, **og([200, 300]), "lambda1": [60, 90], "lambda2": [900, 900]}),
    "w0 (200, 300), surface (60, 120)/(900, 1600)": (RED, FAST),
    "  same, w0 (150, 300)": (RED, {**FAST, **og([150, 300])}),
    "  same, w0 (150, 250)": (RED, {**FAST, **og([150, 250])}),
    "found: same, obs sliding (0.5, 25, 500), phi 1e-3": (RED, FOUND),
    "found observer, A2 surface": (RED, {**FOUND, "lambda1": [40, 90], "lambda2": [400, 900]}),
    "literal obs gains, A2 surface and Gamma": (RED, {**A2, **LITERAL}),
    "literal obs gains, found surface and Gamma": (RED, {**FAST, **LITERAL}),
    "literal obs gains, no Gamma (w0 0.1)": (RED, {**A2, **LITERAL, **og(0.1)}),
    "literal obs gains, found surface, w0 100": (RED, {**FAST, **LITERAL, **og(100)}),
    "literal, L2o = 30 L1o, Q = 30, found surface": (RED, {**FAST, **LITERAL, "obs_lambda2": [1200, 2700],
                                                           "obs_lambda3": (30 - B_HAT) * np.array([1200, 2700])}),
    "literal obs gains, full model, A2 surface/Gamma": (FULL, {**A2, **LITERAL}),
}


def _row(name: str, path: str, gains: dict[str, Any], duration: float, cache: dict[str, Any], noise: float) -> str:
    if path not in cache:
        robot = smcgen.load(ROOT / path)
        out = Path(tempfile.mkdtemp(prefix="a3-")) / robot.name
        cache[path] = (robot, smcgen.load_controller(smcgen.build(ROOT / path, out=out)))
    robot, ctl = cache[path]
    line = f"{name:52s} {fmt(trial(robot, ctl, gains, duration))}"
    if noise > 0:
        line += f"\n{'  + noise ' + str(noise) + ' rad':52s} {fmt(trial(robot, ctl, gains, duration, noise))}"
    return line


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=4.0)
    ap.add_argument("--only", default=None, help="run the trials whose name contains this")
    ap.add_argument("--noise", type=float, default=0.0, help="also run each trial with this Gaussian noise on q [rad]")
    args = ap.parse_args()
    cache: dict[str, Any] = {}
    for name, (path, gains) in TRIALS.items():
        if args.only and args.only not in name:
            continue
        print(_row(name, path, gains, args.duration, cache, args.noise), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
