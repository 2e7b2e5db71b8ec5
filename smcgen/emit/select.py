"""C99's fmin and fmax as compare-selects: the form the generated C uses for CasADi's fmin/fmax.

Without -ffinite-math-only, gcc -O2 does not inline fmin/fmax (their NaN rule, C99 F.9.9, is not
that of x86's minsd/maxsd), so each is a library call; the lever guards' four fmax made the
hydraulic arm's step 11 % slower. The same function written as two selects compiles to maxsd
(minsd) and a conditional move, to a single maxsd where the second argument is a constant, or
(gcc, where it merges code) to a compare and a jump: never a call (gcc and clang -O2, double and
float; docs/generated-c.md "fmin and fmax"). A file whose functions use one prints it once
(templates/select.j2), named after the file's owner (the plant's after the robot: it is not in the
library).
"""

from __future__ import annotations

from dataclasses import dataclass

from .. import naming

# The comparison under which a is the result (before the NaN rule): a < b for fmin, a > b for fmax.
COMPARE = {"fmin": "<", "fmax": ">"}


@dataclass(frozen=True, order=True)
class Select:
    """One compare-select function of a file: `real name(real a, real b)`, C99's `op(a, b)`."""

    name: str  # the C function, e.g. leg_fmax (naming.select)
    op: str  # "fmin" or "fmax"

    @property
    def compare(self) -> str:
        """The C operator under which a is the result: '<' (fmin) or '>' (fmax)."""
        return COMPARE[self.op]

    @property
    def extremum(self) -> str:
        """'min' or 'max' (as in x86's minsd and maxsd)."""
        return self.op[1:]


def helper(owner: str, op: str) -> Select:
    """The select of `op` ("fmin" or "fmax") in the file of `owner` (a robot, or a model function)."""
    return Select(naming.select(owner, op), op)
