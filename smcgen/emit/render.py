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
from .cexpr import DOUBLE
from .observer import observer_context, observer_manifest
from .plan import EmitPlan, Signal

# (template, output path pattern); the list is data, as in acados' interface.
TEMPLATES: tuple[tuple[str, str], ...] = (
    ("header.h.j2", "{robot}.h"),
    ("source.c.j2", "{robot}.c"),
    ("binding.c.j2", "{robot}_py.c"),
    ("CMakeLists.txt.j2", "CMakeLists.txt"),
    ("Makefile.j2", "Makefile"),
    ("example_main.c.j2", "example_main.c"),
)
# Rendered only when the plan has a plant (the batch simulator needs it).
PLANT_TEMPLATES: tuple[tuple[str, str], ...] = (
    ("plant.h.j2", "{robot}_plant.h"),
    ("plant.c.j2", "{robot}_plant.c"),
    ("batch.h.j2", "{robot}_batch.h"),
    ("batch.c.j2", "{robot}_batch.c"),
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
    values = []
    for f in plan.params.fields:
        for v in f.default:
            try:
                values.append(plan.precision.literal(v))
            except ValueError as err:
                raise ValueError(f"parameter {f.name}: {err}") from None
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


LIMIT_FIELDS = ("u_min", "u_max")  # may be infinite; every other parameter must be finite
_PRECISION_DOC = {
    "double": "IEEE double precision",
    "float": "single precision: smcgen build --precision float",
}


def _workspace(plan: EmitPlan) -> list[str]:
    """The header's account of the stack space of every function (no other memory is used)."""
    lines = [
        f"{plan.robot}_step: u_raw[{plan.n}] and s[{plan.n}], plus {plan.law.locals} scalar temporaries "
        "of the law",
    ]
    lines += [f"{f.c.name}: {f.c.locals} scalar temporaries" for f in plan.model]
    return lines


def _math_names(plan: EmitPlan) -> dict[str, str]:
    names = plan.precision.names()
    return {"zero": names["zero"], "fmin": names["fmin"], "fmax": names["fmax"]}


def _loop(plan: EmitPlan) -> dict[str, object]:
    """The example loop's timing: period in ns, ticks per second, rate in words."""
    hz = 1.0 / plan.sample_time
    rate = f"{hz / 1000:g} kHz" if hz >= 1000 else f"{hz:g} Hz"
    return {"period_ns": int(round(plan.sample_time * 1e9)), "default_ticks": max(1, int(round(hz))), "rate": rate}


def _rows(values: list[str], width: int = 4) -> list[str]:
    return [", ".join(values[i : i + width]) + "," for i in range(0, len(values), width)]


PLANT_DOCS = {
    "pneumatic": "Pneumatic (equations.md §2.1): M qdd = tau - C qd - G - Fv, tau_dot = J u - B tau - E qd.",
    "torque": "Direct torque (equations.md §2.3): M qdd = u - C qd - G - Fv.",
    "hydraulic": (
        "Hydraulic (equations.md §2.2), state (q, qd, P): M qdd = J_p A_2 P - C qd - G - Fv,\n"
        " * P_dot = 4 beta0 / V_t (K_v K_i u sqrt(max(P_s - sgn(u) P, 0)) - A_2 J_p qd - k_f P), |P| <= P_s."
    ),
}


def _plant_context(plan: EmitPlan) -> dict[str, object]:
    """Names, layouts and code of the plant and batch files (empty without a plant)."""
    pl = plan.plant
    if pl is None:
        return {}
    offsets = pl.params.offsets()
    fields = [
        {"name": f.name, "offset": offsets[f.name][0], "end": offsets[f.name][0] + f.size - 1, "size": f.size,
         "unit": f.unit, "doc": f.doc, "macro": naming.macro(plan.robot, f"plant_{f.name}")}
        for f in pl.params.fields
    ]
    ctl_offsets = plan.params.offsets()
    return {
        "plant_nx": pl.nx,
        "plant_ny": pl.ny,
        "plant_np": pl.params.size,
        "plant_state": [Signal(name, unit) for name, unit in pl.state],
        "plant_params": fields,
        "plant_measured": ", ".join(pl.measured),
        "plant_doc": PLANT_DOCS[pl.actuator],
        "plant_rest_doc": {"pneumatic": ", the actuator torque balancing gravity (tau = G(q0))",
                           "hydraulic": ", the cylinder torque balancing gravity (J_p A_2 P = G(q0))"}.get(pl.actuator, ""),
        "plant_default_rows": _rows([DOUBLE.literal(v) for v in pl.params.default_vector()]),
        "plant_rhs": pl.rhs.text,
        "plant_y": pl.y.text,
        "plant_rest": pl.rest.text,
        "plant_rhs_prototype": pl.rhs.text.split("\n", 1)[0],
        "plant_y_prototype": pl.y.text.split("\n", 1)[0],
        "plant_rest_prototype": pl.rest.text.split("\n", 1)[0],
        "plant_umin": naming.macro(plan.robot, "plant_u_min"),
        "plant_umax": naming.macro(plan.robot, "plant_u_max"),
        "param_copies": [
            {"name": f.name, "offset": ctl_offsets[f.name][0], "size": f.size} for f in plan.params.fields
        ],
    }


def context(plan: EmitPlan) -> dict[str, object]:
    return {
        **_plant_context(plan),
        **_math_names(plan),
        **_loop(plan),
        "real": plan.precision.ctype,
        "real_t": naming.symbol(plan.robot, "real_t"),
        "precision": plan.precision.ctype,
        "precision_doc": _PRECISION_DOC[plan.precision.ctype],
        "workspace": _workspace(plan),
        "finite_fields": [f for f in plan.params.fields if f.name not in LIMIT_FIELDS],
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


def _plant_manifest(plan: EmitPlan) -> dict[str, object] | None:
    pl = plan.plant
    if pl is None:
        return None
    offsets = pl.params.offsets()
    return {
        "actuator": pl.actuator,
        "nx": pl.nx,
        "ny": pl.ny,
        "np": pl.params.size,
        "measured": list(pl.measured),
        "state": [{"name": n, "unit": u} for n, u in pl.state],
        "params": [
            {"name": f.name, "offset": offsets[f.name][0], "size": f.size, "unit": f.unit, "doc": f.doc,
             "default": list(f.default)}
            for f in pl.params.fields
        ],
        "functions": {
            k: {"c_name": c.name, "operations": c.operations}
            for k, c in (("rhs", pl.rhs), ("y", pl.y), ("rest", pl.rest))
        },
        "sources": [path.format(robot=plan.robot) for _, path in PLANT_TEMPLATES if path.endswith(".c")],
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
        "precision": plan.precision.ctype,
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
        "plant": _plant_manifest(plan),
        "versions": {"smcgen": __version__, "casadi": ca.__version__},
        "input_hash": plan.input_hash,
    }
    if plan.observer is not None:  # absent otherwise, so full-state manifests are unchanged
        out["observer"] = observer_manifest(plan)
    if plan.warnings:  # likewise: only robots read from a URDF with unphysical links have them
        out["warnings"] = list(plan.warnings)
    return out


def render(plan: EmitPlan) -> dict[str, str]:
    env = _environment()
    ctx = context(plan)
    ctx.update(observer_context(plan, env, ctx))
    templates = TEMPLATES + (PLANT_TEMPLATES if plan.plant is not None else ())
    files = {path.format(robot=plan.robot): env.get_template(tpl).render(**ctx) for tpl, path in templates}
    files[MANIFEST] = json.dumps(manifest(plan), indent=2, sort_keys=True) + "\n"
    return files
