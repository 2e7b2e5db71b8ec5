"""Read a robot file into validated, frozen data. The only stage that reads files."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from ..errors import DescriptionError
from .schema import Robot


def _key_path(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in ("pneumatic", "torque", "function-after", "function-before"):
            continue  # discriminator / validator tags pydantic puts into locations
        else:
            out += ("." if out else "") + str(part).rstrip("_")
    return out


def _first_error(file: str, err: ValidationError) -> DescriptionError:
    e = err.errors()[0]
    msg = e["msg"].removeprefix("Value error, ")
    if e["type"] == "extra_forbidden":
        msg = "unknown key"
    elif e["type"] == "missing":
        msg = "required key is missing"
    return DescriptionError(file, _key_path(tuple(e["loc"])), msg)


def parse(data: Any, file: str = "<robot>") -> Robot:
    """Validate already-parsed YAML data (a dict) into a :class:`Robot`."""
    if not isinstance(data, dict):
        raise DescriptionError(file, "", "the file must hold a mapping of keys (version, name, joints, ...)")
    try:
        return Robot.model_validate(data)
    except ValidationError as err:
        raise _first_error(file, err) from None


def load_description(path: str | Path) -> Robot:
    """Read and validate a robot YAML file.

    Raises DescriptionError naming the file, the key path and the reason.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise DescriptionError(str(path), "", f"cannot read file ({err.strerror})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark else ""
        raise DescriptionError(str(path), where, f"not valid YAML ({getattr(err, 'problem', err)})") from None
    return parse(data, str(path))
