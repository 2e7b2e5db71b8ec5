"""Independent NumPy reference for the planar 2-link leg and the sliding-mode laws.

Written from equations.md only (§1 Appendix closed form, §2.4 H, §3.1 and §3.2 laws), so that it
can judge smcgen. It does not import smcgen: robot files are read as plain YAML here, with the
format's defaults (coulomb_eps 0.01, scale 1, ...) restated from the schema.

Closed form (angles from the downward vertical, planar chain in the x-z plane, joints about +y):

    M = [[A + 2 h c2, I2 + h c2], [I2 + h c2, I2]] + diag(armature),   A = I1 + I2 + m2 L1²
    C = [[-h qd2 s2, -h (qd1 + qd2) s2], [h qd1 s2, 0]]
    G = [a (g s1 + gx c1) + b (g s12 + gx c12),  b (g s12 + gx c12)]

with h = m2 L1 l2, a = m1 l1 + m2 L1, b = m2 l2, I_i = I_c,i + m_i l_i², g = -gravity_z,
gx = gravity_x. l_i is the centre-of-mass distance of link i and L1 the distance from the hip to
the knee (the Appendix writes L1 = 2 l1: then h = 2 m2 l1 l2 and a = m1 l1 + 2 m2 l1, as printed).
L1 is kept apart because it is kinematics, not a parameter: a nominal model with a scaled centre of
mass moves l1 but not the knee. The gx terms extend the Appendix to a gravity with an x component
(V = -Σ m_k gᵀ p_k with p_1 = l1 (-s1, -c1) in (x, z) for a rotation about +y); with gx = 0 they
vanish. Components of the centre of mass and of gravity along y (the joint axis) do no work and
add nothing about the axis, so they are ignored (correctly) here.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Mapping, Protocol

import numpy as np
import yaml

N = 2
RD3_GAINS = ("lambda1", "lambda2", "F", "K", "phi", "u_min", "u_max")
RD2_GAINS = ("lambda", "F", "K", "phi", "u_min", "u_max")
BODY_FIELDS = ("viscous", "coulomb", "armature", "mass", "com", "inertia", "gravity")
INERTIA_ORDER = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


# --------------------------------------------------------------------------- the robot file


def read_yaml(source: str | Path | Mapping[str, Any]) -> dict[str, Any]:
    """A robot file (path) or already-parsed data, as a plain dict."""
    if isinstance(source, Mapping):
        return dict(source)
    return yaml.safe_load(Path(source).read_text(encoding="utf-8"))


def _per_joint(value: Any, n: int = N) -> np.ndarray:
    """A scalar or per-joint list as an (n,) float array."""
    arr = np.asarray(value, dtype=float)
    return np.full(n, float(arr)) if arr.ndim == 0 else arr.reshape(n).copy()


def kind(data: Mapping[str, Any]) -> str:
    """'pneumatic' (relative degree 3) or 'torque' (relative degree 2)."""
    kinds = {j["actuator"]["type"] for j in data["joints"]}
    assert len(kinds) == 1, kinds
    return kinds.pop()


def _check_planar_leg(data: Mapping[str, Any]) -> None:
    """The closed form holds for this geometry only; refuse anything else."""
    joints = data["joints"]
    if len(joints) != N:
        raise ValueError(f"the closed form is for 2 joints, the file has {len(joints)}")
    for j in joints:
        axis = np.asarray(j["axis"], dtype=float)
        if j["type"] != "revolute" or not np.allclose(axis / np.linalg.norm(axis), [0, 1, 0], atol=1e-15):
            raise ValueError(f"joint {j['name']}: the closed form needs a revolute joint about +y")
        if any(abs(float(a)) > 0 for a in j.get("rpy", (0, 0, 0))):
            raise ValueError(f"joint {j['name']}: the closed form needs rpy = 0")
        com = j["body"].get("com", (0, 0, 0))
        if abs(float(com[0])) > 0 or float(com[2]) > 0:
            raise ValueError(f"joint {j['name']}: the closed form needs the centre of mass on -z")
    x0 = joints[0].get("xyz", (0, 0, 0))
    x1 = joints[1].get("xyz", (0, 0, 0))
    if abs(float(x0[0])) > 0 or abs(float(x0[2])) > 0 or abs(float(x1[0])) > 0 or float(x1[2]) > 0:
        raise ValueError("the closed form needs the hip at the base origin and the knee on -z")


# --------------------------------------------------------------------------- parameters


@dataclass(frozen=True)
class LegParams:
    """Physical parameters of the closed form (SI units)."""

    m1: float
    m2: float
    l1: float  # centre-of-mass distance of link 1 from the hip [m]
    l2: float  # centre-of-mass distance of link 2 from the knee [m]
    L1: float  # hip-to-knee distance [m] (kinematic)
    Ic1: float  # inertia of link 1 about its centre of mass, axis y [kg m²]
    Ic2: float
    g: float  # -gravity_z [m/s²]
    gx: float  # gravity_x [m/s²]
    viscous: np.ndarray = field(default_factory=lambda: np.zeros(N))
    coulomb: np.ndarray = field(default_factory=lambda: np.zeros(N))
    eps: np.ndarray = field(default_factory=lambda: np.full(N, 0.01))
    armature: np.ndarray = field(default_factory=lambda: np.zeros(N))

    @property
    def I1(self) -> float:
        """Inertia of link 1 about the joint axis, I_c,1 + m1 l1²."""
        return self.Ic1 + self.m1 * self.l1**2

    @property
    def I2(self) -> float:
        return self.Ic2 + self.m2 * self.l2**2


def params_from_file(source: str | Path | Mapping[str, Any]) -> LegParams:
    """The TRUE parameters of a planar-leg robot file."""
    data = read_yaml(source)
    _check_planar_leg(data)
    j1, j2 = data["joints"]
    gravity = np.asarray(data.get("gravity", (0.0, 0.0, -9.81)), dtype=float)
    fr = [j.get("friction", {}) or {} for j in data["joints"]]
    return LegParams(
        m1=float(j1["body"]["mass"]),
        m2=float(j2["body"]["mass"]),
        l1=-float(j1["body"]["com"][2]),
        l2=-float(j2["body"]["com"][2]),
        L1=-float(j2["xyz"][2]),
        Ic1=float(j1["body"]["inertia"]["iyy"]),
        Ic2=float(j2["body"]["inertia"]["iyy"]),
        g=-float(gravity[2]),
        gx=float(gravity[0]),
        viscous=np.array([float(f.get("viscous", 0.0)) for f in fr]),
        coulomb=np.array([float(f.get("coulomb", 0.0)) for f in fr]),
        eps=np.array([float(f.get("coulomb_eps", 0.01)) for f in fr]),
        armature=np.array([float(j.get("armature", 0.0)) for j in data["joints"]]),
    )


def params_from_controller(params: Mapping[str, np.ndarray], source: str | Path | Mapping[str, Any]) -> LegParams:
    """The closed-form parameters a controller's params dict describes (its nominal model).

    Uses the fields mass (2), com (6, xyz per body), inertia (12, per body ixx ixy ixz iyy iyz izz),
    gravity (3), viscous, coulomb, armature; the knee distance and Coulomb eps come from the file.
    """
    true = params_from_file(source)
    com = np.asarray(params["com"], dtype=float).reshape(N, 3)
    if np.any(com[:, 0] != 0) or np.any(com[:, 2] > 0):
        raise ValueError(f"the closed form needs centres of mass on -z, got {com.tolist()}")
    inertia = np.asarray(params["inertia"], dtype=float).reshape(N, 6)
    gravity = np.asarray(params["gravity"], dtype=float).reshape(3)
    mass = np.asarray(params["mass"], dtype=float).reshape(N)
    return replace(
        true,
        m1=float(mass[0]),
        m2=float(mass[1]),
        l1=-float(com[0, 2]),
        l2=-float(com[1, 2]),
        Ic1=float(inertia[0, INERTIA_ORDER.index("iyy")]),
        Ic2=float(inertia[1, INERTIA_ORDER.index("iyy")]),
        g=-float(gravity[2]),
        gx=float(gravity[0]),
        viscous=_per_joint(params["viscous"]),
        coulomb=_per_joint(params["coulomb"]),
        armature=_per_joint(params["armature"]),
    )


def default_params(source: str | Path | Mapping[str, Any]) -> dict[str, np.ndarray]:
    """The controller's default params, computed from the file: file values x nominal scale."""
    data = read_yaml(source)
    n = len(data["joints"])
    ctl = data["controller"]
    scale = {k: _per_joint(v, n) for k, v in (ctl.get("nominal", {}) or {}).get("scale", {}).items()}
    sc = lambda key: scale.get(key, np.ones(n))  # noqa: E731
    joints = data["joints"]
    act = [j["actuator"] for j in joints]
    rng_key = "current" if kind(data) == "pneumatic" else "torque"
    out: dict[str, np.ndarray] = {}
    gains = ("lambda1", "lambda2") if kind(data) == "pneumatic" else ("lambda",)
    for key in gains + ("F", "K"):
        out[key] = _per_joint(ctl[key], n)
    out["phi"] = _per_joint(ctl.get("phi", 1.0), n)
    out["u_min"] = np.array([float(a[rng_key]["min"]) for a in act])
    out["u_max"] = np.array([float(a[rng_key]["max"]) for a in act])
    if kind(data) == "pneumatic":
        for key in ("J", "B", "E"):
            out[key] = np.array([float(a[key]) for a in act]) * sc(key)
    fr = [j.get("friction", {}) or {} for j in joints]
    out["viscous"] = np.array([float(f.get("viscous", 0.0)) for f in fr]) * sc("viscous")
    out["coulomb"] = np.array([float(f.get("coulomb", 0.0)) for f in fr]) * sc("coulomb")
    out["armature"] = np.array([float(j.get("armature", 0.0)) for j in joints]) * sc("armature")
    out["mass"] = np.array([float(j["body"]["mass"]) for j in joints]) * sc("mass")
    out["com"] = np.concatenate(
        [np.asarray(j["body"].get("com", (0, 0, 0)), dtype=float) * sc("com")[k] for k, j in enumerate(joints)]
    )
    out["inertia"] = np.concatenate(
        [
            np.array([float(j["body"]["inertia"].get(name, 0.0)) for name in INERTIA_ORDER]) * sc("inertia")[k]
            for k, j in enumerate(joints)
        ]
    )
    out["gravity"] = np.asarray(data.get("gravity", (0.0, 0.0, -9.81)), dtype=float)
    return out


# --------------------------------------------------------------------------- the closed form


class Leg:
    """M, C, G, F_v and their hand-derived time derivatives for given LegParams.

    Shapes: q, qd, qdd are (2,); matrices (2, 2); vectors (2,).
    """

    def __init__(self, p: LegParams) -> None:
        self.p = p
        self.h = p.m2 * p.L1 * p.l2  # = 2 m2 l1 l2 when L1 = 2 l1
        self.a = p.m1 * p.l1 + p.m2 * p.L1
        self.b = p.m2 * p.l2
        self.A = p.I1 + p.I2 + p.m2 * p.L1**2

    def M(self, q: np.ndarray) -> np.ndarray:
        c2 = np.cos(q[1])
        I2, h = self.p.I2, self.h
        return np.array([[self.A + 2 * h * c2, I2 + h * c2], [I2 + h * c2, I2]]) + np.diag(self.p.armature)

    def C(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        s2, h = np.sin(q[1]), self.h
        return np.array([[-h * qd[1] * s2, -h * (qd[0] + qd[1]) * s2], [h * qd[0] * s2, 0.0]])

    def G(self, q: np.ndarray) -> np.ndarray:
        g, gx = self.p.g, self.p.gx
        s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
        g2 = self.b * (g * s12 + gx * c12)
        return np.array([self.a * (g * s1 + gx * c1) + g2, g2])

    def Fv(self, qd: np.ndarray) -> np.ndarray:
        p = self.p
        return p.viscous * qd + p.coulomb * np.tanh(qd / p.eps)

    def Mdot(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        d = -self.h * np.sin(q[1]) * qd[1]  # d/dt (h c2)
        return np.array([[2 * d, d], [d, 0.0]])

    def Cdot(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        s2, c2, h = np.sin(q[1]), np.cos(q[1]), self.h
        return np.array(
            [
                [-h * (qdd[1] * s2 + qd[1] ** 2 * c2), -h * ((qdd[0] + qdd[1]) * s2 + (qd[0] + qd[1]) * qd[1] * c2)],
                [h * (qdd[0] * s2 + qd[0] * qd[1] * c2), 0.0],
            ]
        )

    def Gdot(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        g, gx = self.p.g, self.p.gx
        s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
        g2 = self.b * (g * c12 - gx * s12) * (qd[0] + qd[1])
        return np.array([self.a * (g * c1 - gx * s1) * qd[0] + g2, g2])

    def Fvdot(self, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        p = self.p
        return (p.viscous + p.coulomb / p.eps * (1.0 - np.tanh(qd / p.eps) ** 2)) * qdd

    # energies and dynamics (for the plant and the oracles)
    def kinetic_energy(self, q: np.ndarray, qd: np.ndarray) -> float:
        return 0.5 * float(qd @ self.M(q) @ qd)

    def potential_energy(self, q: np.ndarray) -> float:
        """V with G = dV/dq (zero at q = 0 for gx = 0)."""
        g, gx, a, b = self.p.g, self.p.gx, self.a, self.b
        q12 = q[0] + q[1]
        return float(a * (g * (1 - np.cos(q[0])) + gx * np.sin(q[0])) + b * (g * (1 - np.cos(q12)) + gx * np.sin(q12)))

    def forward_dynamics(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """qdd from M qdd = tau - C qd - G - Fv."""
        return np.linalg.solve(self.M(q), tau - self.C(q, qd) @ qd - self.G(q) - self.Fv(qd))


def plant_rhs(leg: Leg, J: np.ndarray | None, B: np.ndarray | None, E: np.ndarray | None) -> Callable:
    """Independent closed-loop plant: f(x, u) -> xdot.

    Pneumatic (J, B, E given): x = (q, qd, tau) (6,), u = current, taudot = J u - B tau - E qd.
    Torque (J is None): x = (q, qd) (4,), tau = u.
    """

    def f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        q, qd = x[:N], x[N : 2 * N]
        tau = x[2 * N :] if J is not None else u
        qdd = leg.forward_dynamics(q, qd, tau)
        if J is None:
            return np.concatenate([qd, qdd])
        return np.concatenate([qd, qdd, J * u - B * tau - E * qd])

    return f


# --------------------------------------------------------------------------- the laws


class Model(Protocol):
    def M(self, q: np.ndarray) -> np.ndarray: ...
    def C(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray: ...
    def G(self, q: np.ndarray) -> np.ndarray: ...
    def Fv(self, qd: np.ndarray) -> np.ndarray: ...
    def Mdot(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray: ...
    def Cdot(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray: ...
    def Gdot(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray: ...
    def Fvdot(self, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class Options:
    """Build-time choices of the nominal model and switching (controller.nominal, .switching)."""

    H: str = "full"  # 'full' | 'zero'
    C: str = "full"  # 'full' | 'zero'
    M: str = "full"  # 'full' | 'constant_diagonal'
    M_at: tuple[float, ...] | None = None  # q of the constant M-hat (None: q = 0)
    switching: str = "sat"  # 'sat' | 'sign'

    @classmethod
    def from_file(cls, source: str | Path | Mapping[str, Any]) -> "Options":
        ctl = read_yaml(source)["controller"]
        nom = ctl.get("nominal", {}) or {}
        m_at = nom.get("M_at")
        return cls(
            H=nom.get("H", "full"),
            C=nom.get("C", "full"),
            M=nom.get("M", "full"),
            M_at=None if m_at is None else tuple(float(v) for v in m_at),
            switching=ctl.get("switching", "sat"),
        )


class NominalTerms:
    """M-hat, C-hat and their derivatives after the reduced options are applied."""

    def __init__(self, model: Model, opt: Options, n: int) -> None:
        self.model, self.opt, self.n = model, opt, n
        if opt.M == "constant_diagonal":
            q_at = np.zeros(n) if opt.M_at is None else np.asarray(opt.M_at, dtype=float)
            self.M_const = np.diag(np.diag(model.M(q_at)))

    def M(self, q: np.ndarray) -> np.ndarray:
        return self.M_const if self.opt.M == "constant_diagonal" else self.model.M(q)

    def Mdot(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        return np.zeros((self.n, self.n)) if self.opt.M == "constant_diagonal" else self.model.Mdot(q, qd)

    def C(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        return np.zeros((self.n, self.n)) if self.opt.C == "zero" else self.model.C(q, qd)

    def Cdot(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return np.zeros((self.n, self.n)) if self.opt.C == "zero" else self.model.Cdot(q, qd, qdd)


def _switch(s: np.ndarray, phi: np.ndarray, switching: str) -> np.ndarray:
    return np.sign(s) if switching == "sign" else np.clip(s / phi, -1.0, 1.0)


def law_rd3(
    model: Model, params: Mapping[str, np.ndarray], opt: Options, y: np.ndarray, ref: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Relative degree 3 (§3.1 with Ĥ from §2.4). y = (q, qd, qdd) (3n,), ref = (q_d, qd_d, qdd_d, qddd_d) (4n,).

    Returns (u_raw, s), each (n,). `model` is the nominal model (parameters already nominal).
    """
    n = len(y) // 3
    q, qd, qdd = y[:n], y[n : 2 * n], y[2 * n :]
    q_d, qd_d, qdd_d, qddd_d = (ref[k * n : (k + 1) * n] for k in range(4))
    L1, L2 = np.asarray(params["lambda1"]), np.asarray(params["lambda2"])
    e, ed, edd = q - q_d, qd - qd_d, qdd - qdd_d
    qdd_r = qdd_d - L1 * ed - L2 * e
    qddd_r = qddd_d - L1 * edd - L2 * ed
    s = edd + L1 * ed + L2 * e
    nom = NominalTerms(model, opt, n)
    Mh, Ch = nom.M(q), nom.C(q, qd)
    Bh, Eh = np.diag(params["B"]), np.diag(params["E"])
    if opt.H == "zero":
        H = np.zeros(n)
    else:
        Gh, Fh = model.G(q), model.Fv(qd)
        H = (
            (nom.Mdot(q, qd) + Bh @ Mh) @ qdd
            + (nom.Cdot(q, qd, qdd) + Bh @ Ch + Eh) @ qd
            + model.Gdot(q, qd)
            + model.Fvdot(qd, qdd)
            + Bh @ Gh
            + Bh @ Fh
        )
    sw = _switch(s, np.asarray(params["phi"]), opt.switching)
    rhs = Mh @ qddd_r + Ch @ qdd_r + H - params["F"] * s - params["K"] * sw
    return rhs / np.asarray(params["J"]), s


def law_rd2(
    model: Model, params: Mapping[str, np.ndarray], opt: Options, y: np.ndarray, ref: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Relative degree 2 (§3.2). y = (q, qd) (2n,), ref = (q_d, qd_d, qdd_d, qddd_d) (4n,); returns (tau_raw, s)."""
    n = len(y) // 2
    q, qd = y[:n], y[n:]
    q_d, qd_d, qdd_d = (ref[k * n : (k + 1) * n] for k in range(3))
    lam = np.asarray(params["lambda"])
    e, ed = q - q_d, qd - qd_d
    s = ed + lam * e
    qd_r = qd_d - lam * e
    qdd_r = qdd_d - lam * ed
    nom = NominalTerms(model, opt, n)
    sw = _switch(s, np.asarray(params["phi"]), opt.switching)
    u = nom.M(q) @ qdd_r + nom.C(q, qd) @ qd_r + model.G(q) + model.Fv(qd) - params["F"] * s - params["K"] * sw
    return u, s


class ReferenceLaw:
    """The law a robot file describes, on the closed form at the given (or default) params."""

    def __init__(self, source: str | Path | Mapping[str, Any], params: Mapping[str, np.ndarray] | None = None) -> None:
        self.data = read_yaml(source)
        self.kind = kind(self.data)
        self.options = Options.from_file(self.data)
        self.params = {k: np.array(v, dtype=float) for k, v in (params or default_params(self.data)).items()}
        self.model = Leg(params_from_controller(self.params, self.data))

    def __call__(self, y: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        fn = law_rd3 if self.kind == "pneumatic" else law_rd2
        return fn(self.model, self.params, self.options, np.asarray(y, float), np.asarray(ref, float))

    def saturate(self, u_raw: np.ndarray) -> np.ndarray:
        return np.clip(u_raw, self.params["u_min"], self.params["u_max"])
