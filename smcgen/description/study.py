"""Robot-file sections for analysis (docs/analysis.md): uncertainty, scenario, requirements.

None of them changes the generated controller: they describe what the plant may really be
(`uncertainty`), what to run it through (`scenario`) and what counts as success
(`requirements`), for `smcgen check`, `smcgen simulate` and `smcgen robustness`.
Kept apart from schema.py so that the controller's format stays one readable definition.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, Union

from pydantic import Field, Strict, create_model

from .. import actuators
from .perjoint import check_len as _len_ok  # one rule for per-joint list lengths
from .perjoint import moving
from .messages import KeyedValueError
from .rig import RigUncertainty, check_rig
from .types import (
    Frozen, NonNegative, PerJointFraction, PerJointNonNegative, PerJointPositive, PerJointReal, Positive, Real,
    Share,
)

# Rigid-body parameters a file may declare uncertain or in error; the actuator kinds add theirs
# (ActuatorKind.uncertain), each a field of the plant's parameter layout (smcgen.model.plant).
RIGID_PARAMETERS = ("mass", "inertia", "com", "viscous", "coulomb", "armature")


# What the rigid-body keys are; the actuator kinds add theirs (ActuatorKind.uncertain) after them.
_RIGID = {
    "mass": "each body's mass", "inertia": "each inertia tensor", "com": "each centre-of-mass vector",
    "viscous": "viscous friction", "coulomb": "Coulomb friction", "armature": "the armature inertia",
}
assert tuple(_RIGID) == RIGID_PARAMETERS
_KEYS = {**_RIGID, **actuators.section_keys("uncertain")}

Uncertainty = create_model(
    "Uncertainty",
    __base__=Frozen,
    __doc__="""Relative half-widths r: the real plant parameter lies in value x [1 - r, 1 + r].

    `value` is the robot file's own (true) value; r is a scalar or one per joint.
    """,
    __module__=__name__,
    **{key: (PerJointFraction, Field(0.0, description=f"relative bound on {what}")) for key, what in _KEYS.items()},
    rig=(RigUncertainty | None, Field(None, description="relative bounds on the rig section's values")),
)

ParameterError = create_model(
    "ParameterError",
    __base__=Frozen,
    __doc__="Factors on the plant: simulated parameter = file value x factor (scalar or per joint).",
    __module__=__name__,
    **{key: (PerJointNonNegative if key in ("viscous", "coulomb", "armature") else PerJointPositive,
             Field(1.0, description=f"factor on {what}")) for key, what in _KEYS.items()},
)


class SineRef(Frozen):
    """q_d = offset + amplitude sin(omega t + phase), per joint."""

    type: Literal["sine"] = Field(description="reference kind")
    amplitude: PerJointReal = Field(description="amplitude [rad or m]")
    omega: PerJointPositive = Field(description="angular frequency [rad/s]")
    offset: PerJointReal = Field(0.0, description="offset [rad or m]")
    phase: PerJointReal = Field(0.0, description="phase [rad]")
    fade_in: NonNegative = Field(
        0.0, description="the sines grow from 0 to full amplitude over this time (septic ramp) [s]"
    )


class StepRef(Frozen):
    """q_d jumps from the start position to `target` at time `at` (derivatives zero)."""

    type: Literal["step"] = Field(description="reference kind")
    target: PerJointReal = Field(description="position after the step [rad or m]")
    at: NonNegative = Field(0.0, description="time of the step [s]")


class PointToPointRef(Frozen):
    """Smooth move from the start position to `target` over [start, start + time].

    Seventh-order polynomial: velocity, acceleration and jerk are zero at both ends, so the
    reference's third derivative (needed by relative-degree-3 laws) is continuous.
    """

    type: Literal["point_to_point"] = Field(description="reference kind")
    target: PerJointReal = Field(description="final position [rad or m]")
    time: Positive = Field(description="duration of the move [s]")
    start: NonNegative = Field(0.0, description="time the move starts [s]")


class SineTerm(Frozen):
    """One term of a multi-sine: amplitude sin(omega t + phase), per joint."""

    amplitude: PerJointReal = Field(description="amplitude [rad or m]")
    omega: PerJointPositive = Field(description="angular frequency [rad/s]")
    phase: PerJointReal = Field(0.0, description="phase [rad]")


class MultiSineRef(Frozen):
    """q_d = offset + sum of the terms' amplitude sin(omega t + phase), per joint."""

    type: Literal["multisine"] = Field(description="reference kind")
    terms: list[SineTerm] = Field(min_length=1, description="the sines that add up")
    offset: PerJointReal = Field(0.0, description="offset [rad or m]")
    fade_in: NonNegative = Field(
        0.0, description="the sines grow from 0 to full amplitude over this time (septic ramp) [s]"
    )


class FileRef(Frozen):
    """q_d and its derivatives from a CSV table, linearly interpolated between its rows.

    Columns (by header): t, then q_d[j], qd_d[j], qdd_d[j], qddd_d[j] for every joint name j.
    """

    type: Literal["file"] = Field(description="reference kind")
    path: str = Field(min_length=1, description="the CSV file, absolute or relative to the robot file")


Reference = Annotated[
    Union[SineRef, StepRef, PointToPointRef, MultiSineRef, FileRef], Field(discriminator="type")
]


class Noise(Frozen):
    """White Gaussian measurement noise, standard deviation per measured signal."""

    q: PerJointNonNegative = Field(0.0, description="on q [rad or m]")
    qd: PerJointNonNegative = Field(0.0, description="on qd [rad/s or m/s]")
    qdd: PerJointNonNegative = Field(0.0, description="on qdd [rad/s^2 or m/s^2]")
    tau: PerJointNonNegative = Field(0.0, description="on tau, with measured [q, tau] [N m or N]")
    seed: Annotated[int, Strict(), Field(ge=0)] = Field(0, description="seed of the noise generator")


class Scenario(Frozen):
    """A closed-loop run: duration, reference, start, noise and plant parameter errors."""

    duration: Positive = Field(description="simulated time [s]")
    reference: Reference = Field(description="the reference q_d(t); selected by 'type'")
    q0: list[Real] | None = Field(None, description="start position, one per joint (default 0); at rest")
    noise: Noise = Field(Noise(), description="measurement noise (default none)")
    parameter_error: ParameterError = Field(
        ParameterError(), description="plant = file value x factor (default: the file's values)"
    )


class Requirements(Frozen):
    """What a run must achieve (robustness success, simulate's pass line)."""

    max_error: PerJointPositive = Field(description="bound on max |q - q_d| over the window [rad or m]")
    rms_error: PerJointPositive | None = Field(None, description="bound on the RMS error over the window")
    after: NonNegative = Field(0.0, description="the window starts here: the transient is excluded [s]")
    max_saturated_share: Share | None = Field(
        None, description="bound on the share of samples at the command limit (over the whole run)"
    )
    max_chattering: PerJointPositive | None = Field(
        None, description="bound on the chattering index, mean |u_k - u_(k-1)| over the window [command unit]"
    )


def _check_factors(section: Any, key: str, n: int, kinds: list[actuators.ActuatorKind]) -> None:
    for name in type(section).model_fields:
        _len_ok(getattr(section, name), n, f"{key}.{name}")
    own = set().union(*(k.uncertain for k in kinds))
    foreign = set().union(*(k.uncertain for k in actuators.KINDS.values())) - own
    given = sorted(section.model_fields_set & foreign)
    if given:
        raise KeyedValueError(f"{key}.{given[0]}", f"{actuators.label(kinds)} joints have no parameter {given[0]}")


def check_study(robot: Any) -> Any:
    """Per-joint lengths (moving joints: the entries of q) and actuator-specific keys."""
    joints = [j for _, j in moving(robot)]
    if not joints:
        return robot  # the robot's own checks report this
    n = len(joints)
    kinds = list(dict.fromkeys(actuators.kind_of(j) for j in joints if j.actuator is not None))
    if robot.uncertainty is not None:
        _check_factors(robot.uncertainty, "uncertainty", n, kinds)
    sc = robot.scenario
    if sc is not None:
        _check_factors(sc.parameter_error, "scenario.parameter_error", n, kinds)
        ref = sc.reference
        for name in type(ref).model_fields:
            if name != "terms":
                _len_ok(getattr(ref, name), n, f"scenario.reference.{name}")
        for i, term in enumerate(getattr(ref, "terms", ())):
            for name in type(term).model_fields:
                _len_ok(getattr(term, name), n, f"scenario.reference.terms[{i}].{name}")
        for name in ("q", "qd", "qdd"):
            _len_ok(getattr(sc.noise, name), n, f"scenario.noise.{name}")
        if sc.q0 is not None and len(sc.q0) != n:
            _len_ok(sc.q0, n, "scenario.q0")
    if robot.rig is not None:
        check_rig(robot, robot.rig)
    runc = robot.uncertainty.rig if robot.uncertainty is not None else None
    for name in type(runc).model_fields if runc is not None else ():
        _len_ok(getattr(runc, name), n, f"uncertainty.rig.{name}")
    req = robot.requirements
    if req is not None:
        for name in ("max_error", "rms_error", "max_chattering"):
            _len_ok(getattr(req, name), n, f"requirements.{name}")
    return robot
