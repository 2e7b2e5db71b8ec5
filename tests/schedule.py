"""The order the suite runs in: the costliest test modules first (tests/conftest.py applies it).

pytest-xdist's worksteal (pyproject.toml) hands each worker one half of the collected items, in
order, and an idle worker then steals the end of the other's queue. In collection (alphabetical)
order the WP proof (then 140 s, tests/test_verify_wp.py) came among the last items and was the
last test of the run, its worker alone for over two minutes. Run longest first, the end of every
queue is short tests and the two workers finish close together (the greedy longest-first rule).

Modules stay whole and in their own order, so a module-scoped fixture is still made once per
worker. Their cost is the sum of their tests' seconds in a full run (`pytest --durations=0`, 2
workers, AMD EPYC VM, 2026-12-25, modules of 10 s or more), rounded: a hint for the order, never a
limit; a module not listed runs after these, in collection order. tests/test_schedule.py checks
that every name is a test module.
"""

from __future__ import annotations

from collections.abc import Sequence

import pytest

MODULE_SECONDS: dict[str, float] = {
    "test_c_safety.py": 219,
    "test_c_compilers.py": 124,
    "test_verify_wp.py": 103,
    "test_cli.py": 96,
    "test_example_robot_data.py": 87,
    "test_verify_eva.py": 72,
    "test_hyq.py": 58,
    "test_switching_closed_loop.py": 51,
    "test_c_misra.py": 48,
    "test_observer_closed_loop.py": 46,
    "test_verify_fuzz.py": 41,
    "test_rig_identify.py": 33,
    "test_panda_workflow.py": 28,
    "test_fmu.py": 28,
    "test_switching.py": 26,
    "test_build.py": 26,
    "test_analysis_simulate.py": 24,
    "test_c_embed.py": 22,
    "test_tune_cases.py": 22,
    "test_hydraulic.py": 21,
    "test_analysis_robustness.py": 20,
    "test_identify_cases.py": 19,
    "test_identify_bias.py": 16,
    "test_closed_loop.py": 15,
    "test_identify_honest.py": 14,
    "test_identify_truth.py": 14,
    "test_law.py": 13,
    "test_rig.py": 13,
    "test_rig_target.py": 13,
    "test_rig_replay.py": 12,
    "test_analysis_check.py": 12,
    "test_mixed.py": 12,
    "test_analysis_equations.py": 11,
    "test_c_static.py": 11,
}


def module_of(item: pytest.Item) -> str:
    """The file name of an item's module: 'tests/test_hyq.py::test_x[a]' -> 'test_hyq.py'."""
    return item.nodeid.split("::", 1)[0].rsplit("/", 1)[-1]


def costliest_first(items: Sequence[pytest.Item]) -> list[pytest.Item]:
    """items (in collection order) with the listed modules first, costliest first; the sort is
    stable, so each module's items keep their order and the others their collection order."""
    return sorted(items, key=lambda item: -MODULE_SECONDS.get(module_of(item), 0.0))
