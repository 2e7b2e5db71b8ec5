"""smcgen fmu: the robot file -> the emit plan -> two FMUs (controller, plant) in a folder.

The C inside is the generated folder's own (the core's `<robot>.c` and the plant's
`<robot>_plant.c`, rendered by the same emit pipeline as `smcgen build`), plus a wrapper that
implements the FMI functions around it. Both archives are written only when both were built and
compiled: a failed export leaves the previous FMUs as they were.
"""

from __future__ import annotations

import math
import os
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from .. import naming
from ..emit.plan import EmitPlan
from ..emit.render import environment, render, template_dir
from ..emit.write import write_files
from ..errors import BuildError
from ..pipeline import load, plan_of, precision_of
from ..rig import rig_of
from .context import FMU_CFLAGS, FmuContext, controller_context, plant_context
from .package import compile_binary, pack, platform_folder
from .rig import fmu_rig_of

FMI_VERSIONS = (2, 3)
# The standard headers each version's wrapper includes (templates/fmi/, with their licence).
FMI_HEADERS = {
    2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
    3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"),
}
LICENSE = "documentation/licenses/fmi-standard-headers.txt"
# The plant's default RK4 steps per T_s: the batch simulator's (smcgen.sim.batch.DEFAULT_SUBSTEPS,
# not imported: smcgen.sim brings SciPy, a second of the export's start-up; a test keeps them equal).
DEFAULT_SUBSTEPS = 2


@dataclass(frozen=True)
class Exported:
    """The two archives written."""

    controller: Path
    plant: Path
    plant_step: float  # the plant integrator's largest step [s]


def _fmi_file(name: str) -> str:
    return template_dir().joinpath("fmi").joinpath(name).read_text(encoding="utf-8")


def fmu_files(ctx: FmuContext, files: dict[str, str]) -> dict[str, str]:
    """Every text file of one FMU: {path in the archive: text}; `files`: the rendered folder."""
    env = environment()
    variables = {"fmu": ctx}
    body = "fmu_controller.c.j2" if ctx.kind == "controller" else "fmu_plant.c.j2"
    out = {
        "modelDescription.xml": env.get_template(f"fmu{ctx.fmi}_model_description.xml.j2").render(variables),
        f"sources/{ctx.wrapper}": env.get_template(body).render(variables),
        LICENSE: _fmi_file("LICENSE.txt"),
    }
    needed = [ctx.header, ctx.model_header] + ([ctx.plant_header] if ctx.kind == "plant" else []) + list(ctx.sources[:-1])
    for name in needed:
        out[f"sources/{name}"] = files[name]
    for name in FMI_HEADERS[ctx.fmi]:
        out[f"sources/{name}"] = _fmi_file(name)
    if ctx.fmi == 3:
        out["sources/buildDescription.xml"] = env.get_template("fmu3_build_description.xml.j2").render(variables)
    return out


def build_fmu(ctx: FmuContext, files: dict[str, str], folder: Path, archive: Path) -> None:
    """Write, compile and pack one FMU: its tree in `folder` (empty), the zip at `archive`."""
    platform, suffix = platform_folder(ctx.fmi)
    write_files(fmu_files(ctx, files), folder)
    compile_binary(folder, ctx.sources, FMU_CFLAGS, f"binaries/{platform}/{ctx.model_identifier}{suffix}")
    pack(folder, archive)


def plant_step_of(plan: EmitPlan, step: float | None) -> float:
    """The plant integrator's largest step: given, or T_s / DEFAULT_SUBSTEPS."""
    value = plan.sample_time / DEFAULT_SUBSTEPS if step is None else float(step)
    if not (math.isfinite(value) and value > 0.0):
        raise BuildError(f"--plant-step {step!r}: the plant step must be a positive number of seconds")
    return value


def export(path: str | Path, out: str | Path, fmi: int = 3, precision: str = "double",
           plant_step: float | None = None) -> Exported:
    """Write `<robot>_controller.fmu` and `<robot>_plant.fmu` (co-simulation, FMI `fmi`) into `out`.

    precision: the controller's real type ("double" or "float"; the FMU's variables are Float64
    either way, rounded to float on the way in as the binding does). plant_step: the plant's
    largest RK4 step [s] (default T_s / 2); a parameter of the plant FMU too.
    """
    if fmi not in FMI_VERSIONS:
        raise BuildError(f"FMI version {fmi!r} is not one of {list(FMI_VERSIONS)}")
    prec = precision_of(precision)
    robot = load(path)
    if robot.model_only:
        raise BuildError(f"{path}: the file has no controller section: the controller FMU is its step")
    try:
        plan = plan_of(robot, prec)
        files = render(plan)
    except BuildError as err:
        raise BuildError(f"{path}: {err}") from None
    assert isinstance(plan, EmitPlan)
    if plan.plant is None:
        raise BuildError(f"{path}: the robot has no plant whose measurement is the controller's y: no plant FMU")
    step = plant_step_of(plan, plant_step)
    try:  # the file's rig (smcgen/fmu/rig.py): jitter and sensor noise are left out
        rig = fmu_rig_of(plan, rig_of(robot.description))
    except BuildError as err:
        raise BuildError(f"{path}: {err}") from None
    feedthrough = not robot.plant.command_free and "qdd" in plan.plant.measured
    contexts = (controller_context(plan, fmi), plant_context(plan, fmi, step, feedthrough, rig))
    out_dir = Path(out)
    try:
        return _write(contexts, files, plan.robot, out_dir, step)
    except OSError as err:
        raise BuildError(f"{out_dir}: cannot write the FMUs ({err.strerror or err})") from None


def _write(contexts: tuple[FmuContext, ...], files: dict[str, str], robot: str, out_dir: Path,
           step: float) -> Exported:
    """Build every FMU in a staging folder inside out_dir, then move the archives in."""
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".fmu-", dir=out_dir) as tmp:
        built = [Path(tmp) / naming.fmu_archive(robot, ctx.kind) for ctx in contexts]
        # The two compilations are most of the time: side by side (the compiler runs outside the GIL).
        with ThreadPoolExecutor(max_workers=len(contexts)) as pool:
            jobs = [pool.submit(build_fmu, ctx, files, Path(tmp) / ctx.kind, archive)
                    for ctx, archive in zip(contexts, built)]
            for job in jobs:
                job.result()
        targets = [out_dir / a.name for a in built]
        for archive, target in zip(built, targets):
            os.replace(archive, target)
    return Exported(targets[0], targets[1], step)
