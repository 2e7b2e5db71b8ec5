"""Each actuator kind's identification equation against the plant's own physical chain.

The arm of tests/test_hydraulic_rotary.py (a rotary shoulder, a cylinder elbow: the kinds mix)
follows a smooth motion; its pressures are those whose torque moves it (rigid model), and the
valve input, held over each sample interval, is the one for which the plant's pressure rate (smcgen.model.plant,
the orifice and continuity equations as the plant integrates them) at the interval's midpoint equals
the mean rate of those pressures over it (a root per sample by bisection; the valve's flow rises with u and the joints' rates are
independent). From that noise-free log (q, u, P) smcgen identify must
return the file's valve gain, bulk modulus and leakage for both kinds.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from identify_support import fourier, write_log
from test_hydraulic_rotary import _arm

from smcgen import actuators
from smcgen.description import parse
from smcgen.identify.run import Options, identify
from smcgen.pipeline import LoadedRobot


@pytest.fixture(scope="module")
def mixed(tmp_path_factory):
    path = tmp_path_factory.mktemp("mixed") / "mixed.yaml"
    path.write_text(yaml.safe_dump(_arm()), encoding="utf-8")
    return LoadedRobot(parse(yaml.safe_load(path.read_text()), str(path)))


def test_pressure_kinds_identify_their_constants(mixed, tmp_path) -> None:
    robot = mixed
    desc = robot.description
    kinds = actuators.kinds_of(desc)
    assert {k.name for k in kinds} == {"hydraulic", "hydraulic_rotary"}
    dt = 1e-3
    t = np.arange(0.0, 4.0, dt)
    q, qd, qdd = fourier(t, 2, seed=5, base=0.5, harmonics=3, amplitude=0.5)
    tau = np.array([robot.tau(*s) for s in zip(q, qd, qdd)])
    pressure = np.column_stack([kinds[j].ident_state(desc.joints[j], q[:, j], tau[:, j]) for j in range(2)])
    # The command is held over each sample interval (as a controller's): u_k gives the interval's
    # mean pressure rate at its midpoint state.
    p_dot = np.diff(pressure, axis=0) / dt
    mid = lambda v: 0.5 * (v[1:] + v[:-1])  # noqa: E731
    plant, p = robot.plant, robot.plant.defaults
    rhs = plant.rhs.map(len(t) - 1)
    x = np.column_stack([mid(q), mid(qd), mid(pressure)]).T
    lo, hi = -np.ones_like(p_dot), np.ones_like(p_dot)
    for _ in range(60):  # bisection on every sample and joint at once: the rate rises with u
        mid = 0.5 * (lo + hi)
        above = np.asarray(rhs(x, mid.T, p))[4:6].T > p_dot
        hi, lo = np.where(above, mid, hi), np.where(above, lo, mid)
    u = np.vstack([0.5 * (lo + hi), 0.5 * (lo[-1:] + hi[-1:])])
    log = write_log(tmp_path / "mixed.csv", t, [j.name for j in desc.joints], q=q, qd=qd, qdd=qdd, u=u, P=pressure)
    ident = identify(robot, [log], Options(base_frequency=0.5))
    for joint in desc.joints:
        for key in ("valve_gain", "bulk_modulus", "leakage"):
            est = next(e for e in ident.estimates if e.name == f"{joint.name}.{key}")
            assert abs(est.value / getattr(joint.actuator, key) - 1) < 1e-3, est
