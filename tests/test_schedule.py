"""The suite's order (tests/schedule.py): the recorded costs name real modules, and the order puts
the costliest modules first without splitting or reordering any module."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from schedule import MODULE_SECONDS, costliest_first, module_of

TESTS = Path(__file__).resolve().parent


def test_every_recorded_module_exists():
    missing = sorted(name for name in MODULE_SECONDS if not (TESTS / name).is_file())
    assert not missing, f"tests/schedule.py lists modules that are not in tests/: {missing}"


@dataclass(frozen=True)
class _Item:
    nodeid: str


def test_costliest_modules_first_each_module_whole_and_in_order():
    cheap, dear = min(MODULE_SECONDS, key=MODULE_SECONDS.get), max(MODULE_SECONDS, key=MODULE_SECONDS.get)
    ids = ["tests/test_a_unlisted.py::t1", f"tests/{cheap}::c1", f"tests/{cheap}::c2[x]",
           "tests/test_z_unlisted.py::t2", f"tests/{dear}::d1", f"tests/{dear}::d2", "tests/test_a_unlisted.py::t3"]
    order = [item.nodeid for item in costliest_first([_Item(i) for i in ids])]
    assert order == [f"tests/{dear}::d1", f"tests/{dear}::d2", f"tests/{cheap}::c1", f"tests/{cheap}::c2[x]",
                     "tests/test_a_unlisted.py::t1", "tests/test_z_unlisted.py::t2", "tests/test_a_unlisted.py::t3"]
    assert module_of(_Item("tests/test_hyq.py::test_x[a/b::c]")) == "test_hyq.py"
