"""Helpers of the identification tests: synthetic logs in smcgen simulate's trajectory layout."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def fourier(t: np.ndarray, n: int, seed: int, base: float = 0.5, harmonics: int = 4, amplitude: float = 0.4):
    """A seeded periodic motion q, qd, qdd (N, n): a sum of `harmonics` sines at multiples of base [Hz]."""
    rng = np.random.default_rng(seed)
    w = 2 * np.pi * base * np.arange(1, harmonics + 1)
    a = rng.normal(0.0, amplitude / harmonics, (harmonics, n))
    p = rng.uniform(0, 2 * np.pi, (harmonics, n))
    arg = w[None, :, None] * t[:, None, None] + p[None]
    q = (a[None] * np.sin(arg)).sum(1)
    qd = (a[None] * w[None, :, None] * np.cos(arg)).sum(1)
    qdd = -(a[None] * w[None, :, None] ** 2 * np.sin(arg)).sum(1)
    return q, qd, qdd


def write_log(path: Path, t: np.ndarray, joints: list[str], **signals: np.ndarray) -> Path:
    """CSV with t and signal[joint] columns (signals (N, n) by name), full precision."""
    cols = {"t": t}
    for name, arr in signals.items():
        for j, joint in enumerate(joints):
            cols[f"{name}[{joint}]"] = arr[:, j]
    np.savetxt(path, np.column_stack(list(cols.values())), delimiter=",", header=",".join(cols), comments="", fmt="%.17g")
    return path
