"""The robot-file format, defined once: validation, frozen data and the JSON Schema all come from here.

Every model is frozen and forbids unknown keys. Semantic checks that need the whole
robot (per-joint list lengths, limits against the actuator kind) live in
:mod:`smcgen.description.checks`, so that this file stays a readable definition.
"""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from .checks import check_inertia, check_robot, nonzero_vector

Vec3 = tuple[float, float, float]
Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]
# A gain given once for all joints or once per joint.
PerJointPositive = Union[Positive, list[Positive]]
PerJointNonNegative = Union[NonNegative, list[NonNegative]]
Identifier = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$", max_length=48)]


class Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


class Inertia(Frozen):
    """Inertia tensor about the centre of mass, in body axes (URDF convention) [kg m^2]."""

    ixx: NonNegative
    iyy: NonNegative
    izz: NonNegative
    ixy: float = 0.0
    ixz: float = 0.0
    iyz: float = 0.0

    _check = model_validator(mode="after")(check_inertia)


class Body(Frozen):
    """The link moved by a joint; its frame is the joint frame."""

    mass: Positive = Field(description="mass [kg]")
    com: Vec3 = Field((0.0, 0.0, 0.0), description="centre of mass in the body frame [m]")
    inertia: Inertia


class Friction(Frozen):
    viscous: NonNegative = Field(0.0, description="viscous coefficient f_v [N m s/rad or N s/m]")
    coulomb: NonNegative = Field(0.0, description="Coulomb level f_c [N m or N]")
    coulomb_eps: Positive = Field(
        0.01, description="smoothing velocity of f_c tanh(qd/eps) [rad/s or m/s]"
    )


class Limits(Frozen):
    position: tuple[float, float] = Field(description="[lower, upper] [rad or m]")
    velocity: Positive = Field(description="|qd| bound [rad/s or m/s]")
    acceleration: Positive = Field(description="|qdd| bound [rad/s^2 or m/s^2]")

    @field_validator("position")
    @classmethod
    def _ordered(cls, v: tuple[float, float]) -> tuple[float, float]:
        if not v[0] < v[1]:
            raise ValueError(f"lower limit {v[0]} is not below upper limit {v[1]}")
        return v


class Range(Frozen):
    min: float
    max: float

    @model_validator(mode="after")
    def _ordered(self) -> "Range":
        if not self.min < self.max:
            raise ValueError(f"min {self.min} is not below max {self.max}")
        return self


class PneumaticActuator(Frozen):
    """Identified linear pneumatic model: tau_dot = J i - B tau - E qd (equations.md §2.1)."""

    type: Literal["pneumatic"]
    J: Positive = Field(description="current gain [N m/(A s)]")
    B: Positive = Field(description="torque decay [1/s]")
    E: Positive = Field(description="velocity feedback [N m/rad]")
    current: Range = Field(description="servo-valve current range [A]")


class TorqueActuator(Frozen):
    """Direct torque input (relative degree 2)."""

    type: Literal["torque"]
    torque: Range = Field(description="torque range [N m or N]")


Actuator = Annotated[Union[PneumaticActuator, TorqueActuator], Field(discriminator="type")]


class Joint(Frozen):
    name: Identifier
    type: Literal["revolute", "prismatic"]
    axis: Vec3 = Field(description="joint axis in the joint frame (normalised on load)")
    xyz: Vec3 = Field((0.0, 0.0, 0.0), description="joint origin in the parent frame [m]")
    rpy: Vec3 = Field((0.0, 0.0, 0.0), description="joint orientation in the parent frame [rad]")
    armature: NonNegative = Field(
        0.0, description="reflected actuator inertia m l^2 added to M's diagonal (0.2.21)"
    )
    body: Body
    friction: Friction = Friction()
    limits: Limits
    actuator: Actuator

    _axis = field_validator("axis")(nonzero_vector)


class Scale(Frozen):
    """Per-parameter factors: nominal value = true value x factor (scalar or per joint)."""

    J: PerJointPositive = 1.0
    B: PerJointPositive = 1.0
    E: PerJointPositive = 1.0
    mass: PerJointPositive = 1.0
    inertia: PerJointPositive = 1.0
    com: PerJointPositive = 1.0
    viscous: PerJointNonNegative = 1.0
    coulomb: PerJointNonNegative = 1.0
    armature: PerJointNonNegative = 1.0


class Nominal(Frozen):
    """The controller's model: the true structure scaled, or reduced (equations.md §3.1)."""

    scale: Scale = Scale()
    H: Literal["full", "zero"] = Field("full", description="zero drops H-hat entirely")
    C: Literal["full", "zero"] = Field("full", description="zero drops C-hat (and its derivative)")
    M: Literal["full", "constant_diagonal"] = Field(
        "full", description="constant_diagonal: diag(M-hat(M_at)), constant in time"
    )
    M_at: list[float] | None = Field(None, description="q at which the constant M-hat is taken")


class Controller(Frozen):
    lambda1: PerJointPositive | None = Field(None, description="surface gain on e_dot [1/s] (RD3)")
    lambda2: PerJointPositive | None = Field(None, description="surface gain on e [1/s^2] (RD3)")
    lambda_: PerJointPositive | None = Field(
        None, alias="lambda", description="surface gain on e [1/s] (RD2)"
    )
    F: PerJointPositive = Field(description="linear feedback on s")
    K: PerJointPositive = Field(description="switching gain")
    phi: PerJointPositive = Field(1.0, description="boundary layer of sat(s/phi)")
    switching: Literal["sat", "sign"] = "sat"
    sample_time: Positive = Field(description="T_s [s]")
    measured: list[Literal["q", "qd", "qdd"]] = Field(description="measured signals, in order")
    nominal: Nominal = Nominal()

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)


class Robot(Frozen):
    """A serial chain: joint k's parent is joint k-1 (the first joint's is the fixed base)."""

    version: Literal[1] = Field(description="format version")
    name: Identifier = Field(description="C identifier naming the robot and its functions")
    gravity: Vec3 = Field((0.0, 0.0, -9.81), description="gravity in the base frame [m/s^2]")
    joints: list[Joint] = Field(min_length=1)
    controller: Controller

    _check = model_validator(mode="after")(check_robot)
