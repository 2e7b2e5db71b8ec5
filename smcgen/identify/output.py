"""The robot-file changes of an identification: key paths to new values (smcgen.description.roundtrip).

- bodies: mass, com and inertia about the com of every body whose parameters changed (the
  physically consistent values of consistent.py): a robot file's own bodies in place (without
  fixed joints merged into them); a URDF robot's as per-link overrides (``links.<link>``,
  smcgen.description.linkoverride) where the body is one link, the others named by
  :func:`not_written` (merged links: the data give only their sum), with what else is left out;
- friction (viscous, coulomb) and armature that changed;
- the actuator parameters identified (a URDF robot's actuator section is written whole);
- ``uncertainty``: per key the relative half-width K_SIGMA sigma / |value| (never below FLOOR):
  actuator keys and viscous/Coulomb friction per joint from their own sigma, mass, com and
  inertia one value from the widest identifiable inertial base parameter. Parameters that are not
  identifiable keep the file's uncertainty.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..description.types import expand
from .consistent import scales
from .fit import K_SIGMA
from .regressor import INERTIAL, body_values

FLOOR = 0.01  # an identified value is never claimed better than 1 %
CEILING = 0.99  # uncertainty is a fraction below 1
CHANGED = 1e-6  # change (relative to the parameter's scale) below which a value is left as written


def _changed(a: float, b: float, scale: float) -> bool:
    """Whether a differs from b by more than CHANGED relative to the parameter's scale."""
    return abs(a - b) > CHANGED * max(abs(b), scale)


def _key(robot, raw, k: int) -> Any:
    """How the file addresses joint k: its index in the joints list, or its name (URDF robots)."""
    return robot.joints[k].name if raw.source is not None else [j.name for j in raw.joints].index(robot.joints[k].name)


def _half_width(sigma: float, value: float) -> float:
    return float(min(max(K_SIGMA * sigma / abs(value), FLOOR), CEILING)) if value else CEILING


def identified_columns(ident) -> set[int]:
    """The columns of pi that an identifiable base parameter involves: only those may be written
    (the others move by the minimum-norm projection's round-off, not by the data)."""
    fit = ident.fit
    if fit.base is None:
        return set()
    ok = np.array([e.identifiable for e in fit.estimates[: fit.base.rank]], dtype=bool)
    rows = fit.base.matrix(fit.free.size)[ok]
    return {int(fit.free[c]) for c in np.flatnonzero(np.any(np.abs(rows) > 1e-12, axis=0))}


def changes(ident, raw) -> dict[tuple, Any]:
    """Key path -> value for the identified file; raw: the description as loaded (fixed joints not merged)."""
    robot = ident.model.description
    n = len(robot.joints)
    pi, pi0 = ident.pi, ident.pi0
    out: dict[tuple, Any] = {}
    s = scales(pi0, n)
    urdf = raw.source is not None
    touched = identified_columns(ident)
    for k in range(n):
        key = ("joints", _key(robot, raw, k))
        body = _body_key(robot, raw, k)
        if body is not None and any(_changed(pi[10 * k + i], pi0[10 * k + i], s[10 * k + i]) for i in range(10)):
            m, c, ic = body_values(pi, k)
            m0, c0, ic0 = body_values(pi0, k)
            size = max(abs(np.trace(ic)), 1e-300)
            if _changed(m, m0, s[10 * k]):
                out[body + ("mass",)] = float(m)
            if any(_changed(a, b, s[10 * k + 1] / max(m0, 1e-300)) for a, b in zip(c, c0)):
                out[body + ("com",)] = [float(v) if abs(v) > 1e-12 else 0.0 for v in c]
            if any(_changed(a, b, s[10 * k + 4] / max(m0, 1e-300)) for a, b in zip(ic.ravel(), ic0.ravel())):
                inertia = {"ixx": ic[0, 0], "iyy": ic[1, 1], "izz": ic[2, 2]}
                for name, (a, b) in (("ixy", (0, 1)), ("ixz", (0, 2)), ("iyz", (1, 2))):
                    if abs(ic[a, b]) > 1e-9 * size:
                        inertia[name] = ic[a, b]
                out[body + ("inertia",)] = {name: float(v) for name, v in inertia.items()}
        for i, what in enumerate(("viscous", "coulomb")):
            idx = 10 * n + i * n + k
            if idx in touched and _changed(pi[idx], pi0[idx], s[idx]):
                out[key + ("friction", what)] = max(float(pi[idx]), 0.0)  # consistent.py allows round-off below 0
        if 12 * n + k in touched and _changed(pi[12 * n + k], pi0[12 * n + k], s[12 * n + k]):
            out[key + ("armature",)] = max(float(pi[12 * n + k]), 0.0)
    by_joint: dict[str, dict[str, float]] = {}
    for e in ident.estimates:
        if e.joint is not None and e.identifiable and _changed(e.value, e.prior, 0.0):
            by_joint.setdefault(e.joint, {})[e.key] = e.value
    for k, joint in enumerate(robot.joints):
        new = by_joint.get(joint.name)
        if not new:
            continue
        key = ("joints", _key(robot, raw, k), "actuator")
        if urdf:
            out[key] = {**joint.actuator.model_dump(mode="json"), **new}
        else:
            for name, value in new.items():
                out[key + (name,)] = value
    out.update(uncertainty(ident, raw))
    return out


def _body_key(robot, raw, k: int) -> tuple | None:
    """Where body k's values go in the file: its joint's ``body`` (a robot file's own bodies, none
    merged), its one link's override ``links.<link>`` (URDF robots), or None (merged bodies)."""
    if raw.source is None:
        return ("joints", _key(robot, raw, k), "body") if len(raw.joints) == len(robot.joints) else None
    links = raw.source.body_links(robot.joints[k].name)
    return ("links", links[0]) if len(links) == 1 else None


def _moved(ident, k: int) -> bool:
    s = scales(ident.pi0, len(ident.model.description.joints))
    return any(_changed(ident.pi[10 * k + i], ident.pi0[10 * k + i], s[10 * k + i]) for i in range(10))


def not_written(ident, raw) -> list[str]:
    """What the identified file leaves out although it was identified, and why (one line each)."""
    robot = ident.model.description
    n = len(robot.joints)
    out = []
    if raw.source is not None:
        for k, joint in enumerate(robot.joints):
            links = raw.source.body_links(joint.name)
            if len(links) > 1 and _moved(ident, k):
                out.append(f"the identified inertial parameters of joint {raw.source.urdf_name(joint.name)!r}'s body "
                           f"are not written: it is the links {', '.join(links)} merged (fixed joints), and the data "
                           "give only their sum; the report's values are the merged body's")
    elif len(raw.joints) != n:
        out.append("the identified inertial parameters are not written: the file has fixed joints merged into the "
                   "bodies, whose share of the identified values is not defined")
    skipped = [f"{e.name} ({e.why_not})" for e in ident.estimates if not e.identifiable]
    if skipped:
        out.append("not written (kept at the file's values): " + "; ".join(skipped))
    return out


def uncertainty(ident, raw) -> dict[tuple, Any]:
    """The uncertainty section's keys (module docstring)."""
    robot = ident.model.description
    n = len(robot.joints)
    old = raw.uncertainty
    per_joint: dict[str, list[float]] = {}

    def current(key: str) -> list[float]:
        return list(expand(getattr(old, key), n)) if old is not None and hasattr(old, key) else [0.0] * n

    names = [j.name for j in robot.joints]
    for e in ident.estimates:
        if e.joint is not None and e.identifiable and e.sigma > 0:
            per_joint.setdefault(e.key, current(e.key))[names.index(e.joint)] = _half_width(e.sigma, e.value)
    inertial, fit = [], ident.fit
    if fit.base is not None:
        for i, e in enumerate(fit.estimates[: fit.base.rank]):
            col = ident.reg.names[fit.free[fit.base.independent[i]]]
            joint, what = col.split(".")
            if not e.identifiable:
                continue
            if what in ("viscous", "coulomb"):
                per_joint.setdefault(what, current(what))[names.index(joint)] = _half_width(e.sigma, e.value)
            elif what in INERTIAL:
                inertial.append(_half_width(e.sigma, e.value))
    out: dict[tuple, Any] = {}
    for key, values in per_joint.items():
        out[("uncertainty", key)] = values[0] if len(set(values)) == 1 else values
    if inertial:
        for key in ("mass", "com", "inertia"):
            out[("uncertainty", key)] = max(inertial)
    return out
