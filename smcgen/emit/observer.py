"""The observer's share of the generated files (equations.md §4), as ready-made template values.

The main templates carry a few hooks that are empty without an observer (extra ctl members,
code blocks, reset lines, binding methods, the law's input); this module fills them. The
observer's own C lives in templates/observer_*.j2.
"""

from __future__ import annotations

from typing import Any

import jinja2

from .plan import EmitPlan

METHOD_DOC = {"euler": "explicit Euler", "rk4": "classical Runge-Kutta (RK4)"}

# Hook -> value when the robot has no observer: the generated files are then unchanged.
# (law_guard, which names the status macro, is added per robot.)
EMPTY: dict[str, Any] = {
    "ctl_members": [],
    "header_blocks": [],
    "decl_blocks": [],
    "source_blocks": [],
    "reset_lines": [],
    "numeric_lines": [],
    "law_y": "y",
    "binding_blocks": [],
    "binding_methods": [],
    "binding_getters": [],
    "module_constants": [],
}


def observer_context(plan: EmitPlan, env: jinja2.Environment, ctx: dict[str, Any]) -> dict[str, Any]:
    """The hook values for `plan` (EMPTY without an observer); ctx is the main template context."""
    obs = plan.observer
    robot, name = plan.robot, ctx["NAME"]
    if obs is None:
        return {**EMPTY, "law_guard": f"if (status == {name}_STATUS_OK) {{"}
    real = ctx.get("real_t", plan.precision.ctype)
    sub = {
        **ctx,
        "real_t": real,
        "zero": ctx.get("zero", plan.precision.literal(0.0)),
        "nx": obs.nx,
        "substeps": obs.substeps,
        "method_doc": METHOD_DOC[obs.method],
        "h": repr(obs.h),
        "substep": obs.substep.text,
    }
    render = lambda tpl: env.get_template(tpl).render(**sub)  # noqa: E731
    return {
        "ctl_members": [
            f"{real} xhat[{name}_NX];  /* observer estimate (q, qd, qdd)-hat, the law's input */",
            f"int xhat_phase;           /* {name}_XHAT_FROM_Y, _GIVEN or _RUNNING */",
        ],
        "header_blocks": [render("observer_header.h.j2")],
        "decl_blocks": [render("observer_decl.h.j2")],
        "source_blocks": [render("observer_source.c.j2")],
        # memset: all-bits-zero is 0.0 in IEEE 754, the only float format the core supports.
        "reset_lines": ["memset(c->xhat, 0, sizeof(c->xhat));", f"c->xhat_phase = {name}_XHAT_FROM_Y;"],
        # The law runs only when the observer brought a finite estimate to this sample.
        "law_guard": f"if (status == {name}_STATUS_OK && {robot}_observe(c, y, &status)) {{",
        # A law that overflows on a finite estimate was most likely given a wild one: restart it,
        # so that the next good sample gives a finite command again.
        "numeric_lines": [f"c->xhat_phase = {name}_XHAT_FROM_Y; /* the estimate may be the cause: restart it */"],
        "law_y": "c->xhat",
        "binding_blocks": [render("observer_binding.c.j2")],
        "binding_methods": [
            '{"set_xhat", (PyCFunction)(void (*)(void))ctl_set_xhat, METH_FASTCALL, '
            '"set_xhat(xhat0): start the observer from xhat0 (3n,) at the next step"},',
        ],
        "binding_getters": [
            '{"xhat", (getter)ctl_get_xhat, NULL, "observer estimate (q, qd, qdd)-hat (3n,)", NULL},',
            '{"xhat_phase", (getter)ctl_get_xhat_phase, NULL, "0 from y, 1 given, 2 running", NULL},',
        ],
        "module_constants": [f'PyModule_AddIntConstant(m, "NX", {name}_NX);'],
        # The header's memory account: the observer's state and its stack space.
        "workspace": [*ctx.get("workspace", []), (
            f"{robot}_observe (in the step): next[{obs.nx}] plus {obs.substep.locals} scalar temporaries of "
            f"{obs.substep.name}; the state {robot}_ctl_t also holds xhat[{obs.nx}] and the int xhat_phase"
        )],
    }


def observer_manifest(plan: EmitPlan) -> dict[str, Any] | None:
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
        "measured": ["q"],
    }
