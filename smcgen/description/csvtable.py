"""CSV tables with a header row: what the reference reader (smcgen.sim.references) and the log
reader (log.py) share. Errors are the caller's type, built as error(file, where, reason), where
names the row (1 = the header) and the column.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

Error = Callable[[str, str, str], Exception]


def read_rows(path: str | Path, error: Error, what: str, header_hint: str) -> tuple[list[str], list[list[str]]]:
    """(header with stripped names, data rows) of a CSV file; what: 'the log', header_hint: its columns."""
    file = str(path)
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError) as err:
        raise error(file, "", f"cannot read {what} ({getattr(err, 'strerror', None) or err})") from None
    if not rows:
        raise error(file, "", f"the file is empty; it needs a header row ({header_hint}) and data rows")
    return [h.strip() for h in rows[0]], rows[1:]


def numbers(file: str, header: Sequence[str], data: Sequence[Sequence[str]], names: Sequence[str], error: Error) -> np.ndarray:
    """(rows, len(names)) of the named columns; every value must be a finite number."""
    index = [header.index(n) for n in names]
    table = np.empty((len(data), len(names)))
    for r, row in enumerate(data, start=2):
        for c, k in enumerate(index):
            text = row[k].strip() if k < len(row) else ""
            try:
                value = float(text)
            except ValueError:
                value = math.nan
            if not math.isfinite(value):
                raise error(file, f"row {r}, column {names[c]}", f"not a finite number ({text!r})")
            table[r - 2, c] = value
    return table


def check_increasing(file: str, t: np.ndarray, error: Error) -> None:
    """t must increase strictly from row to row (its column is named t)."""
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        r = int(bad[0]) + 3
        raise error(file, f"row {r}, column t", f"t = {t[r - 2]:g} does not increase (previous row {t[r - 3]:g})")
