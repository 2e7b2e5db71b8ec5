"""The robot-file format, defined once: validation, frozen data and the JSON Schema all come from here.

Every model is frozen and forbids unknown keys. Semantic checks that need the whole
robot (per-joint list lengths, limits against the actuator kind) live in
:mod:`smcgen.description.checks`, so that this file stays a readable definition.
"""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import AfterValidator, ConfigDict, Field, PrivateAttr, Strict, create_model, field_validator, model_validator

from ..actuators import ActuatorSchema, section_keys
from .checks import (
    SWEEPS_DEFAULT, check_actuator, check_inertia, check_robot, check_version, nonzero_vector, not_c_keyword, not_null,
)
from .source import Source
from .rig import Rig
from .study import Requirements, Scenario, Uncertainty, check_study
from .types import (
    Frozen, NonNegative, PerJointNonNegative, PerJointPositive, Positive, Real, Vec3,
)

Identifier = Annotated[
    str,
    Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$", max_length=48),
    AfterValidator(not_c_keyword),
]


class Inertia(Frozen):
    """Inertia tensor about the centre of mass, in body axes (URDF convention) [kg m^2]."""

    ixx: NonNegative = Field(description="moment about the body x axis [kg m^2]")
    iyy: NonNegative = Field(description="moment about the body y axis [kg m^2]")
    izz: NonNegative = Field(description="moment about the body z axis [kg m^2]")
    ixy: Real = Field(0.0, description="product of inertia (URDF sign: the tensor entry) [kg m^2]")
    ixz: Real = Field(0.0, description="product of inertia [kg m^2]")
    iyz: Real = Field(0.0, description="product of inertia [kg m^2]")

    _check = model_validator(mode="after")(check_inertia)


class Body(Frozen):
    """The link moved by a joint; its frame is the joint frame."""

    mass: Positive = Field(description="mass [kg]")
    com: Vec3 = Field((0.0, 0.0, 0.0), description="centre of mass in the body frame [m]")
    inertia: Inertia = Field(description="inertia tensor about the centre of mass, body axes")


class Friction(Frozen):
    """Per-joint friction f_v qd + f_c tanh(qd / eps) (smooth, so that its derivative exists)."""

    viscous: NonNegative = Field(0.0, description="viscous coefficient f_v [N m s/rad or N s/m]")
    coulomb: NonNegative = Field(0.0, description="Coulomb level f_c [N m or N]")
    coulomb_eps: Positive = Field(
        0.01, description="smoothing velocity of f_c tanh(qd/eps) [rad/s or m/s]"
    )


def _ordered_pair(cls, v: tuple[float, float] | None) -> tuple[float, float] | None:
    if v is not None and not v[0] < v[1]:
        raise ValueError(f"lower limit {v[0]} is not below upper limit {v[1]}")
    return v


class Limits(Frozen):
    """Joint range and motion bounds (docs/equations.md §1: |qd| < qd_max, |qdd| < qdd_max)."""

    position: tuple[Real, Real] | None = Field(
        None, description="[lower, upper] [rad or m]; required except for continuous joints"
    )
    velocity: Positive = Field(description="|qd| bound [rad/s or m/s]")
    acceleration: Positive | None = Field(
        None, description="|qdd| bound [rad/s^2 or m/s^2]; needed only by smcgen check's gain bound"
    )

    _position = field_validator("position")(_ordered_pair)


# One of the actuator kinds' sections (smcgen.actuators: pneumatic, hydraulic, torque), by `type`.
Actuator = ActuatorSchema


JointType = Literal["revolute", "continuous", "prismatic", "fixed"]


class Joint(Frozen):
    """One joint of the kinematic tree and the body it moves (fixed joints: merged on load)."""

    name: Identifier = Field(description="C identifier, unique within the robot")
    type: JointType = Field(
        description="revolute [rad], continuous (revolute without range) [rad], prismatic [m], "
        "or fixed (its body is merged into the parent's)"
    )
    parent: Identifier | None = Field(
        None, description="name of the parent joint, or 'base'; default: the previous joint (base for the first)"
    )
    axis: Vec3 | None = Field(
        None, description="joint axis in the joint frame (normalised on load); required unless fixed"
    )
    xyz: Vec3 = Field((0.0, 0.0, 0.0), description="joint origin in the parent frame [m]")
    rpy: Vec3 = Field((0.0, 0.0, 0.0), description="joint orientation in the parent frame [rad]")
    armature: NonNegative = Field(
        0.0, description="reflected actuator inertia m l^2 added to M's diagonal (0.2.21)"
    )
    body: Body | None = Field(
        None, description="the link this joint moves; required unless fixed (a fixed joint without one is a frame)"
    )
    friction: Friction = Field(Friction(), description="joint friction (default none)")
    limits: Limits | None = Field(None, description="joint range and motion bounds; required unless fixed")
    actuator: Actuator | None = Field(
        None, description="what drives the joint; selected by 'type'; required unless fixed"
    )

    _axis = field_validator("axis")(nonzero_vector)
    _actuator = model_validator(mode="after")(check_actuator)


# The rigid body's nominal scale keys; the actuator kinds add theirs (ActuatorKind.scales) before them.
RIGID_SCALES = {
    "mass": (PerJointPositive, "factor on each body's mass"),
    "inertia": (PerJointPositive, "factor on each body's inertia tensor"),
    "com": (PerJointPositive, "factor on each body's centre-of-mass vector"),
    "viscous": (PerJointNonNegative, "factor on viscous friction"),
    "coulomb": (PerJointNonNegative, "factor on Coulomb friction"),
    "armature": (PerJointNonNegative, "factor on the armature inertia"),
}
Scale = create_model(
    "Scale",
    __base__=Frozen,
    __doc__="Per-parameter factors: nominal value = true value x factor (scalar or per joint).",
    __module__=__name__,
    **{key: (PerJointPositive, Field(1.0, description=doc)) for key, doc in section_keys("scales").items()},
    **{key: (kind, Field(1.0, description=doc)) for key, (kind, doc) in RIGID_SCALES.items()},
)


class Nominal(Frozen):
    """The controller's model: the true structure scaled, or reduced (docs/equations.md §3.1)."""

    scale: Scale = Field(Scale(), description="nominal = true x factor, per parameter")
    H: Literal["full", "zero"] = Field("full", description="zero drops H-hat entirely")
    C: Literal["full", "zero", "median"] = Field(
        "full", description="zero drops C-hat (and its derivative); median: C-hat(q_med, qd)"
    )
    M: Literal["full", "constant_diagonal", "median"] = Field(
        "full",
        description="constant_diagonal: diag(M-hat(M_at)); median: M-hat(q_med); both constant in time",
    )
    gain: Literal["full", "constant"] = Field(
        "full",
        description="hydraulic valve gain: full inverts J(q, tau-hat, sgn i); constant uses J_o k_o, "
        "J_o = max J_p sqrt(P_s) over the joint range",
    )
    M_at: list[Real] | None = Field(
        None, description="q at which the constant M-hat is taken, one per joint [rad or m] (default 0)"
    )


class Lambda3Formula(Frozen):
    """Lambda3-o = (Q - M^-1 dM/dt - M^-1 C - M^-1 B M) Lambda2-o, state dependent (docs/equations.md §4, (0.4.10))."""

    Q: PerJointPositive = Field(description="positive diagonal Q [1/s]")


class ObserverNominal(Frozen):
    """Structure of the observer's model f4-hat; each option defaults to the controller's."""

    H: Literal["full", "zero"] | None = Field(None, description="zero drops H-hat from f4-hat (default: as controller)")
    C: Literal["full", "zero", "median"] | None = Field(
        None, description="zero drops C-hat from f4-hat, median takes it at the range midpoints (default: as controller)"
    )
    M: Literal["full", "constant_diagonal", "median"] | None = Field(
        None, description="constant_diagonal: M-hat = diag(M-hat(M_at)) in f4-hat (default: as controller)"
    )
    M_at: list[Real] | None = Field(
        None, description="q of the constant M-hat, one per joint [rad or m] (default: as controller, else 0)"
    )


class Observer(Frozen):
    """Sliding-mode observer (0.4.2) for position-only measurement (docs/equations.md §4)."""

    Gamma1: PerJointPositive = Field(description="linear gain on x1-tilde in dx1-hat [1/s]")
    Gamma2: PerJointPositive = Field(description="linear gain on x1-tilde in dx2-hat [1/s^2]")
    Gamma3: PerJointPositive = Field(description="linear gain on x1-tilde in dx3-hat [1/s^3]")
    lambda1: PerJointPositive = Field(description="sliding gain Lambda1-o in dx1-hat [rad/s]")
    lambda2: PerJointPositive = Field(description="sliding gain Lambda2-o in dx2-hat [rad/s^2]")
    lambda3: Union[PerJointPositive, Lambda3Formula] = Field(
        description="sliding gain Lambda3-o in dx3-hat: constant [rad/s^3], or {Q: ...} for the formula of §4"
    )
    beta02: NonNegative = Field(0.0, description="bound of the robustifying term v [rad/s^3]; 0 switches v off")
    switching: Literal["sat", "sign"] = Field("sat", description="sat(x1-tilde/phi) or sgn(x1-tilde)")
    phi: PerJointPositive = Field(1e-4, description="boundary layer of sat(x1-tilde/phi) [rad or m]")
    method: Literal["euler", "rk4"] = Field("euler", description="explicit method between samples")
    substeps: Annotated[int, Strict(), Field(ge=1, le=1000)] = Field(
        10, description="fixed sub-steps per sample period"
    )
    f4: Literal["sample", "substep"] = Field(
        "sample", description="sample: the model part f4-hat once per sample, held over the sub-steps; "
        "substep: at every sub-step (and RK4 stage)",
    )
    nominal: ObserverNominal = Field(ObserverNominal(), description="structure of f4-hat")


class Estimator(Frozen):
    """Model-based estimator for measured [q, tau] (docs/estimator.md): qdd from the measured torque
    through the nominal rigid-body model, qd from a linear observer on q with that as feed-forward."""

    Gamma1: PerJointPositive = Field(description="gain on the position error in dq-hat [1/s]")
    Gamma2: PerJointPositive = Field(description="gain on the position error in dqd-hat [1/s^2]")
    Gamma3: PerJointPositive = Field(description="gain on the position error in the disturbance estimate [1/s^3]")
    method: Literal["euler", "rk4"] = Field("euler", description="explicit method between samples")
    substeps: Annotated[int, Strict(), Field(ge=1, le=1000)] = Field(
        10, description="fixed sub-steps per sample period"
    )


class Controller(Frozen):
    """Sliding-mode law (docs/equations.md §3): surface gains, feedback, switching and sampling."""

    lambda1: PerJointPositive | None = Field(None, description="surface gain on e_dot [1/s] (RD3)")
    lambda2: PerJointPositive | None = Field(None, description="surface gain on e [1/s^2] (RD3)")
    lambda_: PerJointPositive | None = Field(
        None, alias="lambda", description="surface gain on e [1/s] (RD2)"
    )
    F: PerJointPositive = Field(description="linear feedback on s [N m s/rad]")
    K: PerJointPositive | None = Field(
        None, description="switching gain [N m/s (pneumatic) or N m (torque)]; required except for super_twisting"
    )
    phi: PerJointPositive = Field(
        1.0, description="boundary layer of sat(s/phi) [rad/s^2 (pneumatic) or rad/s (torque)]; sat only"
    )
    switching: Literal["sat", "sign", "implicit", "super_twisting"] = Field(
        "sat",
        description="sat(s/phi), sgn(s), implicit (the one-step prediction solved for the switching term, "
        "docs/equations.md §6.1) or super_twisting (§6.2); docs/switching.md",
    )
    sweeps: Annotated[int, Strict(), Field(ge=1, le=100)] = Field(
        SWEEPS_DEFAULT,
        description="implicit with a full M-hat: coordinate-descent sweeps per step (fixed; a diagonal "
        "M-hat is solved exactly)",
    )
    k1: PerJointPositive | None = Field(None, description="super_twisting gain on |s|^(1/2) sgn(s) [sqrt(s units)/s]")
    k2: PerJointPositive | None = Field(None, description="super_twisting integral gain [s units/s^2]")
    L: PerJointPositive | None = Field(
        None, description="super_twisting: bound on |d/dt (M^-1 delta)| [s units/s^2]; gives k1 = 1.5 sqrt(L), k2 = 1.1 L"
    )
    discretisation: Literal["explicit", "implicit"] = Field(
        "explicit", description="super_twisting: explicit Euler or the implicit closed form (§6.2; docs/switching.md)"
    )
    sample_time: Positive = Field(description="T_s [s]")
    measured: list[Literal["q", "qd", "qdd", "tau"]] = Field(description="measured signals, in order")
    nominal: Nominal = Field(Nominal(), description="the controller's model of the robot")
    observer: Observer | None = Field(
        None, description="sliding-mode observer; required with measured [q], not allowed otherwise"
    )
    estimator: Estimator | None = Field(
        None, description="model-based estimator; required with measured [q, tau], not allowed otherwise"
    )

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)


class Robot(Frozen):
    """A fixed-base kinematic tree; a joint's parent is named, or the previous joint.

    After loading, ``joints`` holds the moving joints only, in the order of q (fixed joints
    are merged into their parent body by :func:`smcgen.description.tree.merge_fixed`).
    """

    version: Literal[1] = Field(description="format version")
    name: Identifier = Field(description="C identifier naming the robot and its functions")
    gravity: Vec3 = Field((0.0, 0.0, -9.81), description="gravity in the base frame [m/s^2]")
    joints: list[Joint] = Field(
        min_length=1, description="parents before children; the moving joints' order is the order of q"
    )
    controller: Controller | None = Field(
        None, description="the sliding-mode controller to generate; absent: model only (functions, plant, binding)"
    )
    # Analysis only (smcgen check/simulate/robustness); they do not change the generated code.
    uncertainty: Uncertainty | None = Field(None, description="bounds on the plant parameters")
    scenario: Scenario | None = Field(None, description="a closed-loop run to simulate")
    requirements: Requirements | None = Field(None, description="what a run must achieve")
    rig: Rig | None = Field(None, description="what the test rig adds to the plant (valve, delay, encoder, ...)")

    _version = field_validator("version", mode="before")(check_version)
    _controller = field_validator("controller", mode="before")(not_null)
    _check = model_validator(mode="after")(check_robot)
    _study = model_validator(mode="after")(check_study)
    # Set by the loader, kept by merge_fixed: where each joint (name -> key path: 'joints[3]', the
    # file's index with fixed joints counted, or "joints.<URDF name>") and the actuators of those
    # that do not have their own (URDF robots: 'default_actuator') are written in the robot file.
    _joint_keys: dict[str, str] = PrivateAttr(default_factory=dict)
    _actuator_keys: dict[str, str] = PrivateAttr(default_factory=dict)
    # Set by the loader for robots read from a URDF; not part of the format (nor of model_dump).
    _source: Source | None = PrivateAttr(None)

    @property
    def source(self) -> Source | None:
        """The URDF the robot was read from (its joint names, the load's warnings), else None."""
        return self._source

    def with_source(self, source: Source) -> "Robot":
        """The same robot, read from a URDF."""
        robot = self.model_copy()
        robot._source = source
        return robot

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the moving joints, in the order of q: the URDF's names for a URDF robot.

        The C names (``joints[k].name``) differ from them only where a URDF name is not a C
        identifier (docs/robot-format.md, URDF robots).
        """
        name = self._source.urdf_name if self._source is not None else str
        return tuple(name(j.name) for j in self.joints if j.type != "fixed")

    def joint_key(self, name: str, rest: str) -> str:
        """The key path of a setting `rest` of joint `name` (its C name) in its file: 'joints[3].rest'
        (the file's index, fixed joints counted), or for a URDF robot 'joints.<URDF name>.rest'."""
        return f"{self._joint_keys[name]}.{rest}"

    def actuator_key(self, name: str) -> str:
        """The key path of joint `name`'s actuator: joint_key(name, 'actuator'), or for a URDF joint
        without its own, 'default_actuator'."""
        return self._actuator_keys.get(name) or self.joint_key(name, "actuator")


class LimitsOverride(Frozen):
    """Limits for a URDF joint: each key given here replaces the URDF's value."""

    position: tuple[Real, Real] | None = Field(None, description="[lower, upper] [rad or m]")
    velocity: Positive | None = Field(None, description="|qd| bound [rad/s or m/s]")
    acceleration: Positive | None = Field(None, description="|qdd| bound [rad/s^2 or m/s^2] (URDF has none)")

    _position = field_validator("position")(_ordered_pair)


class JointOverride(Frozen):
    """What a URDF joint lacks: its actuator, friction, limits and armature."""

    actuator: Actuator | None = Field(None, description="replaces default_actuator for this joint")
    friction: Friction | None = Field(None, description="replaces the URDF's damping and friction")
    limits: LimitsOverride | None = Field(None, description="replaces the URDF's limits key by key")
    armature: NonNegative | None = Field(None, description="reflected actuator inertia [kg m^2 or kg]")


class LinkOverride(Frozen):
    """A URDF link's inertial parameters that replace the URDF's, key by key (link frame and axes)."""

    mass: Positive | None = Field(None, description="mass [kg]")
    com: Vec3 | None = Field(None, description="centre of mass in the link frame [m]")
    inertia: Inertia | None = Field(None, description="inertia tensor about the centre of mass, link axes [kg m^2]")


class UrdfRobot(Frozen):
    """A robot whose tree and bodies come from a URDF file; the rest is given here."""

    version: Literal[1] = Field(description="format version")
    name: Identifier = Field(description="C identifier naming the robot and its functions")
    gravity: Vec3 = Field((0.0, 0.0, -9.81), description="gravity in the base frame [m/s^2]")
    urdf: str = Field(min_length=1, description="the URDF file, absolute or relative to this file")
    default_actuator: Actuator | None = Field(
        None, description="actuator of the joints not given one in 'joints' (default: torque, range from URDF effort)"
    )
    default_limits: LimitsOverride | None = Field(
        None, description="limits applied to every moving joint before its own 'joints' entry"
    )
    joints: dict[str, JointOverride] = Field(
        default_factory=dict, description="per URDF joint name: actuator, friction, limits, armature"
    )
    locked: dict[str, Real] = Field(
        default_factory=dict,
        description="per URDF joint name: the position [rad or m] it is fixed at before anything else "
        "(a fixed joint placed by its motion there, as Pinocchio's buildReducedModel)",
    )
    links: dict[str, LinkOverride] = Field(
        default_factory=dict,
        description="per URDF link name: mass, com, inertia replacing the URDF's (smcgen identify writes them)",
    )
    controller: Controller | None = Field(
        None, description="the sliding-mode controller to generate; absent: model only (functions, plant, binding)"
    )
    # Analysis only, as in Robot (carried over to the expanded robot).
    uncertainty: Uncertainty | None = Field(None, description="bounds on the plant parameters")
    scenario: Scenario | None = Field(None, description="a closed-loop run to simulate")
    requirements: Requirements | None = Field(None, description="what a run must achieve")
    rig: Rig | None = Field(None, description="what the test rig adds to the plant (valve, delay, encoder, ...)")

    _version = field_validator("version", mode="before")(check_version)
    _controller = field_validator("controller", mode="before")(not_null)
