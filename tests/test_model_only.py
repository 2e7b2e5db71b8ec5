"""Model-only robot files (issue 11 item 3): no controller section, no acceleration limits.

`smcgen.load` gives the model (M, C, G, friction, their time derivatives, nle, tau, the plant),
judged by the planar leg's closed form (tests/reference/leg.py); `smcgen build` writes the
model functions, the plant and the binding (no step, no batch simulator, no example loop) and
says so; the binding's functions are the model's; what needs a controller (the law, the
analyses, load_controller) refuses with one line; the gain bound of `smcgen check` is the only
thing that needs acceleration limits and says so.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import smcgen
from reference import leg as legref
from robots import PNEUMATIC_LEG, TORQUE_LEG, UR5_TORQUE
from smcgen import naming
from smcgen.analysis.check.report import run_checks

SEED = 5
REL = 1e-12


def _model_only(path: Path, folder: Path, name: str) -> Path:
    """The robot file without its controller and analysis sections, and without accelerations."""
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    data["name"] = name
    for key in ("controller", "uncertainty", "scenario", "requirements"):
        data.pop(key, None)
    for joint in data.get("joints", []):
        if isinstance(joint, dict) and "limits" in joint:
            joint["limits"].pop("acceleration", None)
    data.pop("default_limits", None)
    if "urdf" in data:
        data["urdf"] = str((path.parent / data["urdf"]).resolve())
    out = folder / f"{name}.yaml"
    out.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return out


@pytest.fixture(scope="module")
def leg(tmp_path_factory):
    """(file, model, built folder) of the pneumatic leg, model only."""
    folder = tmp_path_factory.mktemp("model_only")
    path = _model_only(PNEUMATIC_LEG, folder, "leg_model")
    proc = subprocess.run([sys.executable, "-m", "smcgen.cli", "build", str(path), "--out", str(folder / "out")],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "model only" in proc.stdout and "no step" in proc.stdout and proc.stdout.count("\n") == 1
    return path, smcgen.load(path), folder / "out"


def test_the_model_is_the_closed_form(leg):
    path, model, _ = leg
    assert model.model_only and model.description.controller is None
    ref = legref.Leg(legref.params_from_file(yaml.safe_load(path.read_text())))
    rng = np.random.default_rng(SEED)
    for _ in range(50):
        q, qd, qdd = rng.uniform(-1.5, 1.5, 2), rng.uniform(-5, 5, 2), rng.uniform(-50, 50, 2)
        for got, want in ((model.M(q), ref.M(q)), (model.C(q, qd), ref.C(q, qd)), (model.G(q), ref.G(q)),
                          (model.Fv(qd), ref.Fv(qd)), (model.Mdot(q, qd), ref.Mdot(q, qd)),
                          (model.Cdot(q, qd, qdd), ref.Cdot(q, qd, qdd)), (model.Gdot(q, qd), ref.Gdot(q, qd)),
                          (model.Fvdot(qd, qdd), ref.Fvdot(qd, qdd))):
            np.testing.assert_allclose(got, want, rtol=REL, atol=REL * (1 + np.max(np.abs(want))))
        tau = ref.M(q) @ qdd + ref.C(q, qd) @ qd + ref.G(q) + ref.Fv(qd)
        np.testing.assert_allclose(model.tau(q, qd, qdd), tau, rtol=1e-11, atol=1e-11)
    # The plant: the pneumatic torque state beside (q, qd), measuring the full state.
    assert model.plant.nx == 6 and model.plant.measured == ("q", "qd", "qdd")


def test_what_needs_a_controller_refuses(leg):
    path, model, folder = leg
    with pytest.raises(smcgen.AnalysisError, match="no controller section"):
        model.control_law  # noqa: B018 (the property is the call)
    assert model.observer is None
    with pytest.raises(smcgen.BindingError, match="model-only folder"):
        smcgen.load_controller(folder)
    proc = subprocess.run([sys.executable, "-m", "smcgen.cli", "check", str(path)], capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "controller" in proc.stderr, proc.stderr


def test_tune_refuses_a_model_only_file(leg):
    from smcgen.tune.run import tune

    path, _, folder = leg
    with pytest.raises(smcgen.AnalysisError, match="no controller section"):
        tune(path, folder / "tune")


def test_the_folder_and_its_binding(leg):
    _, model, folder = leg
    files = naming.files("leg_model")
    names = sorted(p.name for p in folder.iterdir() if p.is_file())
    assert names == sorted([files.header, files.source, files.binding, files.plant_header, files.plant_source,
                            naming.CMAKE, naming.MAKEFILE, naming.MANIFEST, naming.MISRA_SUPPRESSIONS])
    header = (folder / files.header).read_text()
    assert "_step" not in header and "leg_model_M(" in header
    manifest = json.loads((folder / naming.MANIFEST).read_text())
    assert manifest["controller"] is None and manifest["plant"]["sources"] == [files.plant_source]
    built = smcgen.load_model(folder)
    assert built.n == 2 and built.joint_names == ["hip", "knee"]
    rng = np.random.default_rng(SEED)
    for _ in range(20):
        q, qd, qdd = rng.uniform(-1.5, 1.5, 2), rng.uniform(-5, 5, 2), rng.uniform(-50, 50, 2)
        np.testing.assert_allclose(built.M(q), model.M(q), rtol=REL)
        np.testing.assert_allclose(built.C(q, qd), model.C(q, qd), rtol=REL, atol=1e-15)
        np.testing.assert_allclose(built.tau(q, qd, qdd), model.tau(q, qd, qdd), rtol=REL)
        for got, want in zip(built.MCG(q, qd), (model.M(q), model.C(q, qd), model.G(q))):  # fused = separate
            np.testing.assert_allclose(got, want, rtol=REL, atol=1e-15)
    with pytest.raises(AttributeError, match="no model function"):
        built.step  # noqa: B018
    # The Makefile builds the library alone (no example loop).
    proc = subprocess.run(["make", "-s", "-C", str(folder), f"BUILD={folder / 'mk'}"], capture_output=True, text=True)
    assert proc.returncode == 0 and (folder / "mk" / "libleg_model.a").exists(), proc.stderr


def test_a_controller_folder_is_not_a_model(builds):
    with pytest.raises(smcgen.BindingError, match="load_controller"):
        smcgen.load_model(builds.controller("pneumatic_leg").folder)


def test_urdf_robot_without_controller_or_limits(tmp_path):
    """A URDF file with nothing but urdf: the default torque actuators; the plant measures (q, qd)."""
    path = _model_only(UR5_TORQUE, tmp_path, "ur5_model")
    model = smcgen.load(path)
    assert model.model_only and model.n == 6 and model.plant.measured == ("q", "qd")
    out = smcgen.build(path, out=tmp_path / "out", python=False)
    assert json.loads((out / naming.MANIFEST).read_text())["controller"] is None


def test_gain_bound_alone_needs_accelerations(tmp_path):
    """A controller without |qdd| bounds: every check runs; the K bound says what it needs."""
    data = yaml.safe_load(TORQUE_LEG.read_text(encoding="utf-8"))
    for joint in data["joints"]:
        joint["limits"].pop("acceleration")
    path = tmp_path / "torque_leg.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    report = run_checks(smcgen.load(path), samples=50)
    by_name = {c.name: c for c in report.checks}
    gain = by_name["K against eta (Lemmas 5-6)"]
    assert gain.status == "n/a" and "limits.acceleration" in gain.summary and "hip, knee" in gain.summary
    assert all(c.status in ("pass", "n/a") for c in report.checks), [(c.name, c.status) for c in report.checks]
