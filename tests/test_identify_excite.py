"""smcgen excite: the CSV layout smcgen simulate --reference file: reads, within the limits; P[j] in trajectories."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from click.testing import CliRunner
from robots import TORQUE_LEG

from smcgen.analysis.simulate.outputs import columns
from smcgen.cli import main
from smcgen.description import load_description
from smcgen.identify.excite import MARGIN
from smcgen.sim.references import read_csv


def test_excite_writes_a_reference_within_the_limits(tmp_path) -> None:
    out = tmp_path / "excitation.csv"
    result = CliRunner().invoke(main, ["excite", str(TORQUE_LEG), "--out", str(out), "--harmonics", "2",
                                       "--base-frequency", "0.5", "--periods", "2"])
    assert result.exit_code == 0, result.output
    assert "condition number" in result.output
    robot = load_description(TORQUE_LEG)
    ref = read_csv(out, [j.name for j in robot.joints])  # what simulate --reference file: reads
    assert abs(ref.t[-1] - 4.0) < 1e-9 and np.allclose(np.diff(ref.t), robot.controller.sample_time)
    q, qd, qdd, qddd = (ref.values[:, k, :] for k in range(4))
    for k, j in enumerate(robot.joints):
        lo, hi = j.limits.position
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        assert np.max(np.abs(q[:, k] - mid)) <= MARGIN * half * (1 + 1e-6)
        assert np.max(np.abs(qd[:, k])) <= MARGIN * j.limits.velocity * 1.01
        assert np.max(np.abs(qdd[:, k])) <= MARGIN * j.limits.acceleration * 1.01
    # the columns are derivatives of each other (central differences of the tabulated values)
    dt = ref.t[1] - ref.t[0]
    for low, high in ((q, qd), (qd, qdd), (qdd, qddd)):
        assert np.allclose(np.gradient(low, dt, axis=0)[2:-2], high[2:-2], atol=1e-4 * np.abs(high).max())
    # periodic: the end of the second period meets the start
    assert np.allclose(q[0], q[-1], atol=1e-9)


def test_trajectory_columns_hold_the_actuator_state() -> None:
    """smcgen simulate writes P_true[j] (hydraulic chamber pressure, Pa) from the plant state: the truth,
    apart from what the controller measured (tests/test_rig_logs.py)."""
    t = np.arange(3.0)
    z = np.zeros((3, 2))
    x = np.column_stack([z, z, [[1e6, 2e6]] * 3])
    traj = SimpleNamespace(t=t, q=z, q_d=z, e=z, qd=z, qd_d=z, qdd=z, tau=z, u=z, u_raw=None, s=None,
                           status=None, xhat=None, x=x)
    cols = columns(traj, ["a", "b"], ["q[a]", "q[b]", "qd[a]", "qd[b]", "P[a]", "P[b]"])
    assert np.array_equal(cols["P_true[a]"], [1e6] * 3) and np.array_equal(cols["P_true[b]"], [2e6] * 3)
    assert "P[a]" not in cols  # not measured: not a log signal
    pneumatic = columns(traj, ["a", "b"], ["q[a]", "q[b]", "qd[a]", "qd[b]", "tau[a]", "tau[b]"])
    assert np.array_equal(pneumatic["tau_true[a]"], z[:, 0]) and "tau[a]" not in pneumatic  # once, as the truth
