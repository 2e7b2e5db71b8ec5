"""What a non-editable install ships: every package of smcgen/ and every template."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from robots import ROOT

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    tomllib = pytest.importorskip("tomli")


def test_every_package_is_listed_in_pyproject():
    # The list is explicit (templates/ is mapped in as smcgen.templates), so a new subpackage
    # must be added by hand; `pip install .` would leave it out otherwise.
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "smcgen").rglob("__init__.py")}
    assert found - listed == set(), f"packages missing from pyproject.toml: {sorted(found - listed)}"
    assert listed - found == {"smcgen.templates"}  # the top-level templates/ folder


def test_templates_are_package_data():
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    patterns = data["smcgen.templates"]
    folder = ROOT / "templates"
    for template in folder.rglob("*"):
        rel = template.relative_to(folder)
        if template.is_dir() or rel.name == "__init__.py" or any(part.startswith((".", "__")) for part in rel.parts):
            continue  # the package itself, not a template
        # setuptools matches a pattern against the whole relative path (fmi/*.h: the FMI headers)
        assert any(len(rel.parts) == len(Path(p).parts) and rel.match(p) for p in patterns), f"{rel} is not shipped"
