"""The rigid-body regressor and the base parameters (docs/equations.md §7).

Per moving body k (fixed joints merged), in its own frame, the 10 inertial parameters

    pi_k = (m, m c_x, m c_y, m c_z, I°_xx, I°_xy, I°_xz, I°_yy, I°_yz, I°_zz)

with I° the inertia about the body frame's origin (I° = I_c + m(|c|² 1 - c cᵀ)), then per joint
viscous friction, Coulomb friction and armature. The inverse dynamics with friction,
tau = M qdd + C qd + G + f_v qd + f_c tanh(qd/eps), is linear in them, so the regressor
Y = ∂tau/∂pi (n, 13 n) is exact by CasADi AD of the recursive Newton-Euler model
(smcgen.model.recursive.rnea) with symbolic parameters: no hand-written regressor.

Base parameters: the columns of Y stacked over random states, each scaled to unit norm, are
split by QR with column pivoting; a column is independent while |R_ii| > RANK_TOL (relative to
the unit-norm columns), and the others are combinations of those: beta = pi_1 + K pi_2 with
Y pi = Y_1 beta.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np
import scipy.linalg

from ..model.kinematics import Kinematics
from ..model.recursive import BodyInertia, rnea

INERTIAL = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz")
PER_JOINT = ("viscous", "coulomb", "armature")
RANK_TOL = 1e-8  # |R_ii| of unit-norm columns below this: dependent on the columns before it
ZERO_COLUMN = 1e-12  # a column whose norm is below this times the largest one is not excited at all
BASE_STATES = 60  # random states per joint for the base-parameter analysis (run.random_stack)
BASE_SEED = 20261222


def names_of(joints: list[str]) -> list[str]:
    """Parameter names (13 n,): 'hip.m', ..., then 'hip.viscous', ..., 'hip.armature', ..."""
    return [f"{j}.{p}" for j in joints for p in INERTIAL] + [f"{j}.{p}" for p in PER_JOINT for j in joints]


def prior_vector(robot) -> np.ndarray:
    """pi (13 n,) of a description whose joints are the moving ones (fixed merged)."""
    out = []
    for j in robot.joints:
        m, c = j.body.mass, np.array(j.body.com, dtype=float)
        i = j.body.inertia
        ic = np.array([[i.ixx, i.ixy, i.ixz], [i.ixy, i.iyy, i.iyz], [i.ixz, i.iyz, i.izz]])
        io = ic + m * (c @ c * np.eye(3) - np.outer(c, c))
        out.append([m, *(m * c), io[0, 0], io[0, 1], io[0, 2], io[1, 1], io[1, 2], io[2, 2]])
    rest = [[j.friction.viscous for j in robot.joints], [j.friction.coulomb for j in robot.joints],
            [j.armature for j in robot.joints]]
    return np.concatenate([np.ravel(out), np.ravel(rest)])


def body_values(pi: np.ndarray, k: int) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, com (3,), inertia about the com (3,3)) of body k from pi (13 n,)."""
    p = pi[10 * k : 10 * k + 10]
    m = float(p[0])
    c = p[1:4] / m
    io = np.array([[p[4], p[5], p[6]], [p[5], p[7], p[8]], [p[6], p[8], p[9]]])
    return m, c, io - m * (c @ c * np.eye(3) - np.outer(c, c))


@dataclass(frozen=True)
class Base:
    """The base parameters: beta = pi[independent] + K pi[dependent] (r,), Y pi = Y[:, independent] beta.

    unexcited: columns that are zero for every state (their parameters never act).
    """

    independent: np.ndarray  # (r,) column indices
    dependent: np.ndarray  # (P - r,)
    K: np.ndarray  # (r, P - r)
    unexcited: np.ndarray  # indices among dependent whose column is zero

    @property
    def rank(self) -> int:
        return len(self.independent)

    def of(self, pi: np.ndarray) -> np.ndarray:
        """beta (r,) of a full parameter vector pi (P,)."""
        return pi[self.independent] + self.K @ pi[self.dependent]

    def matrix(self, size: int) -> np.ndarray:
        """The (r, P) matrix of beta = matrix @ pi."""
        out = np.zeros((self.rank, size))
        out[:, self.independent] = np.eye(self.rank)
        out[:, self.dependent] = self.K
        return out

    def names(self, names: list[str]) -> list[str]:
        """A readable name per base parameter: 'hip.Iyy + 0.09 knee.m + ...'."""
        out = []
        for i, col in enumerate(self.independent):
            terms = [names[col]] + [f"{self.K[i, d]:+.4g} {names[c]}" for d, c in enumerate(self.dependent)
                                    if abs(self.K[i, d]) > 1e-12]
            out.append(" ".join(terms))
        return out


def base_of(y: np.ndarray) -> Base:
    """Base parameters of a stacked regressor y (rows, P) (see the module docstring)."""
    norms = np.linalg.norm(y, axis=0)
    scale = np.where(norms > ZERO_COLUMN * max(norms.max(), 1e-300), norms, 1.0)
    zero = norms <= ZERO_COLUMN * max(norms.max(), 1e-300)
    _, r, perm = scipy.linalg.qr(y / scale, mode="economic", pivoting=True)
    d = np.abs(np.diag(r))
    rank = int(np.sum(d > RANK_TOL))
    ind = np.sort(perm[:rank])
    dep = np.sort(perm[rank:])
    k, *_ = np.linalg.lstsq(y[:, ind], y[:, dep], rcond=None)
    k[np.abs(k) < 1e-10 * max(1.0, np.abs(k).max(initial=0.0))] = 0.0
    return Base(ind, dep, k, np.flatnonzero(zero[dep]))


class Regressor:
    """Y(q, qd, qdd) of a robot's kinematics and gravity, evaluated over many samples at once."""

    def __init__(self, kin: Kinematics, gravity: np.ndarray, joints: list[str]) -> None:
        self.kin, self.n = kin, kin.n
        self.gravity = np.asarray(gravity, dtype=float)
        self.names = names_of(joints)
        self.size = len(self.names)

    @cached_property
    def function(self) -> ca.Function:
        """Y: (q, qd, qdd) (n,) each -> (n, 13 n)."""
        n, kin = self.n, self.kin
        pi = ca.SX.sym("pi", self.size)
        inertias = []
        for k in range(n):
            p = pi[10 * k : 10 * k + 10]
            io = ca.vertcat(ca.horzcat(p[4], p[5], p[6]), ca.horzcat(p[5], p[7], p[8]), ca.horzcat(p[6], p[8], p[9]))
            inertias.append(BodyInertia(p[0], p[1:4], io))
        fv, fc, arm = pi[10 * n : 11 * n], pi[11 * n : 12 * n], pi[12 * n : 13 * n]
        q, qd, qdd = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n)
        tau = rnea(kin, inertias, [arm[k] for k in range(n)], q, qd, qdd, [ca.SX(g) for g in self.gravity])
        tau = tau + fv * qd + fc * ca.tanh(qd * ca.DM(1.0 / kin.coulomb_eps))
        y = ca.jacobian(tau, pi)
        return ca.Function("Y", [q, qd, qdd], [y], ["q", "qd", "qdd"], ["Y"], {"cse": True})

    def tau_function(self) -> ca.Function:
        """tau(q, qd, qdd, pi) (n,): Y pi, for output-error fits and predictions."""
        q, qd, qdd, pi = (ca.SX.sym(s, m) for s, m in (("q", self.n), ("qd", self.n), ("qdd", self.n), ("pi", self.size)))
        return ca.Function("tau", [q, qd, qdd, pi], [ca.mtimes(self.function(q, qd, qdd), pi)])

    def evaluate(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Y at N samples: q, qd, qdd (N, n) -> (N, n, 13 n)."""
        samples = q.shape[0]
        f = self.function.map(samples) if samples > 1 else self.function  # serial: threads lose on a shared machine
        out = f(q.T, qd.T, qdd.T).full()  # (n, 13 n * N), one block per sample
        return out.reshape(self.n, samples, self.size).transpose(1, 0, 2)
