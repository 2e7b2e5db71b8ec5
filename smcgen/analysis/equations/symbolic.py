"""`smcgen equations`: M(q), C(q, q̇), G(q) in closed form with SymPy (docs/equations.md §1).

The same Lagrange formulation as the CasADi model (smcgen.model.rigid), written in SymPy:
kinematics (axes, joint placements, gravity direction) are exact rationals from the robot
file; every inertial parameter the file gives as non-zero is a symbol (m_k, c_kx.., I_kxx..,
g), so the result reads like the chapter's Appendix 0.5.1. ``numeric=True`` puts the file's
values in instead. Simplification runs in a child process within a time budget; entries it
did not finish are given unsimplified, and the result says which.
"""

from __future__ import annotations

import multiprocessing as mp
import queue
import time
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from ...description import Robot
from ...errors import AnalysisError

MAX_JOINTS = 3
INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


@dataclass(frozen=True)
class Equations:
    """M (n, n), C (n, n), G (n, 1) as SymPy matrices; q, qd the joint symbols (n,)."""

    robot: str
    joint_names: tuple[str, ...]
    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    M: sp.Matrix
    C: sp.Matrix
    G: sp.Matrix
    parameters: dict[sp.Symbol, float]  # symbol -> the file's value
    simplified: bool  # every entry simplified within the budget
    unsimplified: tuple[str, ...] = field(default=())  # entries left as derived, e.g. "M[0,0]"


def exact(x: float) -> sp.Expr:
    """A float of the file as an exact rational (0.3 -> 3/10), so that cancellations are exact."""
    return sp.nsimplify(float(x), rational=True, tolerance=1e-15)


def _rotation(axis: sp.Matrix, angle: sp.Expr) -> sp.Matrix:
    """Rodrigues' formula for a unit axis."""
    k = sp.Matrix([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return sp.cos(angle) * sp.eye(3) + sp.sin(angle) * k + (1 - sp.cos(angle)) * axis * axis.T


def _rpy(rpy: tuple[float, float, float]) -> sp.Matrix:
    """URDF: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = (exact(v) for v in rpy)
    rx = _rotation(sp.Matrix([1, 0, 0]), r)
    ry = _rotation(sp.Matrix([0, 1, 0]), p)
    rz = _rotation(sp.Matrix([0, 0, 1]), y)
    return rz * ry * rx


def _unit(v) -> sp.Matrix:
    a = np.asarray(v, dtype=float)
    a = a / np.linalg.norm(a)
    return sp.Matrix([exact(x) for x in a])


def _param(value: float, name: str, numeric: bool, table: dict[sp.Symbol, float]) -> sp.Expr:
    """0 stays a structural zero; other values are a symbol (or the exact value if numeric)."""
    if value == 0:
        return sp.Integer(0)
    if numeric:
        return exact(value)
    sym = sp.Symbol(name, real=True)
    table[sym] = float(value)
    return sym


def derive(robot: Robot, numeric: bool = False) -> Equations:
    """M, C, G of a chain or tree of at most MAX_JOINTS moving joints, unsimplified.

    `robot` as loaded (fixed joints merged into their parents); parents precede children.
    """
    n = len(robot.joints)
    if n > MAX_JOINTS:
        raise AnalysisError(f"{robot.name}: closed forms are given for up to {MAX_JOINTS} joints (this robot has {n})")
    q = sp.symbols(f"q_1:{n + 1}", real=True)
    qd = sp.symbols(f"qdot_1:{n + 1}", real=True)
    table: dict[sp.Symbol, float] = {}
    gvec = np.asarray(robot.gravity, dtype=float)
    gnorm = float(np.linalg.norm(gvec))
    g = (_param(gnorm, "g", numeric, table) * _unit(gvec)) if gnorm > 0 else sp.zeros(3, 1)
    qv = sp.Matrix(q)
    index = {j.name: k for k, j in enumerate(robot.joints)}
    parent = [index.get(j.parent, -1) if j.parent is not None else k - 1 for k, j in enumerate(robot.joints)]
    frames: list[tuple[sp.Matrix, sp.Matrix]] = []  # (R, p) of each body, world frame
    z_axes: list[sp.Matrix] = []
    M = sp.zeros(n, n)
    V = sp.Integer(0)
    for k, j in enumerate(robot.joints):
        idx = k + 1
        r_prev, p_prev = frames[parent[k]] if parent[k] >= 0 else (sp.eye(3), sp.zeros(3, 1))
        r_joint = r_prev * _rpy(j.rpy)
        p_joint = p_prev + r_prev * sp.Matrix([exact(v) for v in j.xyz])
        axis = _unit(j.axis)
        z = r_joint * axis
        revolute = j.type != "prismatic"
        if revolute:
            r_body, p_body = r_joint * _rotation(axis, q[k]), p_joint
        else:
            r_body, p_body = r_joint, p_joint + z * q[k]
        frames.append((r_body, p_body))
        z_axes.append(z if revolute else sp.zeros(3, 1))
        b = j.body
        mass = _param(b.mass, f"m_{idx}", numeric, table)
        com = sp.Matrix([_param(c, f"c_{idx}{a}", numeric, table) for c, a in zip(b.com, "xyz")])
        i6 = {key: _param(getattr(b.inertia, key), f"I_{idx}{key[1:]}", numeric, table) for key in INERTIA_KEYS}
        inertia = sp.Matrix([[i6["ixx"], i6["ixy"], i6["ixz"]], [i6["ixy"], i6["iyy"], i6["iyz"]],
                             [i6["ixz"], i6["iyz"], i6["izz"]]])
        p_c = p_body + r_body * com
        j_v = p_c.jacobian(qv)
        j_w = sp.zeros(3, n)
        a = k
        while a >= 0:  # the joints between this body and the base turn it
            j_w[:, a] = z_axes[a]
            a = parent[a]
        M += mass * j_v.T * j_v + j_w.T * (r_body * inertia * r_body.T) * j_w
        V -= mass * (g.T * p_c)[0, 0]
        arm = _param(j.armature, f"a_{idx}", numeric, table)
        M[k, k] += arm
    G = sp.Matrix([sp.diff(V, qi) for qi in q])
    C = christoffel(M, q, qd)
    return Equations(robot.name, tuple(j.name for j in robot.joints), q, qd, M, C, G, table, False,
                     tuple(entry_names(n)))


def christoffel(M: sp.Matrix, q, qd) -> sp.Matrix:
    """C_kj = Σ_i c_ijk q̇_i, c_ijk = ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j - ∂M_ij/∂q_k)."""
    n = len(q)
    C = sp.zeros(n, n)
    for k in range(n):
        for j in range(n):
            C[k, j] = sum(sp.Rational(1, 2) * (sp.diff(M[k, j], q[i]) + sp.diff(M[k, i], q[j]) - sp.diff(M[i, j], q[k]))
                          * qd[i] for i in range(n))
    return C


def entry_names(n: int) -> list[str]:
    return [f"{m}[{r},{c}]" for m in ("M", "C") for r in range(n) for c in range(n)] + [f"G[{r}]" for r in range(n)]


def _entries(eq: Equations) -> list[sp.Expr]:
    return list(eq.M) + list(eq.C) + list(eq.G)


def simplify_entry(expr: sp.Expr) -> sp.Expr:
    """trigsimp first (the Lagrange terms are sums of sin² + cos²), then a full simplify."""
    return sp.simplify(sp.trigsimp(sp.expand(expr)))


def _worker(exprs: list[sp.Expr], out: "mp.Queue") -> None:
    for k, e in enumerate(exprs):
        out.put((k, simplify_entry(e)))


def simplified(eq: Equations, budget: float) -> Equations:
    """eq with its entries simplified in a child process for at most `budget` seconds in all.

    Entries not done by then stay as derived (and are listed in .unsimplified). The work is in
    a process because SymPy's simplify cannot be interrupted otherwise.
    """
    exprs = _entries(eq)
    done: dict[int, sp.Expr] = {}
    if budget > 0:
        ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else mp.get_context()
        out: mp.Queue = ctx.Queue()
        proc = ctx.Process(target=_worker, args=(exprs, out), daemon=True)
        proc.start()
        deadline = time.monotonic() + budget
        while len(done) < len(exprs):
            left = deadline - time.monotonic()
            if left <= 0:
                break
            try:
                k, e = out.get(timeout=min(left, 0.5))
                done[k] = e
            except queue.Empty:
                if not proc.is_alive() and out.empty():
                    break
        if proc.is_alive():
            proc.terminate()
        proc.join(timeout=5)
    final = [done.get(k, e) for k, e in enumerate(exprs)]
    n = len(eq.q)
    names = entry_names(n)
    M = sp.Matrix(n, n, final[: n * n])
    C = sp.Matrix(n, n, final[n * n : 2 * n * n])
    G = sp.Matrix(n, 1, final[2 * n * n :])
    left_out = tuple(names[k] for k in range(len(exprs)) if k not in done)
    return Equations(eq.robot, eq.joint_names, eq.q, eq.qd, M, C, G, eq.parameters, not left_out, left_out)


# --------------------------------------------------------------------------- output


def _matrix_latex(name: str, mat: sp.Matrix) -> str:
    return f"{name} = " + sp.latex(mat, mat_delim="", mat_str="bmatrix")


def to_latex(eq: Equations) -> str:
    """A LaTeX fragment (amsmath): the three matrices, one display each."""
    lines = [f"% {eq.robot}: M(q), C(q, \\dot q), G(q) by smcgen equations (docs/equations.md §1)"]
    if not eq.simplified:
        lines.append(f"% not simplified within the time budget: {', '.join(eq.unsimplified)}")
    for label, mat in (("M(q)", eq.M), ("C(q, \\dot q)", eq.C), ("G(q)", eq.G)):
        lines.append("\\begin{equation*}\n" + _matrix_latex(label, mat) + "\n\\end{equation*}")
    return "\n".join(lines)


def to_markdown(eq: Equations) -> str:
    """Markdown with $$ math blocks, the joint symbols and the parameter values."""
    out = [f"# {eq.robot}: M(q), C(q, q̇), G(q)", ""]
    out.append("Joint variables: " + ", ".join(f"${sp.latex(s)}$ = {name}" for s, name in zip(eq.q, eq.joint_names)))
    out.append("")
    if eq.parameters:
        out += ["| symbol | value in the robot file |", "|---|---|"]
        out += [f"| ${sp.latex(s)}$ | {v:.10g} |" for s, v in eq.parameters.items()]
        out.append("")
    if eq.simplified:
        out.append("All entries simplified.")
    else:
        out.append(f"**Not simplified within the time budget** (given as derived): {', '.join(eq.unsimplified)}.")
    out.append("")
    for title, label, mat in (("Mass matrix", "M(q)", eq.M), ("Coriolis matrix (Christoffel symbols)", "C(q, \\dot q)", eq.C),
                              ("Gravity", "G(q)", eq.G)):
        out += [f"## {title}", "", "$$", _matrix_latex(label, mat), "$$", ""]
    return "\n".join(out)
