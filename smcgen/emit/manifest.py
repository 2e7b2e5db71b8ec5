"""manifest.json of a generated folder: sizes, signal and parameter layouts, versions, input hash.

Machine-readable for the loaders (smcgen.bind, smcgen.sim.batch, the analysis commands).
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from .. import naming
from ..model.layout import ParamLayout
from ..version import __version__
from .plan import EmitPlan, ModelFunction, ModelPlan, Signal


def _signals(signals: tuple[Signal, ...]) -> list[dict[str, str]]:
    return [{"name": s.name, "unit": s.unit} for s in signals]


def _params(layout: ParamLayout) -> list[dict[str, Any]]:
    offsets = layout.offsets()
    return [
        {"name": f.name, "offset": offsets[f.name][0], "size": f.size, "unit": f.unit, "doc": f.doc,
         "default": list(f.default)}
        for f in layout.fields
    ]


def _plant(plan: EmitPlan | ModelPlan) -> dict[str, Any] | None:
    pl = plan.plant
    if pl is None:
        return None
    files = naming.files(plan.robot)
    sources = [files.plant_source] if isinstance(plan, ModelPlan) else [files.plant_source, files.batch_source]
    return {
        "actuator": pl.actuator,
        "nx": pl.nx,
        "ny": pl.ny,
        "np": pl.params.size,
        "measured": list(pl.measured),
        "state": [{"name": n, "unit": u} for n, u in pl.state],
        "params": _params(pl.params),
        "functions": {
            k: {"c_name": c.name, "operations": c.operations}
            for k, c in (("rhs", pl.rhs), ("y", pl.y), ("rest", pl.rest))
        },
        "sources": sources,
    }


def _observer(plan: EmitPlan) -> dict[str, Any] | None:
    obs = plan.observer
    if obs is None:
        return None
    return {
        "nx": obs.nx,
        "method": obs.method,
        "substeps": obs.substeps,
        "substep_time": obs.h,
        "lambda3": obs.lambda3,
        "substep_function": {"c_name": obs.substep.name, "operations": obs.substep.operations},
        "f4": obs.f4,
        **({"model_function": {"c_name": obs.model.name, "operations": obs.model.operations}} if obs.model else {}),
        **({"jump_function": {"c_name": obs.jump.name, "operations": obs.jump.operations}} if obs.jump else {}),
        **({"accel_function": {"c_name": obs.accel.name, "operations": obs.accel.operations}} if obs.accel else {}),
        "measured": ["q"],
        # Only the estimator's manifests carry a kind, so the observer's are unchanged.
        **({"kind": "estimator", "measured": ["q", "tau"]} if obs.kind == "estimator" else {}),
    }


def _model_entry(f: ModelFunction) -> dict[str, Any]:
    """A model function's manifest entry; "outputs" only where it has several (MCG), so the others are
    unchanged."""
    entry: dict[str, Any] = {"c_name": f.c.name, "operations": f.c.operations, "args": list(f.args)}
    if len(f.outputs) > 1:
        entry["outputs"] = [o.name for o in f.outputs]
    return entry


def _step(plan: EmitPlan) -> dict[str, Any]:
    """What one step executes, from the plan alone (so the same on every machine): the generated
    expressions' arithmetic (the law once; the observer's model part once and its sub-step
    `substeps` times) and the trip counts of its loops, every one a constant (docs/verification.md).
    Compiler-dependent figures (stack use, time) are not here: they go to build/ and the docs."""
    obs = plan.observer
    ops = plan.law.operations
    if obs is not None:
        ops += obs.substeps * obs.substep.operations + (obs.model.operations if obs.model else 0)
        ops += obs.accel.operations if obs.accel else 0
    return {
        "c_name": naming.symbol(plan.robot, "step"),
        "operations": ops,
        "loop_trips": {"params": plan.params.size, "y": plan.ny, "ref": plan.nref, "joints": plan.n,
                       **({"observer_substeps": obs.substeps} if obs is not None else {})},
    }


def manifest(plan: EmitPlan) -> dict[str, Any]:
    """The manifest of a plan's folder, as JSON-ready data."""
    out: dict[str, Any] = {
        "robot": plan.robot,
        "n": plan.n,
        "ny": plan.ny,
        "nref": plan.nref,
        "np": plan.params.size,
        "precision": plan.precision.ctype,
        # One number, or each joint's when the orders mix (docs/mixed.md).
        "relative_degree": list(plan.orders) if plan.mixed else plan.relative_degree,
        "sample_time": plan.sample_time,
        "switching": plan.switching,
        "joint_names": list(plan.joint_names),
        "signals": {"y": _signals(plan.y), "ref": _signals(plan.ref), "u": _signals(plan.u)},
        "params": _params(plan.params),
        "functions": {
            **{f.quantity: _model_entry(f) for f in plan.model},
            "law": {"c_name": plan.law.name, "operations": plan.law.operations},
        },
        "step": _step(plan),
        "extension_module": naming.extension_module(plan.robot),
        "plant": _plant(plan),
        "versions": {"smcgen": __version__, "casadi": ca.__version__},
        "input_hash": plan.input_hash,
    }
    if plan.observer is not None:  # absent otherwise, so full-state manifests are unchanged
        out["observer"] = _observer(plan)
    if plan.law_state:  # likewise: only super-twisting carries state in the law
        out["law_state"] = {"w": plan.n}
    if plan.warnings:  # likewise: only robots read from a URDF with unphysical links have them
        out["warnings"] = list(plan.warnings)
    return out


def model_manifest(plan: ModelPlan) -> dict[str, Any]:
    """The manifest of a model-only folder: "controller" is null (smcgen.load_model reads it)."""
    out: dict[str, Any] = {
        "robot": plan.robot,
        "n": plan.n,
        "precision": plan.precision.ctype,
        "joint_names": list(plan.joint_names),
        "controller": None,
        "functions": {f.quantity: _model_entry(f)
                      for f in plan.model},
        "extension_module": naming.extension_module(plan.robot),
        "plant": _plant(plan),
        "versions": {"smcgen": __version__, "casadi": ca.__version__},
        "input_hash": plan.input_hash,
    }
    if plan.warnings:
        out["warnings"] = list(plan.warnings)
    return out
