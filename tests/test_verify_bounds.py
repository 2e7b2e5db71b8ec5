"""Bounded time and stack of the step (docs/verification.md, issue 23 item 3).

- Every loop of every shipped controller's <robot>.c has a constant trip count (a literal, a size
  macro, or a helper's bound that every call gives as one) and there is no while/do/goto: the
  step's cost cannot grow with the data. The check is shown to catch each kind of violation.
- gcc -fstack-usage at the build's own flags: every frame bounded, written to build/stack.json
  (not to manifest.json: it depends on the compiler), and the whole core's frames sum (an upper
  bound on the deepest call path, there being no recursion: tests/test_c_static.py) is small.
- manifest.json's step entry: the expressions one step evaluates, from the plan alone.
"""

from __future__ import annotations

import json
import shutil

import pytest
from c_support import require
from robots import ROOT, SHIPPED

from smcgen import naming
from smcgen.verify import bounds


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_every_loop_has_a_constant_trip_count(name):
    text = (ROOT / naming.GENERATED / name / naming.files(name).source).read_text()
    found, problems = bounds.loops(text, name)
    assert problems == [], problems
    assert len(found) >= 10 and all(loop.constant for loop in found)  # the sums, the joints, the finite test


def test_the_loop_check_finds_each_kind_of_violation():
    bad = """
    static int leg_finite(const double v[], int size) { int i; for (i = 0; i < size; ++i) {} return 1; }
    void f(const double *y, int n, int k) {
        int i;
        for (i = 0; i < n; ++i) {}              /* a run-time bound */
        for (i = 0; i < LEG_N; ++i) {}          /* fine */
        while (k > 0) { --k; }
        (void)leg_finite(y, k);                 /* a run-time size */
        (void)leg_finite(y, LEG_NY);            /* fine */
    again: goto again;
    }"""
    found, problems = bounds.loops(bad, "leg")
    assert [loop.constant for loop in found] == [True, False, True]
    assert sorted(p.split(":")[0].split(" ")[0] for p in problems) == ["'goto'", "'while'", "call", "loop"], problems
    assert bounds.loops("/* while we wait */ void g(void) {}", "leg")[1] == []  # comments are not code


@pytest.mark.parametrize("name", ["pneumatic_leg", "ur5_pneumatic", "pneumatic_leg_observer"])
def test_stack_use_is_bounded_and_written_to_build(name, tmp_path, record_property):
    require("gcc")
    folder = tmp_path / name
    shutil.copytree(ROOT / naming.GENERATED / name, folder, ignore=shutil.ignore_patterns(naming.BUILD))
    frames = bounds.stack_usage(folder, name)
    step = naming.symbol(name, "step")
    assert set(frames) >= {step, naming.symbol(name, "reset"), naming.symbol(name, "init")}
    assert 0 < frames[step] and sum(frames.values()) < 16384, frames
    written = json.loads((folder / naming.BUILD / bounds.STACK_FILE).read_text())
    assert written["frames"] == frames and written["compiler"] == "gcc"
    record_property("figures", f"{name}: stack {frames}")


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_manifest_step_counts_what_a_step_evaluates(name):
    m = json.loads((ROOT / naming.GENERATED / name / naming.MANIFEST).read_text())
    ops = m["functions"]["law"]["operations"]
    if "observer" in m:
        obs = m["observer"]
        ops += obs["substeps"] * obs["substep_function"]["operations"]
        ops += obs["model_function"]["operations"] if "model_function" in obs else 0
        ops += obs["accel_function"]["operations"] if "accel_function" in obs else 0  # the estimator's, once
    assert m["step"]["c_name"] == naming.symbol(name, "step") and m["step"]["operations"] == ops
    trips = m["step"]["loop_trips"]
    assert (trips["params"], trips["y"], trips["ref"], trips["joints"]) == (m["np"], m["ny"], m["nref"], m["n"])
