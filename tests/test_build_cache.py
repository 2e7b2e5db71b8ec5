"""Builds that scale (issue 15): one translation unit per model function, compiled in parallel,
objects cached by content hash outside the generated folder (smcgen/bind/objcache.py)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml
from robots import PNEUMATIC_LEG

import smcgen
from smcgen import naming
from smcgen.bind import objcache
from smcgen.bind.compile import compile_folder, units
from smcgen.model.robot import MODEL_FUNCTIONS

LEG = naming.files("pneumatic_leg")


@pytest.fixture
def cache(tmp_path, monkeypatch) -> Path:
    """An empty cache of this test's own."""
    folder = tmp_path / "cache"
    monkeypatch.setenv("SMCGEN_CACHE_DIR", str(folder))
    return folder


def _with_gain(tmp_path: Path, K: float) -> Path:
    data = yaml.safe_load(PNEUMATIC_LEG.read_text())
    data["controller"]["K"] = K
    path = tmp_path / f"leg_K{K}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_one_file_per_model_function():
    assert naming.MODEL_QUANTITIES == tuple(name for name, _, _ in MODEL_FUNCTIONS)
    assert LEG.core_sources == (LEG.source, *(f"pneumatic_leg_{q}.c" for q in naming.MODEL_QUANTITIES))


def test_a_gain_change_leaves_the_model_files_alone(tmp_path, cache):
    """The model functions' files hold nothing of the controller, so their bytes (their cache keys)
    survive a change of a gain; the controller's file changes."""
    a = smcgen.build(_with_gain(tmp_path, 4.0), out=tmp_path / "a", python=False)
    b = smcgen.build(_with_gain(tmp_path, 5.0), out=tmp_path / "b", python=False)
    for src in LEG.model_sources:
        assert (a / src).read_bytes() == (b / src).read_bytes(), src
    assert (a / LEG.source).read_bytes() != (b / LEG.source).read_bytes()


def test_unchanged_units_come_from_the_cache(tmp_path, cache):
    folder = smcgen.build(PNEUMATIC_LEG, out=tmp_path / "leg", python=False)
    assert any(cache.rglob("*.o"))  # stored, and outside the generated folder
    assert not list(folder.rglob("*cache*"))
    again = tmp_path / "again"
    shutil.copytree(folder, again, ignore=shutil.ignore_patterns(naming.BUILD))
    core = again / LEG.source
    core.write_text(core.read_text().replace("/* what is held if the law cannot run */", "/* changed */", 1))
    done = compile_folder(again, "pneumatic_leg", python=False)
    assert done[LEG.source] == "compiled"
    assert all(done[src] == "cached" for src in LEG.model_sources), done
    assert {u.source for u in units(again, "pneumatic_leg", python=False)} == set(done)
    # the objects are the same as compiling afresh
    fresh = tmp_path / "fresh"
    shutil.copytree(again, fresh, ignore=shutil.ignore_patterns(naming.BUILD))
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("SMCGEN_CACHE_DIR", objcache.OFF)
        assert set(compile_folder(fresh, "pneumatic_leg", python=False).values()) == {"compiled"}
    for src in LEG.model_sources:
        obj = f"{Path(src).stem}.o"
        assert (again / naming.BUILD / obj).read_bytes() == (fresh / naming.BUILD / obj).read_bytes(), obj


def test_a_header_change_misses_the_cache_of_the_units_that_include_it(tmp_path, cache):
    folder = smcgen.build(PNEUMATIC_LEG, out=tmp_path / "leg", python=False)
    header = folder / LEG.header
    header.write_text(header.read_text() + "/* changed */\n")
    done = compile_folder(folder, "pneumatic_leg", python=False)
    assert done[LEG.source] == "compiled" and done[LEG.plant_source] == "compiled"
    assert all(done[src] == "cached" for src in LEG.model_sources)  # they include no robot header


def test_the_cache_can_be_switched_off(tmp_path, monkeypatch):
    monkeypatch.setenv("SMCGEN_CACHE_DIR", objcache.OFF)
    assert objcache.cache_dir() is None
    folder = smcgen.build(PNEUMATIC_LEG, out=tmp_path / "leg", python=False)
    assert set(compile_folder(folder, "pneumatic_leg", python=False).values()) == {"compiled"}


def test_default_cache_location(monkeypatch, tmp_path):
    monkeypatch.delenv("SMCGEN_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert objcache.cache_dir() == tmp_path / "smcgen" / "objects"


def test_large_model_functions_compile_for_size(builds):
    """-Os from SMALL_CODE_FROM operations (as fast, a fraction of the compile time); -O2 below, and
    for the controller's file (the law runs in the step)."""
    from smcgen.bind.compile import SMALL_CODE_FROM

    folder = builds.controller("ur5_pneumatic").folder
    ops = {k: v["operations"] for k, v in smcgen.load_controller(folder).manifest["functions"].items()}
    files = naming.files("ur5_pneumatic")
    level = {u.source: [f for f in u.flags if f.startswith("-O")] for u in units(folder, "ur5_pneumatic")}
    assert level[files.source] == ["-O2"]
    for quantity, src in zip(naming.MODEL_QUANTITIES, files.model_sources):
        assert level[src] == (["-Os"] if ops[quantity] >= SMALL_CODE_FROM else ["-O2"]), src
    assert {"-Os"} < {lv[0] for lv in level.values()} and ops["Cdot"] >= SMALL_CODE_FROM > ops["M"]
