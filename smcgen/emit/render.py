"""Render an EmitPlan into file texts: `render(plan) -> {relative path: text}`.

The templates (the top-level templates/ folder, shipped as the package data smcgen.templates)
hold the C and its layout; emit/context.py computes everything they print.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Any

import jinja2

from .. import naming
from . import misra
from .context import context
from .manifest import manifest, model_manifest
from .plan import EmitPlan, ModelPlan
from .select import Select

# (template, output file name pattern of naming.py); the list is data, as in acados' interface.
TEMPLATES: tuple[tuple[str, str], ...] = (
    ("header.h.j2", naming.HEADER),
    ("model_functions.h.j2", naming.MODEL_HEADER),
    ("source.c.j2", naming.SOURCE),
    ("binding.c.j2", naming.BINDING),
    ("CMakeLists.txt.j2", naming.CMAKE),
    ("Makefile.j2", naming.MAKEFILE),
    ("example_main.c.j2", naming.EXAMPLE),
    ("fuzz.c.j2", naming.FUZZ),  # the checks of docs/verification.md, not in the library
    ("eva.c.j2", naming.EVA),
)
# Rendered once per model function (the variable `f`, a ModelFunction, and `file`, its name).
MODEL_TEMPLATE = "model.c.j2"
# Rendered only when the plan has a plant (the batch simulator needs it).
PLANT_TEMPLATES: tuple[tuple[str, str], ...] = (
    ("plant.h.j2", naming.PLANT_HEADER),
    ("plant.c.j2", naming.PLANT_SOURCE),
    ("batch.h.j2", naming.BATCH_HEADER),
    ("batch.c.j2", naming.BATCH_SOURCE),
)
# A model-only folder (no controller): the model, its binding, the build files and the plant
# (no batch simulator: it steps a controller).
MODEL_TEMPLATES: tuple[tuple[str, str], ...] = (
    ("model_header.h.j2", naming.HEADER),
    ("model_source.c.j2", naming.SOURCE),
    ("model_binding.c.j2", naming.BINDING),
    ("CMakeLists.txt.j2", naming.CMAKE),
    ("Makefile.j2", naming.MAKEFILE),
)
MODEL_PLANT_TEMPLATES = PLANT_TEMPLATES[:2]


def template_dir() -> Any:
    """The templates of the smcgen being run.

    In a source checkout (one beside pyproject.toml) that is its own templates/, even when
    another copy of smcgen is installed; in an installed package, the package data.
    """
    checkout = Path(__file__).resolve().parents[2]
    if (checkout / "pyproject.toml").exists() and (checkout / "templates" / "header.h.j2").exists():
        return checkout / "templates"
    return resources.files("smcgen.templates")  # a Traversable


def environment() -> jinja2.Environment:
    """Block tags take their line with them (trim_blocks, lstrip_blocks), so templates indent freely."""
    folder = template_dir()
    loader = jinja2.FunctionLoader(lambda name: folder.joinpath(name).read_text(encoding="utf-8"))
    return jinja2.Environment(
        loader=loader, undefined=jinja2.StrictUndefined, keep_trailing_newline=True, autoescape=False,
        trim_blocks=True, lstrip_blocks=True,
    )


def render(plan: EmitPlan | ModelPlan) -> dict[str, str]:
    """The files of a controller's folder, or of a model-only one (a ModelPlan)."""
    env = environment()
    variables = context(plan).variables()
    if isinstance(plan, ModelPlan):
        templates = MODEL_TEMPLATES + (MODEL_PLANT_TEMPLATES if plan.plant is not None else ())
        data = model_manifest(plan)
    else:
        templates = TEMPLATES + (PLANT_TEMPLATES if plan.plant is not None else ())
        data = manifest(plan)
    files = {
        naming.file_name(path, plan.robot): env.get_template(tpl).render(variables) for tpl, path in templates
    }
    if not isinstance(plan, ModelPlan):  # a model-only folder keeps its functions in <robot>.c
        model = env.get_template(MODEL_TEMPLATE)
        for f in plan.model:
            name = naming.model_source(plan.robot, f.quantity)
            files[name] = model.render({**variables, "f": f, "file": name})
    files[naming.MISRA_SUPPRESSIONS] = misra.suppressions(plan.robot, files)
    files[naming.MANIFEST] = json.dumps(data, indent=2, sort_keys=True) + "\n"
    return files


def sincos_kernel(name: str, real: str = "double") -> str:
    """The C of the sincos kernel `static void name(x, s, c)` (templates/trig.j2), for C of one's
    own around emit_function's output (benchmarks, tests): what the templates print beside it,
    after the header it needs (<stdint.h>: its lane test is on uint32_t)."""
    return "#include <stdint.h>\n" + str(environment().get_template("trig.j2").module.sincos_function(name, real)) + "\n"


def select_functions(selects: tuple[Select, ...], real: str = "double") -> str:
    """The C of compare-select fmin/fmax functions (templates/select.j2), for C of one's own around
    emit_function's output (benchmarks, tests): what the templates print beside it."""
    module = environment().get_template("select.j2").module
    return "".join(str(module.select_function(s, real)) + "\n" for s in selects)
