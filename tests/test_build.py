"""The generated folder: reproducible, strict C99, embeddable, and replaced only on success."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from c_support import require
from robots import EXAMPLES, FULL_STATE, ROOT, SHIPPED

import smcgen
from smcgen import naming
from smcgen.emit.render import render
from smcgen.pipeline import plan_of
from smcgen.status import BITS

GENERATED = ROOT / naming.GENERATED
LEG = naming.files("pneumatic_leg")


def _tracked_sources(folder: Path) -> dict[str, bytes]:
    """Every file of a generated folder except build products."""
    return {
        str(p.relative_to(folder)): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and naming.BUILD not in p.relative_to(folder).parts
    }


def _rendered(builds, name: str) -> dict[str, bytes]:
    """The files a fresh build of example `name` writes (compiled products aside), made in memory."""
    return {rel: text.encode("utf-8") for rel, text in render(plan_of(builds.model(name))).items()}


def test_every_example_has_its_checked_in_folder():
    assert sorted(p.stem for p in EXAMPLES.glob("*.yaml")) == sorted(SHIPPED)
    assert sorted(p.name for p in GENERATED.iterdir() if p.is_dir()) == sorted(SHIPPED)


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_checked_in_output_is_what_a_fresh_build_gives(builds, name):
    assert builds.model(name).name == name  # generated/<name>/ is the default output of examples/<name>.yaml
    fresh = _rendered(builds, name)
    checked_in = _tracked_sources(GENERATED / name)
    assert sorted(fresh) == sorted(checked_in)
    stale = [f for f in fresh if fresh[f] != checked_in[f]]
    assert not stale, f"generated/{name} differs from a fresh build in {stale}; run smcgen build"


def test_build_is_deterministic(builds, tmp_path):
    again = smcgen.build(builds.path("pneumatic_leg"), out=tmp_path / "again", python=False)
    built = _tracked_sources(builds.controller("pneumatic_leg").folder)
    assert _tracked_sources(again) == built == _rendered(builds, "pneumatic_leg")


# That the core compiles warning-free under the strict flags is tests/test_c_compilers.py's (gcc and
# clang, the same files and more, double and float builds).


@pytest.mark.parametrize("name", sorted(FULL_STATE))
def test_no_dynamic_memory_or_writable_globals(builds, name):
    folder = builds.controller(name).folder
    files = naming.files(name)
    text = "".join((folder / f).read_text() for f in (*files.core_sources, files.header))
    assert not re.search(r"\b(malloc|calloc|realloc|free|alloca)\s*\(", text)
    # File-scope objects must be const; function definitions and typedefs are fine.
    for line in text.splitlines():
        if re.match(r"^(static\s+)?(double|float|int|char)\s+\w+(\[.*\])?\s*(=|;)", line):
            pytest.fail(f"writable file-scope object in generated code: {line}")


def test_header_documents_sizes_and_layout(builds):
    ctl = builds.controller("pneumatic_leg")
    header = (ctl.folder / LEG.header).read_text()
    for macro, value in (("N", 2), ("NY", 6), ("NREF", 8)):
        assert re.search(rf"#define PNEUMATIC_LEG_{macro} {value}\b", header)
    manifest = json.loads((ctl.folder / naming.MANIFEST).read_text())
    assert [s["name"] for s in manifest["signals"]["y"]] == [
        "q[hip]", "q[knee]", "qd[hip]", "qd[knee]", "qdd[hip]", "qdd[knee]"]
    assert {s["unit"] for s in manifest["signals"]["u"]} == {"A"}
    assert manifest["input_hash"].startswith("sha256:")
    assert manifest["np"] == sum(p["size"] for p in manifest["params"])


def test_status_bits_are_one_definition(builds):
    """The header's macros and the binding's constants are smcgen.status, and so smcgen.STATUS_*."""
    ctl = builds.controller("pneumatic_leg")
    header = (ctl.folder / LEG.header).read_text()
    macros = {m[1]: int(m[2]) for m in re.finditer(r"^#define PNEUMATIC_LEG_STATUS_(\w+) (\d+)\b", header, re.M)}
    exported = {name: getattr(smcgen, f"STATUS_{name}") for name in macros}
    assert macros == {b.name: b.value for b in BITS if not b.observer_only} == exported
    observed = (builds.controller("pneumatic_leg_observer").folder / "pneumatic_leg_observer.h").read_text()
    assert "#define PNEUMATIC_LEG_OBSERVER_STATUS_ESTIMATE_CLAMPED 16 " in observed
    assert macros["ERROR_MASK"] == macros["BAD_INPUT"] | macros["NUMERIC"] | macros["BAD_PARAM"]
    assert {name: getattr(ctl.module, f"STATUS_{name}") for name in macros} == macros


def test_a_folder_with_other_status_bits_is_refused(builds, tmp_path):
    folder = tmp_path / "leg"
    shutil.copytree(builds.controller("pneumatic_leg").folder, folder, ignore=shutil.ignore_patterns(naming.BUILD))
    header = folder / LEG.header
    text = header.read_text()
    header.write_text(text.replace("#define PNEUMATIC_LEG_STATUS_NUMERIC 4", "#define PNEUMATIC_LEG_STATUS_NUMERIC 16"))
    with pytest.raises(smcgen.BindingError, match="NUMERIC"):
        smcgen.load_controller(folder)


def _embed_main(folder: Path, name: str) -> str:
    upper = name.upper()
    return f"""
#include <stdio.h>
#include "{name}.h"
int main(void) {{
    {name}_ctl_t c; double y[{upper}_NY] = {{0}}, ref[{upper}_NREF] = {{0}}, u[{upper}_N];
    int st;
    {name}_init(&c);
    y[0] = 0.1;
    st = {name}_step(&c, y, ref, u);
    printf("%d %.17g\\n", st, u[0]);
    return 0;
}}
"""


def test_cmake_add_subdirectory_and_make_build(builds, tmp_path):
    require("cmake")
    ctl = builds.controller("pneumatic_leg")
    core = tmp_path / "core"
    shutil.copytree(ctl.folder, core, ignore=shutil.ignore_patterns(naming.BUILD))
    app = tmp_path / "app"
    app.mkdir()
    (app / "main.c").write_text(_embed_main(core, "pneumatic_leg"))
    (app / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.13)\nproject(app C)\n"
        f"add_subdirectory({core} core)\nadd_executable(app main.c)\ntarget_link_libraries(app pneumatic_leg)\n"
    )
    subprocess.run(["cmake", "-S", str(app), "-B", str(app / "b")], check=True, capture_output=True)
    subprocess.run(["cmake", "--build", str(app / "b")], check=True, capture_output=True)
    out = subprocess.run([str(app / "b" / "app")], check=True, capture_output=True, text=True).stdout.split()
    ctl.reset()
    y, ref = np.zeros(6), np.zeros(8)
    y[0] = 0.1
    u = ctl.step(y, ref)
    assert int(out[0]) == ctl.status and float(out[1]) == u[0]

    subprocess.run(["make", "-C", str(core)], check=True, capture_output=True)
    assert (core / naming.BUILD / "libpneumatic_leg.a").exists()  # the Makefile's product


def test_failed_build_leaves_previous_output(builds, tmp_path):
    out = tmp_path / "out"
    smcgen.build(builds.path("pneumatic_leg"), out=out, python=False)
    before = _tracked_sources(out)
    bad = tmp_path / "bad.yaml"
    bad.write_text(builds.path("pneumatic_leg").read_text().replace("mass: 1.5", "mass: -1.5"))
    with pytest.raises(smcgen.DescriptionError):
        smcgen.build(bad, out=out)
    assert _tracked_sources(out) == before
    leftovers = [p.name for p in out.parent.iterdir() if p.name.startswith(".out.")]
    assert leftovers == []


def test_failed_compile_leaves_previous_output(builds, tmp_path, monkeypatch):
    out = tmp_path / "out"
    smcgen.build(builds.path("pneumatic_leg"), out=out, python=False)
    before = _tracked_sources(out)
    monkeypatch.setenv("CC", "false")  # a compiler that always fails
    with pytest.raises(smcgen.BuildError):
        smcgen.build(builds.path("torque_leg"), out=out)
    assert _tracked_sources(out) == before


def test_stale_binary_is_rebuilt(builds, tmp_path):
    folder = tmp_path / "leg"
    shutil.copytree(builds.controller("pneumatic_leg").folder, folder)
    source = folder / LEG.source
    # Change the code's behaviour: the loader must notice and compile the new sources.
    source.write_text(source.read_text().replace("        u[i] = clipped;", "        u[i] = 0.25;", 1))
    ctl = smcgen.load_controller(folder)
    assert np.all(ctl.step(np.zeros(6), np.zeros(8)) == 0.25)
