"""The robot-file JSON Schema, generated from the pydantic models (the single definition).

``python -m smcgen.description.jsonschema [OUT]`` writes it, by default to the repository's
``docs/robot.schema.json``. The output is deterministic (sorted keys, indent 2, trailing
newline) so that the checked-in file can be compared byte for byte. The schema states the
structure, types and bounds; the whole-robot rules (per-joint list lengths, the surface gains of the joints' orders,
positive definite inertia, ...) are only enforced by :func:`smcgen.description.load_description`.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any, Union

from pydantic import TypeAdapter

from .schema import Robot, UrdfRobot

DIALECT = "https://json-schema.org/draft/2020-12/schema"
DEFAULT_OUT = Path(__file__).resolve().parents[2] / "docs" / "robot.schema.json"


def json_schema() -> dict[str, Any]:
    """The JSON Schema of a robot file (keys as written in YAML, e.g. ``lambda``).

    A robot file is either native (Robot: the joints written out) or refers to a URDF
    (UrdfRobot: a `urdf` key, and per-joint additions by name).
    """
    schema = TypeAdapter(Union[Robot, UrdfRobot]).json_schema(by_alias=True)
    return {"$schema": DIALECT, "title": "smcgen robot file", **schema}


def render() -> str:
    """The schema as the exact text of docs/robot.schema.json."""
    return json.dumps(json_schema(), indent=2, sort_keys=True, ensure_ascii=False) + "\n"


def write(path: Path = DEFAULT_OUT) -> Path:
    """Write the schema file (creating its folder) and return its path."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(render(), encoding="utf-8")
    return path


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m smcgen.description.jsonschema [OUT]``."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) > 1:
        sys.stderr.write("usage: python -m smcgen.description.jsonschema [OUT]\n")
        return 2
    write(Path(args[0]) if args else DEFAULT_OUT)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
