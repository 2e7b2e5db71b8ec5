"""smcgen.description.roundtrip: values written into users' files in place, nothing else changed."""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest
import yaml

from robots import HYDRAULIC_ARM, PNEUMATIC_LEG, SHIPPED
from smcgen.description import load_description
from smcgen.description.load import StrictLoader
from smcgen.description.roundtrip import render_yaml, update_yaml
from smcgen.errors import DescriptionError


def _strict(text: str) -> dict:
    return yaml.load(text, Loader=StrictLoader)  # noqa: S506 - StrictLoader is a SafeLoader


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_no_change_is_byte_identical(name: str) -> None:
    path = SHIPPED[name]
    assert render_yaml(path, {}) == path.read_text(encoding="utf-8")


def test_changed_values_read_back_and_nothing_else_moves(tmp_path: Path) -> None:
    out = tmp_path / "leg.yaml"
    changes = {
        ("joints", 0, "actuator", "B"): 10.3,
        ("joints", 1, "body", "com"): np.array([0.0, 0.0, -0.131]),
        ("controller", "K"): [2.0e-7, 3.5],
    }
    update_yaml(PNEUMATIC_LEG, out, changes)
    before, after = _strict(PNEUMATIC_LEG.read_text()), _strict(out.read_text())
    assert after["joints"][0]["actuator"]["B"] == 10.3
    assert after["joints"][1]["body"]["com"] == [0.0, 0.0, -0.131]
    assert after["controller"]["K"] == [2.0e-7, 3.5]
    for path in changes:  # put the old values back: the rest must be exactly as before
        node_a, node_b = after, before
        for part in path[:-1]:
            node_a, node_b = node_a[part], node_b[part]
        if path[-1] in node_b:
            node_a[path[-1]] = node_b[path[-1]]
        else:
            del node_a[path[-1]]
    assert after == before
    # comments survive, and the file is still a valid robot file
    text = out.read_text()
    assert "# half of the 0.30 m link" in text
    assert load_description(out).name == "pneumatic_leg"
    # only the changed lines differ
    changed = [a for a, b in zip(PNEUMATIC_LEG.read_text().splitlines(), text.splitlines()) if a != b]
    assert len(changed) == 3, changed


def test_floats_read_back_bit_exact() -> None:
    rng = random.Random(7)
    values = [rng.uniform(-1, 1) * 10 ** rng.randint(-12, 12) for _ in range(200)] + [1e-5, 3e8, 1.0]
    text = render_yaml(PNEUMATIC_LEG, {("extra",): values})
    assert _strict(text)["extra"] == values


def test_anchor_merged_elsewhere_keeps_the_other_joint(tmp_path: Path) -> None:
    # hydraulic_arm.yaml shares its valve constants through `&valve` / `<<: *valve`.
    text = render_yaml(
        HYDRAULIC_ARM,
        {("joints", 0, "actuator", "valve_gain"): 2.0e-3, ("joints", 1, "actuator", "input", "max"): 0.5},
    )
    before, after = _strict(HYDRAULIC_ARM.read_text()), _strict(text)
    assert after["joints"][0]["actuator"]["valve_gain"] == 2.0e-3
    assert after["joints"][1]["actuator"]["valve_gain"] == before["joints"][1]["actuator"]["valve_gain"]
    assert after["joints"][1]["actuator"]["input"]["max"] == 0.5
    assert after["joints"][0]["actuator"]["input"] == before["joints"][0]["actuator"]["input"]


@pytest.mark.parametrize(
    ("changes", "key", "reason"),
    [
        ({("joints", 5, "body", "mass"): 1.0}, "joints[5]", "not in the file"),
        ({("name", "x"): 1.0}, "name", "is a value"),
        ({("joints", 0, "friction", 0): 1.0}, "joints[0].friction[0]", "mapping, not a list"),
        ({("gravity", 3): 1.0}, "gravity[3]", "index out of range"),
    ],
)
def test_bad_key_paths_name_the_key_and_write_nothing(
    tmp_path: Path, changes: dict, key: str, reason: str
) -> None:
    out = tmp_path / "out.yaml"
    out.write_text("previous\n")
    with pytest.raises(DescriptionError) as err:
        update_yaml(PNEUMATIC_LEG, out, changes)
    assert err.value.key == key and reason in err.value.reason
    assert out.read_text() == "previous\n"
    assert list(tmp_path.iterdir()) == [out]  # no temporary file left behind


def test_unreadable_and_invalid_sources(tmp_path: Path) -> None:
    with pytest.raises(DescriptionError, match="cannot read"):
        render_yaml(tmp_path / "missing.yaml", {})
    bad = tmp_path / "bad.yaml"
    bad.write_text("a: [1, 2\n")
    with pytest.raises(DescriptionError, match="not valid YAML") as err:
        render_yaml(bad, {})
    assert "\n" not in str(err.value)


def test_remove_deletes_a_key_and_keeps_the_rest() -> None:
    from smcgen.description.roundtrip import REMOVE

    text = render_yaml(PNEUMATIC_LEG, {("controller", "phi"): REMOVE, ("controller", "switching"): "implicit",
                                       ("controller", "absent"): REMOVE})
    before = PNEUMATIC_LEG.read_text(encoding="utf-8").splitlines()
    after = text.splitlines()
    assert [ln for ln in before if ln not in after] == ["  phi: 1.0", "  switching: sat"]
    assert yaml.safe_load(text)["controller"]["switching"] == "implicit" and "phi" not in yaml.safe_load(text)["controller"]


def test_written_file_has_the_sources_mode(tmp_path: Path) -> None:
    """mkstemp's private 0600 is not kept: a new file gets the source's mode, a replaced one its own."""
    import os
    import stat

    source = tmp_path / "leg.yaml"
    source.write_text(PNEUMATIC_LEG.read_text(encoding="utf-8"), encoding="utf-8")
    os.chmod(source, 0o644)
    out = tmp_path / "tuned.yaml"
    update_yaml(source, out, {("controller", "K"): [6.0, 6.0]})
    assert stat.S_IMODE(out.stat().st_mode) == 0o644
    os.chmod(out, 0o640)
    update_yaml(source, out, {("controller", "K"): [7.0, 7.0]})
    assert stat.S_IMODE(out.stat().st_mode) == 0o640


def test_written_elsewhere_the_urdf_path_follows(tmp_path: Path) -> None:
    """A URDF robot written to another folder (identify --out, tune --out) still reads its URDF."""
    from robots import PANDA_MIXED

    out = tmp_path / "deeper" / "panda.yaml"
    out.parent.mkdir()
    update_yaml(PANDA_MIXED, out, {("controller", "phi"): 2.0})
    written = yaml.safe_load(out.read_text())
    assert not Path(written["urdf"]).is_absolute()
    assert (out.parent / written["urdf"]).resolve() == (PANDA_MIXED.parent / "urdf" / "panda.urdf").resolve()
    assert load_description(out).name == "panda_mixed"  # its URDF found
    folder = tmp_path / "own"
    folder.mkdir()
    (folder / "urdf").symlink_to(PANDA_MIXED.parent / "urdf")
    source = folder / "robot.yaml"
    source.write_text(PANDA_MIXED.read_text())
    update_yaml(source, folder / "beside.yaml", {})
    assert yaml.safe_load((folder / "beside.yaml").read_text())["urdf"] == "urdf/panda.urdf"  # same folder: as written
