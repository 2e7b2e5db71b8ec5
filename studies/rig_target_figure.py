"""The figure and table of docs/tune.md, "A1 tuned for the combined rig" (issue 20's targets).

Before: examples/pneumatic_leg_tau.yaml (A2's leg measuring [q, tau], A1's sat gains, untuned);
after: examples/pneumatic_leg_rig.yaml (super-twisting, the gains `smcgen tune` found on the
combined rig of its rig section). Both on the C batch simulator (linear plant with the file's true
J, B, E; 4 RK4 sub-steps per sample), A1's scenario 0.2 sin(pi t), 3 s, metrics over t >= 1 s;
the rig's effects one at a time and combined (the after file's rig section). Prints one markdown
row per rig: max|e| in % of the peak (hip / knee), mean |di| per sample in mA, saturated share.
The figure: the knee's error and both designs' knee current on the combined rig.

    python studies/rig_target_figure.py [--out docs/tune_rig.png]   # a few seconds
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import smcgen  # noqa: E402
from smcgen.analysis.plots import _pyplot  # noqa: E402
from smcgen.description.rig import Rig  # noqa: E402
from smcgen.rig import effects_of, rig_of  # noqa: E402
from smcgen.sim import Sine, metrics, simulate_batch  # noqa: E402

AMPLITUDE, OMEGA, DURATION, AFTER = 0.2, np.pi, 3.0, 1.0
DESIGNS = {"before: pneumatic_leg_tau (sat, A1's gains)": "pneumatic_leg_tau",
           "after: pneumatic_leg_rig (super-twisting, tuned)": "pneumatic_leg_rig"}


def run(name: str, rig_keys: tuple[str, ...] | None):
    """(batch result, metrics) of one design with the chosen effects of pneumatic_leg_rig's rig."""
    path = ROOT / "examples" / f"{name}.yaml"
    ctl = smcgen.load_controller(ROOT / "generated" / name)
    ctl.init()
    desc = smcgen.load(path).description
    section = smcgen.load(ROOT / "examples" / "pneumatic_leg_rig.yaml").description.rig
    fx = None
    if rig_keys:
        fx = effects_of(Rig.model_validate({k: getattr(section, k) for k in rig_keys}), desc)
    res = simulate_batch(ctl, Sine(AMPLITUDE, OMEGA), DURATION, rig=fx, substeps=4, record=("q", "u", "u_raw"))
    return res, metrics(res, after=AFTER)


def row(m) -> str:
    err = 100 * m.max_error[0] / AMPLITUDE
    ch = 1e3 * m.chattering[0]
    sat = 100 * m.saturated_share[0]
    return (f"{err[0]:.2f} / {err[1]:.2f} %, {ch[0]:.3f} / {ch[1]:.3f} mA, "
            f"{sat[0]:.0f} / {sat[1]:.0f} % saturated")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "tune_rig.png"))
    args = ap.parse_args()
    rigs = {"none": None, "valve 100 Hz, ζ 0.7": ("valve",), "delay one sample": ("delay",),
            "encoder 2^14": ("encoder",), "friction 2 %": ("friction",),
            "combined": ("valve", "delay", "encoder", "friction")}
    print("| rig | " + " | ".join(DESIGNS) + " |")
    print("|---|---|---|")
    for label, keys in rigs.items():
        print(f"| {label} | " + " | ".join(row(run(name, keys)[1]) for name in DESIGNS.values()) + " |")
    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for label, name in DESIGNS.items():
        res, _ = run(name, tuple(rigs["combined"]))
        q, u = np.asarray(res.q)[0], np.asarray(res.u)[0]
        t = np.arange(q.shape[0]) * 1e-3
        axes[0].plot(t, 100 * (q[:, 1] - AMPLITUDE * np.sin(OMEGA * t)) / AMPLITUDE, lw=0.8, label=label)
        axes[1].plot(t, 1e3 * u[:, 1], lw=0.6, label=label)
    axes[0].axhline(1.0, color="k", lw=0.5, ls="--")
    axes[0].axhline(-1.0, color="k", lw=0.5, ls="--")
    axes[0].set_ylim(-6, 6)
    axes[0].set_ylabel("knee error [% of 0.2 rad]")
    axes[1].set_ylabel("knee current [mA]")
    axes[1].set_xlabel("t [s]")
    axes[0].set_title("A1 on the combined rig (100 Hz valve, 1 ms delay, 2^14 encoder, 2 % Coulomb)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
