"""Render an EmitPlan into file texts: `render(plan) -> {relative path: text}`.

Templates hold layout only; every dimension, name and flag is computed here.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Any

import casadi as ca
import jinja2

from .. import __version__, naming
from .observer import observer_context, observer_manifest
from .plan import EmitPlan

# (template, output path pattern); the list is data, as in acados' interface.
TEMPLATES: tuple[tuple[str, str], ...] = (
    ("header.h.j2", "{robot}.h"),
    ("source.c.j2", "{robot}.c"),
    ("binding.c.j2", "{robot}_py.c"),
    ("CMakeLists.txt.j2", "CMakeLists.txt"),
    ("Makefile.j2", "Makefile"),
)
MANIFEST = "manifest.json"
CORE_CFLAGS = "-std=c99 -O2 -Wall -Wextra -pedantic"


def template_dir() -> Any:
    """The templates of the smcgen being run.

    In a source checkout (one beside pyproject.toml) that is its own templates/, even when
    another copy of smcgen is installed; in an installed package, the package data.
    """
    checkout = Path(__file__).resolve().parents[2]
    if (checkout / "pyproject.toml").exists() and (checkout / "templates" / "header.h.j2").exists():
        return checkout / "templates"
    return resources.files("smcgen.templates")  # a Traversable


def _environment() -> jinja2.Environment:
    folder = template_dir()
    loader = jinja2.FunctionLoader(lambda name: folder.joinpath(name).read_text(encoding="utf-8"))
    return jinja2.Environment(
        loader=loader, undefined=jinja2.StrictUndefined, keep_trailing_newline=True, autoescape=False,
        trim_blocks=False, lstrip_blocks=False,
    )


def _default_rows(plan: EmitPlan) -> list[str]:
    values = [plan.precision.literal(v) for v in plan.params.default_vector()]
    return [", ".join(values[i : i + 4]) + "," for i in range(0, len(values), 4)]


def _model_context(plan: EmitPlan) -> list[dict[str, object]]:
    out = []
    for f in plan.model:
        head = f.c.text.split("\n", 1)[0]
        out.append(
            {
                "quantity": f.quantity,
                "doc": f.doc,
                "text": f.c.text,
                "prototype": head,
                "c_name": f.c.name,
                "nargs": len(f.args),
                "size": f.rows * f.cols,
                "rows": f.rows,
                "cols": f.cols,
                "ndim_cols": f.cols if f.cols > 1 else 0,
                "call_args": ", ".join(f"in[{k}]" for k in range(len(f.args))),
            }
        )
    return out


def context(plan: EmitPlan) -> dict[str, object]:
    return {
        "robot": plan.robot,
        "NAME": naming.macro_prefix(plan.robot),
        "module": naming.extension_module(plan.robot),
        "smcgen_version": __version__,
        "casadi_version": ca.__version__,
        "input_hash": plan.input_hash,
        "sample_time": repr(plan.sample_time),
        "joint_list": ", ".join(plan.joint_names),
        "relative_degree": plan.relative_degree,
        "switching": plan.switching,
        "n": plan.n,
        "ny": plan.ny,
        "nref": plan.nref,
        "np": plan.params.size,
        "y": plan.y,
        "ref": plan.ref,
        "u": plan.u,
        "params": plan.params.fields,
        "model": _model_context(plan),
        "law": plan.law.text,
        "law_params": ", ".join(f"p->{f.name}" for f in plan.params.fields),
        "default_rows": _default_rows(plan),
        "cflags": CORE_CFLAGS,
    }


def manifest(plan: EmitPlan) -> dict[str, object]:
    """Machine-readable description of the generated folder (read by the binding loader)."""
    sig = lambda signals: [{"name": s.name, "unit": s.unit} for s in signals]  # noqa: E731
    offsets = plan.params.offsets()
    out: dict[str, object] = {
        "robot": plan.robot,
        "n": plan.n,
        "ny": plan.ny,
        "nref": plan.nref,
        "np": plan.params.size,
        "relative_degree": plan.relative_degree,
        "sample_time": plan.sample_time,
        "switching": plan.switching,
        "joint_names": list(plan.joint_names),
        "signals": {"y": sig(plan.y), "ref": sig(plan.ref), "u": sig(plan.u)},
        "params": [
            {"name": f.name, "offset": offsets[f.name][0], "size": f.size, "unit": f.unit, "doc": f.doc,
             "default": list(f.default)}
            for f in plan.params.fields
        ],
        "functions": {
            **{f.quantity: {"c_name": f.c.name, "operations": f.c.operations, "args": list(f.args)} for f in plan.model},
            "law": {"c_name": plan.law.name, "operations": plan.law.operations},
        },
        "extension_module": naming.extension_module(plan.robot),
        "versions": {"smcgen": __version__, "casadi": ca.__version__},
        "input_hash": plan.input_hash,
    }
    if plan.observer is not None:  # absent otherwise, so full-state manifests are unchanged
        out["observer"] = observer_manifest(plan)
    return out


def render(plan: EmitPlan) -> dict[str, str]:
    env = _environment()
    ctx = context(plan)
    ctx.update(observer_context(plan, env, ctx))
    files = {path.format(robot=plan.robot): env.get_template(tpl).render(**ctx) for tpl, path in TEMPLATES}
    files[MANIFEST] = json.dumps(manifest(plan), indent=2, sort_keys=True) + "\n"
    return files
