"""smcgen fmu: the two co-simulation FMUs, validated and run with fmpy (issue 22).

Each FMU is exported once per module. The checks: fmpy.validation finds nothing (FMI 2 and 3);
the archives are byte-identical when exported twice; the controller FMU gives the Python
binding's outputs bit for bit (same C), also across a tunable-parameter change and NaN inputs;
a communication step that is not a whole number of samples is refused; the closed loop of the
two FMUs, exchanging u and y every T_s through the master below, reproduces the reference
simulator (smcgen.sim.simulate: DOP853, what `smcgen simulate` runs) on A1, B1 and the UR5.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest
from click.testing import CliRunner
from robots import EXAMPLES, PNEUMATIC_LEG

import smcgen
from smcgen.cli import main
from smcgen.fmu import export
from smcgen.sim import Sine, simulate
from smcgen.sim.references import at

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.fmi3 import FMU3Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

RNG_SEED = 20261224


class Unit:
    """One FMU instance through fmpy's low-level API, FMI 2 or 3, by variable name.

    start: {name: value} set in initialization mode (parameters, q0). log: FMI 3 messages land here.
    """

    def __init__(self, path: Path, start: dict[str, float] | None = None) -> None:
        md = read_model_description(str(path))
        self.fmi = 3 if md.fmiVersion.startswith("3") else 2
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.log: list[str] = []
        cls = FMU3Slave if self.fmi == 3 else FMU2Slave
        self.slave = cls(guid=md.guid, unzipDirectory=extract(str(path)),
                         modelIdentifier=md.coSimulation.modelIdentifier, instanceName=path.stem)
        if self.fmi == 3:
            self.slave.instantiate(logMessage=lambda env, status, category, message: self.log.append(message.decode()))
        else:
            self.slave.instantiate()
            self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        for name, value in (start or {}).items():
            self.set([name], [value])
        self.slave.exitInitializationMode()

    def names(self, block: str, size: int) -> list[str]:
        return [f"{block}[{k + 1}]" for k in range(size)]

    def set(self, names: list[str], values: Any) -> None:
        fn = self.slave.setFloat64 if self.fmi == 3 else self.slave.setReal
        fn([self.vr[n] for n in names], [float(v) for v in values])

    def get(self, names: list[str]) -> np.ndarray:
        fn = self.slave.getFloat64 if self.fmi == 3 else self.slave.getReal
        return np.array(fn([self.vr[n] for n in names]))

    def status(self) -> int:
        fn = self.slave.getInt32 if self.fmi == 3 else self.slave.getInteger
        return int(fn([self.vr["status"]])[0])

    def step(self, t: float, h: float) -> None:
        self.slave.doStep(t, h)

    def close(self) -> None:
        self.slave.terminate()
        self.slave.freeInstance()


class FmuStep:
    """The controller FMU as a step callable (y, ref) -> u, for smcgen.sim.simulate."""

    def __init__(self, path: Path, n: int, ny: int, sample_time: float) -> None:
        self.unit, self.n, self.ny, self.Ts, self.k = Unit(path), n, ny, sample_time, 0
        self.y, self.ref, self.u = (self.unit.names(b, s) for b, s in (("y", ny), ("ref", 4 * n), ("u", n)))

    def __call__(self, y: np.ndarray, ref: np.ndarray) -> np.ndarray:
        self.unit.set(self.y, y)
        self.unit.set(self.ref, ref)
        self.unit.step(self.k * self.Ts, self.Ts)
        self.k += 1
        return self.unit.get(self.u)


def cosimulate(controller: Path, plant: Path, reference: Callable, duration: float, n: int, ny: int,
               sample_time: float, q0: np.ndarray, plant_start: dict[str, float] | None = None,
               ) -> tuple[np.ndarray, np.ndarray]:
    """The master: at t_k read the plant's y, step the controller on it, hand its u to the plant,
    step the plant over [t_k, t_k + T_s]. Returns q (N, n) and u (N, n) at the samples.
    plant_start: more start values of the plant (its parameters p by name)."""
    start = {f"q0[{j + 1}]": q0[j] for j in range(n)} | (plant_start or {})
    ctl, pl = FmuStep(controller, n, ny, sample_time), Unit(plant, start)
    y_names, u_names = pl.names("y", ny), pl.names("u", n)
    samples = int(round(duration / sample_time)) + 1
    q, u = np.zeros((samples, n)), np.zeros((samples, n))
    for k in range(samples):
        y = pl.get(y_names)
        q[k] = y[:n]
        u[k] = ctl(y, np.concatenate(at(reference, k * sample_time, n)))
        if k < samples - 1:
            pl.set(u_names, u[k])
            pl.step(k * sample_time, sample_time)
    ctl.unit.close()
    pl.close()
    return q, u


@pytest.fixture(scope="module")
def leg_fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[int, Any]:
    """The leg's two FMUs for FMI 2 and FMI 3."""
    return {fmi: export(PNEUMATIC_LEG, tmp_path_factory.mktemp(f"leg-fmi{fmi}"), fmi=fmi) for fmi in (2, 3)}


@pytest.fixture(scope="module")
def leg(builds: Any) -> tuple[Any, Any]:
    """The leg's model and its Python binding (the session's shared build)."""
    return builds.model("pneumatic_leg"), builds.controller("pneumatic_leg")


@pytest.mark.parametrize("fmi", [2, 3])
def test_fmpy_validation_finds_nothing_and_fmpy_runs_both(leg_fmus: dict[int, Any], fmi: int) -> None:
    for path in (leg_fmus[fmi].controller, leg_fmus[fmi].plant):
        assert validate_fmu(str(path)) == [], path.name
        result = fmpy.simulate_fmu(str(path), stop_time=0.01)
        assert result["time"][-1] == pytest.approx(0.01)
        md = read_model_description(str(path))
        assert md.fmiVersion == f"{fmi}.0" and md.coSimulation is not None


def test_archives_are_reproducible(leg_fmus: dict[int, Any], tmp_path: Path) -> None:
    again = export(PNEUMATIC_LEG, tmp_path, fmi=3)
    for first, second in ((leg_fmus[3].controller, again.controller), (leg_fmus[3].plant, again.plant)):
        assert first.read_bytes() == second.read_bytes(), first.name  # the compiled binary included
        with zipfile.ZipFile(first) as zf:
            infos = zf.infolist()
        names = [i.filename for i in infos]
        assert names == sorted(names)
        assert {i.date_time for i in infos} == {(1980, 1, 1, 0, 0, 0)}
        assert {i.external_attr >> 16 for i in infos} == {0o100644}
        assert f"binaries/x86_64-linux/{first.stem}.so" in names and "sources/buildDescription.xml" in names


@pytest.mark.parametrize("cc", ["gcc", "clang"])
def test_wrappers_compile_without_warnings(leg_fmus: dict[int, Any], leg_rig: Any, tmp_path: Path, cc: str) -> None:
    """The FMI wrappers (both kinds, FMI 2 and 3, and the plant on the rig) under the project's
    strict flags, both compilers (the export itself compiles with them and -Werror under cc)."""
    from c_support import require, run

    from smcgen.fmu.context import FMU_CFLAGS

    compiler = require(cc)
    units = [(fmi, path) for fmi, fmus in leg_fmus.items() for path in (fmus.controller, fmus.plant)]
    for k, (fmi, path) in enumerate(units + [(fmi, fmus.plant) for fmi, fmus in leg_rig[1].items()]):
        folder = tmp_path / f"{path.stem}-{fmi}-{k}"
        with zipfile.ZipFile(path) as zf:
            zf.extractall(folder)
        wrapper = next((folder / "sources").glob("*_fmi?.c"))
        proc = run([compiler, *FMU_CFLAGS, "-Isources", "-c", wrapper.relative_to(folder), "-o", "w.o"],
                   cwd=folder)
        assert proc.returncode == 0 and proc.stderr == "", (wrapper.name, proc.stderr)


def test_the_sources_rebuild_the_binary(leg_fmus: dict[int, Any], tmp_path: Path) -> None:
    """FMPy's build from the archive's sources alone (FMI 3: buildDescription.xml; FMI 2:
    <SourceFiles>) gives a binary that computes what the shipped one does."""
    import shutil

    from c_support import require
    from fmpy.build import build_platform_binary

    require("cmake")

    cases = [(leg_fmus[3].controller, {"y[1]": 0.1, "ref[3]": 0.2}, "u[1]"),
             (leg_fmus[2].plant, {"u[1]": 0.01, "u[2]": -0.02}, "y[1]")]
    for path, start, name in cases:
        folder = Path(extract(str(path), unzipdir=str(tmp_path / path.stem)))
        shutil.rmtree(folder / "binaries")
        build_platform_binary(str(folder.resolve()))
        shipped = fmpy.simulate_fmu(str(path), stop_time=0.05, start_values=start)
        rebuilt = fmpy.simulate_fmu(str(folder), stop_time=0.05, start_values=start)
        assert np.any(shipped[name] != 0.0)
        np.testing.assert_allclose(rebuilt[name], shipped[name], rtol=1e-12, atol=1e-15)


def test_structured_names_units_and_descriptions(leg_fmus: dict[int, Any], leg: tuple[Any, Any]) -> None:
    _, ctl = leg
    md = read_model_description(str(leg_fmus[3].controller))
    var = {v.name: v for v in md.modelVariables}
    assert (var["y[1]"].causality, var["y[1]"].unit, var["y[1]"].description) == ("input", "rad", "measured q hip")
    assert var["ref[8]"].unit == "rad/s^3"
    assert var["u[2]"].causality == "output" and var["u[2]"].unit == "A"
    assert var["status"].type == "Int32" and var["status"].causality == "output"
    for name in ctl.params.names():
        values = getattr(ctl.params, name)
        for k, value in enumerate(values):
            v = var[f"{name}[{k + 1}]"]
            assert (v.causality, v.variability) == ("parameter", "tunable")
            assert float(v.start) == value
    plant = {v.name: v for v in read_model_description(str(leg_fmus[3].plant)).modelVariables}
    assert plant["x[5]"].unit == "N m" and plant["mass[2]"].description.endswith("(knee)")
    assert plant["step"].variability == "fixed" and float(plant["step"].start) == 0.0005


def _inputs(rng: np.random.Generator, steps: int, ny: int, nref: int) -> tuple[np.ndarray, np.ndarray]:
    return rng.uniform(-0.3, 0.3, (steps, ny)), rng.uniform(-0.3, 0.3, (steps, nref))


def _same_steps(path: Path, ctl: Any, steps: int, bad: tuple[int, ...] = (70, 71)) -> None:
    """Step the controller FMU at `path` and the binding `ctl` on the same seeded random inputs
    (NaN / inf at the samples `bad`, a gain and a limit changed at sample 40 on both sides, as
    ctl.params writes them) and require the same bits of u, s (and xhat) and the same status."""
    n, ny, nref, Ts = ctl.n, ctl.ny, ctl.nref, ctl.sample_time
    ys, refs = _inputs(np.random.default_rng(RNG_SEED), steps, ny, nref)
    ys[bad[0], ny - 1] = np.nan  # a bad measurement: BAD_INPUT, the command held
    refs[bad[1], 0] = np.inf
    ctl.reset()
    unchanged = np.array([ctl.step(y, r) for y, r in zip(ys, refs)], dtype=float)  # no parameter change
    fmu = FmuStep(path, n, ny, Ts)
    xhat = fmu.unit.names("xhat", 3 * n) if ctl.observer is not None else []
    ctl.reset()
    defaults = ctl.params.as_dict()
    bits = lambda a: np.asarray(a, dtype=float).tobytes()  # noqa: E731 (float builds: widened exactly)
    commands = []
    try:
        for k in range(steps):
            if k == 40:  # tunable between steps, like writing ctl.params
                fmu.unit.set(["K[1]", "u_max[2]"], [2.5, 0.05])
                ctl.params.K[0], ctl.params.u_max[1] = 2.5, 0.05
            held = fmu.unit.get(fmu.u)
            u = fmu(ys[k], refs[k])
            expected = ctl.step(ys[k], refs[k])
            commands.append(u)
            assert bits(u) == bits(expected), k
            assert bits(fmu.unit.get(fmu.unit.names("s", n))) == bits(ctl.s), k
            if xhat:
                assert bits(fmu.unit.get(xhat)) == bits(ctl.xhat), k
            assert fmu.unit.status() == ctl.status, k
            if k in bad:
                assert ctl.status & smcgen.STATUS_BAD_INPUT
                assert np.array_equal(u, held)  # held, and no FMU error
        # The change acted: the commands after it are not those of the run without it.
        assert np.array_equal(np.array(commands)[:40], unchanged[:40])
        assert not np.array_equal(np.array(commands)[40:], unchanged[40:])
    finally:
        for name, value in defaults.items():
            setattr(ctl.params, name, value)
        fmu.unit.close()


@pytest.mark.parametrize("fmi", [2, 3])
def test_controller_fmu_equals_the_binding_bit_for_bit(leg_fmus: dict[int, Any], leg: tuple[Any, Any],
                                                       fmi: int) -> None:
    """Random inputs, a gain and a limit changed mid-run, NaN inputs: the same bits."""
    _, ctl = leg
    _same_steps(leg_fmus[fmi].controller, ctl, 120)


def test_float_and_observer_controller_fmus_equal_their_bindings(builds: Any, tmp_path_factory: Any) -> None:
    """--precision float (the FMU's Float64 variables rounded to float on the way in, as the
    binding rounds its numpy inputs) and the observer's xhat outputs (A2)."""
    from c_support import float_controller

    single = export(PNEUMATIC_LEG, tmp_path_factory.mktemp("leg-float"), fmi=3, precision="float")
    _same_steps(single.controller, float_controller(builds, tmp_path_factory, "pneumatic_leg"), 80)
    observer = export(builds.path("pneumatic_leg_observer"), tmp_path_factory.mktemp("leg-observer"), fmi=3)
    _same_steps(observer.controller, builds.controller("pneumatic_leg_observer"), 80)


@pytest.mark.parametrize("fmi", [2, 3])
def test_step_not_a_multiple_of_the_sample_is_refused(leg_fmus: dict[int, Any], leg: tuple[Any, Any],
                                                      fmi: int) -> None:
    _, ctl = leg
    fmu = FmuStep(leg_fmus[fmi].controller, ctl.n, ctl.ny, ctl.sample_time)
    Ts = ctl.sample_time
    y, ref = _inputs(np.random.default_rng(RNG_SEED + 1), 1, ctl.ny, ctl.nref)
    fmu.unit.set(fmu.y, y[0])
    fmu.unit.set(fmu.ref, ref[0])
    before = fmu.unit.get(fmu.unit.names("s", ctl.n))
    with pytest.raises(FMICallException) as err:
        fmu.unit.step(0.0, 1.5 * Ts)
    assert err.value.status == 3  # fmi2Error, fmi3Error
    if fmi == 3:  # (FMPy's FMI 2 logger prints instead)
        assert "not a positive whole number of controller samples" in fmu.unit.log[-1]
    assert np.array_equal(fmu.unit.get(fmu.unit.names("s", ctl.n)), before)  # nothing ran
    # Two samples in one communication step: two steps on the held inputs.
    fmu.unit.step(0.0, 2 * Ts)
    ctl.reset()
    ctl.step(y[0], ref[0])
    expected = ctl.step(y[0], ref[0])
    assert fmu.unit.get(fmu.u).tobytes() == np.asarray(expected, dtype=float).tobytes()
    fmu.unit.close()


def _closed_loop(model: Any, controller: Any, fmus: Any, duration: float, q0: np.ndarray,
                 factors: dict[str, list[float]] | None = None) -> float:
    """max |q_FMU - q_reference| [rad] over the run, after checking the loop really tracks.
    factors: per-joint factors on the plant's parameters (robot.plant.params), set into the
    plant FMU by name."""
    reference = Sine(0.2, np.pi)
    Ts = float(model.description.controller.sample_time)
    ny = len(model.plant.measured) * model.n
    p = model.plant.params(factors=factors) if factors else model.plant.defaults
    start = {}
    for name, (offset, size) in model.plant.layout.offsets().items():
        changed = [k for k in range(size) if p[offset + k] != model.plant.defaults[offset + k]]
        start |= {f"{name}[{k + 1}]": p[offset + k] for k in changed}
    traj = simulate(model, controller, reference, duration, q0=q0, params=p)
    q, u = cosimulate(fmus.controller, fmus.plant, reference, duration, model.n, ny, Ts, q0, start)
    assert q.shape == traj.q.shape
    assert np.max(np.abs(traj.u)) > 0.0 and np.max(np.abs(traj.q - q0)) > 1e-3  # the loop moved
    return float(np.max(np.abs(q - traj.q)))


def test_closed_loop_reproduces_simulate_on_a1(leg_fmus: dict[int, Any], leg: tuple[Any, Any]) -> None:
    # The plant FMU integrates by RK4 in steps of T_s/2 (default): on A1 it agrees with DOP853
    # (rtol 1e-10) to about 4e-11 rad over 1 s; the issue asks for 1e-6 rad.
    model, ctl = leg
    err = _closed_loop(model, ctl, leg_fmus[2], 0.6, np.array([0.1, -0.2]))
    assert err <= 1e-9


def test_plant_parameters_by_name_act_like_simulate_params(leg_fmus: dict[int, Any], leg: tuple[Any, Any]) -> None:
    """Masses and the actuators' J set into the plant FMU by name = simulate(params=p) with the
    same vector (parameter errors between plant and controller, as smcgen simulate's factors)."""
    model, ctl = leg
    err = _closed_loop(model, ctl, leg_fmus[3], 0.3, np.array([0.05, 0.1]), {"mass": [1.3, 0.8], "J": [0.9, 1.2]})
    assert err <= 1e-9


@pytest.mark.parametrize("name, tol", [("hydraulic_arm", 1e-7), ("ur5_pneumatic", 1e-9)], ids=["B1", "UR5"])
def test_closed_loop_reproduces_simulate(builds: Any, tmp_path: Path, name: str, tol: float) -> None:
    """B1's hydraulic chain is the stiffest: RK4 at T_s/2 is within about 2e-8 rad of DOP853 there
    (1e-9 rad at T_s/4, docs/fmu.md). The model and binding are the session's shared builds."""
    fmus = export(builds.path(name), tmp_path)
    assert validate_fmu(str(fmus.controller)) == [] and validate_fmu(str(fmus.plant)) == []
    err = _closed_loop(builds.model(name), builds.controller(name), fmus, 0.3, np.zeros(builds.model(name).n))
    assert err <= tol


def test_plant_step_option_sets_the_integrator(leg_fmus: dict[int, Any], leg: tuple[Any, Any]) -> None:
    """--plant-step is the plant FMU's `step` start value (default T_s/2, the batch simulator's);
    open loop under a constant command, `step` = T_s/10 set at initialisation is closer to DOP853
    than the default (RK4 is of fourth order)."""
    from smcgen.emit.render import render
    from smcgen.fmu.build import DEFAULT_SUBSTEPS, fmu_files, plant_step_of
    from smcgen.fmu.context import plant_context
    from smcgen.pipeline import plan_of
    from smcgen.sim.batch import DEFAULT_SUBSTEPS as BATCH_SUBSTEPS

    model, _ = leg
    assert DEFAULT_SUBSTEPS == BATCH_SUBSTEPS
    plan = plan_of(model)
    assert plant_step_of(plan, None) == plan.sample_time / 2 and plant_step_of(plan, 1e-4) == 1e-4
    text = fmu_files(plant_context(plan, 3, 1e-4, False), render(plan))["modelDescription.xml"]
    assert 'name="step" valueReference' in text and 'start="0.0001" unit="s"' in text
    command = np.array([0.4, -0.3])
    traj = simulate(model, lambda y, ref: command, Sine(0.2, np.pi), 0.3)
    errors = []
    for start in ({}, {"step": 1e-4}):
        plant = Unit(leg_fmus[3].plant, start)
        plant.set(plant.names("u", 2), command)
        q = [plant.get(plant.names("x", 2))]
        for k in range(len(traj.t) - 1):
            plant.step(k * traj.sample_time, traj.sample_time)
            q.append(plant.get(plant.names("x", 2)))
        plant.close()
        errors.append(float(np.max(np.abs(np.array(q) - traj.q))))
    assert np.max(np.abs(traj.q)) > 0.05  # it moved
    assert errors[1] < errors[0] / 10, errors


def test_the_example_script_closes_the_loop(leg_fmus: dict[int, Any]) -> None:
    """examples/fmu_cosim.py's master (docs/fmu.md) on the module's FMUs, a short run: the same
    trajectory as this module's own master."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("fmu_cosim", EXAMPLES / "fmu_cosim.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    run = example.cosimulate(leg_fmus[3].controller, leg_fmus[3].plant, 0.2)
    q, u = cosimulate(leg_fmus[3].controller, leg_fmus[3].plant, Sine(0.2, np.pi), 0.2, 2, 6, 1e-3, np.zeros(2))
    assert np.array_equal(run["q"], q) and np.array_equal(run["u"], u)


def test_cli_errors_are_one_line(tmp_path: Path) -> None:
    runner = CliRunner()
    bad = runner.invoke(main, ["fmu", str(PNEUMATIC_LEG), "--out", str(tmp_path), "--plant-step", "0"])
    assert bad.exit_code == 2 and bad.output.count("\n") == 1 and "plant step" in bad.output
    missing = runner.invoke(main, ["fmu", str(tmp_path / "nope.yaml"), "--out", str(tmp_path)])
    assert missing.exit_code == 2 and missing.output.startswith("error: ") and missing.output.count("\n") == 1
    assert list(tmp_path.glob("*.fmu")) == []


def test_a_failed_export_leaves_the_previous_fmus(leg_fmus: dict[int, Any], tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    import shutil

    from smcgen.errors import BuildError

    out = tmp_path / "out"
    out.mkdir()
    for path in (leg_fmus[3].controller, leg_fmus[3].plant):
        shutil.copy(path, out / path.name)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    monkeypatch.setenv("CC", "false")  # a compiler that fails
    with pytest.raises(BuildError):
        export(PNEUMATIC_LEG, out, fmi=3, precision="float")
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # no staging folder left either


def test_a_file_without_a_controller_is_refused(tmp_path: Path) -> None:
    import yaml

    data = yaml.safe_load(PNEUMATIC_LEG.read_text(encoding="utf-8"))
    del data["controller"]
    for key in ("scenario", "requirements", "uncertainty"):
        data.pop(key, None)
    model_only = tmp_path / "leg_model.yaml"
    model_only.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    proc = CliRunner().invoke(main, ["fmu", str(model_only), "--out", str(tmp_path / "out")])
    assert proc.exit_code == 2 and proc.output.count("\n") == 1 and "no controller section" in proc.output



# The leg on a rig (docs/rig.md): 100 Hz ζ 0.7 valve, a one-sample delay, 2^14-count encoders and the
# docs' rig friction (about 2 % of the leg's torques).
# Per joint (docs/rig.md): a second-order valve on the hip, a first-order one on the knee; their
# own delays; an encoder on the hip only (the knee's q exact).
LEG_RIG = """
rig:
  valve: {frequency: [100, null], damping: [0.7, null], time_constant: [null, 0.004]}
  delay: [0.001, 0.0015]
  encoder: {counts: [16384, null]}
  friction: {coulomb: [0.0186, 0.0064], stribeck: [0.0279, 0.0096], stribeck_velocity: 0.05}
"""


@pytest.fixture(scope="module")
def leg_rig(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[int, Any]]:
    """The leg's file with LEG_RIG, and its FMUs for FMI 2 and FMI 3."""
    folder = tmp_path_factory.mktemp("leg-rig")
    path = folder / "pneumatic_leg.yaml"
    path.write_text(Path(PNEUMATIC_LEG).read_text() + LEG_RIG)
    return path, {fmi: export(path, folder / f"fmi{fmi}", fmi=fmi) for fmi in (2, 3)}


@pytest.mark.parametrize("fmi", [2, 3])
def test_plant_fmu_on_the_rig_reproduces_the_batch(leg: tuple[Any, Any], leg_rig: Any, fmi: int) -> None:
    """The plant FMU with the file's rig, in the closed loop of the two FMUs, = the C batch
    simulator with the same rig and RK4 steps (T_s/2) (the same C functions: to the last bit
    here); and clearly not the ideal loop."""
    from smcgen.rig import rig_of
    from smcgen.sim import simulate_batch

    model, ctl = leg
    path, fmus = leg_rig[0], leg_rig[1][fmi]
    assert validate_fmu(str(fmus.plant)) == [] and validate_fmu(str(fmus.controller)) == []
    rig = rig_of(smcgen.load(path).description)
    assert rig.valve.order == (2, 1) and list(rig.delay) == [0.001, 0.0015] and rig.coulomb is not None
    assert rig.encoder_step[0] > 0 and rig.encoder_step[1] == 0.0
    md = {v.name: v.start for v in read_model_description(str(fmus.plant)).modelVariables}
    assert float(md["rig_coulomb[1]"]) == 0.0186  # the rig's friction is the plant's start value
    reference, Ts, duration, q0 = Sine(0.2, np.pi), 0.001, 0.4, np.array([0.1, -0.2])
    ny = len(model.plant.measured) * model.n
    q, u = cosimulate(fmus.controller, fmus.plant, reference, duration, model.n, ny, Ts, q0)
    batch = simulate_batch(ctl, reference, duration, q0=q0, rig=rig, substeps=2, record=("q", "u", "y"))
    ideal = simulate_batch(ctl, reference, duration, q0=q0, substeps=2)
    measured = batch.y[0][:, :model.n]  # the encoder's q, what the FMU's y[1..n] reads
    assert q.shape == measured.shape
    assert np.max(np.abs(batch.q[0] - q0)) > 1e-2  # the loop moved
    assert np.max(np.abs(measured[:, 0] - batch.q[0][:, 0])) > 0.0  # the encoder quantised the hip
    assert np.array_equal(measured[:, 1], batch.q[0][:, 1])  # and not the knee
    assert np.max(np.abs(q - measured)) <= 1e-9
    assert np.max(np.abs(u - batch.u[0])) <= 1e-9
    assert np.max(np.abs(ideal.q[0] - batch.q[0])) > 1e-3  # the rig changes the run (by 0.09 rad)
