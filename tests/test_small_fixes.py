"""Issue 21 item 8, the small ones: gain units, the campaign figure's grid, settling 'never out',
the requirement on the error figure, one naming of joints in a URDF robot's messages."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from pin_support import robot_file
from robots import ROOT

import smcgen
from smcgen.analysis.plots import campaign_figure, run_figures
from smcgen.analysis.simulate.report import table
from smcgen.control.params import layout_of
from smcgen.description import urdf
from smcgen.description.load import _urdf_error
from smcgen.description.schema import UrdfRobot
from smcgen.errors import DescriptionError
from smcgen.sim import metrics


def _units(path: Path) -> dict[str, str]:
    return {f.name: f.unit for f in layout_of(smcgen.load(path).description).fields}


@pytest.mark.parametrize("example, expected", [
    ("torque_leg", {"F": "N m s/rad", "K": "N m", "phi": "rad/s"}),
    ("pneumatic_leg", {"F": "N m s/rad", "K": "N m/s", "phi": "rad/s^2"}),
    ("hydraulic_arm", {"F": "N m s/rad", "K": "N m/s", "phi": "rad/s^2"}),
    ("pneumatic_leg_super_twisting", {"F": "N m s/rad", "k1": "(rad/s^2)^1/2/s", "k2": "rad/s^4"}),
])
def test_gain_units_are_those_of_the_format(example: str, expected: dict[str, str]) -> None:
    units = _units(ROOT / "examples" / f"{example}.yaml")
    assert {k: units[k] for k in expected} == expected
    assert "-" not in units.values()


def test_gain_units_of_prismatic_joints() -> None:
    from smcgen.description.load import parse_urdf_robot

    robot = parse_urdf_robot(robot_file(ROOT / "tests" / "urdf" / "prismatic.urdf"), str(ROOT / "robot.yaml"))
    units = {f.name: f.unit for f in layout_of(robot).fields}
    assert units["F"] == "N s/m or N m s/rad (per joint)" and units["K"] == "N or N m (per joint)"


def test_generated_header_states_the_units() -> None:
    header = (ROOT / "generated" / "torque_leg" / "torque_leg.h").read_text()
    assert "F[2]; /* [N m s/rad]" in header and "K[2]; /* [N m]" in header and "phi[2]; /* [rad/s]" in header


def _png_size(path: Path) -> tuple[int, int]:
    import matplotlib.image

    h, w = matplotlib.image.imread(path).shape[:2]
    return w, h


def test_campaign_figure_of_seven_joints_is_a_grid(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    names = [f"panda_joint{k}" for k in range(1, 8)]
    path = campaign_figure(rng.uniform(0, 1e-3, (50, 7)), np.full(7, 8e-4), names, tmp_path / "c.png")
    w, h = _png_size(path)
    assert w <= 1500 and h > 3 * 300 and w / h < 2, (w, h)  # 3 x 3 panels, not one 3465 x 374 row


def _fake_run(e0: float) -> SimpleNamespace:
    t = np.arange(0, 0.5001, 1e-3)
    q_d = np.column_stack([0.1 * np.sin(3 * t), 0.05 * np.sin(2 * t)])
    q = q_d + np.column_stack([e0 * np.exp(-20 * t), 1e-5 * np.ones_like(t)])
    u = np.zeros_like(q)
    return SimpleNamespace(t=t, q=q, q_d=q_d, u=u, sample_time=1e-3, u_min=np.full(2, -1.0), u_max=np.full(2, 1.0),
                           qd=np.gradient(q, t, axis=0), qd_d=np.gradient(q_d, t, axis=0), e=q - q_d,
                           ed=np.gradient(q - q_d, t, axis=0), u_raw=None, s=None, status=None, xhat=None)


def test_settling_never_out_is_said(tmp_path: Path) -> None:
    m = metrics(_fake_run(0.05), band=np.full(2, 1e-3))
    assert m.settling_time[0] == pytest.approx(np.log(50) / 20, abs=2e-3) and m.settling_time[1] == 0
    text = table(m, ["a", "b"], "N m")
    row = next(line for line in text.splitlines() if line.startswith("settling time"))
    assert "never out" in row
    assert f"{m.settling_time[0]:.4g}" in row and "no transient to settle" in text


def test_error_figure_draws_the_requirement(tmp_path: Path) -> None:
    run = _fake_run(0.05)
    plain = run_figures(run, ["a", "b"], tmp_path / "plain", "N m")
    drawn = run_figures(run, ["a", "b"], tmp_path / "req", "N m", requirement=np.full(2, 0.02), after=0.1)
    errors = [p for p in plain if p.name == "errors.png"][0], [p for p in drawn if p.name == "errors.png"][0]
    assert errors[0].read_bytes() != errors[1].read_bytes()
    assert (tmp_path / "plain" / "positions.png").read_bytes() == (tmp_path / "req" / "positions.png").read_bytes()


def test_urdf_messages_name_joints_one_way() -> None:
    spec = UrdfRobot.model_validate(robot_file(ROOT / "examples" / "urdf" / "ur5_robot.urdf"))
    expanded = urdf.expand(spec, str(ROOT / "robot.yaml"))
    index = {j.name: k for k, j in enumerate(expanded.joints)}
    raw = DescriptionError("x", f"joints[{index['elbow_joint']}].limits", f"disagrees with joints[{index['shoulder_pan_joint']}]'s")
    err = _urdf_error(raw, expanded, "robot.yaml")
    assert err.key == "joints.elbow_joint.limits" and "joints.shoulder_pan_joint's" in err.reason
    assert "joints[" not in str(err)
