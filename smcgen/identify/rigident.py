"""smcgen identify --rig valve,delay: the rig's valve and delay (and J, B, E with them) from the logs.

The logs' pneumatic joints give the command u, the position q and the actuator torque τ (a
``tau[j]`` column, or the chamber pressures ``P_p[j]``, ``P_n[j]`` with the actuator's
``displacement``); rigfit.py fits the valve and delay by output error on τ. q̇ is q low-passed
by the identification's zero-phase filter at :data:`QD_CUTOFF` (or --cutoff when higher) and
differentiated (a logged qd low-passed): the rigid-body fit's 8 Hz would strip the fast part of
E q̇ that a valve-lagged loop has (on the test rig's knee it biased J by 1 % and the delay by
8 %); u and τ are used raw (output error needs no derivative of them).

When the actuators are identified too (the group asked for), each joint's J, B, E (those not
--known) are fitted with the valve and delay, from the equation-error values: those take
the command for the valve's output and are biased by the lag. The results join the
identification's estimates (rows ``rig.valve.time_constant``, ``rig.delay``, ...; the joints'
J, B, E replaced), so the table, the JSON, the not-written rule and the uncertainty of the
written file treat them as every other estimate; :func:`rig_changes` gives the rig section's
keys for the written file (the scalar form: one valve and one delay for the whole rig).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from .. import actuators
from ..description.log import read_log
from ..description.roundtrip import REMOVE
from ..errors import IdentificationError, LogError
from .filter import derivative, lowpass
from .fit import K_SIGMA, Estimate
from .output import FLOOR, CEILING
from .rigfit import RigFit, Series, fit_rig

ITEMS = ("valve", "delay")
QD_CUTOFF = 50.0  # Hz: q̇ for the rig fit (module docstring)
VALVE_KEYS = {1: ("time_constant",), 2: ("frequency", "damping")}


@dataclass(frozen=True)
class RigIdentified:
    """What --rig found: the fit, the joints it used, what was fitted, the valve's order."""

    fit: RigFit
    joints: tuple[str, ...]
    items: frozenset[str]
    actuator: str  # which of J, B, E ("JBE", "BE", ...) were fitted with the valve and delay


def parse_items(text: str) -> frozenset[str]:
    """The --rig option's items (valve, delay); raise IdentificationError naming an unknown one."""
    items = frozenset(s.strip() for s in text.split(",") if s.strip())
    bad = sorted(items - set(ITEMS))
    if bad or not items:
        raise IdentificationError(f"--rig {bad[0] if bad else text!r}: not a rig value identify can fit "
                                  f"(it fits: {', '.join(ITEMS)}, comma-separated)")
    return items


def valve_order(robot: Any, order: int | None) -> int:
    """The valve's order: as asked, else the robot file's rig valve's form, else first order."""
    if order is not None:
        return order
    rig = robot.rig
    if rig is not None and rig.valve is not None:
        return 1 if rig.valve.time_constant is not None else 2
    return 1


def _series(path: str | Path, robot: Any, joints: list[int], cutoff: float, states: list[str]) -> Series:
    """One log's t, u, q̇, τ (N, len(joints)) of the pneumatic joints; LogError when a joint lacks τ."""
    names = [j.name for j in robot.joints]
    log = read_log(path, names, [*states, "P"])
    dt = log.sample_time
    q_raw, u = log.get("q", names), log.get("u", names)
    if log.has("qd", names):
        qd = lowpass(log.get("qd", names), dt, cutoff)
    else:
        qd = derivative(lowpass(q_raw, dt, cutoff), dt)
    kinds = actuators.kinds_of(robot)
    tau = []
    for k in joints:
        joint, kind = robot.joints[k], kinds[k]
        given = {s.name: log.columns[f"{s.name}[{joint.name}]"] for s in kind.log_signals
                 if f"{s.name}[{joint.name}]" in log.columns}
        problem = kind.ident_columns_problem(joint, set(given))
        if problem:
            raise LogError(log.path, "", f"joint {joint.name!r}: {problem}")
        torque = kind.ident_torque_of(joint, q_raw[:, k], given, u[:, k])
        if torque is None:
            raise LogError(log.path, "", f"--rig: no actuator torque of pneumatic joint {joint.name!r}: the valve and "
                           f"delay are fitted on it; log tau[{joint.name}], or P_p[{joint.name}] and P_n[{joint.name}] "
                           "with actuator.displacement in the robot file")
        tau.append(torque)
    return Series(log.t - log.t[0], u[:, joints], qd[:, joints], np.column_stack(tau))


def read_series(robot: Any, log_paths: Sequence[str | Path], cutoff: float) -> tuple[tuple[int, ...], list[Series]]:
    """The pneumatic joints (indices) and each log's signals for the rig fit; read before the main
    fit, so that a log without the torque is one line at once. Raises IdentificationError, LogError."""
    from .run import state_signals

    kinds = actuators.kinds_of(robot)
    joints = [k for k, kind in enumerate(kinds) if kind.linear_torque_rate]
    if not joints:
        raise IdentificationError("--rig: the valve and delay are fitted through the pneumatic actuator's torque "
                                  "(tau_dot = J i - B tau - E qd); this robot has no pneumatic joint")
    states = state_signals(robot)
    return tuple(joints), [_series(p, robot, joints, max(cutoff, QD_CUTOFF), states) for p in log_paths]


def identify_rig(ident: Any, joints: tuple[int, ...], series: list[Series], items: frozenset[str],
                 order: int | None = None) -> RigIdentified:
    """Fit the rig's valve and/or delay on the logs' series (read_series), add the estimates to
    ident (in place), return the fit."""
    robot = ident.model.description
    rig = robot.rig
    if "valve" not in items and (rig is None or rig.valve is None):
        order = 0  # the delay alone, and the file has no valve: none between command and actuator
    else:
        order = valve_order(robot, order if "valve" in items else None)
    by_name = {e.name: i for i, e in enumerate(ident.estimates)}
    fit_actuator = ("".join(k for k in "JBE" if k not in ident.options.known)
                    if "actuators" in ident.options.groups else "")

    def start(k: int, key: str) -> float:
        where = by_name.get(f"{robot.joints[k].name}.{key}")
        e = None if where is None else ident.estimates[where]
        return e.value if e is not None and e.identifiable else float(getattr(robot.joints[k].actuator, key))

    J, B, E = (np.array([start(k, key) for k in joints]) for key in "JBE")
    file_valve = _file_valve(rig, order)
    file_delay = float(_one(rig.delay) or 0.0) if rig is not None else 0.0
    fit = fit_rig(series, J, B, E, order, valve0=file_valve, delay0=file_delay if rig is not None else None,
                  fit_valve="valve" in items, fit_delay="delay" in items, fit_actuator=fit_actuator)
    result = RigIdentified(fit, tuple(robot.joints[k].name for k in joints), items, fit_actuator)
    _add_estimates(ident, result, file_valve, file_delay)
    return result


def _file_valve(rig: Any, order: int) -> np.ndarray | None:
    """The file's valve values in the order's keys (None when the file has no valve of that form)."""
    if rig is None or rig.valve is None:
        return None
    values = [_one(getattr(rig.valve, key)) for key in VALVE_KEYS[order]]
    return None if any(v is None for v in values) else np.array(values, dtype=float)


def _one(value: Any) -> float | None:
    """A rig value the fit can start from: the scalar, or a per-joint list's common value (None
    when the joints' values differ or one is null: the fit has one valve and delay for all)."""
    if not isinstance(value, list):
        return value
    return value[0] if value and all(v is not None and v == value[0] for v in value) else None


def _estimate(name: str, prior: float, value: float, sigma: float) -> Estimate:
    return Estimate(name, prior, value, sigma, bool(abs(value) > K_SIGMA * sigma))


def _add_estimates(ident: Any, res: RigIdentified, file_valve: np.ndarray | None, file_delay: float) -> None:
    fit = res.fit
    rows = []
    if "valve" in res.items:
        found = {"time_constant": fit.time_constant, "frequency": fit.frequency, "damping": fit.damping}
        for i, key in enumerate(VALVE_KEYS[fit.order]):
            prior = float(file_valve[i]) if file_valve is not None else 0.0
            rows.append(_estimate(f"rig.valve.{key}", prior, float(found[key]), fit.sigma[key]))
    if "delay" in res.items:
        rows.append(_estimate("rig.delay", file_delay, fit.delay, fit.sigma["delay"]))
    if res.actuator:
        by_name = {e.name: k for k, e in enumerate(ident.estimates)}
        moved = []
        for i, name in enumerate(res.joints):
            for c, key in enumerate("JBE"):
                if key not in res.actuator:
                    continue
                where = by_name.get(f"{name}.{key}")
                if where is None:
                    continue
                old = ident.estimates[where]
                value, sigma = fit.actuator[i][c], fit.sigma[f"{i}.{key}"]
                ident.estimates[where] = replace(old, value=value, sigma=sigma, identifiable=bool(
                    abs(value) > K_SIGMA * sigma and not old.reason))
                moved.append(f"{name}.{key} {old.value:.5g} -> {value:.5g}")
        ident.notes.append(f"--rig: {', '.join(res.actuator)} fitted with the valve and delay by output error on "
                           "tau (the equation-error values take the command for the valve's output): "
                           + ", ".join(moved))
    ident.fit.estimates.extend(rows)
    ident.notes.append(f"--rig: {_describe(fit)} from the torque of {', '.join(res.joints)} (output error, residual "
                       f"RMS {fit.rms:.3g} N m, {100 * fit.rel:.3g} % of tau's RMS)")


def _describe(fit: RigFit) -> str:
    valve = ("no valve" if fit.order == 0 else f"valve T = {fit.time_constant:.5g} s" if fit.order == 1
             else f"valve {fit.frequency:.5g} Hz, damping {fit.damping:.4g}")
    return f"{valve}, delay {fit.delay:.4g} s"


def rig_changes(ident: Any, res: RigIdentified) -> dict[tuple, Any]:
    """The written file's rig keys (the identifiable estimates) and their uncertainty.rig half-widths.

    A first-order fit removes a second-order valve's keys and the reverse, so the section stays
    one valve; other rig keys (rate_limit, encoder, ...) and comments are kept.
    """
    out: dict[tuple, Any] = {}
    rows = {e.name: e for e in ident.estimates if e.name.startswith("rig.")}
    fit = res.fit
    valve_rows = [rows[f"rig.valve.{k}"] for k in VALVE_KEYS.get(fit.order, ()) if f"rig.valve.{k}" in rows]
    if valve_rows and all(e.identifiable for e in valve_rows):
        for e in valve_rows:
            out[("rig", "valve", e.name.rsplit(".", 1)[1])] = float(e.value)
        for key in VALVE_KEYS[3 - fit.order]:
            out[("rig", "valve", key)] = REMOVE
        out[("uncertainty", "rig", "valve")] = _half_width(valve_rows[0])
        out[("uncertainty", "rig", "damping")] = _half_width(valve_rows[1]) if fit.order == 2 else REMOVE
    delay = rows.get("rig.delay")
    if delay is not None and delay.identifiable:
        out[("rig", "delay")] = float(delay.value)
        out[("uncertainty", "rig", "delay")] = _half_width(delay)
    return out


def _half_width(e: Estimate) -> float:
    """The relative half-width K_SIGMA sigma / value, as output.py writes the other keys."""
    return float(min(max(K_SIGMA * e.sigma / abs(e.value), FLOOR), CEILING)) if e.value else CEILING
