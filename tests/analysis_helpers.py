"""Helpers for the analysis tests: robot-file variants and the CLI in a subprocess."""

from __future__ import annotations

import copy
import subprocess
import sys
from pathlib import Path
from typing import Any

import yaml

from robots import ROOT


def merge(base: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    """base updated in place by changes (nested mappings merge; None deletes a key)."""
    for key, value in changes.items():
        if value is None:
            base.pop(key, None)
        elif isinstance(value, dict) and isinstance(base.get(key), dict):
            merge(base[key], value)
        else:
            base[key] = copy.deepcopy(value)
    return base


def variant(source: Path, folder: Path, name: str, changes: dict[str, Any]) -> Path:
    """A copy of robot file `source` with `changes` merged in, written to folder/name.yaml."""
    data = merge(yaml.safe_load(source.read_text(encoding="utf-8")), changes)
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def smcgen_cli(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    env_path = str(ROOT)
    import os

    env = {**os.environ, "PYTHONPATH": env_path + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return subprocess.run([sys.executable, "-m", "smcgen.cli", *args], capture_output=True, text=True,
                          timeout=timeout, env=env, cwd=str(ROOT))
