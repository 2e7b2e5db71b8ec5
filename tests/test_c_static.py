"""No dynamic memory, no hidden state, bounded stack: checked on the compiled objects.

For the core (<robot>.c) and the simulation files (<robot>_plant.c, <robot>_batch.c) of every
shipped example, in double and float builds, gcc's own view of the code is checked:
  - symbol table (nm): no writable object at all (no .data/.bss/common symbol: no writable
    global and no static local), and nothing called outside a short list of C99 math and string
    functions (so no malloc/free/printf/...);
  - -fstack-usage: every function's frame is bounded (no variable-length array, no alloca);
  - -fcallgraph-info: the call graph has no cycle (no recursion), so the worst stack depth is
    a finite sum, reported in the figures.
The checker itself is run on a file that breaks each rule, to show that it would notice.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from c_support import STRICT, check, float_controller, require, run
from robots import FULL_STATE

from smcgen import naming

# C99 <math.h> (double and float forms) and the <string.h> copies gcc may emit for struct copies.
_MATH = ("sin cos tan asin acos atan atan2 sinh cosh tanh sqrt exp log pow fmin fmax fabs hypot copysign "
         "fmod floor ceil erf expm1 log1p asinh acosh atanh sincos").split()
ALLOWED_CALLS = {*_MATH, *(m + "f" for m in _MATH), "memcpy", "memset", "memmove"}
WRITABLE = set("DdBbCcGgSsVv")  # nm: initialised/uninitialised data, common, small data, weak objects


def analyse(src: Path, workdir: Path, extra: list[str] | None = None) -> dict:
    """Compile src at -O0 (no inlining: calls and recursion stay visible) with gcc's
    stack-usage and call-graph dumps; return symbols, frames and edges."""
    gcc = require("gcc")
    obj = workdir / (src.stem + ".o")
    check(run([gcc, "-std=c99", "-O0", "-fstack-usage", "-fcallgraph-info=su", *(extra or []), "-c", src,
               "-o", obj], cwd=workdir), quiet=False)
    symbols = []
    for line in check(run(["nm", "-P", obj])).stdout.splitlines():
        fields = line.split()
        if len(fields) >= 2 and not fields[0].startswith(".L"):
            symbols.append((fields[0], fields[1]))
    frames = {}
    for line in (workdir / (src.stem + ".su")).read_text().splitlines():
        where, size, kind = line.rsplit("\t", 2)
        frames[where.rsplit(":", 1)[1]] = (int(size), kind)
    text = (workdir / (src.stem + ".ci")).read_text()
    edges: dict[str, set[str]] = {}
    for a, b in re.findall(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', text):
        # static functions are titled "file:name"; names are robot-prefixed, hence unique
        edges.setdefault(a.rsplit(":", 1)[-1], set()).add(b.rsplit(":", 1)[-1])
    return {"symbols": symbols, "frames": frames, "edges": edges}


def merge(infos: list[dict]) -> dict:
    """One program's view of several objects (calls between them resolved)."""
    out: dict = {"symbols": [], "frames": {}, "edges": {}}
    for info in infos:
        out["symbols"] += info["symbols"]
        out["frames"].update(info["frames"])
        for a, bs in info["edges"].items():
            out["edges"].setdefault(a, set()).update(bs)
    defined = {n for n, k in out["symbols"] if k != "U"}
    out["symbols"] = [(n, k) for n, k in out["symbols"] if k != "U" or n not in defined]
    return out


def violations(info: dict) -> list[str]:
    out = []
    for name, kind in info["symbols"]:
        if kind in WRITABLE:
            out.append(f"writable object {name} ({kind})")
        if kind == "U" and name not in ALLOWED_CALLS:
            out.append(f"calls {name}")
    # "dynamic,bounded": gcc -O0 pushes a call's stack arguments (the law has ~20) but knows the
    # bound; a VLA or alloca is "dynamic" (unbounded).
    out += [f"{fn} has a {kind} stack frame" for fn, (_, kind) in info["frames"].items()
            if kind not in ("static", "dynamic,bounded")]
    cycle = find_cycle(info["edges"])
    if cycle:
        out.append("recursion: " + " -> ".join(cycle))
    return out


def find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    path: list[str] = []

    def visit(v: str) -> list[str] | None:
        state[v] = 1
        path.append(v)
        for w in sorted(edges.get(v, ())):
            if state.get(w) == 1:
                return path[path.index(w):] + [w]
            if w not in state:
                found = visit(w)
                if found:
                    return found
        state[v] = 2
        path.pop()
        return None

    for v in sorted(edges):
        if v not in state:
            found = visit(v)
            if found:
                return found
    return None


def worst_stack(info: dict, root: str) -> int:
    """Deepest stack from root: frame sizes summed along the worst call path (acyclic graph)."""
    frames, edges = info["frames"], info["edges"]
    return frames.get(root, (0, ""))[0] + max((worst_stack(info, c) for c in edges.get(root, ()) if c in frames),
                                               default=0)


@pytest.mark.parametrize("precision", ("double", "float"))
@pytest.mark.parametrize("name", sorted(FULL_STATE))
def test_no_dynamic_memory_no_state_no_recursion(builds, tmp_path_factory, tmp_path, name, precision,
                                                 record_property):
    if precision == "double":
        folder = builds.controller(name).folder
    else:
        folder = float_controller(builds, tmp_path_factory, name).folder
    files = naming.files(name)
    infos = [analyse(folder / src, tmp_path, [f"-I{folder}"])
             for src in (files.source, files.plant_source, files.batch_source)]
    core = merge(infos[:1])
    assert violations(core) == [], f"{name}.c: {violations(core)}"  # the core stands alone
    program = merge(infos)
    assert violations(program) == [], f"{name}.c + plant + batch: {violations(program)}"
    assert f"{name}_step" in core["frames"] and f"{name}_batch_run" in program["frames"]
    figures = [f"{name} ({precision}): worst stack depth at -O0 of {name}_step {worst_stack(core, f'{name}_step')} "
               f"bytes, of {name}_batch_run {worst_stack(program, f'{name}_batch_run')} bytes"]
    record_property("figures", "\n".join(figures))
    print("\n".join(figures))


def test_checker_finds_every_kind_of_violation(tmp_path):
    bad = tmp_path / "bad.c"
    bad.write_text(
        "#include <stdlib.h>\n"
        "int counter;\n"
        "static double table[4];\n"
        "int fact(int n) { return n <= 1 ? 1 : n * fact(n - 1); }\n"
        "int f(int n) { static int calls = 0; double v[n]; v[0] = table[0]; return (int)v[0] + ++calls + counter; }\n"
        "void *g(void) { return malloc(4); }\n"
    )
    found = " | ".join(violations(analyse(bad, tmp_path)))
    for what in ("writable object counter", "writable object table", "writable object calls",
                 "calls malloc", "f has a dynamic stack frame", "recursion: fact -> fact"):
        assert what in found, found


def test_vla_is_a_compile_error_under_the_strict_flags(tmp_path):
    src = tmp_path / "vla.c"
    src.write_text("int f(int n) { double v[n]; v[0] = 1.0; return (int)v[0]; }\n")
    proc = run([require("gcc"), *STRICT, "-c", src, "-o", tmp_path / "vla.o"])
    assert proc.returncode != 0 and "variable length array" in proc.stderr


def test_header_documents_the_work_space(builds):
    """Every function's stack work space is stated in the header, sized at generation time."""
    import json

    folder = builds.controller("pneumatic_leg").folder
    header = (folder / naming.files("pneumatic_leg").header).read_text()
    manifest = json.loads((folder / naming.MANIFEST).read_text())
    assert re.search(r"pneumatic_leg_step: u_raw\[2\] and s\[2\], plus \d+ scalar temporaries of the law", header)
    for fn in manifest["functions"].values():
        if fn["c_name"] != "pneumatic_leg_law":
            assert re.search(rf"{fn['c_name']}: \d+ scalar temporaries", header), fn["c_name"]
    assert "no dynamic memory" in header.lower()
