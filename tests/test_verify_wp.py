"""Frama-C WP, composed with EVA in one session, on the relation of scenario (c') (verify/wp.py,
docs/verification.md): with the limits written arbitrarily between steps, every joint's command,
when it is finite and its limits are valid, is written inside [u_min, u_max] (IEEE comparisons).

The leg's double build (the checked-in C): WP proves the step's check, EVA finds no alarm in
eva_limits and proves the step's precondition at the harness's call, and the report's
consolidated status of the check is Valid; the same for its float build (rendered here, C only:
its goal stays in float32 since the step compares with (float)FLT_MAX, docs/verification.md,
"Float builds"). And the proof can fail: with lo and hi swapped in the clip the check is not
proven (double; the float build's mutant is documented, not run here, to keep the suite short).

frama-c, why3 and z3 are Debian packages (.ci/run installs them when it can); without one these
tests are skipped with one line saying that the proof was NOT run.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from robots import ROOT

from smcgen import naming
from smcgen.emit.render import render
from smcgen.pipeline import plan_of, precision_of
from smcgen.verify import wp

LEG = "pneumatic_leg"
CLIP = "clipped = (v < lo) ? lo : ((v > hi) ? hi : v);"


@pytest.fixture(autouse=True)
def _tools():
    if (what := wp.missing()) is not None:
        pytest.skip(f"{what} is not installed: the WP proof of the (c') relation was NOT run")


def _copy(folder: Path, to: Path, robot: str = LEG) -> Path:
    """The files the harness reads, into `to` (WP writes its report under the folder's build/)."""
    files = naming.files(robot)
    to.mkdir(parents=True, exist_ok=True)
    for name in (files.header, files.model_header, files.eva, files.source):
        shutil.copy(folder / name, to / name)
    return to


def _proven(r: wp.WpResult) -> None:
    assert r.wp == "Valid", (r.wp, r.log[-3000:])
    assert r.alarms == 0 and r.precondition == "Valid", (r.alarms, r.precondition)
    assert r.status == "Valid" and r.proven, r.status


def test_leg_double(tmp_path, record_property):
    r = wp.run(_copy(ROOT / naming.GENERATED / LEG, tmp_path / "leg"), LEG, 2)
    _proven(r)
    record_property("figures", f"leg double: {r.status}, {r.seconds:.0f} s")


def test_leg_float(builds, tmp_path, record_property):
    """The leg's float build: the files the harness reads, rendered (no compiler needed)."""
    folder = tmp_path / "leg_float"
    folder.mkdir()
    files = naming.files(LEG)
    rendered = render(plan_of(builds.model(LEG), precision_of("float")))
    for name in (files.header, files.model_header, files.eva, files.source):
        (folder / name).write_text(rendered[name], encoding="utf-8")
    assert "typedef float" in rendered[files.model_header] and "(float)FLT_MAX" in rendered[files.source]
    r = wp.run(folder, LEG, 2)
    _proven(r)
    record_property("figures", f"leg float: {r.status}, {r.seconds:.0f} s")


def test_swapped_limits_are_not_proven(tmp_path):
    """The same session on a step whose clip has lo and hi swapped: WP does not prove the check
    (a wrong clip gives u = hi when v < hi), so the consolidated status is not Valid. Z3 times out
    on it rather than refuting it (WP's memory-model axioms), so the goal limit decides the time:
    30 s, about 5x what the real goal takes with the loop's frame (6.4 s, 12 M steps, at load 7),
    so that "not proven" is the prover failing, not the prover being slow."""
    folder = _copy(ROOT / naming.GENERATED / LEG, tmp_path / "leg")
    source = folder / naming.files(LEG).source
    text = source.read_text()
    assert text.count(CLIP) == 1
    source.write_text(text.replace(CLIP, "clipped = (v < hi) ? hi : ((v > lo) ? lo : v);"))
    r = wp.run(folder, LEG, 2, goal_timeout=30)
    assert r.wp != "Valid" and r.status != "Valid" and not r.proven, (r.wp, r.status)
