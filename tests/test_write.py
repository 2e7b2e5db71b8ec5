"""Staged output folders: replaced only on success, and leftovers of killed builds cleaned up.

A build killed midway (kill -9) leaves its staging folder `.<out>.new-*` beside the output; the
next build of the same output removes it, but never the folders of a build still running.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from robots import ROOT, TORQUE_LEG

import smcgen
from smcgen import naming
from smcgen.emit.write import remove_leftovers, staged, write_files

# A child process that stages `out` (writing one file), says where, and waits to be killed.
STAGING_CHILD = """
import sys, time
from pathlib import Path
from smcgen.emit.write import staged
with staged(Path(sys.argv[1])) as stage:
    (stage / "half.txt").write_text("half")
    print(stage, flush=True)
    time.sleep(600)
"""


def _siblings(out: Path) -> list[str]:
    return sorted(p.name for p in out.parent.iterdir() if p.name.startswith(f".{out.name}."))


def _build_once(out: Path, text: str) -> None:
    with staged(out) as stage:
        write_files({"a.txt": text}, stage)


@pytest.fixture
def child(tmp_path):
    """Start a staging child on tmp_path/out; yields (process, its staging folder)."""
    procs = []

    def start(out: Path) -> tuple[subprocess.Popen, Path]:
        proc = subprocess.Popen([sys.executable, "-c", STAGING_CHILD, str(out)], stdout=subprocess.PIPE, text=True,
                                env={**os.environ, "PYTHONPATH": str(ROOT)})
        procs.append(proc)
        return proc, Path(proc.stdout.readline().strip())

    yield start
    for proc in procs:
        proc.kill()
        proc.wait()


def test_success_replaces_and_leaves_nothing_beside(tmp_path):
    out = tmp_path / "out"
    _build_once(out, "one")
    _build_once(out, "two")
    assert (out / "a.txt").read_text() == "two" and _siblings(out) == []


def test_failure_keeps_the_previous_output(tmp_path):
    out = tmp_path / "out"
    _build_once(out, "one")
    with pytest.raises(RuntimeError), staged(out) as stage:
        write_files({"a.txt": "broken"}, stage)
        raise RuntimeError("compile failed")
    assert (out / "a.txt").read_text() == "one" and _siblings(out) == []


def test_leftovers_without_a_lock_are_removed(tmp_path):
    """Folders like those of a build killed before locks existed (or by an older smcgen)."""
    out = tmp_path / "out"
    _build_once(out, "one")
    for name in (".out.new-k1ll3d00", ".out.old-k1ll3d01/previous"):
        (tmp_path / name).mkdir(parents=True)
        (tmp_path / name / "a.txt").write_text("stale")
    (tmp_path / ".other.new-k1ll3d02").mkdir()  # another output's: not ours to touch
    _build_once(out, "two")
    assert (out / "a.txt").read_text() == "two"
    assert _siblings(out) == [] and (tmp_path / ".other.new-k1ll3d02").is_dir()


def test_a_killed_build_is_cleaned_up_by_the_next(tmp_path, child):
    out = tmp_path / "out"
    _build_once(out, "one")
    proc, stage = child(out)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert stage.is_dir() and any(n.startswith(".out.lock-") for n in _siblings(out))  # what kill -9 leaves
    assert remove_leftovers(out) == [stage]
    assert _siblings(out) == [] and (out / "a.txt").read_text() == "one"


def test_a_running_build_keeps_its_folders(tmp_path, child):
    out = tmp_path / "out"
    proc, stage = child(out)
    _build_once(out, "mine")  # a second build of the same output, at the same time
    assert (out / "a.txt").read_text() == "mine"
    assert stage.is_dir() and (stage / "half.txt").read_text() == "half"
    proc.kill()
    proc.wait()
    _build_once(out, "later")
    assert _siblings(out) == []


def test_previous_output_comes_back_after_a_death_inside_the_swap(tmp_path):
    """Killed between its two renames: the output is in .old-*/previous and out is missing."""
    out = tmp_path / "out"
    _build_once(out, "one")
    old = tmp_path / ".out.old-k1ll3d03"
    old.mkdir()
    out.rename(old / "previous")
    (tmp_path / ".out.new-k1ll3d03").mkdir()
    (tmp_path / ".out.lock-k1ll3d03").write_text("")  # its lock file, no longer held by anyone
    assert remove_leftovers(out) == [tmp_path / ".out.new-k1ll3d03", old]
    assert (out / "a.txt").read_text() == "one" and _siblings(out) == []


def test_a_real_build_killed_midway_is_cleaned_up(tmp_path):
    """kill -9 of `smcgen build` while it compiles (a compiler that hangs), then a build again."""
    out = tmp_path / "leg"
    hang = tmp_path / "hanging-cc"
    hang.write_text("#!/bin/sh\nsleep 600\n")
    hang.chmod(0o755)
    env = {**os.environ, "PYTHONPATH": str(ROOT), "CC": str(hang)}
    proc = subprocess.Popen([sys.executable, "-m", "smcgen.cli", "build", str(TORQUE_LEG), "--out", str(out),
                             "--no-python"], env=env, start_new_session=True, stderr=subprocess.PIPE)
    source = naming.files("torque_leg").source
    deadline = time.monotonic() + 120
    while not list(tmp_path.glob(f".leg.new-*/{source}")):  # written: the compile is next
        assert proc.poll() is None and time.monotonic() < deadline, "the build did not reach its compile"
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert [n for n in _siblings(out) if ".new-" in n]  # the leftover of issue 10
    smcgen.build(TORQUE_LEG, out=out, python=False)
    assert _siblings(out) == [] and (out / source).exists()
