"""Shared fixtures: the example robots loaded and built once per run, plus build variants.

Builds go into pytest's temporary folders, never into the work tree. Variants of an example
(the reduced nominal options are build-time choices) are written as modified YAML next to their
build. Robot files and builds are made at most once per run, on first use, and shared by every
pytest-xdist worker (tests/once.py); models (CasADi objects) are loaded once per worker.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import pytest
import yaml

from once import made_once
from robots import PNEUMATIC_LEG, SHIPPED, TORQUE_LEG
from schedule import costliest_first

# name -> (shipped example, changes to its controller section). Nested dicts merge.
VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "pneumatic_leg-H_zero": ("pneumatic_leg", {"nominal": {"H": "zero"}}),
    "pneumatic_leg-C_zero": ("pneumatic_leg", {"nominal": {"C": "zero"}}),
    "pneumatic_leg-M_constant_diagonal": ("pneumatic_leg", {"nominal": {"M": "constant_diagonal"}}),
    "pneumatic_leg-M_constant_diagonal_at": (
        "pneumatic_leg", {"nominal": {"M": "constant_diagonal", "M_at": [0.3, -0.7]}}
    ),
    "pneumatic_leg-chapter_A3": ("pneumatic_leg", {"nominal": {"C": "zero", "M": "constant_diagonal"}}),
    "pneumatic_leg-sign": ("pneumatic_leg", {"switching": "sign"}),
    "torque_leg-C_zero": ("torque_leg", {"nominal": {"C": "zero"}}),
    "torque_leg-M_constant_diagonal": ("torque_leg", {"nominal": {"M": "constant_diagonal", "M_at": [0.2, 0.4]}}),
    "torque_leg-sign": ("torque_leg", {"switching": "sign"}),
}
# Build-time variants of the position-only examples (observer options), apart from VARIANTS because
# their step takes y = q only (the full-state law tests iterate over VARIANTS).
OBSERVER_VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "pneumatic_leg_observer-rk4": ("pneumatic_leg_observer", {"observer": {"method": "rk4", "substeps": 2}}),
    "pneumatic_leg_observer-euler1": ("pneumatic_leg_observer", {"observer": {"substeps": 1}}),
    # f4-hat at every sub-step (observer.f4: substep), as (0.4.2) is written; the default holds it a sample.
    "pneumatic_leg_observer-substep": ("pneumatic_leg_observer", {"observer": {"f4": "substep"}}),
    "pneumatic_leg_observer-formula-substep": (
        "pneumatic_leg_observer",
        {"observer": {"lambda3": {"Q": [40, 60]}, "beta02": 0.3, "switching": "sign", "f4": "substep"}},
    ),
    "pneumatic_leg_observer-formula": (
        "pneumatic_leg_observer", {"observer": {"lambda3": {"Q": [40, 60]}, "beta02": 0.3, "switching": "sign"}}
    ),
    "pneumatic_leg_observer-reduced": (
        "pneumatic_leg_observer",
        {"nominal": {"C": "zero", "M": "constant_diagonal", "M_at": [0.1, -0.2]}, "observer": {"nominal": {"H": "zero"}}},
    ),
    "pneumatic_leg_observer-own_nominal": (
        "pneumatic_leg_observer", {"nominal": {"H": "zero"}, "observer": {"nominal": {"H": "full", "C": "zero"}}}
    ),
}
# The laws of equations.md §6 (docs/switching.md) with every nominal option, relative degree 2, the
# observer and the implicit super-twisting; None removes a key (phi, K of a sat-law base).
_TORQUE_IMPLICIT = {"switching": "implicit", "phi": None}
_TORQUE_ST = {"switching": "super_twisting", "phi": None, "K": None, "k1": [4, 4], "k2": [20, 20]}
SWITCHING_VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "pneumatic_leg_implicit-H_zero": ("pneumatic_leg_implicit", {"nominal": {"H": "zero"}}),
    "pneumatic_leg_implicit-C_zero": ("pneumatic_leg_implicit", {"nominal": {"C": "zero"}}),
    "pneumatic_leg_implicit-M_constant_diagonal": (
        "pneumatic_leg_implicit", {"nominal": {"M": "constant_diagonal", "M_at": [0.3, -0.7]}}
    ),
    "pneumatic_leg_implicit-median": ("pneumatic_leg_implicit", {"nominal": {"M": "median", "C": "median"}}),
    "pneumatic_leg_super_twisting-implicit": ("pneumatic_leg_super_twisting", {"discretisation": "implicit"}),
    "pneumatic_leg_super_twisting-L": ("pneumatic_leg_super_twisting", {"k1": None, "k2": None, "L": 200}),
    "pneumatic_leg_super_twisting-M_constant_diagonal": (
        "pneumatic_leg_super_twisting", {"nominal": {"M": "constant_diagonal", "C": "zero", "H": "zero"}}
    ),
    "torque_leg-implicit": ("torque_leg", _TORQUE_IMPLICIT),
    "torque_leg-super_twisting": ("torque_leg", _TORQUE_ST),
    "pneumatic_leg_observer-implicit": ("pneumatic_leg_observer", {"switching": "implicit", "phi": None}),
    "pneumatic_leg_observer-super_twisting": (
        "pneumatic_leg_observer", {"switching": "super_twisting", "phi": None, "K": None, "k1": 20, "k2": 400}
    ),
}
ALL_VARIANTS = {**VARIANTS, **OBSERVER_VARIANTS, **SWITCHING_VARIANTS}


def _merge(base: dict[str, Any], changes: dict[str, Any]) -> None:
    for key, value in changes.items():
        if value is None:
            base.pop(key, None)
        elif isinstance(value, dict) and isinstance(base.get(key), dict):
            _merge(base[key], value)
        else:
            base[key] = copy.deepcopy(value)


class Builds:
    """Robot files and compiled controllers by name, each made once per run; models once per worker."""

    def __init__(self, factory: pytest.TempPathFactory) -> None:
        self._factory = factory
        self._paths: dict[str, Path] = {}
        self._models: dict[str, Any] = {}
        self._controllers: dict[str, Any] = {}

    def path(self, name: str) -> Path:
        if name not in self._paths:
            if name in SHIPPED:
                path = SHIPPED[name]
                if not path.exists():
                    pytest.skip(f"{path.relative_to(path.parents[1])} is not in the work tree yet")
            elif name in ALL_VARIANTS:
                base, changes = ALL_VARIANTS[name]
                data = yaml.safe_load(self.path(base).read_text(encoding="utf-8"))
                _merge(data["controller"], changes)
                text = yaml.safe_dump(data, sort_keys=False)

                def write(folder: Path) -> None:
                    (folder / f"{name}.yaml").write_text(text, encoding="utf-8")

                path = made_once(self._factory, name, write) / f"{name}.yaml"
            else:
                raise KeyError(f"no robot named {name!r}")
            self._paths[name] = path
        return self._paths[name]

    def model(self, name: str) -> Any:
        import smcgen

        if name not in self._models:
            self._models[name] = smcgen.load(self.path(name))
        return self._models[name]

    def controller(self, name: str) -> Any:
        import smcgen

        if name not in self._controllers:
            path = self.path(name)
            folder = made_once(self._factory, f"build-{name}", lambda d: smcgen.build(path, out=d / name))
            self._controllers[name] = smcgen.load_controller(folder / name)
        return self._controllers[name]


@pytest.fixture(scope="session")
def builds(tmp_path_factory: pytest.TempPathFactory) -> Builds:
    return Builds(tmp_path_factory)


@pytest.fixture(scope="session")
def leg_model(builds: Builds) -> Any:
    """smcgen.load('examples/pneumatic_leg.yaml')."""
    return builds.model("pneumatic_leg")


@pytest.fixture(scope="session")
def leg_ctl(builds: Builds) -> Any:
    """The compiled controller of examples/pneumatic_leg.yaml (built once per run)."""
    return builds.controller("pneumatic_leg")


@pytest.fixture(scope="session")
def torque_leg_model(builds: Builds) -> Any:
    return builds.model("torque_leg")


@pytest.fixture(scope="session")
def torque_leg_ctl(builds: Builds) -> Any:
    return builds.controller("torque_leg")


# ----------------------------------------------------------------- the order of the run


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The costliest modules first (tests/schedule.py: why, and the recorded costs)."""
    items[:] = costliest_first(items)


# ----------------------------------------------------------------- measured figures in the summary


def pytest_terminal_summary(terminalreporter: Any) -> None:
    """Print every ('figures', text) a test recorded with record_property, passed or failed."""
    lines = []
    for key in ("passed", "failed"):
        for rep in terminalreporter.stats.get(key, []):
            for name, value in getattr(rep, "user_properties", []):
                if name == "figures" and rep.when == "call":
                    lines.append(f"{rep.nodeid} [{key}]\n    " + str(value).replace("\n", "\n    "))
    if lines:
        terminalreporter.write_sep("-", "measured figures")
        for line in lines:
            terminalreporter.write_line(line)


__all__ = ["OBSERVER_VARIANTS", "PNEUMATIC_LEG", "TORQUE_LEG", "VARIANTS", "Builds"]
