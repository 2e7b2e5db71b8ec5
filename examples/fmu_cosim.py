#!/usr/bin/env python3
"""Co-simulate the two FMUs of `smcgen fmu` with FMPy: the controller FMU closes the loop around the
plant FMU, exchanging y and u every T_s (docs/fmu.md).

    python examples/fmu_cosim.py                          # case study A1, 3 s, FMI 3.0
    python examples/fmu_cosim.py --fmi 2 --figure leg.png
    python examples/fmu_cosim.py examples/hydraulic_arm.yaml --duration 2

Needs `pip install fmpy` (and matplotlib for --figure). The master is the loop any co-simulation
tool runs: at t_k read the plant's y, set it and the reference into the controller, step the
controller (its u is then that sample's command), set u into the plant and step the plant over
[t_k, t_k + T_s].
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from smcgen.fmu import export
from smcgen.sim import Sine
from smcgen.sim.references import at


class Unit:
    """One co-simulation FMU instance (FMI 2 or 3), its variables by name."""

    def __init__(self, path: Path) -> None:
        md = read_model_description(str(path))
        self.fmi = int(md.fmiVersion[0])
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.step_size = float(md.defaultExperiment.stepSize)
        cls = FMU3Slave if self.fmi == 3 else FMU2Slave
        self.slave = cls(guid=md.guid, unzipDirectory=extract(str(path)),
                         modelIdentifier=md.coSimulation.modelIdentifier, instanceName=path.stem)
        self.slave.instantiate()
        if self.fmi == 2:
            self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()

    def refs(self, block: str) -> list[int]:
        """The value references of block[1], block[2], ... (FMI's structured names, 1-based)."""
        return [vr for name, vr in self.vr.items() if name.startswith(block + "[")]

    def set(self, vrs: list[int], values: np.ndarray) -> None:
        (self.slave.setFloat64 if self.fmi == 3 else self.slave.setReal)(vrs, [float(v) for v in values])

    def get(self, vrs: list[int]) -> np.ndarray:
        return np.array((self.slave.getFloat64 if self.fmi == 3 else self.slave.getReal)(vrs))


def cosimulate(controller: Path, plant: Path, duration: float) -> dict[str, np.ndarray]:
    """A1's reference 0.2 sin(pi t) on every joint; returns t, q, q_d, u at the samples."""
    ctl, pl = Unit(controller), Unit(plant)
    ts = ctl.step_size  # the controller's T_s
    n = len(ctl.refs("u"))
    reference = Sine(0.2, np.pi)
    y_ctl, ref_ctl, u_ctl = ctl.refs("y"), ctl.refs("ref"), ctl.refs("u")
    y_pl, u_pl = pl.refs("y"), pl.refs("u")
    out: dict[str, list] = {"t": [], "q": [], "q_d": [], "u": []}
    for k in range(int(round(duration / ts)) + 1):
        t = k * ts
        y = pl.get(y_pl)
        ref = at(reference, t, n)
        ctl.set(y_ctl, y)
        ctl.set(ref_ctl, np.concatenate(ref))
        ctl.slave.doStep(t, ts)
        u = ctl.get(u_ctl)
        pl.set(u_pl, u)
        pl.slave.doStep(t, ts)
        for key, value in (("t", t), ("q", y[:n]), ("q_d", ref[0]), ("u", u)):
            out[key].append(value)
    for unit in (ctl, pl):
        unit.slave.terminate()
        unit.slave.freeInstance()
    return {k: np.array(v) for k, v in out.items()}


def figure(run: dict[str, np.ndarray], unit: str, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_q, ax_e, ax_u) = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    for j in range(run["q"].shape[1]):
        ax_q.plot(run["t"], run["q"][:, j], label=f"q[{j + 1}]")
        ax_q.plot(run["t"], run["q_d"][:, j], "k--", lw=0.8)
        ax_e.plot(run["t"], 1e3 * (run["q"][:, j] - run["q_d"][:, j]), label=f"joint {j + 1}")
        ax_u.plot(run["t"], run["u"][:, j], label=f"u[{j + 1}]")
    ax_q.set_ylabel("q [rad]  (dashed: q_d)")
    ax_e.set_ylabel("q - q_d [mrad]")
    ax_u.set_ylabel(f"u [{unit}]")
    ax_u.set_xlabel("t [s]")
    for ax in (ax_q, ax_e, ax_u):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    ax_q.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("robot", nargs="?", default=str(Path(__file__).parent / "pneumatic_leg.yaml"))
    ap.add_argument("--fmi", type=int, choices=(2, 3), default=3)
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--out", type=Path, default=None, help="folder for the FMUs (default: a temporary one)")
    ap.add_argument("--figure", type=Path, default=None, help="write the closed-loop figure (PNG)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        fmus = export(args.robot, args.out or tmp, fmi=args.fmi)
        run = cosimulate(fmus.controller, fmus.plant, args.duration)
        unit = read_model_description(str(fmus.controller)).modelVariables
        u_unit = next(v.unit for v in unit if v.name == "u[1]") or "-"
    after = run["t"] >= 1.0
    err = np.max(np.abs(run["q"] - run["q_d"])[after], axis=0) if after.any() else np.array([])
    print(f"{fmus.controller.name} + {fmus.plant.name}, FMI {args.fmi}.0, {len(run['t'])} samples")
    print("max |q - q_d| after 1 s [rad]:", np.array2string(err, precision=5))
    if args.figure:
        figure(run, u_unit, args.figure, f"{Path(args.robot).stem}: the two FMUs in closed loop "
               f"(FMI {args.fmi}.0, FMPy master)")
        print(f"wrote {args.figure}")


if __name__ == "__main__":
    main()
