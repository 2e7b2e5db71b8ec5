"""HyQ on a test stand (examples/hyq_stand.yaml, issue 11 item 6): a real hydraulic quadruped.

The file: 12 hydraulic joints of example-robot-data's HyQ URDF, the hip abduction rotary (§8),
hip and knee flexion cylinders on levers (§2.2), the values docs/hyq.md derives checked here
against their stated sources (stroke, torque, valve flow) by independent arithmetic. In closed
loop (slow) with the generated C and the reference integrator on the file's trot-like swing:
tracking within 2 % of each joint's swing amplitude after 1 s with the full state, within 5 %
with only q measured (examples/hyq_stand_observer.yaml), and a smooth command.

Smoothness measure (docs/hyq.md): per joint, RMS(Δ²u) / RMS(Δu) over the window, Δ the
sample-to-sample difference. A command that follows the 1.5 Hz swing has about ω T_s = 0.01; a
command chattering at the sampling rate has 2 (each change reverses the last). Bound: 0.05.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import smcgen
from robots import EXAMPLES, HYQ_STAND, HYQ_STAND_OBSERVER
from smcgen.sim import simulate
from smcgen.sim.references import from_section

URDF = EXAMPLES / "urdf" / "hyq_no_sensors.urdf"
KINDS = {"haa": "hydraulic_rotary", "hfe": "hydraulic", "kfe": "hydraulic"}
SMOOTH = 0.05
# The HyQ feet are near-massless links with tiny, not quite physical tensors: loading warns about
# them (one line per link, the URDF semantics of issue 11); the warnings are not under test here.
pytestmark = pytest.mark.filterwarnings("ignore::smcgen.errors.DescriptionWarning")


def _data(path: Path) -> dict:
    return yaml.safe_load(path.read_text(encoding="utf-8"))


def test_the_urdf_is_example_robot_data_s_with_its_licence():
    pkg = Path(sys.prefix) / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "site-packages"
    original = pkg / "cmeel.prefix/share/example-robot-data/robots/hyq_description/robots/hyq_no_sensors.urdf"
    if original.exists():
        assert URDF.read_bytes() == original.read_bytes()
    licences = (EXAMPLES / "urdf" / "LICENSES.md").read_text(encoding="utf-8")
    assert "hyq_no_sensors.urdf" in licences and "Apache-2.0" in licences


def test_joints_actuators_and_their_stated_values():
    robot = smcgen.load_description(HYQ_STAND)
    assert len(robot.joints) == 12
    urdf_effort = 150.0  # every HyQ joint's <limit effort>
    for joint in robot.joints:
        act = joint.actuator
        assert act.type == KINDS[joint.name.split("_")[1]], joint.name
        lo, hi = joint.limits.position
        # The valve: 2.5 l/min at a 70 bar drop for 1 V (docs/hyq.md), K_v = C_d pi d_1 / sqrt(rho).
        flow = act.discharge_coefficient * math.pi * act.spool_diameter / math.sqrt(act.density) \
            * act.valve_gain * act.input.max * math.sqrt(70e5)
        assert flow * 60e3 == pytest.approx(2.5, rel=2e-3)
        if act.type == "hydraulic_rotary":
            assert act.displacement * act.supply_pressure == pytest.approx(urdf_effort, rel=3e-3)
            continue
        # theta = q + theta0 centred on pi/2 over the range; the stroke that needs fits an 80 mm cylinder.
        assert (lo + hi) / 2 + act.theta0 == pytest.approx(math.pi / 2, abs=1e-4)
        theta = np.linspace(lo, hi, 2001) + act.theta0
        length = np.sqrt(act.l_a**2 + act.l_b**2 - 2 * act.l_a * act.l_b * np.cos(theta))
        assert 0.075 < np.ptp(length) <= 0.080
        # Bore 16 mm, rod 10 mm: the model's one area is the mean of the two sides'.
        bore, rod = math.pi * 0.008**2, math.pi * 0.008**2 - math.pi * 0.005**2
        assert act.piston_area == pytest.approx((bore + rod) / 2, rel=2e-3)


def test_observer_file_is_the_full_state_file_with_an_observer():
    full, obs = _data(HYQ_STAND), _data(HYQ_STAND_OBSERVER)
    assert obs.pop("name") == "hyq_stand_observer" and full.pop("name") == "hyq_stand"
    assert obs["controller"].pop("measured") == ["q"] and full["controller"].pop("measured") == ["q", "qd", "qdd"]
    assert "observer" in obs["controller"]
    obs["controller"].pop("observer")
    assert obs == full


def test_smcgen_check_passes():
    proc = subprocess.run([sys.executable, "-m", "smcgen.cli", "check", str(HYQ_STAND)], capture_output=True,
                          text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "FAIL" not in proc.stdout and "PASS  sampled surface loop" in proc.stdout, proc.stdout


# --------------------------------------------------------------------------- closed loop


def _run(builds, name: str, T: float = 2.0):
    robot, ctl = builds.model(name), builds.controller(name)
    sc = robot.description.scenario
    ref = from_section(sc.reference, robot.n, np.array(sc.q0), robot.joint_names)
    traj = simulate(robot, ctl, ref, T, q0=sc.q0)
    after = traj.window(1.0)
    q_d = np.array([ref(t)[0] for t in traj.t])
    err = np.max(np.abs(traj.q - q_d)[after], axis=0) / np.abs(np.array(sc.reference.amplitude, dtype=float))
    du = np.diff(traj.u[after], axis=0)
    smooth = np.sqrt(np.mean(np.diff(du, axis=0) ** 2, axis=0) / np.mean(du**2, axis=0))
    return traj, err, smooth


def _figures(name: str, traj, err, smooth) -> str:
    v = lambda a, f="{:.2g}": "[" + ", ".join(f.format(x) for x in a) + "]"  # noqa: E731
    return (f"{name}: max error after 1 s {v(100 * err)} % of the swing amplitude; RMS(d2u)/RMS(du) "
            f"{v(smooth)}; max|u| {v(np.max(np.abs(traj.u), axis=0))} V")


@pytest.mark.slow
def test_full_state_tracks_the_swing_within_2_percent(builds, record_property):
    traj, err, smooth = _run(builds, "hyq_stand")
    record_property("figures", _figures("hyq_stand", traj, err, smooth))
    assert np.all(err <= 0.02), err
    assert np.all(smooth <= SMOOTH), smooth
    assert not np.any(traj.status & smcgen.STATUS_SATURATED)


@pytest.mark.slow
def test_observer_tracks_the_swing_within_5_percent(builds, record_property):
    traj, err, smooth = _run(builds, "hyq_stand_observer")
    record_property("figures", _figures("hyq_stand_observer", traj, err, smooth))
    assert np.all(err <= 0.05), err
    assert np.all(smooth <= SMOOTH), smooth
    assert not np.any(traj.status & smcgen.STATUS_ERROR_MASK)


@pytest.mark.slow
def test_robustness_campaign_over_the_declared_uncertainty(builds, tmp_path, record_property):
    """The first 10 samples of the campaign docs/hyq.md reports (seed 0, sample i from its own
    stream, so the same draws as there): every run meets the file's requirements."""
    import json

    folder = builds.controller("hyq_stand").folder
    proc = subprocess.run([sys.executable, "-m", "smcgen.cli", "robustness", str(HYQ_STAND), "--samples", "10",
                           "--controller", str(folder), "--out", str(tmp_path)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    report = json.loads((tmp_path / "robustness.json").read_text())
    worst = np.array(report["distribution"]["max_error"]["max"])
    record_property("figures", f"hyq_stand robustness, 10 samples: success {report['success_rate']:.0%}, worst "
                               f"max error after 1 s {np.round(1e3 * worst, 2).tolist()} mrad")
    assert report["success_rate"] == 1.0
