"""Run-time parameter vectors as data: named fields of one flat vector.

A layout is read by whoever needs the vector: the law and the plant (CasADi symbols), the
emitter (the C struct and offsets), the binding (named views), the simulators (values per
run), so none of them can drift from the others. The controller's layout is in
smcgen.control.params, the plant's in smcgen.model.plant.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ParamField:
    """One field: `size` entries of the vector, their unit, what they are, the robot file's values.

    joints: the joint each block of entries belongs to, when the field is per joint (mass: every
    joint, one entry each; com: every joint, 3 entries each; a kind's parameter: the joints of that
    kind); () when it is not (gravity). Per-joint factors act through it.
    """

    name: str
    size: int
    unit: str
    doc: str
    default: tuple[float, ...]
    joints: tuple[int, ...] = ()


@dataclass(frozen=True)
class ParamLayout:
    fields: tuple[ParamField, ...]

    @property
    def size(self) -> int:
        return sum(f.size for f in self.fields)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fields)

    def offsets(self) -> dict[str, tuple[int, int]]:
        out, at = {}, 0
        for f in self.fields:
            out[f.name] = (at, f.size)
            at += f.size
        return out

    def default_vector(self) -> np.ndarray:
        return np.concatenate([np.asarray(f.default, dtype=float) for f in self.fields])

    def vector(self, values: dict[str, np.ndarray]) -> np.ndarray:
        """A full parameter vector from a dict of fields (missing ones at their default)."""
        out = self.default_vector()
        for name, (a, s) in self.offsets().items():
            if name in values:
                out[a : a + s] = np.broadcast_to(np.asarray(values[name], dtype=float), (s,))
        return out

    def per_joint_factors(self, factors: Mapping[str, np.ndarray], n: int) -> np.ndarray:
        """The multiplier (size,) of per-joint factors name -> (n,) on the per-joint fields; 1 elsewhere.

        A factor applies to every entry of its joint's block; joints without the field ignore it.
        """
        out = np.ones(self.size)
        for name, (a, s) in self.offsets().items():
            if name not in factors:
                continue
            f = self.field(name)
            if not f.joints:
                raise ValueError(f"field {name!r} is not per joint")
            factor = np.broadcast_to(np.asarray(factors[name], dtype=float), (n,))
            out[a : a + s] = np.repeat(factor[list(f.joints)], s // len(f.joints))
        return out

    def field(self, name: str) -> ParamField:
        return next(f for f in self.fields if f.name == name)
