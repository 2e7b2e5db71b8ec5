"""How validation failures are worded: the keyed error and the formatting of values in messages.

Shared by the description's checks, the loader and the actuator kinds (smcgen.actuators), so
that every message writes numbers and values the same way.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any


class KeyedValueError(ValueError):
    """A validation failure that names its own key path, relative to the validated model."""

    def __init__(self, key: str, reason: str) -> None:
        super().__init__(reason)
        self.key, self.reason = key, reason


def fmt_number(x: float) -> str:
    """Short, exact-enough rendering for messages (6 significant digits)."""
    return f"{x:.6g}"


def fmt_numbers(xs: Sequence[float]) -> str:
    """A vector for a message: [a, b, c] with fmt_number entries."""
    return "[" + ", ".join(fmt_number(float(x)) for x in xs) + "]"


def plural(n: int, one: str, many: str) -> str:
    """"1 joint", "2 joints"."""
    return f"{n} {one if n == 1 else many}"


def show_value(value: Any, limit: int = 60) -> str:
    """A value as the user wrote it (YAML spelling for true/null), shortened for a message."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif value is None:
        text = "null"
    elif isinstance(value, float):
        text = fmt_number(value)
    elif isinstance(value, (list, tuple)):
        text = "[" + ", ".join(show_value(v, limit) for v in value) + "]"
    elif isinstance(value, dict):
        text = "a mapping with keys " + ", ".join(str(k) for k in value)
    else:
        text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
