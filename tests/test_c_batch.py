"""Batch simulation in compiled code (smcgen.sim.simulate_batch), against the reference
integrator (smcgen.sim.simulate: SciPy DOP853, rtol 1e-10) and against itself.

The batch loop is the sampled loop of equations.md §3.3 with the generated controller, and the
plant (<robot>_plant.c: forward dynamics by an LDL^T solve, pneumatic actuator) integrated by
fixed-step RK4. Case A1 (case-studies.md): trajectories agree to 1e-6 rad.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml

import smcgen
from smcgen.sim import BatchError, Sine, metrics, simulate, simulate_batch
from smcgen.sim.batch import DEFAULT_SUBSTEPS

AMPLITUDE, OMEGA = 0.2, np.pi
REF = Sine(AMPLITUDE, OMEGA)
AGREE_RAD = 1e-6


@pytest.fixture
def leg(builds):
    ctl = builds.controller("pneumatic_leg")
    ctl.init()
    yield ctl
    ctl.init()


@pytest.mark.slow
def test_A1_agrees_with_the_reference_integrator(builds, leg, record_property):
    robot = builds.model("pneumatic_leg")
    traj = simulate(robot, leg, REF, 4.0)
    lines = []
    for sub in (1, DEFAULT_SUBSTEPS):
        res = simulate_batch(leg, REF, 4.0, substeps=sub, record=("q", "u", "status"))
        assert res.q.shape == (1, 4001, 2) and np.array_equal(res.t, traj.t)
        dq = np.max(np.abs(res.q[0] - traj.q))
        du = np.max(np.abs(res.u[0] - traj.u))
        lines.append(f"A1 batch (RK4, {sub} substep(s)) vs simulate (DOP853): max|dq| = {dq:.2g} rad, "
                     f"max|du| = {du:.2g} A")
        assert dq <= AGREE_RAD
        assert np.array_equal(res.status[0], traj.status) or np.mean(res.status[0] != traj.status) < 1e-3
    m = metrics(res, after=1.0).max_error[0]
    lines.append(f"A1 batch max|e| over [1, 4] s: [{100 * m[0] / AMPLITUDE:.4f}, {100 * m[1] / AMPLITUDE:.4f}] % "
                 f"of the amplitude")
    assert np.all(m <= 0.01 * AMPLITUDE)
    record_property("figures", "\n".join(lines))
    print("\n" + "\n".join(lines))


def test_torque_leg_agrees_with_the_reference_integrator(builds):
    ctl = builds.controller("torque_leg")
    ctl.init()
    traj = simulate(builds.model("torque_leg"), ctl, REF, 0.5, q0=[0.1, -0.2])
    res = simulate_batch(ctl, REF, 0.5, q0=[0.1, -0.2])
    assert np.max(np.abs(res.q[0] - traj.q)) <= AGREE_RAD
    assert np.max(np.abs(res.u[0] - traj.u)) <= 1e-6 * np.max(np.abs(traj.u))


def _perturbed_robot(builds, tmp_path):
    """The leg with a heavier thigh, a weaker hip valve and more knee friction, as a robot file."""
    data = yaml.safe_load(builds.path("pneumatic_leg").read_text())
    data["joints"][0]["body"]["mass"] *= 1.2
    data["joints"][0]["actuator"]["J"] *= 0.9
    data["joints"][1]["friction"]["viscous"] *= 2.0
    path = tmp_path / "pneumatic_leg.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return smcgen.load(path)


def test_plant_perturbations_match_a_perturbed_robot_file(builds, leg, tmp_path):
    true = _perturbed_robot(builds, tmp_path)
    traj = simulate(builds.model("pneumatic_leg"), leg, REF, 0.5, params=true.plant.defaults, q0=[0.05, 0.1])
    scale = {"mass": [1.2, 1.0], "J": [0.9, 1.0], "viscous": [1.0, 2.0]}
    res = simulate_batch(leg, REF, 0.5, plant_scale=scale, q0=[0.05, 0.1])
    assert np.max(np.abs(res.q[0] - traj.q)) <= AGREE_RAD
    nominal = simulate_batch(leg, REF, 0.5, q0=[0.05, 0.1])
    assert np.max(np.abs(nominal.q[0] - traj.q)) > 100 * AGREE_RAD  # the perturbation matters
    absolute = simulate_batch(leg, REF, 0.5, plant={"mass": [1.8, 1.0], "J": [3600.0, 3000.0],
                                                     "viscous": [0.05, 0.06]}, q0=[0.05, 0.1])
    assert np.max(np.abs(absolute.q[0] - res.q[0])) <= 1e-12


def test_runs_are_independent_of_threads_and_of_each_other(leg):
    rng = np.random.default_rng(7)
    runs = 6
    scale = {"mass": rng.uniform(0.8, 1.2, (runs, 2)), "E": rng.uniform(0.8, 1.2, (runs, 2))}
    params = {"K": rng.uniform(2, 8, (runs, 2))}
    q0 = rng.uniform(-0.1, 0.1, (runs, 2))
    one = simulate_batch(leg, REF, 0.3, params=params, plant_scale=scale, q0=q0, threads=1,
                         record=("q", "u", "x", "y", "u_raw", "s", "status"))
    two = simulate_batch(leg, REF, 0.3, params=params, plant_scale=scale, q0=q0, threads=2,
                         record=("q", "u", "x", "y", "u_raw", "s", "status"))
    for k in ("q", "u", "x", "y", "u_raw", "s", "status"):
        assert np.array_equal(getattr(one, k), getattr(two, k)), k
    # run 3 alone is run 3 in the batch
    alone = simulate_batch(leg, REF, 0.3, params={"K": params["K"][3]},
                           plant_scale={k: v[3] for k, v in scale.items()}, q0=q0[3])
    assert np.array_equal(alone.q[0], one.q[3]) and np.array_equal(alone.u[0], one.u[3])
    assert len({one.q[i].tobytes() for i in range(runs)}) == runs
    assert np.array_equal(one.x[:, :, :2], one.q) and np.array_equal(one.y[:, :, :4], one.x[:, :, :4])


def test_controller_parameters_per_run_and_the_controller_state(leg):
    base = simulate_batch(leg, REF, 0.3)
    leg.params.K = [1.0, 1.0]  # the controller's current parameters are the defaults
    changed = simulate_batch(leg, REF, 0.3)
    assert not np.array_equal(base.q, changed.q)
    explicit = simulate_batch(leg, REF, 0.3, params={"K": [5.0, 5.0]})
    assert np.array_equal(explicit.q, base.q)


def test_initial_state_and_references(builds, leg):
    plant = builds.model("pneumatic_leg").plant
    q0 = np.array([0.2, -0.3])
    x0 = plant.rest(q0, plant.defaults).full()[:, 0]
    by_q0 = simulate_batch(leg, REF, 0.2, q0=q0, record=("q", "x"))
    assert np.allclose(by_q0.x[0, 0], x0, rtol=1e-13, atol=1e-15)
    by_x0 = simulate_batch(leg, REF, 0.2, x0=x0)
    assert np.max(np.abs(by_x0.q - by_q0.q)) <= 1e-13
    n = len(by_q0.t)
    table = np.array([np.concatenate([np.broadcast_to(v, (2,)) for v in REF(t)]) for t in by_q0.t])
    shared = simulate_batch(leg, table, 0.2, q0=q0)
    assert np.array_equal(shared.q, by_q0.q)
    per_run = np.stack([table, 0.5 * table])
    two = simulate_batch(leg, per_run, 0.2, q0=q0)
    assert two.q.shape == (2, n, 2) and np.array_equal(two.q[0], by_q0.q[0])
    assert np.array_equal(two.q_d[1], 0.5 * table[:, :2])


def test_a_diverging_run_is_reported_and_the_others_finish(leg):
    res = simulate_batch(leg, REF, 0.5, plant={"B": np.array([[10.0, 10.0], [-1e4, -1e4], [10.0, 10.0]])},
                         record=("q", "u", "status"))
    assert list(res.ok) == [True, False, True]
    k = res.failed_at[1]
    assert 0 < k < len(res.t)
    assert np.all(np.isnan(res.q[1, k:])) and np.all(res.status[1, k:] == -1)
    assert np.all(np.isfinite(res.q[1, :k])) and np.array_equal(res.q[0], res.q[2])


def test_actuator_range_of_the_plant(leg):
    wide = {"u_min": [-1.0, -1.0], "u_max": [1.0, 1.0]}
    clipped = simulate_batch(leg, REF, 0.05, params=wide)
    assert np.max(np.abs(clipped.u)) <= 0.02
    free = simulate_batch(leg, REF, 0.05, params=wide, enforce_limits=False)
    assert np.max(np.abs(free.u)) > 0.02
    narrow = simulate_batch(leg, REF, 0.05, plant={"u_min": -0.01, "u_max": 0.01})
    assert np.max(np.abs(narrow.u)) <= 0.01


def test_bad_arguments_are_clear_errors(leg):
    with pytest.raises(BatchError, match="no field"):
        simulate_batch(leg, REF, 0.01, plant_scale={"masses": 1.1})
    with pytest.raises(BatchError, match="no field"):
        simulate_batch(leg, REF, 0.01, params={"gain": 1.0})
    with pytest.raises(BatchError, match="disagree"):
        simulate_batch(leg, REF, 0.01, q0=np.zeros((3, 2)), params={"K": np.ones((4, 2))})
    with pytest.raises(BatchError, match="must be"):
        simulate_batch(leg, REF, 0.01, q0=np.zeros((3, 5)))
    with pytest.raises(BatchError, match="reference"):
        simulate_batch(leg, np.zeros((5, 8)), 0.01)
    with pytest.raises(BatchError, match="record"):
        simulate_batch(leg, REF, 0.01, record=("q", "torque"))
    with pytest.raises(BatchError, match="substeps"):
        simulate_batch(leg, REF, 0.01, substeps=0)


@pytest.mark.slow
def test_thousand_perturbed_runs_of_A1(leg, record_property):
    """1,000 runs of A1 (4 s each), masses and actuator parameters perturbed per run, on all
    cores, all complete. The time is reported, not asserted: the 30 s target is checked by
    benchmarks/bench_batch.py (a timed unit test would fail on a noisy machine)."""
    rng = np.random.default_rng(8)
    runs = 1000
    scale = {k: rng.uniform(0.8, 1.2, (runs, 2)) for k in ("mass", "J", "B", "E")}
    res = simulate_batch(leg, REF, 4.0, runs=runs, plant_scale=scale)
    text = (f"batch: {runs} runs x 4 s of A1 in {res.elapsed:.2f} s "
            f"({runs * (len(res.t) - 1) / res.elapsed / 1e6:.2f} M samples/s, {DEFAULT_SUBSTEPS} RK4 substeps)")
    print("\n" + text)
    record_property("figures", text)
    assert res.ok.all()
