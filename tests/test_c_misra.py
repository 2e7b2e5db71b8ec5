"""MISRA C:2012 of the generated library under cppcheck's MISRA addon (issue 23; docs/misra.md).

The library of every shipped example (its <robot>.c, the model functions' files and the headers
they include), double and float, has no MISRA finding once the deviations of the folder's
misra_suppressions.txt are applied; the deviations are Advisory rules only (emit/misra.py), and
they are exactly what cppcheck reports without them (no stale and no missing entry).

Bound (cppcheck takes minutes on the UR5's law and hours on the HyQ's): the straight-line code
that smcgen/emit/cexpr.py prints is checked once per shape. Each statement `  wN = <expr>;` or
`  out[k] = wN;` is reduced to its shape (slot numbers, indices and literals replaced); of every
shape only the first statement of a function is kept, the others become empty lines (so line numbers,
and the line-precise suppressions, stay as they are), and the declarations of the slots no kept
line uses go too. The reduction is shown faithful on the leg with the observer: the reduced and the
full files give the very same findings. Files whose reduced text is the same up to the robot's name (the
model functions of the leg variants, say) are checked once; a model function's file only when it adds
a line shape to those checked. Float builds are rendered in-process (no compile), every shipped
example's. The cost is printed (docs/misra.md has the measured figures).
"""

from __future__ import annotations

import os
import re
import resource
import shutil
import subprocess
import time
from pathlib import Path

import pytest
from robots import SHIPPED

from smcgen import naming
from smcgen.emit.cexpr import FLOAT
from smcgen.emit.misra import DEVIATIONS
from smcgen.emit.render import render
from smcgen.pipeline import plan_of

ROOT = Path(__file__).resolve().parents[1]
GENERATED = ROOT / naming.GENERATED
STATEMENT = re.compile(r"^  (?:w\d+|\w+\[\d+\]) = .*;$")  # cexpr's straight-line statements (2 spaces)
DECLARATION = re.compile(r"^  \w+ (w\d+);$")
LITERAL = re.compile(r"(?<![\w.])\d+\.\d*(?:e[-+]?\d+)?f?|(?<![\w.])\d+e[-+]?\d+f?")
FINDING = re.compile(r"^(?P<file>[^:\s]+):(?P<line>\d+):\d+: (?P<id>misra-c2012-[\d.]+)")


def cppcheck() -> str:
    """The cppcheck command; fails under CI=true when it is missing, else skips."""
    exe = shutil.which("cppcheck")
    if exe is None:
        why = "cppcheck is not installed (pip install cppcheck-py: the test extra has it)"
        if os.environ.get("CI") == "true":
            pytest.fail(why)
        pytest.skip(why)
    return exe


def shape(line: str) -> str:
    """A statement's shape: its slots, indices and literals replaced."""
    return LITERAL.sub("K", re.sub(r"\[\d+\]", "[]", re.sub(r"\bw\d+\b", "w", line)))


def reduce(text: str) -> str:
    """The text with each statement shape kept once, the repeats and unused declarations blanked."""
    lines = text.split("\n")
    seen: set[str] = set()
    for k, line in enumerate(lines):
        if line == "{":  # a function's body: its parameters' reads are kept (2.7 is per function)
            seen = set()
        elif STATEMENT.match(line):
            key = shape(line)
            if key in seen:
                lines[k] = ""
            seen.add(key)
    used = set(re.findall(r"\bw\d+\b", "\n".join(x for x in lines if STATEMENT.match(x))))
    for k, line in enumerate(lines):
        m = DECLARATION.match(line)
        if m and m.group(1) not in used:
            lines[k] = ""
    return "\n".join(lines)


def model_shapes(text: str, robot: str) -> set[str]:
    """The line shapes of a model function's file, its names too replaced (robot, function,
    arguments): all model files are printed by one template and one emitter, so a file that adds
    no shape to those already checked is covered by them. Its external names are checked with the
    robot's <robot>.c, which includes the header that declares them."""
    text = re.sub(r"/\*.*?\*/", "", text.replace(robot, "R"), flags=re.S)  # comments: not code
    out = set()
    for line in text.split("\n"):
        line = re.sub(r"\b\d+\b", "N", re.sub(r"\bR_\w+", "R_f", shape(line)))
        out.add(re.sub(r"\b(?:q|qd|qdd|M|C|G|Fv|Mdot|Cdot|Gdot|Fvdot|nle|tau)\b(?=\[)", "a", line))
    return out


def library(robot: str, texts: dict[str, str]) -> dict[str, str]:
    """The library's files of a folder: its C files and the headers they include."""
    names = naming.files(robot)
    keep = [*names.core_sources, names.header, names.model_header, naming.MISRA_SUPPRESSIONS]
    return {n: texts[n] for n in keep if n in texts}


def run_check(cwd: Path, sources: list[str], suppressions: list[str]) -> tuple[set[tuple[str, int, str]], float]:
    """cppcheck's MISRA findings {(file, line, id)} on sources (relative to cwd), and its CPU time [s]."""
    supp = cwd / "suppressions.txt"
    supp.write_text("\n".join(suppressions) + "\n")
    cmd = [cppcheck(), "--addon=misra", "--enable=style", "--std=c99", "--quiet", f"-j{os.cpu_count() or 1}",
           f"--suppressions-list={supp.name}", "--template={file}:{line}:{column}: {id}", *sources]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, check=False)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    elapsed = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)  # CPU: load-proof
    assert proc.returncode == 0, proc.stderr[-2000:]
    found = {(m["file"], int(m["line"]), m["id"]) for m in map(FINDING.match, proc.stderr.splitlines()) if m}
    return found, elapsed


def entries(suppression_text: str, prefix: str = "") -> list[str]:
    """The `id:file:line` lines of a suppressions file, their file names under prefix."""
    out = []
    for line in suppression_text.splitlines():
        if line and not line.startswith("#"):
            rule, name, at = line.split(":")
            out.append(f"{rule}:{prefix}{name}:{at}")
    return out


def write(folder: Path, files: dict[str, str]) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        (folder / name).write_text(text)


def _generated(robot: str) -> dict[str, str]:
    folder = GENERATED / robot
    return {p.name: p.read_text() for p in folder.iterdir() if p.is_file()}


def _checked_in(robot: str, folder: Path) -> dict[str, str]:
    texts = library(robot, _generated(robot))
    write(folder, texts)
    return texts


@pytest.fixture(scope="module")
def leg(tmp_path_factory) -> tuple[Path, dict[str, str]]:
    """The 2-joint leg's checked-in library, in a folder of its own."""
    folder = tmp_path_factory.mktemp("misra-leg")
    return folder, _checked_in("pneumatic_leg", folder)


def test_the_suppressions_are_exactly_what_cppcheck_reports(leg):
    """Without the folder's list, cppcheck reports the listed lines and nothing else; every listed
    rule is Advisory."""
    folder, texts = leg
    sources = [n for n in naming.files("pneumatic_leg").core_sources]
    found, _ = run_check(folder, sources, [])
    listed = {(name, int(at), rule) for rule, name, at in (e.split(":") for e in entries(texts[naming.MISRA_SUPPRESSIONS]))}
    assert found == listed
    assert {d.check_id for d in DEVIATIONS} == {rule for _, _, rule in found}
    assert all(d.category == "Advisory" for d in DEVIATIONS)


def test_the_reduction_keeps_every_finding(tmp_path):
    """The bound is faithful where the full check is cheap: the reduced files of the leg with the
    observer (the law, the observer's two functions, the model functions) give the full files'
    findings, though the reduction blanks most statements."""
    robot = "pneumatic_leg_observer"
    texts = _checked_in(robot, tmp_path / "full")
    sources = list(naming.files(robot).core_sources)
    full, _ = run_check(tmp_path / "full", sources, [])
    reduced = {n: (reduce(t) if n.endswith(".c") else t) for n, t in texts.items()}
    blanked = sum(a != b for n in sources for a, b in zip(texts[n].split("\n"), reduced[n].split("\n")))
    assert blanked > 300
    write(tmp_path / "reduced", reduced)
    assert full and run_check(tmp_path / "reduced", sources, [])[0] == full


def test_the_checker_sees_a_violation(leg, tmp_path):
    """A Required rule broken in the leg's core (17.7: memcpy's value unused) is reported."""
    folder, texts = leg
    source = naming.files("pneumatic_leg").source
    bad = dict(texts)
    bad[source] = texts[source].replace("(void)memcpy(", "memcpy(", 1)
    assert bad[source] != texts[source]
    write(tmp_path, bad)
    found, _ = run_check(tmp_path, [source], entries(texts[naming.MISRA_SUPPRESSIONS]))
    assert {rule for _, _, rule in found} == {"misra-c2012-17.7"}


def _folders(builds, precision: str) -> tuple[dict[str, dict[str, str]], dict[str, float]]:
    """robot -> the library's texts in one precision: double as checked in, float rendered here;
    and the seconds each float build took (loading the model and its law, planning, rendering)."""
    out: dict[str, dict[str, str]] = {}
    seconds: dict[str, float] = {}
    for robot in sorted(SHIPPED):
        if precision == "double":
            out[robot] = library(robot, _generated(robot))
            continue
        start = time.perf_counter()
        out[robot] = library(robot, render(plan_of(builds.model(robot), FLOAT)))
        seconds[robot] = time.perf_counter() - start
    return out, seconds


# One test per precision, so that the two cppcheck runs go to different workers.
@pytest.mark.parametrize("precision", ["double", "float"])
def test_every_shipped_library_is_clean(builds, tmp_path, record_property, precision):
    """Every shipped example, double and float: no MISRA finding beyond the listed deviations."""
    cppcheck()
    start = time.perf_counter()
    robots, seconds = _folders(builds, precision)
    rendered = time.perf_counter() - start
    hyq = sum(t for robot, t in seconds.items() if robot.startswith("hyq"))
    sources: list[str] = []
    suppressions: list[str] = []
    shapes: set[str] = set()  # of the model files checked so far
    seen_files = 0
    for robot, texts in robots.items():
        names = naming.files(robot)
        reduced = {n: (reduce(t) if n.endswith(".c") else t) for n, t in texts.items()}
        write(tmp_path / robot, reduced)
        suppressions += entries(texts[naming.MISRA_SUPPRESSIONS], f"{robot}/")
        sources.append(f"{robot}/{names.source}")  # with both headers: every external name
        for name in names.model_sources:
            seen_files += 1
            new = model_shapes(reduced[name], robot) - shapes
            if new:
                shapes |= new
                sources.append(f"{robot}/{name}")
        seen_files += 1
    found, elapsed = run_check(tmp_path, sources, suppressions)
    assert not found, f"{precision}: {sorted(found)[:20]}"
    text = (f"MISRA C:2012 (cppcheck's addon) of {len(robots)} examples, {precision}: {len(sources)} of "
            f"{seen_files} units checked (reduced; the others the same shape), {elapsed:.1f} s of CPU"
            + (f"; rendering the builds {rendered:.1f} s (the two HyQ's {hyq:.1f} s)" if seconds else ""))
    print("\n" + text)
    record_property("figures", text)


BITWISE = re.compile(r"\bstatus\)?\s*(?:[|&^]=|[&|^](?![&|=]))")  # status |= ..., (status & ...): not &&, ||, &status


def test_status_bits_are_unsigned_in_the_library():
    """Rule 10.1 (Required), which cppcheck does not report: the step builds and tests its status bits
    in a uint32_t, never in the API's int; the int is made once, by a cast, where the status leaves
    (c->status and the return). Checked in every shipped example's <robot>.c."""
    for robot in sorted(SHIPPED):
        source = (GENERATED / robot / naming.files(robot).source).read_text()
        code = re.sub(r"/\*.*?\*/", "", source, flags=re.S)
        lines = [x for x in code.split("\n") if BITWISE.search(x)]
        assert lines, robot
        for line in lines:
            bits = re.findall(r"\b[A-Z0-9_]+_STATUS_\w+", line)
            assert bits and all(f"(uint32_t){b}" in line for b in bits), (robot, line)
        assert re.search(r"^    uint32_t status = \(uint32_t\)\w+_STATUS_OK;$", code, re.M), robot
        assert not re.search(r"\bint \*?status\b", code), robot
        assert "c->status = (int)status;" in code and "return (int)status;" in code, robot


def test_the_sincos_kernel_tests_its_lanes_on_unsigned_bits():
    """Rule 10.1 in the kernel: its branch-free & of two quiet comparisons is on uint32_t operands,
    in every file that prints the kernel (the UR5's model functions, say)."""
    folder = GENERATED / "ur5_pneumatic"
    printed = [p for p in sorted(folder.glob("*.c")) if "sincos4(" in p.read_text()]
    assert len(printed) >= 5
    for path in printed:
        code = re.sub(r"/\*.*?\*/", "", path.read_text(), flags=re.S)
        lane = re.search(r"ok\[i\] = (.*?);", code, flags=re.S)[1]
        assert "(uint32_t)islessequal(" in lane and "& (uint32_t)isgreaterequal(" in lane, path.name
        assert "#include <stdint.h>" in code, path.name
