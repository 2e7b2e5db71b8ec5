"""The actuator kinds (smcgen.actuators): each kind's declarations agree with the robot-file format,
its docs, the run-time layouts it produces, and no other module compares kind names."""

from __future__ import annotations

import re
import typing

import numpy as np
import pytest
from robots import ROOT

from smcgen import actuators
from smcgen.description.schema import Joint, Scale
from smcgen.description.study import RIGID_PARAMETERS, ParameterError, Uncertainty

KINDS = list(actuators.KINDS.values())


def test_registry_is_the_schema_union_in_order():
    union = typing.get_args(typing.get_args(Joint.model_fields["actuator"].annotation)[0])[0]
    assert typing.get_args(union) == tuple(k.schema for k in KINDS)
    for kind in KINDS:
        assert typing.get_args(kind.schema.model_fields["type"].annotation) == (kind.name,)


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.name)
def test_kind_declarations_fit_the_format(kind):
    fields = kind.schema.model_fields
    assert kind.command.range_key in fields
    assert {p.name for p in kind.physical} <= set(fields)  # read from the actuator section by name
    assert kind.scale_keys <= set(Scale.model_fields)
    assert {p.scale for p in kind.nominal if p.scale is not None} == kind.scale_keys  # every key acts on a parameter
    assert set(kind.uncertain) <= {p.name for p in kind.physical}
    assert set(kind.uncertain) <= set(Uncertainty.model_fields) & set(ParameterError.model_fields)
    assert (kind.state is None) == (kind.relative_degree == 2)
    assert kind.gain_scale is None or kind.gain_scale in kind.scale_keys


def test_format_sections_are_the_rigid_keys_and_the_kinds():
    """A kind's keys enter controller.nominal.scale, uncertainty and parameter_error by itself."""
    assert list(Scale.model_fields) == [*actuators.section_keys("scales"), "mass", "inertia", "com", "viscous",
                                        "coulomb", "armature"]


def test_analysis_keys_are_the_rigid_ones_and_the_kinds():
    kinds = {k for kind in KINDS for k in kind.uncertain}
    # uncertainty also takes the rig's uncertain values (valve, delay, ...: smcgen/rig), never the plant's
    for section, extra in ((Uncertainty, {"rig"}), (ParameterError, set())):
        assert set(section.model_fields) == set(RIGID_PARAMETERS) | kinds | extra


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: k.name)
def test_format_doc_rows_are_in_the_robot_format_page(kind):
    doc = (ROOT / "docs" / "robot-format.md").read_text(encoding="utf-8")
    assert kind.format_doc in doc, f"docs/robot-format.md lacks the {kind.name} section of smcgen/actuators"


def test_no_module_outside_the_kinds_compares_kind_names():
    pattern = re.compile(r"""["'](""" + "|".join(map(re.escape, actuators.KINDS)) + r""")["']""")
    hits = []
    for path in sorted((ROOT / "smcgen").rglob("*.py")):
        rel = path.relative_to(ROOT / "smcgen").as_posix()
        if rel.startswith("actuators/"):
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            # urdfneeds.py writes the robot-file section of the default actuator (data, not a kind test).
            if pattern.search(line) and not (rel == "description/urdfneeds.py" and '{"type": "torque"' in line):
                hits.append(f"{rel}:{number}: {line.strip()}")
    assert not hits, "\n".join(hits)


def test_mixed_kinds_share_nothing_and_group_by_joint(tmp_path):
    """A parameter covers the joints whose kind has it, in joint order (mixed robots)."""
    import yaml

    from robots import HYDRAULIC_ARM, PNEUMATIC_LEG

    import smcgen

    data = yaml.safe_load(HYDRAULIC_ARM.read_text())
    data["joints"][0]["actuator"] = {**yaml.safe_load(PNEUMATIC_LEG.read_text())["joints"][0]["actuator"], "J": 4e5}
    path = tmp_path / "mixed.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    robot = smcgen.load_description(path)
    groups = {p.name: idx for p, idx in actuators.grouped(robot, "physical")}
    assert groups["J"] == (0,) and groups["supply_pressure"] == (1,)
    fields = {name: np.arange(len(idx)) + 10 * len(idx) for name, idx in groups.items()}
    values = actuators.per_joint(robot, fields, "physical")
    assert values[0].J == 10 and not hasattr(values[0], "supply_pressure")
    assert values[1].supply_pressure == 10 and not hasattr(values[1], "J")
    assert actuators.label(actuators.present(robot)) == "pneumatic and hydraulic"
