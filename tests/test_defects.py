"""Small defects found after issues 21-23 landed, each with the test that found it.

- smcgen's modules import each other in no cycle (description/estimated.py and checks.py did).
- A generated folder given by a relative path compiles, links and loads (the link ran in build/
  with paths relative to the caller's directory), and so does its stack-usage report.
"""

from __future__ import annotations

import ast
import re
import shutil
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from robots import ROOT

import smcgen
from smcgen import naming
from smcgen.analysis.robustness import CampaignResult, text_report
from smcgen.analysis.robustness.spec import SampleResult
from smcgen.analysis.uncertainty import applies, campaign_factors, half_widths, uncertain_names
from smcgen.verify import bounds

PACKAGE = ROOT / "smcgen"


def _modules() -> dict[str, tuple[Path, bool]]:
    """Dotted name -> (file, is a package's __init__) of every smcgen module."""
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        package = parts[-1] == "__init__"
        out[".".join(parts[:-1] if package else parts)] = (path, package)
    return out


def _imports(name: str, path: Path, package: bool, modules: dict[str, tuple[Path, bool]]) -> set[str]:
    """The smcgen modules (not packages) that a module imports at module level (function-level
    imports are deliberate late bindings and are left out)."""
    deps = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.ImportFrom):
            base = name.split(".") if package else name.split(".")[:-1]
            if node.level:
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                deps.add(sub if sub in modules else target)
        elif isinstance(node, ast.Import):
            deps.update(alias.name for alias in node.names)
    return {d for d in deps if d in modules and not modules[d][1] and d != name}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle_between_modules() -> None:
    """No two smcgen modules import each other, directly or around a loop."""
    modules = _modules()
    graph = {n: _imports(n, p, pkg, modules) for n, (p, pkg) in modules.items() if not pkg}
    assert len(graph) > 100
    assert _cycles(graph) == []
    assert "smcgen.description.perjoint" in graph["smcgen.description.estimated"]  # the graph is read


def test_the_cycle_finder_finds_a_cycle() -> None:
    """The finder itself, on the cycle that was there (estimated <-> checks) and a longer one."""
    assert _cycles({"a": {"b"}, "b": {"a"}, "c": {"a"}}) == [["a", "b"]]
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == [["a", "b", "c"]]


def test_a_relative_folder_builds_links_and_loads(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """load_controller("generated/<name>") from the folder above, on a fresh copy (no build/): the
    binding compiles, links and steps like the checked-in controller; stack_usage works on the same
    relative path."""
    robot = "pneumatic_leg"
    folder = Path(naming.GENERATED) / robot
    shutil.copytree(ROOT / folder, tmp_path / folder, ignore=shutil.ignore_patterns(naming.BUILD))
    monkeypatch.chdir(tmp_path)
    ctl = smcgen.load_controller(folder)  # a relative path, as a user types it
    u = ctl.step(np.array([0.1, -0.2, 0.0, 0.0, 0.0, 0.0]), np.zeros(8))  # y (3n,), ref (4n,), n = 2
    assert u.shape == (2,) and np.all(np.isfinite(u))
    assert ctl.status in (smcgen.STATUS_OK, smcgen.STATUS_SATURATED)
    assert np.any(u != 0.0)  # the law ran (a held command after reset is zero)
    frames = bounds.stack_usage(folder, robot)
    assert frames[f"{robot}_step"] > 0


@pytest.fixture(scope="module")
def panda_mixed():
    """The shipped mixed arm (pneumatic joints 1-3, torque 4-7), loaded once."""
    return smcgen.load(ROOT / "examples" / "panda_mixed.yaml")


def test_factors_act_where_the_plant_says(panda_mixed) -> None:
    """applies() agrees with the plant: a factor changes the plant's parameter vector exactly at
    the joints it is said to act on (checked one joint at a time, for every uncertain key)."""
    desc = panda_mixed.description
    mask = applies(desc)
    nominal = panda_mixed.plant.params()
    for name in uncertain_names(desc):
        for j in range(panda_mixed.n):
            f = np.ones(panda_mixed.n)
            f[j] = 1.5
            changed = not np.array_equal(panda_mixed.plant.params(factors={name: f}), nominal)
            assert changed == bool(mask[name][j]), (name, j)
    assert mask["J"].tolist() == [True] * 3 + [False] * 4


def test_robustness_report_gives_each_joint_its_own_factors(panda_mixed) -> None:
    """The text and JSON of a campaign on the mixed arm: J, B, E only at the pneumatic joints, the
    rigid body's factors everywhere."""
    desc = panda_mixed.description
    n = panda_mixed.n
    factors = campaign_factors(desc, 3, 2)
    zero = np.zeros(n)
    results = [SampleResult(i, np.full(n, 1e-3 * (i + 1)), zero, zero, zero, True) for i in range(2)]
    res = CampaignResult(
        robot=desc.name, samples=2, seed=3, runner="test", executor="local", uncertain=uncertain_names(desc),
        bounds=half_widths(desc), factors=factors, results=results, max_error_bound=None,
        success=np.array([True, True]), reasons=["", ""], applies=applies(desc),
    )
    worst = [line for line in text_report(res).splitlines() if line.startswith("  #")]
    assert len(worst) == 2
    for line in worst:
        for key in ("J", "B", "E"):
            values = re.search(rf"\b{key} \[([^]]*)\]", line)[1].split(", ")
            assert [v == "-" for v in values] == [False] * 3 + [True] * 4, (key, line)
        mass = re.search(r"\bmass \[([^]]*)\]", line)[1].split(", ")
        assert "-" not in mass and len(mass) == n
    uncertainty = next(x for x in text_report(res).splitlines() if x.startswith("uncertainty:"))
    assert "J ±[10, 10, 10, -, -, -, -] %" in uncertainty
    body = res.to_dict()
    assert body["worst"][0]["factors"]["E"][3:] == [None] * 4
    assert all(isinstance(v, float) for v in body["worst"][0]["factors"]["E"][:3])


def test_identification_torque_axes_have_units(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The measured-against-predicted figure labels its axes in N m (revolute) and N (prismatic)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from smcgen.identify.report import plots

    labels: dict[str, list[str]] = {}
    monkeypatch.setattr(Figure, "savefig", lambda fig, path, **kw: labels.__setitem__(
        Path(path).name, [ax.get_ylabel() for ax in fig.axes]))
    rng = np.random.default_rng(7)
    joints = [SimpleNamespace(name="hip", type="revolute"), SimpleNamespace(name="slide", type="prismatic")]
    # Y (samples, joints, parameters), so that Y @ pi is the predicted torque (samples, joints)
    data = SimpleNamespace(Y=rng.normal(size=(50, 2, 3)), q=np.zeros((50, 2)), dt=0.01,
                           tau=rng.normal(size=(50, 2)), torque_known=lambda j: True)
    ident = SimpleNamespace(pi=rng.normal(size=3), model=SimpleNamespace(description=SimpleNamespace(joints=joints)))
    plots(ident, [data], tmp_path)
    assert labels == {"torque_hip.png": ["joint torque [N m]", "residual [N m]"],
                      "torque_slide.png": ["joint torque [N]", "residual [N]"]}
