"""FMU export (`smcgen fmu`): the controller and the plant as FMI co-simulation units.

    from smcgen.fmu import export
    fmus = export("examples/pneumatic_leg.yaml", "build/fmu")   # FMI 3.0 by default
    fmus.controller, fmus.plant                                  # the two .fmu archives

variables.py names the variables, context.py computes what the templates print
(templates/fmu*.j2), package.py compiles and zips reproducibly, build.py runs the whole path.
docs/fmu.md describes the units and how to use them.
"""

from .build import Exported, export

__all__ = ["Exported", "export"]
