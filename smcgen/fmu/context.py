"""What the FMU templates print: one typed context per FMU, computed from the emit plan.

The templates (templates/fmu*_*.j2) only lay it out: the modelDescription.xml, FMI 3's
buildDescription.xml and the wrapper C (the model layer of the controller or the plant, then the
FMI 2 or FMI 3 functions around it).
"""

from __future__ import annotations

import hashlib
import uuid
from dataclasses import dataclass

from .. import naming
from ..bind.compile import STRICT_FLAGS
from ..emit.plan import EmitPlan
from ..version import __version__
from .rig import FmuRig
from .variables import Interface, controller_interface, plant_interface

# The compiler flags of the FMU's binary, and of its buildDescription.xml: those the Python
# binding compiles the same C with (bind/compile.py), so that the controller FMU and the binding
# compute the same bits; only the FMI functions are exported.
FMU_CFLAGS = (*STRICT_FLAGS, "-O2", "-fno-math-errno", "-fPIC", "-fvisibility=hidden")
DEFAULT_STOP_TIME = 1.0  # the DefaultExperiment's stop time [s] (a master's default run)


@dataclass(frozen=True)
class FmuContext:
    """Every variable a template of one FMU sees (as `fmu`)."""

    kind: str  # "controller" or "plant"
    fmi: int  # 2 or 3
    robot: str
    NAME: str  # the robot's macro prefix
    model_identifier: str
    wrapper: str  # the wrapper's C file
    header: str  # <robot>.h
    model_header: str  # <robot>_model.h, which <robot>.h includes (the real type, the model prototypes)
    plant_header: str
    token: str  # FMI 3 instantiationToken, FMI 2 guid
    description: str
    smcgen_version: str
    input_hash: str
    sample_time: str  # T_s as Python prints it (a C double literal)
    real_t: str  # the controller's real type
    zero: str  # 0 in that type
    real_cast: str  # what a double is cast with when written into a variable ("" for the plant)
    interface: Interface
    variable_step: str  # canHandleVariableCommunicationStepSize
    fixed_step: str  # FMI 3 fixedInternalStepSize ("" for the plant)
    stop_time: str
    step_size: str  # the DefaultExperiment's communication step: T_s
    sources: tuple[str, ...]  # the C files to compile, in sources/
    cflags: str
    build_doc: str
    api_template: str  # fmu2_api.c.j2 or fmu3_api.c.j2
    plant_doc: str
    step: str  # the plant integrator's largest step [s]
    rig: FmuRig | None = None  # the plant's rig effects (smcgen/fmu/rig.py), None: the ideal plant

    @property
    def units(self) -> tuple[str, ...]:
        return self.interface.units

    @property
    def feedthrough_indices(self) -> tuple[int, ...]:
        """FMI 2 names the inputs an output depends on by their index in ModelVariables."""
        return tuple(self.interface.index(vr) for vr in self.interface.feedthrough)


def token(plan: EmitPlan, kind: str, fmi: int, extra: str = "") -> str:
    """A GUID-shaped token that changes with everything the interface depends on."""
    digest = hashlib.sha256("\0".join(
        [plan.input_hash, kind, str(fmi), plan.precision.ctype, __version__, extra]).encode()).digest()
    return "{" + str(uuid.UUID(bytes=digest[:16], version=5)) + "}"


def _common(plan: EmitPlan, kind: str, fmi: int, interface: Interface, sources: tuple[str, ...],
            description: str, extra: str = "") -> dict:
    files = naming.files(plan.robot)
    return dict(
        kind=kind, fmi=fmi, robot=plan.robot, NAME=naming.macro_prefix(plan.robot),
        model_identifier=naming.fmu_identifier(plan.robot, kind),
        wrapper=naming.fmu_wrapper(plan.robot, kind, fmi), header=files.header,
        model_header=files.model_header, plant_header=files.plant_header,
        token=token(plan, kind, fmi, extra), description=description, smcgen_version=__version__,
        input_hash=plan.input_hash, sample_time=repr(float(plan.sample_time)),
        real_t=naming.symbol(plan.robot, "real_t"), interface=interface,
        stop_time=repr(DEFAULT_STOP_TIME), step_size=repr(float(plan.sample_time)),
        sources=(*sources, naming.fmu_wrapper(plan.robot, kind, fmi)), cflags=" ".join(FMU_CFLAGS),
        build_doc=f"compile every source file as C99 into one shared library "
                  f"{naming.fmu_identifier(plan.robot, kind)}; link libm",
        api_template=f"fmu{fmi}_api.c.j2",
    )


def controller_context(plan: EmitPlan, fmi: int) -> FmuContext:
    """The controller FMU of a plan: the generated step, fixed step T_s."""
    files = naming.files(plan.robot)
    return FmuContext(
        **_common(plan, "controller", fmi, controller_interface(plan), (files.source,),
                  f"sliding-mode controller of robot '{plan.robot}' (smcgen, {plan.precision.ctype} precision): "
                  f"one step per sample T_s = {plan.sample_time} s"),
        zero=plan.precision.literal(0.0), real_cast=f"({naming.symbol(plan.robot, 'real_t')})",
        variable_step="false", fixed_step=repr(float(plan.sample_time)),
        plant_doc="", step="0.0",
    )


def plant_context(plan: EmitPlan, fmi: int, step: float, feedthrough: bool, rig: FmuRig | None = None) -> FmuContext:
    """The plant FMU of a plan: the true plant (on the rig, if given), RK4 steps of at most `step` seconds."""
    pl = plan.plant
    assert pl is not None
    files = naming.files(plan.robot)
    return FmuContext(
        **_common(plan, "plant", fmi, plant_interface(plan, feedthrough and rig is None, step, rig.start if rig else None),
                  (files.plant_source,),
                  f"true plant of robot '{plan.robot}' (smcgen): {pl.doc.rstrip('.')}"
                  f"{'; on the rig of the robot file' if rig else ''}; RK4, steps of at most {step} s",
                  extra=repr(step) + repr(rig)),
        zero="0.0", real_cast="", variable_step="true", fixed_step="",
        plant_doc=pl.doc, step=repr(float(step)), rig=rig,
    )
