#!/usr/bin/env python3
"""Benchmark the generated C controller of the hydraulic arm (case study B1): target <= 0.2 us/step.

The measurement is bench_spine.py's (a generated C driver timing `hydraulic_arm_step` over 1024
precomputed random (y, ref) sets, beside CasADi's own C of the same law; then the Python binding
and the build), run on examples/hydraulic_arm.yaml with the hydraulic target for the C step.
The hydraulic law costs more than the pneumatic one: B(q, qd), E(q) and the valve inverse
J(q, tau-hat, sgn i) need the lever arm (a square root and a division per joint), the
reconstructed torque tau-hat (M, C, G, Fv at the state) and one more square root per joint.

Usage:  python benchmarks/bench_hydraulic.py [--quick] [--json out.json] [any bench_spine option]
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_spine  # noqa: E402
from _bench import REPO  # noqa: E402

ROBOT = REPO / "examples" / "hydraulic_arm.yaml"
TARGET_C_US = 0.2  # issue 4: controller step of the generated C for the hydraulic arm


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if "--robot" not in args:
        args = ["--robot", str(ROBOT), *args]
    bench_spine.TARGET_C_US = TARGET_C_US  # read by bench_spine's C section and its report
    return bench_spine.main(args)


if __name__ == "__main__":
    try:
        sys.exit(main())
    except RuntimeError as err:
        print(f"bench_hydraulic: error: {err}", file=sys.stderr)
        sys.exit(1)
