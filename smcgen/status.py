"""The status bits of `<robot>_step`: the one definition.

The generated header prints them as `<ROBOT>_STATUS_<name>` macros with these comments, the
Python binding exports them as module constants (`STATUS_<name>`), and `smcgen.STATUS_*` are
the constants below.
"""

from __future__ import annotations

from dataclasses import dataclass

STATUS_OK = 0
STATUS_SATURATED = 1
STATUS_BAD_INPUT = 2
STATUS_NUMERIC = 4
STATUS_BAD_PARAM = 8
STATUS_ESTIMATE_CLAMPED = 16  # observer builds only: a warning, not in the error mask
STATUS_ERROR_MASK = STATUS_BAD_INPUT | STATUS_NUMERIC | STATUS_BAD_PARAM  # the command was not computed


@dataclass(frozen=True)
class StatusBit:
    """One status value: `name` (the macro is <ROBOT>_STATUS_<name>), its value, its comment lines."""

    name: str
    value: int
    doc: tuple[str, ...] = ()
    observer_only: bool = False  # in the header (and binding) of observer builds only


BITS: tuple[StatusBit, ...] = (
    StatusBit("OK", STATUS_OK),
    StatusBit("SATURATED", STATUS_SATURATED, ("warning: a command was clipped to [u_min, u_max]",)),
    StatusBit("BAD_INPUT", STATUS_BAD_INPUT, (
        "y or ref not finite: the law is not run, the last",
        "command is held (clipped to the current limits)",
    )),
    StatusBit("NUMERIC", STATUS_NUMERIC, (
        "the law gave a non-finite value (overflow, e.g. from huge",
        "finite inputs or gains), or a pivot of M-hat it divides by",
        "fell below its floor: the last command is held (clipped",
        "to the current limits)",
    )),
    StatusBit("BAD_PARAM", STATUS_BAD_PARAM, (
        "a parameter is not finite, or the limits are invalid",
        "(u_min > u_max, NaN, u_min = +inf or u_max = -inf; infinite",
        "limits are otherwise allowed): the law is not run and the",
        "last command is held (clipped to the limits of each joint",
        "whose own limits are valid)",
    )),
    StatusBit("ESTIMATE_CLAMPED", STATUS_ESTIMATE_CLAMPED, (
        "warning (observer builds): the estimate left its bounds",
        "(joint range plus 10 % of it, twice the velocity and",
        "acceleration limits; the estimator's disturbance d-hat:",
        "twice the largest one the declared limits allow) and was",
        "brought back to them",
    ), observer_only=True),
    StatusBit("ERROR_MASK", STATUS_ERROR_MASK, ("bits that mean the command was not computed",)),
)
