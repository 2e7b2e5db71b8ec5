"""What every benchmark script shares: statistics, the machine, subprocesses, the C drivers.

The scripts import it as `import _bench` (their own folder is on sys.path when run as scripts).
"""

from __future__ import annotations

import datetime
import os
import platform
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DRIVERS = Path(__file__).resolve().parent / "drivers"  # the C drivers (drivers/README.md)
SEED = 20240611
if str(REPO) not in sys.path:  # this checkout's smcgen, whatever is installed
    sys.path.insert(0, str(REPO))


def summarize(samples: Sequence[float]) -> dict[str, Any]:
    """Median, quartiles, p90, min, max and the samples themselves."""
    a = np.asarray(samples, dtype=float)
    p25, p50, p75, p90 = np.percentile(a, [25, 50, 75, 90])
    return {"median": float(p50), "p25": float(p25), "p75": float(p75), "min": float(a.min()),
            "p90": float(p90), "max": float(a.max()), "n": int(a.size), "samples": [float(x) for x in a]}


def ratios(a: Sequence[float], b: Sequence[float]) -> dict[str, Any]:
    """summarize() of the per-rep ratios a / b (interleaved reps: the noise of a rep hits both)."""
    return summarize([x / y for x, y in zip(a, b)])


def verdict(median: float, target: float, unit: str) -> str:
    """'target <= T unit: MET (headroom)' or 'MISSED (how far over)'."""
    if median <= target:
        return f"target <= {target:g} {unit}: MET ({target / median:.3g}x headroom)"
    return (f"target <= {target:g} {unit}: MISSED (median {median / target:.3g}x the target, "
            f"{(median - target) / target * 100:.3g}% over)")


def speedup_verdict(ratio: float, target: float) -> str:
    """'MET (F x headroom)' when a speed-up ratio reaches its target, else 'MISSED by F x' (how far short)."""
    return f"MET ({ratio / target:.2f}x headroom)" if ratio >= target else f"MISSED by {target / ratio:.2f}x"


def markdown_table(head: str, results: Sequence[dict[str, Any]], row: Callable[[dict[str, Any]], str]) -> str:
    """A Markdown table: the header line `head` ("| a | b |"), then row(r) per result, or a line
    saying why for a result with "skipped"."""
    rows = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in results:
        rows.append(f"| {r['robot']} | skipped: {r['skipped']} |" if "skipped" in r else row(r))
    return "\n".join(rows)


def compiler() -> str:
    return os.environ.get("CC", "cc")


def run(cmd: Sequence[Any], cwd: Path | None = None, check: bool = True,
        env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """Run a command; on failure raise RuntimeError with its last lines of output."""
    proc = subprocess.run([str(c) for c in cmd], cwd=cwd, capture_output=True, text=True, env=env)
    if check and proc.returncode != 0:
        tail = "\n".join((proc.stderr.strip() or proc.stdout.strip()).splitlines()[-8:])
        raise RuntimeError(f"command failed ({proc.returncode}): {' '.join(map(str, cmd))}\n{tail}")
    return proc


def with_repo_path() -> dict[str, str]:
    """The environment for a subprocess that must import this checkout's smcgen."""
    return {**os.environ, "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}


def machine_info(cc: str | None = None) -> dict[str, Any]:
    """CPU, cores, load, Python, compiler and library versions, git commit: the run's context."""
    cc = cc or compiler()
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        cc_version = run([cc, "--version"]).stdout.splitlines()[0]
    except Exception as err:  # noqa: BLE001 (informational only)
        cc_version = f"unknown ({err})"
    import casadi

    import smcgen

    git = {}
    try:
        git["commit"] = run(["git", "-C", str(REPO), "rev-parse", "HEAD"]).stdout.strip()
        git["dirty"] = bool(run(["git", "-C", str(REPO), "status", "--porcelain"]).stdout.strip())
    except Exception:  # noqa: BLE001
        pass
    return {
        "cpu_model": cpu,
        "cpu_count": os.cpu_count(),
        "cpus_usable": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "platform": platform.platform(),
        "python": sys.version.split()[0],
        "python_implementation": platform.python_implementation(),
        "compiler": cc_version,
        "cc": cc,
        "casadi": casadi.__version__,
        "numpy": np.__version__,
        "smcgen": smcgen.__version__,
        "git": git,
        "loadavg_start": list(os.getloadavg()),
        "date_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }


def smcgen_command() -> list[str]:
    """The `smcgen` command line of this checkout: `python -m smcgen.cli` (with with_repo_path())."""
    return [sys.executable, "-m", "smcgen.cli"]


def robot_macros(robot: str) -> list[str]:
    """-D flags by which a driver names one robot's API: SMC_HEADER, SMC(step), SMC_M(NY)."""
    from smcgen import naming

    return [f"-DSMC_HEADER=\"{naming.files(robot).header}\"", f"-DSMC(x)={robot}_##x",
            f"-DSMC_M(x)={naming.macro_prefix(robot)}_##x"]


def compile_driver(driver: str, folder: Path, robot: str, exe: Path, cflags: Sequence[str],
                   defines: Sequence[str] = (), sources: Sequence[Path] | None = None) -> Path:
    """drivers/<driver> linked with the generated core of `folder` (controller and model functions, or
    `sources`) into exe."""
    from smcgen import naming

    srcs = [Path(folder) / s for s in naming.files(robot).core_sources] if sources is None else list(sources)
    cmd = [compiler(), *cflags, f"-I{folder}", *robot_macros(robot), *defines, DRIVERS / driver, *srcs, "-lm",
           "-o", exe]
    run(cmd)
    return exe


def callgrind(exe: Path, args: Sequence[Any], toggle: str, calls: int,
              inclusive: bool = False) -> list[tuple[float, str, str]] | None:
    """Run exe under callgrind, counting only inside function `toggle`: (instructions per call, file,
    function) for every function callgrind_annotate lists, exclusive counts unless `inclusive`.
    None when valgrind or callgrind_annotate is not installed."""
    valgrind, annotate = shutil.which("valgrind"), shutil.which("callgrind_annotate")
    if valgrind is None or annotate is None:
        return None
    out = Path(exe).parent / "callgrind.out"
    run([valgrind, "--tool=callgrind", f"--callgrind-out-file={out}", f"--toggle-collect={toggle}", exe, *args])
    text = run([annotate, f"--inclusive={'yes' if inclusive else 'no'}", "--threshold=100", out]).stdout
    rows = []
    for line in text.splitlines():
        m = re.match(r"\s*([\d,]+)\s+\([^)]*\)\s+(\S*?):(\w+)", line)
        if m:
            rows.append((int(m.group(1).replace(",", "")) / calls, m.group(2), m.group(3)))
    return rows


def robot_variant(base: Path, tmp: Path, name: str, edit: Callable[[dict[str, Any]], None]) -> Path:
    """A copy of robot file `base` named `name` in `tmp`, its controller section changed by `edit`.

    The copy lives elsewhere, so a URDF it reads is given by absolute path.
    """
    import yaml

    data = yaml.safe_load(base.read_text())
    data["name"] = name
    if "urdf" in data:
        data["urdf"] = str((base.parent / data["urdf"]).resolve())
    edit(data["controller"])
    out = tmp / f"{name}.yaml"
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out
