"""Helpers of the generated-C tests (tests/test_c_*.py): tools, strict compiles, float builds.

A missing tool (clang, valgrind, arm-none-eabi-gcc, cmake) skips the tests that need it on a
developer machine, with the reason, and fails them when the environment variable CI is "true"
(`.ci/run` installs them).
"""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest
from once import made_once

from smcgen import naming
from smcgen.bind.compile import STRICT_FLAGS

C_DIR = Path(__file__).resolve().parent / "c"  # the C test drivers
STRICT = list(STRICT_FLAGS)


def in_ci() -> bool:
    return os.environ.get("CI", "").lower() == "true"


def require(tool: str, package: str | None = None) -> str:
    """Path of `tool`; skip (or fail under CI=true) when it is not installed."""
    path = shutil.which(tool)
    if path is None:
        why = f"{tool} is not installed (Debian package {package or tool}; .ci/run installs it)"
        if in_ci():
            pytest.fail(why + " and CI=true")
        pytest.skip(why)
    return path


def run(cmd: list[str], cwd: Path | None = None, timeout: float = 600, env: dict[str, str] | None = None
        ) -> subprocess.CompletedProcess:
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, cwd=cwd, timeout=timeout,
                          env=None if env is None else {**os.environ, **env})


def check(proc: subprocess.CompletedProcess, quiet: bool = True) -> subprocess.CompletedProcess:
    """Assert success (and, for a compiler, no diagnostic at all on stderr)."""
    cmd = shlex.join(proc.args) if isinstance(proc.args, list) else str(proc.args)
    assert proc.returncode == 0, f"{cmd}\nexit {proc.returncode}\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    if quiet:
        assert proc.stderr == "", f"{cmd}\n{proc.stderr[-3000:]}"
    return proc


def robot_macros(robot: str) -> list[str]:
    """-D flags that let a generic driver name one robot's API: SMC(step), SMC_M(NY), SMC_HEADER."""
    return [f"-DSMC_HEADER=\"{naming.files(robot).header}\"", f"-DSMC(x)={robot}_##x", f"-DSMC_M(x)={robot.upper()}_##x"]


def robot_name(folder: Path) -> str:
    import json

    return json.loads((Path(folder) / naming.MANIFEST).read_text())["robot"]


def core_sources(folder: Path) -> list[Path]:
    """The generated C files: core (controller and model functions), plant, batch driver, example
    loop (not the Python binding)."""
    files = naming.files(robot_name(folder))
    names = [*files.core_sources, files.plant_source, files.batch_source, files.example]
    return [Path(folder) / n for n in names if (Path(folder) / n).exists()]


# ------------------------------------------------------------------------- float builds, once

_FLOAT: dict[str, Any] = {}


def float_controller(builds: Any, tmp_path_factory: Any, name: str) -> Any:
    """The float build of `name` (compiled, loaded), made once per run (tests/once.py)."""
    import smcgen

    if name not in _FLOAT:
        path = builds.path(name)
        folder = made_once(tmp_path_factory, f"build-{name}-float",
                           lambda d: smcgen.build(path, out=d / name, precision="float"))
        _FLOAT[name] = smcgen.load_controller(folder / name)
    return _FLOAT[name]


def build_driver(folder: Path, driver: str, exe: Path, flags: list[str], cc: str = "gcc",
                 batch: bool = False, libs: list[str] | None = None, sources: list[Path] | None = None) -> Path:
    """Compile tests/c/<driver> against a generated folder's core (and plant + batch files)."""
    name = robot_name(folder)
    files = naming.files(name)
    srcs = sources if sources is not None else [Path(folder) / s for s in files.core_sources]
    macros = robot_macros(name)
    if batch:
        srcs = [*srcs, Path(folder) / files.plant_source, Path(folder) / files.batch_source]
        macros.append(f"-DSMC_BATCH=\"{files.batch_header}\"")
    check(run([require(cc), "-std=c99", *flags, f"-I{folder}", *macros, C_DIR / driver, *srcs, "-lm",
               *(libs or []), "-o", exe]), quiet=False)
    return exe
