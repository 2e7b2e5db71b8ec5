"""What a user can get wrong is reported with smcgen's typed errors (smcgen/errors.py), not bare
ValueErrors: a constant a float build cannot hold, a reference of the wrong shape, an empty window."""

from __future__ import annotations

import numpy as np
import pytest
from robots import PNEUMATIC_LEG

import smcgen
from smcgen.emit.render import render
from smcgen.pipeline import plan_of
from smcgen.sim import Sine, metrics, simulate


def test_a_gain_beyond_float_is_a_build_error_naming_file_and_parameter(tmp_path):
    robot = tmp_path / "leg.yaml"
    robot.write_text(PNEUMATIC_LEG.read_text().replace("K: [5, 5]", "K: [5, 1.0e39]"))
    out = tmp_path / "out"
    with pytest.raises(smcgen.BuildError, match=r"leg\.yaml: parameter K: constant 1e\+39 is outside the range of float"):
        smcgen.build(robot, out=out, python=False, precision="float")
    assert not out.exists()
    assert render(plan_of(smcgen.load(robot)))  # a double holds it


@pytest.fixture(scope="module")
def short_run(leg_model, leg_ctl):
    return simulate(leg_model, leg_ctl, Sine(0.2, np.pi), 0.01)


def test_a_reference_of_the_wrong_shape_is_a_simulation_error(leg_model, leg_ctl):
    with pytest.raises(smcgen.SimulationError, match="reference"):
        simulate(leg_model, leg_ctl, lambda t: (np.zeros(2), np.zeros(2)), 0.01)
    with pytest.raises(smcgen.SimulationError, match="order 5"):
        Sine(0.2, np.pi).derivative(0.0, 5)


def test_an_empty_window_is_a_typed_error(short_run):
    with pytest.raises(smcgen.SimulationError, match="no sample"):
        metrics(short_run, after=1.0)
