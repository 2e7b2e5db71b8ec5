"""What an actuator kind is: one object per way of driving a joint, read by every stage.

A kind owns everything that depends on it, so that no other code asks which kind a joint is:

- the robot file: the pydantic model of its ``actuator:`` section (:attr:`ActuatorKind.schema`),
  its per-joint checks (joint types it drives, geometry), the checks that need the rigid-body
  model (:meth:`ActuatorKind.load_problem`), the nominal scale keys, analysis parameter keys and
  nominal options it accepts, and its rows of docs/robot-format.md (:attr:`format_doc`);
- the plant (smcgen.model.plant): its actuator state (name, unit, tolerance scale of the
  reference integrator), its physical parameters (the plant's run-time layout), the torque
  from the state, the state's rate and the rest state that balances gravity;
- identification (smcgen.identify, docs/equations.md §7): the torque a log gives, the actuator
  equation linear in the kind's unknowns theta (:meth:`ActuatorKind.ident_rows`), and the
  physical values theta stands for;
- the law (smcgen.control): the relative degree, the command (name, range key, unit), the
  nominal run-time parameters with their scale keys, and the third-order pieces of docs/equations.md
  §2.4: the diagonals of B and E and the input gain, full or constant.

Symbolic pieces work per joint on scalars (CasADi SX, or floats): q, qd, the actuator state a,
the command u, and the joint's parameter values as attributes of a namespace (physical ones for
the plant, nominal ones for the law), so the same code builds the true model (numbers) and the
controller's (run-time symbols).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any, ClassVar

import numpy as np

Values = SimpleNamespace  # a joint's parameter values by name: floats, or SX entries of a layout


@dataclass(frozen=True)
class Parameter:
    """A run-time parameter of a kind: one entry per joint of that kind.

    scale: for a nominal parameter, the ``controller.nominal.scale`` key whose factor it takes.
    """

    name: str
    unit: str
    doc: str
    scale: str | None = None


@dataclass(frozen=True)
class Command:
    """The command u of a joint: what it is, the actuator key of its range, its unit.

    display_unit, display_scale: how figures show it (e.g. mA = 1e3 A).
    """

    name: str
    range_key: str
    unit: str
    display_unit: str
    display_scale: float = 1.0


@dataclass(frozen=True)
class State:
    """The actuator's own state in the plant, one entry per joint.

    atol_scale: how much larger its absolute tolerance is than that of q and qd in the
    reference integrator (its unit may be much smaller: Pa against rad).
    """

    name: str
    unit: str
    atol_scale: float


def joint_range(joint: Any) -> tuple[float, float]:
    """A moving joint's position range; a full turn for a continuous joint (no range)."""
    position = joint.limits.position
    return (-math.pi, math.pi) if position is None else (float(position[0]), float(position[1]))


class ActuatorKind:
    """Base of the kinds; a kind module subclasses it once and registers the instance.

    Class attributes describe the kind; methods take the joint (its ``actuator`` is the
    kind's schema instance, ``limits`` its range) and per-joint scalars.
    """

    name: ClassVar[str]
    schema: ClassVar[type]
    relative_degree: ClassVar[int]
    command: ClassVar[Command]
    state: ClassVar[State | None] = None
    # Further state entries per joint after `state` (a two-chamber cylinder's P_n after P_p): the
    # plant then passes the joint's entries as one vector `a` and state_rate, rest_state return
    # as many rows.
    more_states: ClassVar[tuple[State, ...]] = ()
    # Columns a log may hold for identification that are not plant states (a linear pneumatic
    # joint's chamber pressures, which give its torque: ident_torque_of).
    log_states: ClassVar[tuple[State, ...]] = ()
    # Physical parameters: the plant's run-time layout, read from the actuator section by name.
    physical: ClassVar[tuple[Parameter, ...]] = ()
    # Nominal parameters: the controller's run-time layout (true values x scale factor).
    nominal: ClassVar[tuple[Parameter, ...]] = ()
    # controller.nominal.scale keys that act on this kind's nominal parameters -> description.
    scales: ClassVar[dict[str, str]] = {}
    # Physical parameters a file may declare uncertain or in error (uncertainty, parameter_error)
    # -> what they are ("the pneumatic current gain J").
    uncertain: ClassVar[dict[str, str]] = {}
    # controller.nominal options only this kind has: key -> what it is, for messages.
    options: ClassVar[dict[str, str]] = {}
    # The nominal scale key of the input gain: the sampled loop's Phi = 1 / its factor.
    gain_scale: ClassVar[str | None] = None
    # The parameter (physical and nominal, one name) that is a constant input gain; None when the
    # gain is 1 (direct torque) or depends on the state (then state_dependent_gain).
    gain_parameter: ClassVar[str | None] = None
    state_dependent_gain: ClassVar[bool] = False
    # Identification unknowns theta of the actuator equation, in the order of ident_rows' columns
    # (empty: the kind has nothing to identify), and the physical parameters they give.
    ident_theta: ClassVar[tuple[str, ...]] = ()
    ident_physical_names: ClassVar[tuple[str, ...]] = ()
    # Whether the torque obeys tau_dot = J u - B tau - E qd with the constant actuator keys J, B, E
    # (the chain through which smcgen identify --rig fits the rig's valve and delay, rigfit.py).
    linear_torque_rate: ClassVar[bool] = False
    # Whether load_problem says anything (the check then needs the gravity torque over a grid).
    checks_load: ClassVar[bool] = False
    plant_doc: ClassVar[str]  # the plant's equations, one C comment line (or two, joined by "\n * ")
    rest_doc: ClassVar[str] = ""  # what the rest state holds, appended to "at rest at q0"
    format_doc: ClassVar[str]  # its section of docs/robot-format.md, verbatim

    @property
    def states(self) -> tuple[State, ...]:
        """Every state entry of one joint's actuator, in the plant's order."""
        return () if self.state is None else (self.state, *self.more_states)

    @property
    def log_signals(self) -> tuple[State, ...]:
        """Every actuator column of one joint a log may hold: its states, then log_states."""
        return (*self.states, *self.log_states)

    @property
    def scale_keys(self) -> frozenset[str]:
        """The controller.nominal.scale keys that act on this kind's parameters."""
        return frozenset(self.scales)

    # ----------------------------------------------------------------- the robot file

    def command_range(self, joint: Any) -> tuple[float, float]:
        """(min, max) of the joint's command."""
        r = getattr(joint.actuator, self.command.range_key)
        return float(r.min), float(r.max)

    def torque_bound(self, joint: Any) -> float:
        """The largest |tau| [N m] the actuator can apply on the joint's declared limits (its range,
        and limits.velocity where the torque's own dynamics depend on it), from the file's physical
        values; inf when nothing bounds it. The estimator's range of a measured tau and its bound on
        d-hat (docs/estimator.md, "The box of d-hat")."""
        return math.inf

    def check_joint(self, joint: Any) -> None:
        """Raise KeyedValueError (key relative to the joint) if the kind cannot drive it."""

    def load_problem(self, joint: Any, q: np.ndarray, gravity: np.ndarray, grid: np.ndarray) -> tuple[str, str] | None:
        """(actuator key, reason) when the joint cannot hold its gravity load, else None.

        q (N,): the joint's position at N configurations grid (N, n); gravity (N,): its static
        gravity torque there. Kinds whose torque range is unbounded have no such problem.
        """
        return None

    # ----------------------------------------------------------------- values

    def physical_values(self, joint: Any) -> Values:
        """The joint's physical parameters as floats, from its actuator section."""
        return Values(**{p.name: float(getattr(joint.actuator, p.name)) for p in self.physical})

    def nominal_values(self, joint: Any, physical: Values) -> dict[str, Any]:
        """The nominal parameters (before scale factors) that physical values give, by name."""
        return {p.name: getattr(physical, p.name) for p in self.nominal}

    # ----------------------------------------------------------------- plant

    def torque(self, joint: Any, q: Any, a: Any, u: Any, p: Values) -> Any:
        """Joint torque from the actuator state a (None without a state) and command u."""
        raise NotImplementedError

    def state_rate(self, joint: Any, q: Any, qd: Any, a: Any, u: Any, p: Values) -> Any:
        """d a / dt of the actuator state (kinds with a state)."""
        raise NotImplementedError

    def rest_state(self, joint: Any, q0: Any, torque: Any, p: Values) -> Any:
        """The actuator state that gives `torque` (gravity) at rest at q0 (kinds with a state)."""
        raise NotImplementedError

    # ----------------------------------------------------------------- law (relative degree 3)

    def b_e(self, joint: Any, nom: Values, q: Any, qd: Any) -> tuple[Any, Any]:
        """(B, E) of the torque equation tau_dot + B tau + E qd = g u (docs/equations.md §2.4)."""
        raise ValueError(f"joint {joint.name!r} is {self.name}-driven: it has no third-order form")

    def input_gain(self, joint: Any, nom: Values, q: Any, tau: Any, sign: Any) -> Any:
        """g of that equation at (q, tau) for a command of sign `sign` (full model)."""
        raise ValueError(f"joint {joint.name!r} is {self.name}-driven: it has no third-order form")

    def constant_input_gain(self, joint: Any, nom: Values) -> Any:
        """A constant g for the whole joint range (nominal option gain: constant)."""
        raise ValueError(f"joint {joint.name!r} is {self.name}-driven: it has no third-order form")

    # ----------------------------------------------------------------- analysis

    def lever_arm(self, joint: Any, q: np.ndarray) -> np.ndarray | None:
        """The actuator's moment arm over positions q (N,), when its gain depends on it; else None."""
        return None

    def linearisation(self, joint: Any, q: np.ndarray) -> dict[str, np.ndarray] | None:
        """{"J", "B", "E"} (N,) each over positions q (N,), for a kind that derives them by
        linearising its plant (smcgen check reports them); None for the others."""
        return None

    # ----------------------------------------------------------------- identification (docs/equations.md §7)

    def ident_torque(self, joint: Any, q: np.ndarray, a: np.ndarray | None, u: np.ndarray) -> np.ndarray | None:
        """The joint torque (N,) a log gives: from the logged actuator state a (N,), None when not
        logged, and the command u (N,); None when the log does not determine it."""
        return None

    def ident_torque_of(self, joint: Any, q: np.ndarray, states: dict[str, np.ndarray], u: np.ndarray) -> np.ndarray | None:
        """The joint torque (N,) from the log's state columns `states` (name -> (N,), the kind's
        states that the log gives) and the command u (N,); None when they do not determine it.
        By default ident_torque of the first state."""
        return self.ident_torque(joint, q, states.get(self.state.name) if self.state is not None else None, u)

    def ident_columns_problem(self, joint: Any, present: set[str]) -> str | None:
        """Why the log's actuator columns of this joint (`present`: names of log_signals it has) do
        not give what they mean (a pressure without its pair, a constant the file lacks), else None."""
        return None

    def ident_state(self, joint: Any, q: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """The actuator state (N, ...) that gives torque tau (N, ...) at q (N,): linear in tau."""
        raise NotImplementedError

    def ident_rows(self, joint: Any, q: np.ndarray, qd: np.ndarray, a: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Phi (N, k) with Phi theta = d a / dt, the actuator equation linear in theta (k = len(ident_theta))."""
        raise NotImplementedError

    def ident_valid(self, joint: Any, a: np.ndarray) -> np.ndarray:
        """Where (N,) bool the actuator equation holds for the logged state a (N,); everywhere by default."""
        return np.ones(a.shape, dtype=bool)

    def ident_prior(self, joint: Any) -> np.ndarray:
        """theta (k,) at the robot file's values."""
        raise NotImplementedError

    def ident_physical(self, joint: Any, theta: np.ndarray) -> dict[str, float]:
        """The physical parameters (ident_physical_names, actuator keys of the robot file) theta gives."""
        raise NotImplementedError
