"""smcgen simulate: references, scenario options, metrics, files, and the A1 figures."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from analysis_helpers import smcgen_cli, variant
from robots import PNEUMATIC_LEG, TORQUE_LEG

import smcgen
from smcgen.analysis.simulate.scenario import NoisySensor, parse_reference, resolve
from smcgen.errors import AnalysisError
from smcgen.sim import metrics
from smcgen.sim.metrics import settling_times
from smcgen.sim.references import (
    FadeIn, FromFile, MultiSine, PointToPoint, ReferenceFileError, Sine, Step, from_section, max_derivatives,
    read_csv,
)


def _fd(ref, t: float, k: int, h: float = 1e-5) -> np.ndarray:
    """Central difference of derivative k-1 of the reference."""
    return (np.asarray(ref(t + h)[k - 1]) - np.asarray(ref(t - h)[k - 1])) / (2 * h)


@pytest.mark.parametrize("ref", [
    Sine(np.array([0.2, 0.1]), np.array([np.pi, 2.0]), np.array([0.0, 0.3]), np.array([0.0, 1.0])),
    PointToPoint(np.array([0.0, 0.1]), np.array([0.5, -0.2]), 0.2, 0.8),
    MultiSine(np.array([[0.2, 0.1], [0.05, 0.02]]), np.array([[np.pi, 2.0], [9.0, 11.0]]), np.array([[0.0, 1.0], [0.5, 0.0]]),
              np.array([0.1, -0.1])),
    FadeIn(Sine(np.array([0.2, 0.1]), np.array([9.0, 2.0]), np.array([0.0, 0.3]), np.array([0.0, 1.0])), 0.6),
], ids=["sine", "point_to_point", "multisine", "fade_in"])
def test_reference_derivatives_are_consistent(ref):
    for t in (0.31, 0.55, 0.87):
        for k in (1, 2, 3):
            assert np.allclose(ref(t)[k], _fd(ref, t, k), rtol=1e-5, atol=1e-6)


def test_point_to_point_ends_at_rest_with_zero_jerk():
    p = PointToPoint(np.zeros(2), np.array([0.5, -0.2]), 0.2, 0.8)
    for t in (0.2, 1.0):
        assert all(np.allclose(p(t)[k], 0) for k in (1, 2, 3))
    assert np.allclose(p(0.0)[0], 0) and np.allclose(p(1.0)[0], [0.5, -0.2]) and np.allclose(p(5.0)[0], [0.5, -0.2])
    assert np.allclose(p(0.6)[0], [0.25, -0.1])  # symmetric septic: halfway at mid-time
    # peak velocity of the septic is 35/16 of the mean velocity
    assert max_derivatives(p, 1.2, dt=1e-4)[1][0] == pytest.approx(35 / 16 * 0.5 / 0.8, rel=1e-4)


def test_multisine_is_the_sum_of_its_sines():
    terms = [Sine([0.2, 0.1], [np.pi, 2.0], 0.0, [0.0, 1.0]), Sine([0.05, 0.02], [9.0, 11.0], 0.0, [0.5, 0.0])]
    multi = MultiSine(np.array([[0.2, 0.1], [0.05, 0.02]]), np.array([[np.pi, 2.0], [9.0, 11.0]]),
                      np.array([[0.0, 1.0], [0.5, 0.0]]), np.array([0.1, -0.1]))
    for t in (0.0, 0.37, 1.2):
        for k in range(4):
            expect = terms[0](t)[k] + terms[1](t)[k] + (np.array([0.1, -0.1]) if k == 0 else 0.0)
            assert np.allclose(multi(t)[k], expect, rtol=1e-14, atol=1e-14)


def test_fade_in_starts_at_rest_and_becomes_the_sines():
    """w(t) (sines - offset) + offset: at rest at the offset at t = 0 (no jump in q_d .. q⃛_d), the
    sines themselves from the end of the ramp on, and half the wave at mid-ramp (septic s(1/2) = 1/2)."""
    sines = Sine(np.array([0.2, 0.1]), np.array([9.0, 2.0]), np.array([0.05, 0.3]), np.array([0.4, 1.0]))
    fade = FadeIn(sines, 0.5)
    np.testing.assert_array_equal(fade(0.0)[0], [0.05, 0.3])
    assert all(np.all(fade(0.0)[k] == 0) for k in (1, 2, 3))
    for t in (0.5, 0.8, 2.3):
        for k in range(4):
            np.testing.assert_allclose(fade(t)[k], sines(t)[k], rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(fade(0.25)[0] - sines.offset, 0.5 * (sines(0.25)[0] - sines.offset), rtol=1e-13)
    # Continuity of the derivatives the laws use across both ends of the ramp.
    for t in (0.0, 0.5):
        for k in range(4):
            np.testing.assert_allclose(fade(t + 1e-9)[k], fade(max(t - 1e-9, 0.0))[k], atol=1e-5)


def test_scenario_fade_in_key_makes_a_fade_in(tmp_path):
    from types import SimpleNamespace as NS

    sine = NS(type="sine", amplitude=0.2, omega=3.0, offset=0.1, phase=0.0, fade_in=0.4)
    assert isinstance(from_section(sine, 2, np.zeros(2)), FadeIn)
    assert isinstance(from_section(NS(**{**vars(sine), "fade_in": 0.0}), 2, np.zeros(2)), MultiSine)


def _table(path, rows, header=None):
    names = ("hip", "knee")
    head = header or ["t"] + [f"{s}[{j}]" for s in ("q_d", "qd_d", "qdd_d", "qddd_d") for j in names]
    path.write_text("\n".join([",".join(head)] + [",".join(str(v) for v in r) for r in rows]) + "\n")
    return path


def test_reference_from_a_csv_file_interpolates_linearly_and_holds(tmp_path):
    rows = [[0.0] + [0.0] * 8, [1.0] + list(range(1, 9)), [3.0] + [2 * v for v in range(1, 9)]]
    ref = read_csv(_table(tmp_path / "r.csv", rows), ("hip", "knee"))
    assert isinstance(ref, FromFile)
    assert np.allclose(ref(0.5)[0], [0.5, 1.0]) and np.allclose(ref(0.5)[3], [3.5, 4.0])
    assert np.allclose(ref(2.0)[1], [4.5, 6.0])  # halfway between (3, 4) and (6, 8)
    assert np.allclose(ref(-1.0)[0], [0, 0]) and np.allclose(ref(10.0)[2], [10, 12])  # held outside
    # Columns may come in any order, extra ones are ignored.
    header = ["x", "t"] + [f"{s}[{j}]" for s in ("q_d", "qd_d", "qdd_d", "qddd_d") for j in ("knee", "hip")]
    swapped = read_csv(_table(tmp_path / "s.csv", [[9.0, 0.0, 1, 2, 3, 4, 5, 6, 7, 8]], header), ("hip", "knee"))
    assert np.allclose(swapped(0.0)[0], [2, 1]) and np.allclose(swapped(0.0)[3], [8, 7])


@pytest.mark.parametrize("rows,header,where,reason", [
    ([[0.0] + [0.0] * 8, [0.0] + [1.0] * 8], None, "row 3, column t", "does not increase"),
    ([[0.0] + [0.0] * 7 + ["x"]], None, "row 2, column qddd_d[knee]", "not a finite number"),
    ([[0.0] + [0.0] * 7 + ["nan"]], None, "row 2, column qddd_d[knee]", "not a finite number"),
    ([[0.0] * 8], ["t", "q_d[hip]"], "row 1", "no column 'q_d[knee]'"),
    ([], None, "", "no data rows"),
])
def test_bad_reference_files_name_the_file_row_and_column(tmp_path, rows, header, where, reason):
    path = _table(tmp_path / "bad.csv", rows, header)
    with pytest.raises(ReferenceFileError) as info:
        read_csv(path, ("hip", "knee"))
    assert info.value.where == where and reason in info.value.reason and str(path) in str(info.value)
    with pytest.raises(ReferenceFileError, match="cannot read"):
        read_csv(tmp_path / "absent.csv", ("hip", "knee"))


def test_multisine_and_file_references_in_options_and_in_the_robot_file(tmp_path, torque_leg_model):
    names, q0 = ("hip", "knee"), np.zeros(2)
    multi = parse_reference("multisine:0.1,3+0.05/0.02,7,1.5", names, q0)
    assert isinstance(multi, MultiSine) and np.allclose(multi.amplitude, [[0.1, 0.1], [0.05, 0.02]])
    assert np.allclose(multi.phase, [[0, 0], [1.5, 1.5]])
    for bad, match in (("multisine:0.1,0", "OMEGA must be > 0"), ("multisine:0.1", "takes 2 to 3"), ("file:", "give the CSV")):
        with pytest.raises(AnalysisError, match=match):
            parse_reference(bad, names, q0)
    table = _table(tmp_path / "ref.csv", [[0.0] + [0.0] * 8, [1.0, 0.2, 0.1] + [0.0] * 6])
    assert isinstance(parse_reference(f"file:{table}", names, q0), FromFile)
    # In the scenario section: a multisine, and a file relative to the robot file.
    drop = {"amplitude": None, "omega": None}  # the example's sine keys
    sec = variant(TORQUE_LEG, tmp_path, "multi", {"scenario": {"reference": {**drop,
        "type": "multisine", "terms": [{"amplitude": 0.1, "omega": 3.0}, {"amplitude": [0.05, 0.0], "omega": 7.0}]}}})
    run = resolve(smcgen.load_description(sec))
    assert isinstance(run.reference, MultiSine) and np.allclose(run.reference(0.1)[0], [0.1 * np.sin(0.3) + 0.05 * np.sin(0.7),
                                                                                       0.1 * np.sin(0.3)])
    sub = tmp_path / "refs"
    sub.mkdir()
    _table(sub / "move.csv", [[0.0] + [0.0] * 8, [1.0, 0.2, 0.1] + [0.0] * 6])
    from_file = variant(TORQUE_LEG, tmp_path, "from_file", {"scenario": {"reference": {**drop, "type": "file", "path": "refs/move.csv"}}})
    run = resolve(smcgen.load_description(from_file))
    assert isinstance(run.reference, FromFile) and np.allclose(run.reference(0.5)[0], [0.1, 0.05])
    with pytest.raises(smcgen.DescriptionError, match=r"scenario\.reference\.terms\[0\]\.amplitude: has 3 values"):
        smcgen.load_description(variant(TORQUE_LEG, tmp_path, "bad_terms", {"scenario": {"reference": {**drop,
            "type": "multisine", "terms": [{"amplitude": [0.1, 0.2, 0.3], "omega": 3.0}]}}}))
    with pytest.raises(smcgen.DescriptionError, match=r"scenario\.reference\.terms: must have at least 1 entry"):
        smcgen.load_description(variant(TORQUE_LEG, tmp_path, "no_terms", {"scenario": {"reference": {**drop,
            "type": "multisine", "terms": []}}}))


def test_step_and_option_parsing():
    q0 = np.array([0.1, 0.0])
    names = ("hip", "knee")
    s = parse_reference("step:0.3/0.2,0.5", names, q0)
    assert isinstance(s, Step) and np.allclose(s(0.4)[0], q0) and np.allclose(s(0.5)[0], [0.3, 0.2])
    sine = parse_reference("sine:0.2,3.14", names, q0)
    assert np.allclose(sine.amplitude, 0.2) and np.allclose(sine.omega, 3.14)
    for bad, match in (("wobble:1", "unknown kind"), ("sine:0.2", "takes 2"), ("p2p:1,0", "TIME must be > 0"),
                       ("step:a", "not a number"), ("sine:1/2/3,1", "3 values for 2 joints")):
        with pytest.raises(AnalysisError, match=match):
            parse_reference(bad, names, q0)


def test_resolve_overrides_the_file_scenario(torque_leg_model):
    desc = torque_leg_model.description
    base = resolve(desc)
    assert base.duration == 4.0 and isinstance(base.reference, Sine) and not base.noise and not base.has_errors
    run = resolve(desc, duration=0.5, reference="p2p:0.4,0.3", noise="q=1e-4", error="mass=1.2/0.9")
    assert run.duration == 0.5 and isinstance(run.reference, PointToPoint)
    assert np.allclose(run.noise["q"], 1e-4) and np.allclose(run.factors["mass"], [1.2, 0.9])
    a, size = torque_leg_model.plant.layout.offsets()["mass"]
    assert run.plant_params(torque_leg_model.plant)[a : a + size] == pytest.approx([1.8, 0.9])
    for kwargs, match in (({"noise": "qdd=1"}, "not a measured signal"), ({"error": "J=1.1"}, "unknown parameter 'J'"),
                          ({"error": "mass=-1"}, "must be > 0"), ({"duration": -1.0}, "must be > 0")):
        with pytest.raises(AnalysisError, match=match):
            resolve(desc, **kwargs)


def test_metrics_on_a_synthetic_run():
    t = np.arange(0, 1.001, 0.1)
    e = np.array([[0.5, 0.3, 0.1, 0.02, 0.005, 0.002, -0.001, 0.003, 0.0, 0.001, 0.0]]).T
    assert settling_times(t, e, np.array([0.004]))[0] == pytest.approx(0.5)
    assert settling_times(t, e, np.array([1.0]))[0] == 0.0
    assert settling_times(t, np.ones((11, 1)), np.array([0.5]))[0] == np.inf

    class Traj:  # the fields of smcgen.sim.Trajectory that metrics reads
        def __init__(self):
            self.t, self.sample_time = t, 0.1
            self.q, self.q_d = e.copy(), np.zeros_like(e)
            self.e = self.q - self.q_d
            self.u = np.array([[0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]]).T
            self.u_raw = self.u.copy()
            self.u_raw[1] = 5.0  # one saturated sample of 11
            self.u_min, self.u_max = np.array([-1.0]), np.array([1.0])

    m = metrics(Traj(), after=0.25, band=np.array([0.004]))
    assert m.max_error[0] == pytest.approx(0.02) and m.saturated_share[0] == pytest.approx(1 / 11)
    assert m.chattering[0] == pytest.approx(2 / 7)  # two changes of 1 over the 7 pairs in t >= 0.3


def test_noisy_sensor_is_seeded():
    def draws():
        sensor = NoisySensor(["q", "qd"], {"q": np.array([1.0, 1.0])}, seed=4, n=2)
        return [sensor(np.zeros(4)) for _ in range(3)]

    first, again = draws(), draws()
    assert all(np.array_equal(a, b) for a, b in zip(first, again))
    assert np.all(first[0][2:] == 0) and np.all(first[0][:2] != 0)  # only q is noisy
    assert not np.array_equal(first[0], first[1])  # the draws continue from call to call


@pytest.mark.slow
def test_simulate_cli_reproduces_case_a1(tmp_path, builds):
    """Case A1, 4 s: the figures of case-studies.md (0.41 % / 0.09 %, 1.2 % / 0.15 % saturated,
    mean |Δi| 0.008 / 0.006 mA) within 10 %, every file written."""
    folder = str(builds.controller("pneumatic_leg").folder)
    out = tmp_path / "a1"
    proc = smcgen_cli("simulate", str(PNEUMATIC_LEG), "--out", str(out), "--controller", folder)
    assert proc.returncode == 0, proc.stderr
    assert "requirements met" in proc.stdout
    m = json.loads((out / "metrics.json").read_text())["metrics"]
    assert np.allclose(100 * np.array(m["max_error"]) / 0.2, [0.41, 0.09], rtol=0.1)
    assert np.allclose(100 * np.array(m["saturated_share"]), [1.2, 0.15], rtol=0.1)
    assert np.allclose(1e3 * np.array(m["chattering"]), [0.008, 0.006], rtol=0.1)
    assert np.all(np.array(m["settling_time"]) < 1.0)
    for name in ("positions", "errors", "commands", "sliding", "phase"):
        assert (out / f"{name}.png").stat().st_size > 10_000, name
    with open(out / "trajectory.csv") as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:3] == ["t", "q[hip]", "q[knee]"] and len(rows) == 1 + 4001
    assert float(rows[-1][0]) == pytest.approx(4.0)


def test_simulate_cli_options_npz_and_failing_requirement(tmp_path, builds):
    folder = str(builds.controller("torque_leg").folder)
    out = tmp_path / "p2p"
    proc = smcgen_cli("simulate", str(TORQUE_LEG), "--out", str(out), "--controller", folder, "--duration", "0.6",
                      "--reference", "p2p:0.3/-0.2,0.4", "--noise", "q=1e-5", "--error", "mass=1.1",
                      "--after", "0.5", "--format", "npz", "--no-plots", "--json")
    assert proc.returncode == 0, proc.stderr
    data = np.load(out / "trajectory.npz")
    assert data["q"].shape == (601, 2) and list(data["joint_names"]) == ["hip", "knee"]
    assert np.allclose(data["q_d"][-1], [0.3, -0.2])
    assert np.max(np.abs(data["q"][-1] - [0.3, -0.2])) < 2e-3  # settled by 0.6 s
    assert json.loads(proc.stdout)["requirements_met"] is True
    tight = variant(TORQUE_LEG, tmp_path, "tight", {"requirements": {"max_error": 1e-9}})
    proc = smcgen_cli("simulate", str(tight), "--out", str(tmp_path / "t"), "--controller", folder,
                      "--duration", "0.3", "--after", "0", "--no-plots")
    assert proc.returncode == 1 and "requirements NOT met" in proc.stdout


@pytest.mark.parametrize("args,needle", [
    (("--reference", "wobble:1"), "unknown kind"),
    (("--reference", "file:/nonexistent/ref.csv"), "/nonexistent/ref.csv: cannot read the reference file"),
    (("--noise", "qdd=1"), "not a measured signal"),
    (("--error", "foo=1"), "unknown parameter"),
    (("--duration", "0.2", "--after", "1.0"), "past the end of the run"),
    (("--duration", "0.2",), "give --after"),
    (("--controller", "generated/pneumatic_leg"), "different robot description"),
])
def test_simulate_bad_input_is_one_line(args, needle, tmp_path, builds):
    folder = ["--controller", str(builds.controller("torque_leg").folder)] if "--controller" not in args else []
    proc = smcgen_cli("simulate", str(TORQUE_LEG), "--out", str(tmp_path / "o"), "--no-plots", *folder, *args)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    errors = [ln for ln in proc.stderr.strip().splitlines() if ln.startswith("error")]
    assert len(errors) == 1 and needle in errors[0] and "Traceback" not in proc.stderr, proc.stderr


def test_simulate_without_scenario_needs_a_reference(tmp_path):
    bare = variant(TORQUE_LEG, tmp_path, "bare", {"scenario": None})
    proc = smcgen_cli("simulate", str(bare), "--out", str(tmp_path / "o"))
    assert proc.returncode == 2 and "no scenario" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_observer_estimate_gets_a_figure_and_columns(tmp_path, builds):
    """A run that records the observer's estimate (xhat, as smcgen.sim.simulate does for
    position-only controllers) gets observer.png and q_hat/qd_hat/qdd_hat columns."""
    from types import SimpleNamespace

    from smcgen.analysis.plots import run_figures
    from smcgen.analysis.simulate.outputs import write_trajectory
    from smcgen.sim import simulate

    robot, ctl = builds.model("torque_leg"), builds.controller("torque_leg")
    traj = simulate(robot, ctl, Sine(np.full(2, 0.1), np.full(2, 3.0), np.zeros(2), np.zeros(2)), 0.05)
    fields = {k: getattr(traj, k) for k in ("t", "q", "qd", "qdd", "tau", "u", "q_d", "qd_d", "qdd_d", "qddd_d",
                                            "u_min", "u_max", "u_raw", "s", "status", "e", "ed")}
    xhat = np.hstack([traj.q + 1e-3, traj.qd, traj.qdd])
    fake = SimpleNamespace(**fields, xhat=xhat)
    files = run_figures(fake, ["hip", "knee"], tmp_path, "N m")
    assert (tmp_path / "observer.png") in files and (tmp_path / "observer.png").stat().st_size > 10_000
    write_trajectory(fake, ["hip", "knee"], tmp_path / "t.csv")
    header = (tmp_path / "t.csv").read_text().splitlines()[0].split(",")
    assert "q_hat[hip]" in header and "qdd_hat[knee]" in header
    col = header.index("q_hat[knee]")
    row = (tmp_path / "t.csv").read_text().splitlines()[3].split(",")
    assert float(row[col]) == pytest.approx(traj.q[2, 1] + 1e-3, abs=1e-9)
