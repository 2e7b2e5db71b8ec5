"""The one place that names everything generated: C symbols `{robot}_{quantity}` and the files.

File names are patterns of the robot name (`SOURCE = "{robot}.c"`); `files(robot)` spells every
one of them for a robot, so the templates, the compiler driver and the tests agree on them.
"""

from __future__ import annotations

from dataclasses import dataclass

# The files of a generated folder.
HEADER = "{robot}.h"  # the real-time core: API, params struct, model functions
SOURCE = "{robot}.c"  # the controller: params, init/reset/step, the law (and the observer)
MODEL_SOURCE = "{robot}_{quantity}.c"  # one model function a file, named as its C symbol
# The real type and the model functions' declarations, included by HEADER and by every model
# function's file (MISRA C:2012 8.4, 5.6): nothing in it changes with a gain, so the model
# functions' cached objects survive such a change.
MODEL_HEADER = "{robot}_model.h"
# The model functions, in emission order (model/robot.py MODEL_FUNCTIONS has their arguments).
MODEL_QUANTITIES = ("M", "C", "G", "Fv", "Mdot", "Cdot", "Gdot", "Fvdot", "nle", "tau", "MCG")
BINDING = "{robot}_py.c"  # the CPython extension of the same C
PLANT_HEADER = "{robot}_plant.h"  # the true plant, for closed-loop simulation (not in the library)
PLANT_SOURCE = "{robot}_plant.c"
BATCH_HEADER = "{robot}_batch.h"  # many closed-loop runs in one call
BATCH_SOURCE = "{robot}_batch.c"
EXAMPLE = "example_main.c"  # a control loop around the step
FUZZ = "{robot}_fuzz.c"  # libFuzzer target of the core's contract (make fuzz; docs/verification.md)
EVA = "{robot}_eva.c"  # Frama-C EVA harness of the core (make verify; docs/verification.md)
CMAKE = "CMakeLists.txt"
MAKEFILE = "Makefile"
MANIFEST = "manifest.json"  # sizes, layouts, versions, input hash: read by the loaders
MISRA_SUPPRESSIONS = "misra_suppressions.txt"  # cppcheck's list of the deviated lines (emit/misra.py)
BUILD = "build"  # compiled products, inside the folder (ignored by git)
STAMP = "stamp.json"  # in BUILD: the hash of the sources the extension was compiled from
GENERATED = "generated"  # the default parent of a robot's folder: generated/<robot>/
# smcgen fmu: two co-simulation FMUs per robot, kind "controller" or "plant" (smcgen/fmu).
FMU_KINDS = ("controller", "plant")
FMU_IDENTIFIER = "{robot}_{kind}"  # the modelIdentifier: also the binary's name
FMU_ARCHIVE = "{robot}_{kind}.fmu"
FMU_WRAPPER = "{robot}_{kind}_fmi{fmi}.c"  # the FMI functions around the generated C


@dataclass(frozen=True)
class Files:
    """Every file name of one robot's generated folder (relative to the folder)."""

    header: str
    model_header: str
    source: str
    binding: str
    plant_header: str
    plant_source: str
    batch_header: str
    batch_source: str
    example: str
    fuzz: str
    eva: str
    cmake: str
    makefile: str
    manifest: str
    model_sources: tuple[str, ...]  # one translation unit per model function

    @property
    def core_sources(self) -> tuple[str, ...]:
        """The C files of the real-time core (the static library): the controller, then the model."""
        return (self.source, *self.model_sources)

    @property
    def simulation(self) -> tuple[str, ...]:
        """The plant and batch files, C sources first."""
        return (self.plant_source, self.batch_source, self.plant_header, self.batch_header)


def file_name(pattern: str, robot: str) -> str:
    """A file name pattern above spelled for a robot, e.g. ('{robot}.c', 'leg') -> 'leg.c'."""
    return pattern.format(robot=robot)


def files(robot: str) -> Files:
    def name(pattern: str) -> str:
        return file_name(pattern, robot)

    return Files(
        header=name(HEADER), model_header=name(MODEL_HEADER), source=name(SOURCE), binding=name(BINDING), plant_header=name(PLANT_HEADER),
        plant_source=name(PLANT_SOURCE), batch_header=name(BATCH_HEADER), batch_source=name(BATCH_SOURCE),
        example=name(EXAMPLE), fuzz=name(FUZZ), eva=name(EVA), cmake=name(CMAKE), makefile=name(MAKEFILE), manifest=name(MANIFEST),
        model_sources=tuple(model_source(robot, q) for q in MODEL_QUANTITIES),
    )


def model_source(robot: str, quantity: str) -> str:
    """The file of one model function, e.g. ('leg', 'M') -> 'leg_M.c'."""
    return MODEL_SOURCE.format(robot=robot, quantity=quantity)


def symbol(robot: str, quantity: str) -> str:
    """C function or type name, e.g. symbol('leg', 'M') -> 'leg_M'."""
    return f"{robot}_{quantity}"


def select(owner: str, op: str) -> str:
    """A file's compare-select form of C99's fmin or fmax (emit/select.py), named after the file's
    owner so that these identifiers of internal linkage stay unique across the library (MISRA
    C:2012 5.9), e.g. ('leg', 'fmax') -> 'leg_fmax', ('leg_M', 'fmin') -> 'leg_M_fmin'."""
    return f"{owner}_{op}"


def macro(robot: str, quantity: str) -> str:
    """C macro name, e.g. macro('leg', 'N') -> 'LEG_N'."""
    return f"{macro_prefix(robot)}_{quantity.upper()}"


def extension_module(robot: str) -> str:
    """Python extension module compiled from a generated folder."""
    return f"_{robot}"


def extension_file(robot: str, tag: str, suffix: str) -> str:
    """The extension's file in BUILD: its source hash `tag` in the name, `suffix` the interpreter's."""
    return f"{extension_module(robot)}-{tag}{suffix}"


def macro_prefix(robot: str) -> str:
    """Prefix of every macro of a robot, e.g. 'LEG' (then LEG_N, LEG_STATUS_OK)."""
    return robot.upper()


def fmu_identifier(robot: str, kind: str) -> str:
    """The FMU's modelIdentifier, e.g. ('leg', 'plant') -> 'leg_plant'."""
    return FMU_IDENTIFIER.format(robot=robot, kind=kind)


def fmu_archive(robot: str, kind: str) -> str:
    """The FMU's file, e.g. ('leg', 'controller') -> 'leg_controller.fmu'."""
    return FMU_ARCHIVE.format(robot=robot, kind=kind)


def fmu_wrapper(robot: str, kind: str, fmi: int) -> str:
    """The wrapper's C file in the FMU's sources, e.g. ('leg', 'controller', 3) -> 'leg_controller_fmi3.c'."""
    return FMU_WRAPPER.format(robot=robot, kind=kind, fmi=fmi)
