"""The bound on the estimator's disturbance estimate d-hat (docs/estimator.md, "The box of d-hat").

d is the part of the acceleration that the nominal rigid-body model misses, d = qdd - a(q, qd, tau)
with a = M-hat(q)^-1 (tau - h-hat(q, qd)), h-hat = C-hat qd + G-hat + Fv-hat (estimator.py): that is
what d-hat converges to. For a true state inside the file's declared limits (q in limits.position,
|qd| <= limits.velocity, |qdd| <= limits.acceleration) and a torque inside what the actuators can
apply (|tau_k| <= T_k, ActuatorKind.torque_bound),

    |d_j| <= A_j + max_{q, qd, tau} |a_j| = A_j + max_{q, qd} ( sum_k |M-hat^-1_jk(q)| T_k + |(M-hat^-1 h-hat)_j| )

(over the torque box, |sum_k m_k (tau_k - h_k)| is largest with each tau_k = +-T_k of the sign of
m_k times that of the sum: sum_k |m_k| T_k + |sum_k m_k h_k|). The maximum over (q, qd) is taken on
a seeded sample of SAMPLES states; the bound is MARGIN times it, the factor the observer's box
takes on the velocity and acceleration limits (room for the estimate's transient error, and for
what the sample misses of the maximum). Without a bound d-hat is state integrated over any number
of steps that nothing keeps finite.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

from .. import actuators
from ..actuators import joint_range
from ..description import Robot
from ..model.kinematics import Kinematics
from .estimator import model_acceleration
from .literal import round_up
from .params import layout_of

MARGIN = 2.0
SAMPLES = 20_000
SEED = 23
DIGITS = 3  # significant digits of the bound, rounded up


def declared_acceleration(joint: Any, sample_time: float) -> float:
    """A joint's |qdd| bound [rad/s^2]: limits.acceleration, or velocity / sample_time where none is
    declared (the velocity bound reached in one sample; the stand-in of the EVA harness too)."""
    lim = joint.limits
    return float(lim.acceleration) if lim.acceleration is not None else float(lim.velocity) / sample_time


def torque_bounds(robot: Robot) -> tuple[float, ...]:
    """T (n,): the largest |tau| each joint's actuator can apply [N m] (inf: nothing bounds it)."""
    return tuple(float(actuators.kind_of(j).torque_bound(j)) for j in robot.joints)


def sample_states(robot: Robot, samples: int = SAMPLES, seed: int = SEED) -> tuple[np.ndarray, np.ndarray]:
    """q, qd (samples, n) each: q uniform on the joint ranges (a continuous joint: one turn); qd
    uniform in the velocity box for the first half, on its corners (where the velocity-squared
    terms peak) for the second."""
    rng = np.random.default_rng(seed)
    lo, hi = np.array([joint_range(j) for j in robot.joints]).T
    vel = np.array([float(j.limits.velocity) for j in robot.joints])
    q = rng.uniform(lo, hi, size=(samples, len(vel)))
    half = samples // 2
    unit = np.concatenate([rng.uniform(-1.0, 1.0, size=(half, len(vel))),
                           rng.choice([-1.0, 1.0], size=(samples - half, len(vel)))])
    return q, unit * vel


def model_acceleration_bound(robot: Robot, kin: Kinematics, q: np.ndarray, qd: np.ndarray,
                             torque: tuple[float, ...]) -> np.ndarray:
    """max over |tau_k| <= torque_k of |a_j(q, qd, tau)| at each state: (samples, n), for
    q, qd (samples, n), the nominal model at the file's parameters."""
    n = kin.n
    layout = layout_of(robot)
    f = {fld.name: ca.SX.sym(fld.name, fld.size) for fld in layout.fields}
    qs, qds, taus = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("tau", n)
    a = model_acceleration(kin, f, qs, qds, taus)
    inverse = ca.jacobian(a, taus)  # M-hat^-1: a is linear in tau
    at_zero = ca.substitute(a, taus, ca.SX.zeros(n))  # -M-hat^-1 h-hat
    params = [f[fld.name] for fld in layout.fields]
    fn = ca.Function("a_bound", [qs, qds, *params], [ca.mtimes(ca.fabs(inverse), ca.DM(torque)) + ca.fabs(at_zero)])
    values = [ca.DM(fld.default) for fld in layout.fields]
    return np.asarray(fn.map(len(q))(q.T, qd.T, *values)).T


def disturbance_bound(robot: Robot, kin: Kinematics, samples: int = SAMPLES) -> tuple[float, ...]:
    """D (n,) [rad/s^2]: MARGIN (A_j + max |a_j|) over the sampled declared states, A_j =
    declared_acceleration; () when an actuator's torque is unbounded (d-hat is then left free:
    M-hat^-1 couples every joint to it)."""
    torque = torque_bounds(robot)
    acc = [declared_acceleration(j, robot.controller.sample_time) for j in robot.joints]
    if not all(math.isfinite(t) for t in torque):
        return ()
    q, qd = sample_states(robot, samples)
    peak = model_acceleration_bound(robot, kin, q, qd, torque).max(axis=0)
    return tuple(round_up(MARGIN * (a + p), DIGITS) for a, p in zip(acc, peak))
