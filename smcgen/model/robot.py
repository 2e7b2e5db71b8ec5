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

# Name, arguments and outputs of each model function, in emission order (naming.MODEL_QUANTITIES); every
# output is a field of Dynamics. Shapes follow from n: matrices (n,n), vectors (n,). MCG returns M, C and G
# of one (q, qd) from one expression graph: the sin/cos of q, the placements and the composite inertias
# that M and C's recursions share are computed once (common-subexpression elimination across outputs).
MODEL_FUNCTIONS: tuple[tuple[str, tuple[str, ...], tuple[str, ...]], ...] = (
    ("M", ("q",), ("M",)),
    ("C", ("q", "qd"), ("C",)),
    ("G", ("q",), ("G",)),
    ("Fv", ("qd",), ("Fv",)),
    ("Mdot", ("q", "qd"), ("Mdot",)),
    ("Cdot", ("q", "qd", "qdd"), ("Cdot",)),
    ("Gdot", ("q", "qd"), ("Gdot",)),
    ("Fvdot", ("qd", "qdd"), ("Fvdot",)),
    ("nle", ("q", "qd"), ("nle",)),
    ("tau", ("q", "qd", "qdd"), ("tau",)),
    ("MCG", ("q", "qd"), ("M", "C", "G")),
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
        for name, args, outs in MODEL_FUNCTIONS:
            # A single output is named as its function (the binding's and C's name for it).
            names = [name] if len(outs) == 1 else list(outs)
            out[name] = ca.Function(name, [syms[a] for a in args], [getattr(d, f) for f in outs], list(args), names,
                                    _CSE)
        tau = ca.SX.sym("tau", self.n)
        qdd = ca.solve(d.M, tau - ca.mtimes(d.C, d.qd) - d.G - d.Fv)
        out["forward_dynamics"] = ca.Function("forward_dynamics", [d.q, d.qd, tau], [qdd], ["q", "qd", "tau"], ["qdd"])
        return out

    def _eval(self, name: str, *args: np.ndarray) -> np.ndarray:
        return self._eval_all(name, *args)[0]

    def _eval_all(self, name: str, *args: np.ndarray) -> tuple[np.ndarray, ...]:
        """Every output of a function: vectors (n,), matrices (n, n)."""
        res = self.functions[name].call([np.asarray(a, dtype=float).reshape(self.n) for a in args])
        return tuple(r.full()[:, 0] if r.shape[1] == 1 else r.full() for r in res)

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

    def MCG(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """M (n, n), C (n, n) and G (n,) at one state, from one function (the emitted <robot>_MCG)."""
        m, c, g = self._eval_all("MCG", q, qd)
        return m, c, g

    def forward_dynamics(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """qdd (n,) from M qdd + C qd + G + Fv = tau."""
        return self._eval("forward_dynamics", q, qd, tau)
