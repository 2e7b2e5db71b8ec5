"""Read a measurement log (CSV) for identification: the trajectory layout `smcgen simulate` writes.

A header row names the columns: ``t`` [s], then per joint ``q[j]`` and ``u[j]`` (required) and,
when present, ``qd[j]``, ``qdd[j]``, ``tau[j]`` and the actuator states of the kinds (``P[j]``,
the hydraulic load pressure). Other columns (``q_d[j]``, ``status``, ...) are ignored. Checks,
each one line naming the file and the row or column:

- every required column is there; a signal column names a joint of the robot file;
- t increases strictly, with a constant sample time: every step within :data:`T_TOLERANCE`
  (relative) of the median step;
- every value of a used column is a finite number;
- the log is at least :data:`MIN_SAMPLES` rows long (its duration against the excitation's
  period is checked by the identification, which knows the frequency).

This is the description stage: the only stage that reads files.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import LogError
from .csvtable import check_increasing, numbers, read_rows

REQUIRED = ("q", "u")  # per joint
OPTIONAL = ("qd", "qdd", "tau")  # per joint, used when present
T_TOLERANCE = 0.01  # a step may differ from the median step by 1 % of it
MIN_SAMPLES = 50  # the zero-phase filter needs a few times its order of samples
_SIGNAL = re.compile(r"^([A-Za-z_]\w*)\[(.*)\]$")


@dataclass(frozen=True)
class Log:
    """One log: t (N,) and its signal columns by name ``sig[joint]`` (N,) each."""

    path: str
    t: np.ndarray
    columns: dict[str, np.ndarray]

    @property
    def sample_time(self) -> float:
        return float(np.median(np.diff(self.t)))

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    def has(self, signal: str, joints: Sequence[str]) -> bool:
        """Whether every joint of `joints` has the column signal[joint]."""
        return all(f"{signal}[{j}]" in self.columns for j in joints)

    def get(self, signal: str, joints: Sequence[str]) -> np.ndarray:
        """(N, len(joints)) of signal[joint]."""
        return np.column_stack([self.columns[f"{signal}[{j}]"] for j in joints])


def read_log(path: str | Path, joint_names: Sequence[str], state_signals: Sequence[str] = ("P",)) -> Log:
    """A log for a robot with joints `joint_names`; state_signals: the kinds' actuator-state columns."""
    file = str(path)
    header, data = read_rows(path, LogError, "the log", "t, q[joint], u[joint], ...")
    known = set(REQUIRED) | set(OPTIONAL) | set(state_signals)
    names = set(joint_names)
    for h in header:
        m = _SIGNAL.match(h)
        if m and m.group(1) in known and m.group(2) not in names:
            raise LogError(file, f"row 1, column {h!r}",
                           f"joint {m.group(2)!r} is not in the robot file (its joints: {', '.join(joint_names)})")
    wanted = ["t"] + [f"{s}[{j}]" for s in REQUIRED for j in joint_names]
    missing = [c for c in wanted if c not in header]
    if missing:
        raise LogError(file, "row 1", f"no column {missing[0]!r} (a log needs t, q[joint] and u[joint] for every joint)")
    used = wanted + [h for h in header if h not in wanted and (m := _SIGNAL.match(h)) and m.group(1) in known]
    if len(data) < MIN_SAMPLES:
        raise LogError(file, "", f"{len(data)} data rows: too short, identification needs at least {MIN_SAMPLES}")
    table = numbers(file, header, data, used, LogError)
    t = table[:, 0]
    check_increasing(file, t, LogError)
    dt = np.diff(t)
    step = float(np.median(dt))
    off = np.flatnonzero(np.abs(dt - step) > T_TOLERANCE * step)
    if off.size:
        r = int(off[0]) + 3
        raise LogError(file, f"row {r}, column t",
                       f"irregular sampling: step {dt[r - 3]:.6g} s against the log's {step:.6g} s "
                       f"(tolerance {T_TOLERANCE:.0%}); resample the log to a constant rate")
    return Log(file, t, {name: table[:, c] for c, name in enumerate(used) if name != "t"})
