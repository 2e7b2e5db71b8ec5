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


def true_pi(robot, factors: dict[str, list[float]]) -> np.ndarray:
    """pi (13 n,) of a plant whose per-joint com, inertia, viscous, coulomb, armature are the file's times factors."""
    from smcgen.identify.regressor import prior_vector

    n = len(robot.joints)
    out = []
    for k, j in enumerate(robot.joints):
        m = j.body.mass * factors.get("mass", [1.0] * n)[k]
        c = np.array(j.body.com) * factors.get("com", [1.0] * n)[k]
        i = j.body.inertia
        ic = factors.get("inertia", [1.0] * n)[k] * np.array([[i.ixx, i.ixy, i.ixz], [i.ixy, i.iyy, i.iyz], [i.ixz, i.iyz, i.izz]])
        io = ic + m * (c @ c * np.eye(3) - np.outer(c, c))
        out.append([m, *(m * c), io[0, 0], io[0, 1], io[0, 2], io[1, 1], io[1, 2], io[2, 2]])
    rest = prior_vector(robot)[10 * n :].copy()
    for i, key in enumerate(("viscous", "coulomb", "armature")):
        rest[i * n : (i + 1) * n] *= np.asarray(factors.get(key, [1.0] * n))
    return np.concatenate([np.ravel(out), rest])


def mass_and_gravity(reg, pi: np.ndarray, robot, points: int = 13) -> tuple[np.ndarray, np.ndarray]:
    """M (N, n, n) and G (N, n) of parameters pi over a grid of the joint box (points per joint)."""
    from smcgen.actuators import joint_range

    axes = [np.linspace(*joint_range(j), points) for j in robot.joints]
    q = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, len(axes))
    z = np.zeros_like(q)
    g = reg.evaluate(q, z, z) @ pi
    m = np.stack([reg.evaluate(q, z, np.tile(e, (len(q), 1))) @ pi - g for e in np.eye(q.shape[1])], -1)
    return m, g


def plant_scale(layout, factors: dict[str, list[float]]) -> dict[str, np.ndarray]:
    """simulate_batch's plant_scale: per-joint factors spread over each field's entries."""
    out = {}
    for name, f in factors.items():
        field = layout.field(name)
        out[name] = np.repeat(np.asarray(f, dtype=float), field.size // len(field.joints))
    return out
