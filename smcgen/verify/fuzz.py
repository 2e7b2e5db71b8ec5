"""Build and run a generated folder's libFuzzer target (<robot>_fuzz.c, templates/fuzz.c.j2).

The target links only the controller's source (the step calls no model-function file), so a build
takes seconds even for the UR5. `make fuzz` in the folder runs the same command line.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from .. import naming
from ..errors import BuildError

CC = "clang"  # libFuzzer ships with clang
FLAGS = ("-std=c99", "-g", "-O1", "-fsanitize=fuzzer,address,undefined", "-fno-sanitize-recover=all")


@dataclass(frozen=True)
class FuzzRun:
    """One libFuzzer run: executions, seconds, coverage (edges, features) and the crash, if any."""

    executions: int
    seconds: int
    per_second: int
    edges: int  # libFuzzer's 'cov:' (instrumented edges reached)
    features: int  # its 'ft:'
    crash: str  # the first failed check or sanitizer line; "" when none
    output: str


def build(folder: Path, robot: str, exe: Path, cc: str = CC) -> Path:
    """Compile the target of `folder` into `exe` (raises BuildError with the compiler's message)."""
    if shutil.which(cc) is None:
        raise BuildError(f"{cc}: not installed (libFuzzer needs clang; Debian package clang)")
    files = naming.files(robot)
    cmd = [cc, *FLAGS, f"-I{folder}", str(folder / files.fuzz), str(folder / files.source), "-lm", "-o", str(exe)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise BuildError(f"{folder / files.fuzz}: does not compile: {proc.stderr.strip()[:2000]}")
    return exe


def run(exe: Path, seconds: int, corpus: Path, seed: int = 1, artifacts: Path | None = None) -> FuzzRun:
    """Fuzz for `seconds` (a fixed seed, a corpus folder it grows); never raises on a crash."""
    corpus.mkdir(parents=True, exist_ok=True)
    art = artifacts or corpus.parent
    cmd = [str(exe), f"-max_total_time={seconds}", f"-seed={seed}", "-print_final_stats=1",
           f"-artifact_prefix={art}/", "-max_len=4096", str(corpus)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=seconds * 3 + 60)
    out = proc.stderr

    def stat(name: str) -> int:
        m = re.search(rf"stat::{name}:\s+(\d+)", out)
        return int(m.group(1)) if m else 0

    cov = re.findall(r"cov: (\d+) ft: (\d+)", out)
    crash = next((line for line in out.splitlines() if "_fuzz: " in line or "runtime error" in line
                  or "ERROR: AddressSanitizer" in line or "ERROR: libFuzzer" in line), "")
    if proc.returncode != 0 and not crash:
        crash = f"exit {proc.returncode}"
    execs = stat("number_of_executed_units")
    return FuzzRun(execs, seconds, stat("average_exec_per_sec"), int(cov[-1][0]) if cov else 0,
                   int(cov[-1][1]) if cov else 0, crash, out)
