"""The description stage: examples load, bad files fail with one clear line, schema file is current."""

from __future__ import annotations

import copy
import json
import math
import re
from pathlib import Path

import pytest
import yaml

from smcgen.description import Robot, load_description, parse
from smcgen.description.types import expand
from smcgen.description.jsonschema import json_schema, render
from smcgen.errors import DescriptionError

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
BAD = Path(__file__).resolve().parent / "bad_inputs"
PNEUMATIC = EXAMPLES / "pneumatic_leg.yaml"
TORQUE = EXAMPLES / "torque_leg.yaml"

# file -> (substring of the key path, substring of the reason). "" key: a whole-file error.
EXPECTED: dict[str, tuple[str, str]] = {
    "unknown_key_top.yaml": ("colour", "unknown key"),
    "unknown_key_nested.yaml": ("joints[0].body.mas", "did you mean 'mass'?"),
    "wrong_type_mass.yaml": ("joints[0].body.mass", "expected a number (got 'heavy')"),
    "quoted_number.yaml": ("joints[0].body.mass", "expected a number (got '1.5')"),
    "axis_two_values.yaml": ("joints[0].axis", "expected 3 values (got 2)"),
    "position_three_values.yaml": ("joints[1].limits.position", "expected 2 values (got 3)"),
    "per_joint_wrong_length.yaml": ("controller.F", "has 3 values but the robot has 2 joints"),
    "max_chattering_three_values.yaml": ("requirements.max_chattering", "has 3 values but the robot has 2 joints"),
    "scale_wrong_length.yaml": ("controller.nominal.scale.J", "has 3 values but the robot has 2 joints"),
    "negative_mass.yaml": ("joints[0].body.mass", "must be > 0 (got -1.5)"),
    "zero_mass.yaml": ("joints[1].body.mass", "must be > 0 (got 0)"),
    "nan_mass.yaml": ("joints[0].body.mass", "must be a finite number"),
    "inf_gain.yaml": ("controller.K[0]", "must be a finite number"),
    "inertia_not_positive_definite.yaml": ("joints[0].body.inertia", "not positive definite"),
    "inertia_triangle_inequality.yaml": ("joints[1].body.inertia", "triangle inequality"),
    "inertia_negative_moment.yaml": ("joints[0].body.inertia.ixx", "must be >= 0"),
    "zero_axis.yaml": ("joints[1].axis", "zero length"),
    "gain_F_zero.yaml": ("controller.F[1]", "must be > 0 (got 0)"),
    "gain_K_negative.yaml": ("controller.K", "must be > 0 (got -5)"),
    "gain_lambda1_negative.yaml": ("controller.lambda1[1]", "must be > 0 (got -90)"),
    "negative_friction.yaml": ("joints[0].friction.viscous", "must be >= 0"),
    "position_limits_inverted.yaml": ("joints[0].limits.position", "lower limit 1.5 is not below"),
    "current_range_inverted.yaml": ("joints[1].actuator.current", "min 0.02 is not below max -0.02"),
    "sample_time_zero.yaml": ("controller.sample_time", "must be > 0"),
    "missing_required_key.yaml": ("joints[0].limits", "required key is missing"),
    "missing_lambda2.yaml": ("controller.lambda2", "required for pneumatic joints"),
    "name_not_identifier.yaml": ("name", "must be a C identifier"),
    "joint_name_c_keyword.yaml": ("joints[1].name", "C keyword"),
    "measured_unsupported.yaml": ("controller.measured", "[q, qd] is not supported"),
    "observer_missing.yaml": ("controller.observer", "required when only q is measured"),
    "observer_not_hurwitz.yaml": ("controller.observer", "is not Hurwitz for joint 'knee'"),
    "observer_with_full_state.yaml": ("controller.measured", "the observer takes measured: [q] only"),
    "observer_gamma_wrong_length.yaml": ("controller.observer.Gamma2", "has 3 values but the robot has 2 joints"),
    "observer_lambda3_negative.yaml": ("controller.observer.lambda3", "must be > 0 (got -2)"),
    "observer_lambda3_Q_zero.yaml": ("controller.observer.lambda3.Q[1]", "must be > 0 (got 0)"),
    "observer_substeps_zero.yaml": ("controller.observer.substeps", "must be >= 1"),
    "observer_method_unknown.yaml": ("controller.observer.method", "must be one of 'euler', 'rk4'"),
    "observer_M_at_without_constant_diagonal.yaml": ("controller.observer.nominal.M_at", "only meaningful"),
    "observer_for_torque.yaml": ("controller.observer", "the observer of §4 is third order"),
    "measured_unknown_signal.yaml": ("controller.measured[2]", "must be one of 'q', 'qd', 'qdd', 'tau'"),
    "mixed_actuators.yaml": ("controller.lambda1", "has 2 values but the robot has 1 third-order joint (hip)"),
    "actuator_type_unknown.yaml": ("joints[0].actuator.type", "known types: 'pneumatic', 'hydraulic', 'torque'"),
    "joint_type_unknown.yaml": ("joints[0].type", "must be one of 'revolute', 'continuous', 'prismatic', 'fixed'"),
    "switching_unknown.yaml": ("controller.switching", "must be one of 'sat', 'sign', 'implicit', 'super_twisting'"),
    "implicit_with_phi.yaml": ("controller.phi", "switching 'implicit' does not use phi"),
    "implicit_sweeps_zero.yaml": ("controller.sweeps", "must be >= 1 (got 0)"),
    "super_twisting_without_gains.yaml": ("controller.k1", "super_twisting needs k1 and k2, or L"),
    "super_twisting_k1_zero.yaml": ("controller.k1[1]", "must be > 0 (got 0)"),
    "super_twisting_L_negative.yaml": ("controller.L", "must be > 0 (got -100)"),
    "discretisation_unknown.yaml": ("controller.discretisation", "must be one of 'explicit', 'implicit'"),
    "lambda_for_pneumatic.yaml": ("controller.lambda", "take 'lambda1' and 'lambda2', not 'lambda'"),
    "M_at_without_constant_diagonal.yaml": ("controller.nominal.M_at", "only meaningful with M: constant"),
    "scale_J_for_torque.yaml": ("controller.nominal.scale.J", "torque joints have no parameter J"),
    "unsupported_version.yaml": ("version", "unsupported format version 2"),
    "duplicate_joint_names.yaml": ("joints[1].name", "duplicate joint name 'hip'"),
    "duplicate_yaml_key.yaml": ("joints[0].body.mass", "duplicate key (lines 10 and 11)"),
    "not_a_mapping.yaml": ("", "must hold a mapping of keys"),
    "empty_file.yaml": ("", "the file is empty"),
    "invalid_yaml_syntax.yaml": ("line 29", "not valid YAML"),
    "hydraulic_theta_reaches_zero.yaml": ("joints[0].actuator.theta0", "reaches 0 at q = -0.5"),
    "hydraulic_theta_reaches_pi.yaml": ("joints[1].actuator.theta0", "reaches pi at q = 0.641593"),
    "hydraulic_cylinder_zero_length.yaml": ("joints[0].actuator.l_b", "cylinder length"),
    "hydraulic_negative_bulk_modulus.yaml": ("joints[0].actuator.bulk_modulus", "must be > 0 (got -7e+08)"),
    "hydraulic_zero_piston_area.yaml": ("joints[1].actuator.piston_area", "must be > 0 (got 0)"),
    "hydraulic_discharge_above_one.yaml": ("joints[0].actuator.discharge_coefficient", "must be <= 1 (got 1.2)"),
    "hydraulic_negative_leakage.yaml": ("joints[0].actuator.leakage", "must be >= 0"),
    "hydraulic_input_inverted.yaml": ("joints[0].actuator.input", "min 1.0 is not below max -1.0"),
    "hydraulic_lever_arm_negative.yaml": ("joints[0].actuator.theta0", "spans [3.5, 5.5] rad"),
    "hydraulic_prismatic.yaml": ("joints[0].actuator.type", "prismatic hydraulic joints are not supported"),
    "hydraulic_missing_l_a.yaml": ("joints[0].actuator.l_a", "required key is missing"),
    "hydraulic_measured_q_only.yaml": ("controller.observer", "required when only q is measured"),
    "mixed_torque_hydraulic.yaml": ("controller.lambda", "required for the torque joints (relative degree 2: elbow)"),
    "scale_J_for_hydraulic.yaml": ("controller.nominal.scale.J", "hydraulic joints have no parameter J"),
    "scale_k_o_for_pneumatic.yaml": ("controller.nominal.scale.k_o", "pneumatic joints have no parameter k_o"),
    "gain_option_for_pneumatic.yaml": ("controller.nominal.gain", "only hydraulic and hydraulic_rotary joints"),
    "hydraulic_rotary_prismatic.yaml": ("joints[0].actuator.type", "prismatic joints are not supported"),
    "hydraulic_rotary_cylinder_key.yaml": ("joints[0].actuator.l_a", "unknown key"),
    "scale_displacement_for_hydraulic.yaml": (
        "controller.nominal.scale.displacement", "hydraulic joints have no parameter displacement"
    ),
    "lambda_for_hydraulic.yaml": ("controller.lambda", "hydraulic joints (relative degree 3) take 'lambda1'"),
    "cylinder_exhaust_above_supply.yaml": ("joints[0].actuator.exhaust_pressure", "not below the supply pressure"),
    "cylinder_chamber_too_small.yaml": ("joints[1].actuator.chamber_volume", "would reach zero"),
    "does_not_exist.yaml": ("", "cannot read file"),  # deliberately absent from bad_inputs/
}
# Robot files around a URDF (tests/bad_inputs/urdf/<stem>.urdf), loaded with their model
# (smcgen.load: M(q) is checked there): file ("yaml" or "urdf"), key, reason.
URDF_EXPECTED: dict[str, tuple[str, str, str]] = {
    "urdf_negative_mass.yaml": ("urdf", "link 'lower' (line 13)", "mass -1 kg is negative"),
    "urdf_negative_moment.yaml": ("urdf", "link 'upper' (line 5)", "principal moment -0.0075 kg m^2 is negative"),
    "urdf_no_inertia_about_axis.yaml": (
        "yaml", "joints.elbow.armature", "joint 'elbow' moves no inertia about its axis"
    ),
    "urdf_c_name_collision.yaml": (
        "urdf", "joint 'elbow-1' (line 25)", "its C name 'elbow_1' is also that of joint 'elbow.1' (line 20)"
    ),
}
NOT_YAML = {"invalid_yaml_syntax.yaml", "duplicate_yaml_key.yaml"}  # PyYAML itself accepts duplicates
ABSENT = {"does_not_exist.yaml"}


def _error(path: Path) -> DescriptionError:
    with pytest.raises(DescriptionError) as info:
        load_description(str(path))
    return info.value


def _raw(path: Path = PNEUMATIC) -> dict:
    return yaml.safe_load(path.read_text(encoding="utf-8"))


# --------------------------------------------------------------------------- examples


@pytest.mark.parametrize("path", [PNEUMATIC, TORQUE], ids=lambda p: p.name)
def test_examples_load(path: Path) -> None:
    robot = load_description(path)
    assert isinstance(robot, Robot)
    assert [j.name for j in robot.joints] == ["hip", "knee"]
    assert robot.name == path.stem


def test_pneumatic_leg_values() -> None:
    robot = load_description(PNEUMATIC)
    ctl = robot.controller
    assert {j.actuator.type for j in robot.joints} == {"pneumatic"}
    assert ctl.lambda_ is None and ctl.measured == ["q", "qd", "qdd"]
    assert expand(ctl.lambda1, 2) == (40.0, 90.0)
    assert expand(ctl.nominal.scale.J, 2) == (1.3, 1.3)
    assert robot.joints[1].xyz == (0.0, 0.0, -0.30)


def test_torque_leg_values() -> None:
    robot = load_description(TORQUE)
    ctl = robot.controller
    assert {j.actuator.type for j in robot.joints} == {"torque"}
    assert [(j.actuator.torque.min, j.actuator.torque.max) for j in robot.joints] == [(-15, 15)] * 2
    assert ctl.lambda1 is None and ctl.lambda2 is None
    assert expand(ctl.lambda_, 2) == (20.0, 20.0)
    assert ctl.measured == ["q", "qd"] and ctl.switching == "sat" and ctl.sample_time == 0.001
    assert expand(ctl.nominal.scale.mass, 2) == (1.3, 1.3)


def test_torque_leg_is_the_pneumatic_leg_with_other_actuators() -> None:
    pneumatic, torque = load_description(PNEUMATIC), load_description(TORQUE)
    for a, b in zip(pneumatic.joints, torque.joints):
        assert a.model_dump(exclude={"actuator"}) == b.model_dump(exclude={"actuator"})
    assert pneumatic.gravity == torque.gravity


def test_robot_is_frozen() -> None:
    robot = load_description(PNEUMATIC)
    with pytest.raises(Exception):
        robot.name = "other"  # type: ignore[misc]


def test_axis_is_normalised_on_load() -> None:
    data = _raw()
    data["joints"][0]["axis"] = [0, 2, 0]
    data["joints"][1]["axis"] = [1, 1, 0]
    robot = parse(data)
    assert robot.joints[0].axis == (0.0, 1.0, 0.0)
    assert math.isclose(math.hypot(*robot.joints[1].axis), 1.0)


def test_defaults() -> None:
    data = _raw()
    del data["gravity"], data["joints"][0]["friction"], data["controller"]["nominal"]
    robot = parse(data)
    assert robot.gravity == (0.0, 0.0, -9.81)
    assert robot.joints[0].friction.viscous == 0.0 and robot.joints[0].friction.coulomb_eps == 0.01
    nominal = robot.controller.nominal
    assert (nominal.H, nominal.C, nominal.M, nominal.M_at) == ("full", "full", "full", None)
    assert nominal.scale.mass == 1.0


def test_constant_diagonal_nominal_accepts_M_at() -> None:
    data = _raw()
    data["controller"]["nominal"].update(H="zero", C="zero", M="constant_diagonal", M_at=[0.1, -0.2])
    nominal = parse(data).controller.nominal
    assert nominal.M_at == [0.1, -0.2]


def test_exponent_without_dot_is_a_number(tmp_path: Path) -> None:
    # PyYAML (YAML 1.1) would read 1e-3 as a string; the loader reads it as YAML 1.2 does.
    text = PNEUMATIC.read_text(encoding="utf-8").replace("sample_time: 0.001", "sample_time: 1e-3")
    path = tmp_path / "exp.yaml"
    path.write_text(text, encoding="utf-8")
    assert load_description(path).controller.sample_time == 0.001


# --------------------------------------------------------------------------- expand


def test_expand_scalar_and_list() -> None:
    assert expand(2, 3) == (2.0, 2.0, 2.0)
    assert expand(0.5, 1) == (0.5,)
    assert expand([1, 2.5], 2) == (1.0, 2.5)
    assert all(isinstance(v, float) for v in expand(3, 2))


def test_expand_rejects_wrong_length() -> None:
    with pytest.raises(ValueError, match="expected 3"):
        expand([1.0, 2.0], 3)


def test_per_joint_gains_expand_on_a_loaded_robot() -> None:
    data = _raw()
    data["controller"].update(F=7, K=[1, 2], phi=0.25)
    ctl = parse(data).controller
    n = 2
    assert expand(ctl.F, n) == (7.0, 7.0)
    assert expand(ctl.K, n) == (1.0, 2.0)
    assert expand(ctl.phi, n) == (0.25, 0.25)


# --------------------------------------------------------------------------- bad inputs


def test_every_bad_file_has_an_expectation() -> None:
    files = {p.name for p in BAD.glob("*.yaml")}
    assert files == (set(EXPECTED) - ABSENT) | set(URDF_EXPECTED)
    assert {p.name for p in (BAD / "urdf").glob("*.urdf")} == {Path(n).stem + ".urdf" for n in URDF_EXPECTED}
    assert len(files) >= 20


@pytest.mark.parametrize("name", sorted((set(EXPECTED) - ABSENT) | set(URDF_EXPECTED)))
def test_bad_file_starts_with_a_comment_and_is_yaml_unless_intended(name: str) -> None:
    text = (BAD / name).read_text(encoding="utf-8")
    assert text.startswith("# ") and len(text.splitlines()[0]) > 10
    if name not in NOT_YAML:
        yaml.safe_load(text)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_bad_file_is_rejected_with_one_clear_line(name: str) -> None:
    key, reason = EXPECTED[name]
    path = BAD / name
    err = _error(path)
    text = str(err)
    assert "\n" not in text, text
    assert text.startswith(f"{path}: "), text
    assert err.file == str(path)
    assert key in err.key, text
    assert reason in err.reason, text
    if key:
        assert text.startswith(f"{path}: {err.key}: "), text
    assert text.endswith(err.reason)


@pytest.mark.parametrize("name", sorted(URDF_EXPECTED))
def test_urdf_bad_file_is_rejected_with_one_clear_line(name: str) -> None:
    import smcgen

    which, key, reason = URDF_EXPECTED[name]
    path = BAD / name
    file = str(path) if which == "yaml" else str(BAD / "urdf" / f"{path.stem}.urdf")
    with pytest.raises(DescriptionError) as info:
        smcgen.load(path)
    err = info.value
    assert "\n" not in str(err) and str(err) == f"{file}: {key}: {err.reason}", str(err)
    assert err.key == key and reason in err.reason, str(err)


def test_duplicate_key_same_line(tmp_path: Path) -> None:
    text = PNEUMATIC.read_text(encoding="utf-8")
    text = text.replace("friction: {viscous: 0.05}", "friction: {viscous: 0.05, viscous: 1}")
    path = tmp_path / "dup.yaml"
    path.write_text(text, encoding="utf-8")
    err = _error(path)
    assert err.key == "joints[0].friction.viscous"
    assert "duplicate key" in err.reason and "columns" in err.reason


# --------------------------------------------------------------------------- parse(): messages


DELETE = object()  # marks a key to remove in _edited()


def _edited(data: dict, path: str, value: object) -> dict:
    """A deep copy of data with the value at a key path ("a.b[0].c") replaced or deleted."""
    data = copy.deepcopy(data)
    parts = [int(i) if i else k for k, i in re.findall(r"([^.\[\]]+)|\[(\d+)\]", path)]
    node = data
    for part in parts[:-1]:
        node = node[part]
    if value is DELETE:
        del node[parts[-1]]
    else:
        node[parts[-1]] = value
    return data


def _parse_error(data: dict) -> DescriptionError:
    with pytest.raises(DescriptionError) as info:
        parse(data, "robot.yaml")
    err = info.value
    assert "\n" not in str(err) and str(err).startswith("robot.yaml: ")
    return err


# Every kind of numeric field: scalars, vector entries, per-joint gains, list entries, factors.
NUMERIC_PATHS = [
    "joints[0].body.mass",
    "joints[0].body.com[2]",
    "joints[0].body.inertia.ixy",
    "joints[1].xyz[0]",
    "joints[1].rpy[1]",
    "joints[0].armature",
    "gravity[2]",
    "joints[0].friction.viscous",
    "joints[0].limits.position[1]",
    "joints[0].limits.velocity",
    "joints[0].actuator.current.max",
    "joints[0].actuator.J",
    "controller.F",
    "controller.lambda1[1]",
    "controller.phi",
    "controller.sample_time",
    "controller.nominal.scale.J",
    "controller.nominal.scale.viscous[0]",
]


@pytest.mark.parametrize("value", [float("nan"), float("inf"), float("-inf")], ids=str)
@pytest.mark.parametrize("path", NUMERIC_PATHS)
def test_non_finite_numbers_are_rejected(path: str, value: float) -> None:
    data = _raw()
    data["joints"][1].setdefault("rpy", [0, 0, 0])
    data["joints"][0].setdefault("armature", 0.0)
    data["controller"]["nominal"]["scale"]["viscous"] = [1.0, 1.0]
    assert parse(data)  # the baseline is valid: the error below is the non-finite value's
    err = _parse_error(_edited(data, path, value))
    assert err.key == path
    assert "finite" in err.reason


@pytest.mark.parametrize("spelling", [".nan", ".NaN", ".inf", "-.Inf", "+.inf"])
def test_non_finite_from_yaml_text(tmp_path: Path, spelling: str) -> None:
    text = PNEUMATIC.read_text(encoding="utf-8").replace("  phi: 1.0", f"  phi: {spelling}")
    path = tmp_path / "nf.yaml"
    path.write_text(text, encoding="utf-8")
    err = _error(path)
    assert err.key == "controller.phi" and "finite" in err.reason


@pytest.mark.parametrize(
    "path, value, key, reason",
    [
        ("controller.F", "abc", "controller.F", "expected a number or a list"),
        ("controller.F", [1, "a"], "controller.F[1]", "expected a number (got 'a')"),
        ("joints[0].axis", [0, 1, 0, 0], "joints[0].axis", "expected 3 values (got 4)"),
        ("joints[0].axis", "y", "joints[0].axis", "expected a list"),
        ("joints[0].actuator.type", DELETE, "joints[0].actuator.type", "'pneumatic', 'hydraulic', 'torque'"),
        ("joints[0].actuator.gain", 1, "joints[0].actuator.gain", "allowed keys: type, J"),
        ("joints[0].body.mass", True, "joints[0].body.mass", "expected a number (got true)"),
        ("version", True, "version", "must be the integer 1"),
        ("version", "1", "version", "must be the integer 1"),
        ("joints", [], "joints", "at least 1 entry"),
        ("name", "a" * 49, "name", "at most 48 characters"),
        ("joints[0].body", 5, "joints[0].body", "expected a mapping"),
        ("controller", None, "controller", "expected a mapping of keys (got null)"),
        ("controller.nominal.M", "diagonal", "controller.nominal.M", "'full', 'constant_diagonal'"),
        ("controller.lambda1", DELETE, "controller.lambda1", "required for pneumatic"),
        ("controller.F", [], "controller.F", "has 0 values but the robot has 2 joints"),
        (3, "x", "", "keys must be strings"),
    ],
)
def test_messages(path: str | int, value: object, key: str, reason: str) -> None:
    data = _raw()
    if isinstance(path, int):  # a non-string key cannot be written as a path
        data[path] = value
    else:
        data = _edited(data, path, value)
    err = _parse_error(data)
    assert err.key == key, str(err)
    assert reason in err.reason, str(err)


def test_constant_diagonal_M_at_needs_one_value_per_joint() -> None:
    data = _raw()
    data["controller"]["nominal"].update(M="constant_diagonal", M_at=[0])
    err = _parse_error(data)
    assert err.key == "controller.nominal.M_at" and "has 1 value but" in err.reason


def test_torque_robot_rejects_lambda1() -> None:
    data = _raw(TORQUE)
    data["controller"]["lambda1"] = 10
    with pytest.raises(DescriptionError, match=r"controller\.lambda1: torque joints"):
        parse(data)


def test_torque_robot_needs_lambda() -> None:
    data = _raw(TORQUE)
    del data["controller"]["lambda"]
    with pytest.raises(DescriptionError, match=r"controller\.lambda: required for torque joints"):
        parse(data)


def test_torque_robot_rejects_H_zero() -> None:
    data = _raw(TORQUE)
    data["controller"]["nominal"]["H"] = "zero"
    with pytest.raises(DescriptionError, match=r"controller\.nominal\.H: torque joints"):
        parse(data)


def test_parse_rejects_non_mapping() -> None:
    with pytest.raises(DescriptionError, match="must hold a mapping"):
        parse([1, 2], "x.yaml")


# --------------------------------------------------------------------------- docs


def test_format_doc_worked_example_is_the_example_file() -> None:
    doc = (ROOT / "docs" / "robot-format.md").read_text(encoding="utf-8")
    worked = doc.split("## Worked example", 1)[1]
    block = re.search(r"```yaml\n(.*?)```", worked, re.S)
    assert block is not None
    assert yaml.safe_load(block.group(1)) == _raw(PNEUMATIC)


def test_format_doc_names_every_key() -> None:
    doc = (ROOT / "docs" / "robot-format.md").read_text(encoding="utf-8")
    schema = json_schema()
    for definition in [schema, *schema["$defs"].values()]:
        for key in definition.get("properties", {}):
            assert f"`{key}`" in doc or f"`.{key}`" in doc or f"`inertia.{key}`" in doc, key


# --------------------------------------------------------------------------- JSON Schema


def test_checked_in_json_schema_is_current() -> None:
    checked_in = (ROOT / "docs" / "robot.schema.json").read_text(encoding="utf-8")
    assert checked_in == render(), "regenerate: python -m smcgen.description.jsonschema"


def test_json_schema_shape() -> None:
    schema = json_schema()
    assert schema["$schema"].endswith("2020-12/schema")
    assert [a["$ref"] for a in schema["anyOf"]] == ["#/$defs/Robot", "#/$defs/UrdfRobot"]
    assert set(schema["$defs"]["Robot"]["required"]) == {"version", "name", "joints"}  # controller: model only
    assert set(schema["$defs"]["UrdfRobot"]["required"]) == {"version", "name", "urdf"}
    assert "lambda" in schema["$defs"]["Controller"]["properties"]
    assert render() == render() and render().endswith("}\n")
    json.loads(render())


@pytest.mark.parametrize("path", [PNEUMATIC, TORQUE], ids=lambda p: p.name)
def test_examples_satisfy_the_json_schema(path: Path) -> None:
    jsonschema = pytest.importorskip("jsonschema")
    jsonschema.validate(_raw(path), json_schema())
