"""The Panda workflow of issue 21 on a short scenario, as a user runs it from the command line.

examples/panda_mixed.yaml (pneumatic joints 1-3, torque joints 4-7, fingers locked): check ->
simulate -> robustness -> excite -> simulate the excitation on a true plant off the file (q noise,
an encoder) -> identify (q, u only; --known J with the file's J 10 % above the truth) -> tune ->
the generated C built by an own CMake project and run. Each step's exit code and what it writes;
identify's written E intervals hold the true E. The timed, full-length version with the
identification table is benchmarks/bench_panda_workflow.py (docs/identification.md).
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from once import made_once
from robots import PANDA_MIXED

import smcgen
from smcgen.cli import main

pytestmark = pytest.mark.slow

TRUTH = {"J": 1 / 1.1, "B": 1.15, "E": 0.85}  # the true plant against the file (joints 1-3)
DURATION = 5.0  # s of excitation: one period of 0.2 Hz

MAIN_C = r"""
#include <math.h>
#include <stdio.h>
#include "panda_mixed.h"
int main(void) {
    static panda_mixed_ctl_t c;
    panda_mixed_real_t y[PANDA_MIXED_NY] = {0}, ref[PANDA_MIXED_NREF] = {0}, u[PANDA_MIXED_N];
    int k, status = 0;
    panda_mixed_init(&c);
    for (k = 0; k < 100; ++k) { status = panda_mixed_step(&c, y, ref, u); }
    for (k = 0; k < PANDA_MIXED_N; ++k) { if (!isfinite(u[k])) { return 3; } }
    printf("%d\n", status);
    return 0;
}
"""


def _cli(*args) -> object:
    result = CliRunner().invoke(main, [str(a) for a in args])
    assert result.exit_code in (0, 1), (args[0], result.output)  # 1: requirements not met, still a run
    return result


@pytest.fixture(scope="module")
def gen(builds, tmp_path_factory) -> Path:
    builds.controller("panda_mixed")  # the shared build (tests/once.py)
    return made_once(tmp_path_factory, "build-panda_mixed", lambda d: None) / "panda_mixed"


def test_panda_workflow(gen, tmp_path) -> None:
    assert _cli("check", PANDA_MIXED).exit_code == 0
    sim = _cli("simulate", PANDA_MIXED, "--out", tmp_path / "sim", "--controller", gen, "--duration", 1.2,
               "--no-plots", "--json")
    assert sim.exit_code == 0 and (tmp_path / "sim" / "trajectory.csv").exists()
    rob = _cli("robustness", PANDA_MIXED, "--samples", 4, "--duration", 0.5, "--after", 0.2, "--controller", gen,
               "--out", tmp_path / "rob")
    assert (tmp_path / "rob" / "robustness.json").exists(), rob.output
    exc = tmp_path / "exc.csv"
    assert _cli("excite", PANDA_MIXED, "--out", exc, "--duration", DURATION, "--harmonics", 3).exit_code == 0
    factors = ",".join(f"{k}={v:.12g}" for k, v in TRUTH.items())
    _cli("simulate", PANDA_MIXED, "--out", tmp_path / "log", "--controller", gen, "--reference", f"file:{exc}",
         "--q0", f"file:{exc}", "--duration", DURATION, "--noise", "q=1e-4", "--rig", "encoder.counts=262144",
         "--error", factors, "--no-plots")
    full = tmp_path / "log" / "trajectory.csv"
    header = full.read_text().split("\n", 1)[0].split(",")
    keep = [i for i, h in enumerate(header) if h == "t" or h.startswith(("q[", "u["))]  # what a rig logs
    log = tmp_path / "qu.csv"
    np.savetxt(log, np.loadtxt(full, delimiter=",", skiprows=1, usecols=keep), delimiter=",",
               header=",".join(header[i] for i in keep), comments="", fmt="%.17g")
    out = tmp_path / "identified.yaml"
    ident = _cli("identify", PANDA_MIXED, log, "--known", "J", "--base-frequency", 0.2, "--out", out, "--json")
    assert ident.exit_code == 0
    notes = json.loads(ident.stdout)["notes"]
    assert any("--known J: held at the file's value, assumed within ±10 %" in n for n in notes), notes
    assert any("panda_joint7" in n and "merged" in n for n in notes), notes  # flange, hand, fingers: a sum only
    written = smcgen.load(out).description
    unc = written.uncertainty
    widths = np.broadcast_to(np.asarray(unc.E, dtype=float), (7,))
    for k, joint in enumerate(smcgen.load(PANDA_MIXED).description.joints[:3]):
        truth = joint.actuator.E * TRUTH["E"]
        value = written.joints[k].actuator.E
        assert abs(value - truth) <= widths[k] * value, (joint.name, value, truth, widths[k])
    assert "links" in yaml.safe_load(out.read_text())  # the single-link bodies written as overrides
    tuned = tmp_path / "tuned.yaml"
    # a short search (3 evaluations on 4 plants): gains written, or one line saying none met the target
    result = CliRunner().invoke(main, ["tune", str(PANDA_MIXED), "--out", str(tuned), "--samples", "4", "--budget",
                                       "3e", "--validate", "8"])
    if tuned.exists():
        assert result.exit_code == 0 and smcgen.load(tuned).description.controller is not None, result.output
    else:
        assert result.exit_code != 0 and result.output.strip().splitlines()[-1].endswith("nothing written"), \
            result.output
    if shutil.which("cmake") is None:
        pytest.skip("cmake is not installed (.ci/run installs it)")
    own = tmp_path / "own"
    own.mkdir()
    (own / "main.c").write_text(MAIN_C)
    (own / "CMakeLists.txt").write_text(
        f"cmake_minimum_required(VERSION 3.13)\nproject(own C)\nadd_subdirectory({gen.as_posix()} gen)\n"
        "add_executable(own main.c)\ntarget_link_libraries(own panda_mixed)\n")
    subprocess.run(["cmake", "-S", own, "-B", own / "build"], check=True, capture_output=True)
    subprocess.run(["cmake", "--build", own / "build", "-j", "2"], check=True, capture_output=True)
    run = subprocess.run([own / "build" / "own"], capture_output=True, text=True)
    assert run.returncode == 0 and run.stdout.strip() == "0", (run.returncode, run.stdout)  # at rest: no status bit
