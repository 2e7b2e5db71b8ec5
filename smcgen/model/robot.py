"""The robot's own (true) model as CasADi functions with numpy evaluation."""

from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

from ..description import Robot
from ..description.tree import merge_fixed
from .dynamics import Dynamics, dynamics
from .kinematics import Kinematics, kinematics_of, true_params
from .plant import Plant, build_plant

# Name, arguments and output of each model function, in emission order (naming.MODEL_QUANTITIES). Shapes follow
# from n: matrices (n,n), vectors (n,).
MODEL_FUNCTIONS: tuple[tuple[str, tuple[str, ...], str], ...] = (
    ("M", ("q",), "M"),
    ("C", ("q", "qd"), "C"),
    ("G", ("q",), "G"),
    ("Fv", ("qd",), "Fv"),
    ("Mdot", ("q", "qd"), "Mdot"),
    ("Cdot", ("q", "qd", "qdd"), "Cdot"),
    ("Gdot", ("q", "qd"), "Gdot"),
    ("Fvdot", ("qd", "qdd"), "Fvdot"),
    ("nle", ("q", "qd"), "nle"),
    ("tau", ("q", "qd", "qdd"), "tau"),
)


# Common-subexpression elimination: the expanded Lagrange terms repeat a lot.
_CSE = {"cse": True}


class RobotModel:
    """A validated description with its true Lagrange model.

    Every evaluation takes and returns numpy arrays: q, qd, qdd (n,); matrices (n, n).
    """

    def __init__(self, description: Robot) -> None:
        # Fixed joints merged: joints are then the moving ones, in the order of q.
        self.description = merge_fixed(description)
        self.kinematics: Kinematics = kinematics_of(description)
        self.n = self.kinematics.n
        self.name = description.name
        self.joint_names = self.description.joint_names  # the URDF's names for a URDF robot

    @cached_property
    def symbolic(self) -> Dynamics:
        n = self.n
        q, qd, qdd = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n)
        return dynamics(self.kinematics, true_params(self.description), q, qd, qdd)

    @cached_property
    def plant(self) -> Plant:
        """The robot with its actuators as a plant, its physical parameters as inputs (model/plant.py)."""
        return build_plant(self.description, self.kinematics)

    @cached_property
    def functions(self) -> dict[str, ca.Function]:
        """CasADi functions of the true model, named as in MODEL_FUNCTIONS."""
        d = self.symbolic
        syms = {"q": d.q, "qd": d.qd, "qdd": d.qdd}
        out = {}
        for name, args, field in MODEL_FUNCTIONS:
            out[name] = ca.Function(name, [syms[a] for a in args], [getattr(d, field)], list(args), [name], _CSE)
        tau = ca.SX.sym("tau", self.n)
        qdd = ca.solve(d.M, tau - ca.mtimes(d.C, d.qd) - d.G - d.Fv)
        out["forward_dynamics"] = ca.Function("forward_dynamics", [d.q, d.qd, tau], [qdd], ["q", "qd", "tau"], ["qdd"])
        return out

    def _eval(self, name: str, *args: np.ndarray) -> np.ndarray:
        res = self.functions[name](*[np.asarray(a, dtype=float).reshape(self.n) for a in args]).full()
        return res[:, 0] if res.shape[1] == 1 else res

    def M(self, q: np.ndarray) -> np.ndarray:
        """Mass matrix (n, n)."""
        return self._eval("M", q)

    def C(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Christoffel Coriolis matrix (n, n)."""
        return self._eval("C", q, qd)

    def G(self, q: np.ndarray) -> np.ndarray:
        """Gravity torque (n,)."""
        return self._eval("G", q)

    def Fv(self, qd: np.ndarray) -> np.ndarray:
        """Friction torque (n,)."""
        return self._eval("Fv", qd)

    def Mdot(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        return self._eval("Mdot", q, qd)

    def Cdot(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return self._eval("Cdot", q, qd, qdd)

    def Gdot(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        return self._eval("Gdot", q, qd)

    def Fvdot(self, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return self._eval("Fvdot", qd, qdd)

    def nle(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Nonlinear effects C qd + G + Fv (n,): the torque that holds qdd = 0."""
        return self._eval("nle", q, qd)

    def tau(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Inverse dynamics M qdd + C qd + G + Fv (n,), friction included (the inverse of forward_dynamics)."""
        return self._eval("tau", q, qd, qdd)

    def forward_dynamics(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """qdd (n,) from M qdd + C qd + G + Fv = tau."""
        return self._eval("forward_dynamics", q, qd, tau)
