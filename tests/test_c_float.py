"""Single-precision builds (smcgen build --precision float) on case study A1.

Bound (documented here and in docs/generated-c.md): over the 4 s of A1 the float controller's
command differs from the double controller's, fed the very same measurements and references, by
at most FLOAT_COMMAND_BOUND = 1e-6 A, i.e. 0.0025 % of the 40 mA current span (measured: about
4e-8 A; float's relative precision is 6e-8, and the law's cancellation between the nominal
torque rate and the feedback terms costs about one decimal digit). And the closed loop with the
float controller still meets A1's tracking bound: max |e| over t in [1, 4] s <= 1 % of 0.2 rad.
"""

from __future__ import annotations

import numpy as np
import pytest
from c_support import float_controller

import smcgen
from smcgen.sim import Sine, metrics, simulate_batch

AMPLITUDE, OMEGA, DURATION = 0.2, np.pi, 4.0
FLOAT_COMMAND_BOUND = 1e-6  # A


@pytest.fixture(scope="module")
def a1_double(builds):
    ctl = builds.controller("pneumatic_leg")
    ctl.init()
    return simulate_batch(ctl, Sine(AMPLITUDE, OMEGA), DURATION, record=("q", "u", "y", "status"))


def test_float_commands_stay_within_the_bound_of_double(builds, tmp_path_factory, a1_double, record_property):
    f = float_controller(builds, tmp_path_factory, "pneumatic_leg")
    f.init()
    ref = Sine(AMPLITUDE, OMEGA)
    refs = [np.concatenate([np.broadcast_to(v, (2,)) for v in ref(k * f.sample_time)]) for k in range(len(a1_double.t))]
    u_float = np.array([f.step(y, r) for y, r in zip(a1_double.y[0], refs)])
    diff = np.abs(u_float - a1_double.u[0])
    worst = diff.max(axis=0)
    k = int(np.argmax(diff.max(axis=1)))
    text = (f"A1 float vs double command, same inputs: worst |du| = [{worst[0]:.3g}, {worst[1]:.3g}] A "
            f"(at t = {a1_double.t[k]:.3f} s; bound {FLOAT_COMMAND_BOUND:g} A; "
            f"{100 * worst.max() / 0.04:.2g} % of the 40 mA span)")
    print("\n" + text)
    record_property("figures", text)
    assert np.all(worst <= FLOAT_COMMAND_BOUND)
    assert np.any(diff > 0)  # really a different precision


def test_float_closed_loop_meets_the_A1_tracking_bound(builds, tmp_path_factory, a1_double, record_property):
    f = float_controller(builds, tmp_path_factory, "pneumatic_leg")
    f.init()
    res = simulate_batch(f, Sine(AMPLITUDE, OMEGA), DURATION, record=("q", "u", "status"))
    assert res.ok.all()
    e_float, e_double = metrics(res, after=1.0).max_error[0], metrics(a1_double, after=1.0).max_error[0]
    dq = np.max(np.abs(res.q[0] - a1_double.q[0]))
    text = (f"A1 closed loop, max|e| over [1, 4] s in % of the amplitude: float "
            f"[{100 * e_float[0] / AMPLITUDE:.4f}, {100 * e_float[1] / AMPLITUDE:.4f}], double "
            f"[{100 * e_double[0] / AMPLITUDE:.4f}, {100 * e_double[1] / AMPLITUDE:.4f}]; "
            f"max |q_float - q_double| = {dq:.2g} rad")
    print("\n" + text)
    record_property("figures", text)
    assert np.all(e_float <= 0.01 * AMPLITUDE)
    assert np.all(res.status[0] & smcgen.STATUS_ERROR_MASK == 0)


def test_float_binding_uses_float_parameters(builds, tmp_path_factory):
    f = float_controller(builds, tmp_path_factory, "pneumatic_leg")
    f.init()
    assert f.precision == "float" and f.params.K.dtype == np.float32
    f.params.K = [0.1, 0.2]
    assert f.params.K[0] == np.float32(0.1)
    assert f.manifest["precision"] == "float"
    f.init()


def test_constant_outside_float_range_is_a_build_error(builds, tmp_path):
    bad = tmp_path / "huge.yaml"
    bad.write_text(builds.path("pneumatic_leg").read_text().replace("J: 4000", "J: 4.0e+38"))
    with pytest.raises(smcgen.BuildError, match="range of float"):
        smcgen.build(bad, out=tmp_path / "out", python=False, precision="float")
    assert not (tmp_path / "out").exists()


def test_unknown_precision_is_a_build_error(builds, tmp_path):
    with pytest.raises(smcgen.BuildError, match="precision"):
        smcgen.build(builds.path("pneumatic_leg"), out=tmp_path / "out", precision="half")
