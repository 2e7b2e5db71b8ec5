"""The order the suite runs in: the costliest test modules first (tests/conftest.py applies it).

pytest-xdist's loadfile (pyproject.toml) hands each worker a whole module, in this order, and the
next one when it is free. In collection (alphabetical) order the WP proof (then 140 s,
tests/test_verify_wp.py) came among the last and its worker ran alone at the end. Costliest
first, the end of the run is short modules and the two workers finish close together (the greedy
longest-first rule).

Modules stay whole and in their own order, so a module-scoped fixture is still made once per
worker. Their cost is the CPU seconds of their longest tests in the last full run (`pytest
--durations=40`, 2 workers, AMD EPYC VM, 2026-12-25), sums rounded: a hint for the order, never a
limit; a module not listed runs after these, in collection order. tests/test_schedule.py checks
that every name is a test module.
"""

from __future__ import annotations

from collections.abc import Sequence

import pytest

MODULE_SECONDS: dict[str, float] = {
    "test_verify_wp.py": 244,  # the leg's proof 140 s, the mutant, the float leg ~30 s
    "test_verify_eva.py": 75,  # (a) of the big builds: hydraulic_arm_observer 22 s, hyq_stand 14 s, panda 11 s
    "test_hyq.py": 51,  # three closed loops / campaigns of 12-18 s
    "test_c_safety.py": 45,  # valgrind fuzz of HyQ and Panda, 8-9 s each
    "test_switching_closed_loop.py": 34,
    "test_c_misra.py": 33,  # one cppcheck run per precision, 15-18 s
    "test_c_compilers.py": 30,  # HyQ and Panda float builds 10-11 s
    "test_panda_workflow.py": 24,
    "test_tune_cases.py": 20,
    "test_rig_identify.py": 19,  # its module fixture (an identification)
    "test_build.py": 18,
    "test_identify_bias.py": 16,  # its module fixture
    "test_identify_cases.py": 16,
    "test_switching.py": 13,
    "test_identify_truth.py": 8,
    "test_rig_replay.py": 7,
    "test_example_robot_data.py": 7,
    "test_analysis_check.py": 7,
}


def module_of(item: pytest.Item) -> str:
    """The file name of an item's module: 'tests/test_hyq.py::test_x[a]' -> 'test_hyq.py'."""
    return item.nodeid.split("::", 1)[0].rsplit("/", 1)[-1]


def costliest_first(items: Sequence[pytest.Item]) -> list[pytest.Item]:
    """items (in collection order) with the listed modules first, costliest first; the sort is
    stable, so each module's items keep their order and the others their collection order."""
    return sorted(items, key=lambda item: -MODULE_SECONDS.get(module_of(item), 0.0))
