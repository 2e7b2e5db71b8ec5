"""`--rig key=value,...`: the rig section's keys on the command line (docs/rig.md).

Keys are the section's, dotted below their block: ``valve.frequency=100,valve.damping=0.7,
delay=0.001,encoder.counts=16384,friction.coulomb=0.019/0.0064``; per-joint values separated by
'/', ``none`` for a joint without the effect (``valve.time_constant=0.003/none``: no valve on the
second joint). The option replaces the file's rig section; ``--rig none`` runs the ideal plant.
"""

from __future__ import annotations

from typing import Any

from pydantic import ValidationError

from ..description.messages import KeyedValueError
from ..description.rig import Rig, check_rig
from ..errors import AnalysisError, DescriptionError

INTEGER_KEYS = ("seed",)


NONE_WORDS = ("none", "null")


def _value(key: str, text: str) -> Any:
    parts = text.split("/")
    try:
        vals = [None if v.strip().lower() in NONE_WORDS and len(parts) > 1 else
                int(v) if key in INTEGER_KEYS else float(v) for v in parts]
    except ValueError:
        raise AnalysisError(f"--rig {key}: {text!r} is not a number (or numbers separated by '/', 'none' for a "
                            "joint without)") from None
    return vals[0] if len(vals) == 1 else vals


def parse_rig(spec: str, description: Any) -> Rig | None:
    """The rig section an option gives (None for 'none'), checked as the file's would be."""
    if spec.strip().lower() == "none":
        return None
    data: dict[str, Any] = {}
    for item in filter(None, (s.strip() for s in spec.split(","))):
        key, eq, text = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise AnalysisError(f"--rig: {item!r} is not KEY=VALUE (e.g. valve.time_constant=0.003)")
        block, dot, leaf = key.partition(".")
        if dot:
            data.setdefault(block, {})
            if not isinstance(data[block], dict):
                raise AnalysisError(f"--rig {key}: {block} is a value, not a block of keys")
            data[block][leaf] = _value(key, text.strip())
        else:
            data[key] = _value(key, text.strip())
    from ..description.load import describe_validation_error, _ROOT

    try:
        _ROOT.append(Rig)  # messages name the keys below the section
        try:
            rig = Rig.model_validate(data)
        finally:
            _ROOT.pop()
        check_rig(description, rig)
    except ValidationError as err:
        _ROOT.append(Rig)
        try:
            raise AnalysisError(_option_message(describe_validation_error("--rig", data, err))) from None
        finally:
            _ROOT.pop()
    except KeyedValueError as err:
        raise AnalysisError(f"--rig {err.key.removeprefix('rig.')}: {err.reason}") from None
    return rig


def _option_message(err: DescriptionError) -> str:
    return f"--rig {err.key}: {err.reason}" if err.key else f"--rig: {err.reason}"
