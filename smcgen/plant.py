"""Third-order robots as plants in their physical state, for the reference integrator.

The state is x = (q, qd, a) with one actuator state per joint: the torque tau (pneumatic,
equations.md §2.1) or the cylinder pressure P (hydraulic, §2.2). The hydraulic joint is
integrated through its physical chain (orifice law with the clamp, continuity equation,
tau = J_p A_2 P), not through the torque form (0.5.6) the controller is derived from, so a
closed-loop test checks the derivation too.
"""

from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

from .actuators import kind_of
from .model.robot import RobotModel

# Per actuator kind: how much larger its state's absolute tolerance is than that of q and qd
# (1e-12 by default in smcgen.simulate): tau is in N m, P in Pa (1e6 .. 1e7 in service).
ACTUATOR_ATOL_SCALE = {"pneumatic": 1.0, "hydraulic": 1e8}


class ThirdOrderPlant:
    """The true robot with its actuators: x (3n,) = (q, qd, a), command u (n,) [A or V].

    Same interface as smcgen.simulate.Plant (rhs, initial_state, signals, nx), which builds it
    for any robot with a hydraulic joint.
    """

    has_actuator_state = True  # qdd depends on the state only, not on the command

    def __init__(self, model: RobotModel) -> None:
        self.model = model
        self.n = model.n
        self.nx = 3 * model.n
        self.kinds = tuple(j.actuator.type for j in model.description.joints)
        if "torque" in self.kinds:
            raise ValueError("torque-driven joints have no actuator state; this plant is for third-order robots")

    def torque_symbolic(self, q: ca.SX, a: ca.SX) -> ca.SX:
        """tau (n,) from the actuator states: tau itself, or J_p A_2 P."""
        joints = self.model.description.joints
        return ca.vertcat(*[kind_of(j).torque(j, q[k], a[k], None, kind_of(j).physical_values(j))
                            for k, j in enumerate(joints)])

    def _actuator_rate(self, q: ca.SX, qd: ca.SX, a: ca.SX, u: ca.SX) -> ca.SX:
        joints = self.model.description.joints
        return ca.vertcat(*[kind_of(j).state_rate(j, q[k], qd[k], a[k], u[k], kind_of(j).physical_values(j))
                            for k, j in enumerate(joints)])

    @cached_property
    def functions(self) -> dict[str, ca.Function]:
        """rhs(x, u) -> xdot (3n,), measure(x) -> (q, qd, qdd) (3n,), torque(x) -> tau (n,)."""
        n = self.n
        x, u = ca.SX.sym("x", 3 * n), ca.SX.sym("u", n)
        q, qd, a = x[:n], x[n : 2 * n], x[2 * n :]
        d = self.model.symbolic
        sub = lambda e: ca.substitute(e, ca.vertcat(d.q, d.qd), ca.vertcat(q, qd))  # noqa: E731
        tau = self.torque_symbolic(q, a)
        qdd = ca.solve(sub(d.M), tau - ca.mtimes(sub(d.C), qd) - sub(d.G) - sub(d.Fv))
        xdot = ca.vertcat(qd, qdd, self._actuator_rate(q, qd, a, u))
        return {
            "rhs": ca.Function("rhs", [x, u], [xdot], {"cse": True}),
            "measure": ca.Function("measure", [x], [ca.vertcat(q, qd, qdd)], {"cse": True}),
            "torque": ca.Function("torque", [x], [tau]),
        }

    def rhs(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """xdot (3n,) at state x (3n,) under the held command u (n,)."""
        return self.functions["rhs"](x, u).full()[:, 0]

    def measure(self, x: np.ndarray) -> np.ndarray:
        """Full third-order measurement y = (q, qd, qdd) (3n,)."""
        return self.functions["measure"](x).full()[:, 0]

    def torque(self, x: np.ndarray) -> np.ndarray:
        """Actuator torques tau (n,)."""
        return self.functions["torque"](x).full()[:, 0]

    def initial_state(self, q0: np.ndarray) -> np.ndarray:
        """x0 (3n,): at rest at q0 with the actuator torque balancing gravity (tau = G(q0))."""
        q0 = np.asarray(q0, dtype=float).reshape(self.n)
        g = self.model.G(q0)
        joints = self.model.description.joints
        a = np.array([float(kind_of(j).rest_state(j, q0[k], g[k], kind_of(j).physical_values(j)))
                      for k, j in enumerate(joints)])
        return np.concatenate([q0, np.zeros(self.n), a])

    def atol_scale(self) -> np.ndarray:
        """Factor (nx,) on the integrator's absolute tolerance per state entry (see ACTUATOR_ATOL_SCALE)."""
        return np.concatenate([np.ones(2 * self.n), [ACTUATOR_ATOL_SCALE[k] for k in self.kinds]])

    def signals(self, x: np.ndarray, u: np.ndarray) -> dict[str, np.ndarray]:
        """q, qd, qdd, tau (n,) each at state x (u is not needed: the torque is a state)."""
        del u
        n = self.n
        y = self.measure(x)
        return {"q": x[:n].copy(), "qd": x[n : 2 * n].copy(), "qdd": y[2 * n :], "tau": self.torque(x),
                "P": x[2 * n :].copy()}
