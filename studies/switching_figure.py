"""The comparison figure of docs/switching.md: sat, sign, implicit and super-twisting on case A1,
at T_s = 1 ms and at T_s = 5 ms (the same plant, errors and gains; generated C in the loop,
smcgen.sim.simulate's reference integrator as the plant).

Top row: the knee's current sample by sample over 0.1 s of the tracking phase; bottom row: its
tracking error. One line per law and sample time is printed too: max|e| over [1, T] s in % of the
amplitude and mean |di| per sample in mA (hip / knee).

    python studies/switching_figure.py [--out docs/switching.png] [--duration 4]   # about 2 min
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import smcgen  # noqa: E402
from smcgen.analysis.plots import _pyplot  # noqa: E402
from smcgen.sim import Sine, simulate  # noqa: E402

AMPLITUDE, OMEGA = 0.2, np.pi
LAWS = {  # label -> (example, controller changes; None removes a key)
    "sat (phi = 1)": ("pneumatic_leg", {}),
    "sign": ("pneumatic_leg", {"switching": "sign"}),
    "implicit": ("pneumatic_leg_implicit", {}),
    "super-twisting": ("pneumatic_leg_super_twisting", {}),
}
WINDOW = (2.0, 2.1)  # s: a tenth of a second of tracking, well after the start-up


def controller(key: str, example: str, changes: dict, ts: float, tmp: Path):
    data = yaml.safe_load((ROOT / "examples" / f"{example}.yaml").read_text(encoding="utf-8"))
    data["name"] = f"leg_{key}_{int(round(ts * 1e3))}ms"
    data["controller"].update({k: v for k, v in changes.items() if v is not None})
    data["controller"]["sample_time"] = ts
    path = tmp / f"{data['name']}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return smcgen.load(path), smcgen.load_controller(smcgen.build(path, out=tmp / data["name"]))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "switching.png")
    ap.add_argument("--duration", type=float, default=4.0)
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="switching-figure-"))
    plt = _pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex="col")
    for col, ts in enumerate((1e-3, 5e-3)):
        for label, (example, changes) in LAWS.items():
            key = "".join(c for c in label.split(" (")[0] if c.isalnum())
            model, ctl = controller(key, example, changes, ts, tmp)
            traj = simulate(model, ctl, Sine(AMPLITUDE, OMEGA), args.duration)
            late = traj.window(1.0, args.duration)
            err = 100 * np.max(np.abs(traj.q[late] - traj.q_d[late]), axis=0) / AMPLITUDE
            du = 1e3 * np.mean(np.abs(np.diff(traj.u[late], axis=0)), axis=0)
            print(f"T_s = {ts * 1e3:g} ms, {label:15s} max|e| {err[0]:.4f} / {err[1]:.4f} % of the amplitude, "
                  f"mean|di| {du[0]:.4f} / {du[1]:.4f} mA")
            w = traj.window(*WINDOW)
            text = f"{label}: {err[1]:.3g} %, {du[1]:.3g} mA"
            axes[0, col].step(traj.t[w], 1e3 * traj.u[w, 1], where="post", label=text, lw=0.9)
            axes[1, col].plot(traj.t[w], 1e3 * (traj.q[w, 1] - traj.q_d[w, 1]), label=label, lw=0.9)
        axes[0, col].set_title(f"knee, T_s = {ts * 1e3:g} ms (legend: max|e| over [1, 4] s, mean |di|)", fontsize=9)
        axes[0, col].set_ylabel("current [mA]")
        axes[1, col].set_ylabel("tracking error [mrad]")
        axes[1, col].set_xlabel("t [s]")
        for ax in axes[:, col]:
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=7, loc="best")
    fig.suptitle("case A1: explicit sat and sign, implicit, super-twisting (generated C, reference integrator)")
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
