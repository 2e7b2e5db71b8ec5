"""Identification from rig logs (issue 20 item 7): J, B, E from chamber pressures, the valve and delay.

The logs are what a rig of the pneumatic leg gives: the closed loop of the `[q, tau]` design
(examples/pneumatic_leg_tau.yaml) tracking `smcgen excite`'s trajectory (5 harmonics of 0.25 Hz,
one 4 s period) on smcgen's reference integrator, its plant's J, B, E off
the file's (×1.1/0.9, ×0.8/1.25, ×1.2/0.85: the truth the fit must find), a 2^14-count encoder
on q, and the chamber pressures written here from the plant's true torque,
P_p,n = P0 ± τ/(2D) plus seeded sensor noise (σ 500 Pa), rounded to 100 Pa: τ = D (P_p − P_n)
carries 18 mN m of noise. No qd, qdd or tau columns: an encoder and two pressure sensors per
joint. One log on the ideal actuator, one through a 100 Hz ζ 0.7 valve with 1 ms of delay.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from analysis_helpers import smcgen_cli
from once import made_once
from robots import PNEUMATIC_LEG, PNEUMATIC_LEG_TAU
from ruamel.yaml import YAML

import smcgen
from smcgen.analysis.simulate import resolve, run_closed_loop
from smcgen.errors import IdentificationError
from smcgen.identify.rigident import ITEMS, parse_items
from smcgen.identify.run import Options, identify
from smcgen.rig import rig_of

D = 2.5e-5  # m^3/rad: 5 cm^2 piston on a 5 cm lever
P0, NOISE, RESOLUTION = 4.8e5, 500.0, 100.0  # Pa
FACTORS = {"J": (1.1, 0.9), "B": (0.8, 1.25), "E": (1.2, 0.85)}
VALVE = {"frequency": 100.0, "damping": 0.7, "delay": 0.001}
DURATION, BASE = 4.0, 0.25  # s, Hz: the log is one period of --base-frequency long


def _robot_file(folder: Path, extra: str = "") -> Path:
    """pneumatic_leg_tau.yaml with the actuators' displacement D (and `extra` appended)."""
    text = PNEUMATIC_LEG_TAU.read_text().replace("current: {min: -0.02, max: 0.02}}",
                                                 f"current: {{min: -0.02, max: 0.02}}, displacement: {D}}}")
    assert text.count("displacement") == 2
    path = folder / "leg.yaml"
    path.write_text(text + extra)
    return path


def _excitation(builds, folder: Path) -> Path:
    """smcgen excite's trajectory for the leg (as `smcgen excite --duration 4 --base-frequency 0.25` writes it)."""
    from smcgen.identify.excite import optimise, table

    robot = builds.model("pneumatic_leg_tau")
    header, rows = table(optimise(robot, 5, BASE, 0), DURATION, robot.description.controller.sample_time,
                         list(robot.joint_names))
    path = folder / "excitation.csv"
    np.savetxt(path, rows, delimiter=",", header=",".join(header), comments="", fmt="%.17g")
    return path


def _rig_log(builds, folder: Path, excitation: Path, rig: str, seed: int) -> Path:
    """The closed loop on the rig, logged as the rig gives it: t, q (encoder), u, P_p, P_n."""
    robot, ctl = builds.model("pneumatic_leg_tau"), builds.controller("pneumatic_leg_tau")
    error = ",".join(f"{k}={a}/{b}" for k, (a, b) in FACTORS.items())
    traj = run_closed_loop(robot, ctl, resolve(robot.description, duration=DURATION, reference=f"file:{excitation}",
                                               q0=f"file:{excitation}", rig=rig, error=error))
    rng = np.random.default_rng(seed)
    cols = {"t": traj.t}
    q = traj.measured_signal("q")
    for k, name in enumerate(robot.joint_names):
        cols[f"q[{name}]"], cols[f"u[{name}]"] = q[:, k], traj.u[:, k]
        for side, sign in (("P_p", 1.0), ("P_n", -1.0)):
            p = P0 + sign * traj.tau[:, k] / (2 * D) + rng.normal(0.0, NOISE, len(traj.t))
            cols[f"{side}[{name}]"] = np.round(p / RESOLUTION) * RESOLUTION
    assert np.ptp(q[:, 0] / (2 * np.pi / 16384) - np.round(q[:, 0] / (2 * np.pi / 16384))) < 1e-6  # counts
    path = folder / f"log-{seed}.csv"
    np.savetxt(path, np.column_stack(list(cols.values())), delimiter=",", header=",".join(cols), comments="",
               fmt="%.17g")
    return path


@pytest.fixture(scope="module")
def logs(builds, tmp_path_factory) -> dict[str, Path]:
    """The two rig logs, simulated once per run for every worker (tests/once.py: read-only), and a
    folder of this worker's own for the files the tests write."""
    def make(shared: Path) -> None:
        excitation = _excitation(builds, shared)
        _rig_log(builds, shared, excitation, "encoder.counts=16384", 1)
        _rig_log(builds, shared, excitation, "valve.frequency=100,valve.damping=0.7,delay=0.001,encoder.counts=16384", 2)

    shared = made_once(tmp_path_factory, "rig_identify_logs", make)
    return {"ideal": shared / "log-1.csv", "valve": shared / "log-2.csv",
            "folder": tmp_path_factory.mktemp("rig_identify")}


def _truth(desc) -> dict[str, float]:
    return {f"{j.name}.{k}": getattr(j.actuator, k) * FACTORS[k][i] for i, j in enumerate(desc.joints) for k in "JBE"}


def test_pressures_give_j_b_e(logs, record_property) -> None:
    """The linear regression of τ̇ = J i − B τ − E q̇ on τ = D (P_p − P_n) finds the plant's J, B, E."""
    robot = smcgen.load(_robot_file(logs["folder"]))
    ident = identify(robot, [logs["ideal"]], Options(base_frequency=BASE))
    lines = []
    for name, truth in _truth(robot.description).items():
        e = next(e for e in ident.estimates if e.name == name)
        lines.append(f"{name} {e.value:.6g} (truth {truth:.6g}, {100 * (e.value / truth - 1):+.3f} %, 3 sigma "
                     f"{300 * e.sigma / truth:.2f} %)")
        assert e.identifiable and abs(e.value / truth - 1) < 5e-3 and abs(e.value - truth) < 3 * e.sigma, lines[-1]
    record_property("figures", "pressure log, no valve:\n" + "\n".join(lines))
    # without the pressures the same log is q, u only: the scale is unobservable, and the message says
    # which columns fix it -- the chamber pressures now among them, truthfully
    head = logs["ideal"].read_text().splitlines()[0].split(",")
    data = np.loadtxt(logs["ideal"], delimiter=",", skiprows=1)
    keep = [i for i, h in enumerate(head) if not h.startswith("P_")]
    bare = logs["folder"] / "bare.csv"
    np.savetxt(bare, data[:, keep], delimiter=",", header=",".join(head[i] for i in keep), comments="", fmt="%.17g")
    with pytest.raises(IdentificationError, match=r"the chamber pressures P_p\[joint\] and P_n\[joint\]"):
        identify(robot, [bare], Options(base_frequency=BASE, output_error=False))


def test_pressure_columns_that_cannot_give_the_torque(logs) -> None:
    folder = logs["folder"]
    head = logs["ideal"].read_text().splitlines()[0].split(",")
    data = np.loadtxt(logs["ideal"], delimiter=",", skiprows=1)
    half = folder / "half.csv"
    keep = [i for i, h in enumerate(head) if h != "P_n[hip]"]
    np.savetxt(half, data[:, keep], delimiter=",", header=",".join(head[i] for i in keep), comments="", fmt="%.17g")
    robot = smcgen.load(_robot_file(folder))
    with pytest.raises(IdentificationError, match=r"^.*half.csv: joint 'hip': P_p\[hip\] without P_n\[hip\]: the "
                                                   r"torque D \(P_p - P_n\) needs both chamber pressures$"):
        identify(robot, [half], Options(base_frequency=BASE))
    no_d = smcgen_cli("identify", str(PNEUMATIC_LEG), str(logs["ideal"]), "--base-frequency", str(BASE))
    assert no_d.returncode == 2 and no_d.stderr.strip() == (
        f"error: {logs['ideal']}: joint 'hip': the chamber pressures give the torque D (P_p - P_n) only with "
        "joints.hip.actuator.displacement (D: piston area x lever arm [m^3/rad]) in the robot file")
    lone = folder / "P.csv"  # a hydraulic load pressure on a pneumatic joint: the message names what it takes
    lone.write_text(logs["ideal"].read_text().replace("P_p[hip]", "P[hip]", 1).replace("P_n[hip]", "unused", 1))
    with pytest.raises(IdentificationError, match=r"column P\[hip\]: .*chamber pressures P_p\[hip\] and P_n\[hip\]"):
        identify(robot, [lone], Options(base_frequency=BASE))


def test_valve_and_delay_identified_and_written(logs, tmp_path, record_property) -> None:
    """`smcgen identify --rig valve,delay`: the valve (its order from the file's rig section), the delay and
    J, B, E with them, written into the rig section with their uncertainty, comments kept."""
    prior = "rig:\n  # the valve as the data sheet gives it\n  valve: {frequency: 80, damping: 0.5}\n  delay: 0.0005\n"
    robot_file = _robot_file(tmp_path, prior)
    out = tmp_path / "identified.yaml"
    proc = smcgen_cli("identify", str(robot_file), str(logs["valve"]), "--base-frequency", str(BASE),
                      "--rig", "valve,delay", "--out", str(out), "--json")
    assert proc.returncode == 0, proc.stderr
    rows = {r["parameter"]: r for r in json.loads(proc.stdout)["parameters"]}
    truth = {"rig.valve.frequency": VALVE["frequency"], "rig.valve.damping": VALVE["damping"],
             "rig.delay": VALVE["delay"], **_truth(smcgen.load(robot_file).description)}
    tolerance = {"rig.valve.frequency": 0.05, "rig.valve.damping": 0.05, "rig.delay": 0.2}  # J, B, E: 2 %
    lines = []
    for name, value in truth.items():
        r = rows[name]
        rel = r["identified"] / value - 1
        lines.append(f"{name} {r['identified']:.6g} (truth {value:.6g}, {100 * rel:+.2f} %, 3 sigma "
                     f"{300 * r['sigma'] / value:.2f} %)")
        assert r["identifiable"] and abs(rel) < tolerance.get(name, 0.02), lines[-1]
        assert abs(r["identified"] - value) < 3 * r["sigma"], lines[-1]
    record_property("figures", "valve 100 Hz 0.7, delay 1 ms, --rig valve,delay:\n" + "\n".join(lines))
    written = YAML(typ="rt").load(out.read_text())
    assert written["rig"]["valve"]["frequency"] == pytest.approx(rows["rig.valve.frequency"]["identified"])
    assert written["rig"]["delay"] == pytest.approx(rows["rig.delay"]["identified"])
    assert "# the valve as the data sheet gives it" in out.read_text()
    half = written["uncertainty"]["rig"]
    frequency = rows["rig.valve.frequency"]
    assert half["valve"] == pytest.approx(3 * frequency["sigma"] / frequency["identified"])
    assert 0 < half["delay"] < 0.5 and 0 < half["damping"] < 0.1
    rig = rig_of(smcgen.load(out).description)  # the written file loads, its rig is the identified one
    assert rig.valve.order == (2, 2) and rig.delay == pytest.approx([rows["rig.delay"]["identified"]] * 2)
    # the equation error alone (no --rig) takes the command for the valve's output: biased past its interval
    plain = identify(smcgen.load(robot_file), [logs["valve"]], Options(base_frequency=BASE))
    biased = [e for e in plain.estimates if e.name in truth and abs(e.value - truth[e.name]) > 3 * e.sigma]
    assert len(biased) >= 4, [(e.name, e.value, truth[e.name]) for e in plain.estimates if e.name in truth]


def test_rig_option_needs_the_torque(logs, tmp_path) -> None:
    head = logs["valve"].read_text().splitlines()[0].split(",")
    data = np.loadtxt(logs["valve"], delimiter=",", skiprows=1)
    keep = [i for i, h in enumerate(head) if not h.startswith("P_")]
    bare = tmp_path / "qu.csv"
    np.savetxt(bare, data[:, keep], delimiter=",", header=",".join(head[i] for i in keep), comments="", fmt="%.17g")
    proc = smcgen_cli("identify", str(_robot_file(tmp_path)), str(bare), "--rig", "valve,delay")
    assert proc.returncode == 2 and proc.stderr.strip() == (
        f"error: {bare}: --rig: no actuator torque of pneumatic joint 'hip': the valve and delay are fitted on it; "
        "log tau[hip], or P_p[hip] and P_n[hip] with actuator.displacement in the robot file")
    with pytest.raises(IdentificationError, match="--rig 'valves': not a rig value identify can fit"):
        parse_items("valves,delay")
    torque = smcgen_cli("identify", str(Path(PNEUMATIC_LEG).with_name("torque_leg.yaml")), str(bare), "--rig", "delay")
    assert torque.returncode == 2 and "this robot has no pneumatic joint" in torque.stderr


def test_delay_alone_with_the_file_valve_held(logs, tmp_path) -> None:
    """`--rig delay` holds the file's valve (here the true one) and fits the delay; with no valve in the
    file the delay alone must absorb the valve's lag: longer, and a worse fit."""
    from smcgen.identify.rigident import identify_rig, read_series

    fits = {}
    for name, extra in (("held", "rig:\n  valve: {frequency: 100, damping: 0.7}\n"), ("none", "")):
        (tmp_path / name).mkdir()
        robot = smcgen.load(_robot_file(tmp_path / name, extra))
        ident = identify(robot, [logs["valve"]], Options(base_frequency=BASE))
        joints, series = read_series(robot.description, [logs["valve"]], ident.options.cutoff)
        fits[name] = identify_rig(ident, joints, series, frozenset({"delay"}))
        rows = {e.name for e in ident.estimates}
        assert "rig.delay" in rows and not any(r.startswith("rig.valve") for r in rows)
    held, none = fits["held"].fit, fits["none"].fit
    assert (held.order, held.frequency, held.damping) == (2, 100.0, 0.7) and none.order == 0  # held as written
    assert abs(held.delay / VALVE["delay"] - 1) < 0.1, held.delay
    # a second-order valve's low-frequency lag is 2 zeta / omega = 2.2 ms: the delay alone takes it on,
    # and fits worse (by little here: the pressure sensors' 18 mN m of noise is most of the residual)
    lag = VALVE["delay"] + 2 * VALVE["damping"] / (2 * np.pi * VALVE["frequency"])
    assert abs(none.delay - lag) < 3e-4 and none.rms > 1.03 * held.rms, (none.delay, lag, none.rms, held.rms)


def test_written_rig_section_keeps_one_valve(tmp_path) -> None:
    """A second-order fit over a first-order valve in the file: the section gets frequency and damping,
    loses time_constant, keeps rate_limit, the other rig keys and the comments; a not identifiable
    delay is not written."""
    from types import SimpleNamespace

    from smcgen.description.roundtrip import render_yaml
    from smcgen.identify.fit import Estimate
    from smcgen.identify.rigfit import RigFit
    from smcgen.identify.rigident import RigIdentified, rig_changes

    path = _robot_file(tmp_path, "rig:\n  valve: {time_constant: 0.003, rate_limit: 50}   # first guess\n"
                                 "  delay: 0.0005\n  encoder: {counts: 16384}\n")
    fit = RigFit(2, None, 101.0, 0.71, 2e-5, 0.02, 0.03)
    ident = SimpleNamespace(estimates=[Estimate("rig.valve.frequency", 0.0, 101.0, 1.0, True),
                                       Estimate("rig.valve.damping", 0.0, 0.71, 0.01, True),
                                       Estimate("rig.delay", 5e-4, 2e-5, 1e-4, False)])
    text = render_yaml(path, rig_changes(ident, RigIdentified(fit, ("hip", "knee"), frozenset(ITEMS), "")))
    written = YAML(typ="rt").load(text)
    assert dict(written["rig"]["valve"]) == {"rate_limit": 50, "frequency": 101.0, "damping": 0.71}
    assert written["rig"]["delay"] == 0.0005 and written["rig"]["encoder"]["counts"] == 16384
    assert written["uncertainty"]["rig"]["valve"] == pytest.approx(3 / 101.0)
    assert "delay" not in written["uncertainty"]["rig"] and "# first guess" in text
    out = tmp_path / "written.yaml"
    out.write_text(text)
    assert rig_of(smcgen.load(out).description).valve.order == (2, 2)
