"""First-principles pneumatic joints (type: pneumatic_cylinder, issue 20 item 5), one actuator module.

Judged by tests/reference/cylinder.py (NumPy, from the specification: the two-branch orifice
law with its own constants, brentq, finite differences) and tests/reference/leg.py (the leg's
energies). The robot is examples/pneumatic_leg_cylinder.yaml, sized (case-studies.md A7) to
linearise to A1's J, B, E:

- the orifice law: both branches, their continuity at the critical ratio, reverse flow;
- the null point and the linearisation (J, B, E at q and over the range) against finite
  differences of the reference, and against A7's figures and A1's file;
- the plant: pressure rates against the reference; energy conserved with the valve sealed
  (P V^gamma per chamber too) and the gas's energy ledger with it open;
- the law's nominal model: the null-point J, B, E (scaled) or the position-dependent ones;
- closed loops (the generated C, batch): A1's controller on the cylinder plant matches the
  linear plant at A1's stroke; at ±0.8 rad the linearisation errs (measured for both options)
  and both laws still track. The C plant is the Python plant (reference integrator).
- validation: one clear line per bad value; smcgen check --json reports the linearisation.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml
from scipy.integrate import solve_ivp

import smcgen
from reference import leg as legref
from reference.cylinder import Cylinder
from robots import PNEUMATIC_LEG, PNEUMATIC_LEG_CYLINDER
from smcgen import actuators
from smcgen.actuators import pneumatic_cylinder as pc
from smcgen.analysis.check.report import linearisation as linearisation_check
from smcgen.sim import Sine, metrics, simulate, simulate_batch

SEED = 20
DATA = yaml.safe_load(PNEUMATIC_LEG_CYLINDER.read_text(encoding="utf-8"))
A1 = yaml.safe_load(PNEUMATIC_LEG.read_text(encoding="utf-8"))
REF = [Cylinder.of(j["actuator"]) for j in DATA["joints"]]
A1_JBE = [(j["actuator"]["J"], j["actuator"]["B"], j["actuator"]["E"]) for j in A1["joints"]]


@pytest.fixture(scope="module")
def robot():
    return smcgen.load(PNEUMATIC_LEG_CYLINDER)


def _gas(c: Cylinder) -> SimpleNamespace:
    return SimpleNamespace(gamma=c.gamma, gas_constant=c.r, temperature=c.T)


# --------------------------------------------------------------------------- the orifice law


def test_orifice_law_both_branches_and_reverse_flow():
    c = REF[0]
    gas, area, up = _gas(c), 3.0e-7, 6.0e5
    ratios = np.r_[np.linspace(0.05, 0.999999, 200), c.critical * (1 + np.array([-1e-9, 0.0, 1e-9]))]
    for x in ratios:
        ours = pc.orifice_flow(area, up, x * up, gas)
        assert ours == pytest.approx(c.flow(area, up, x * up), rel=1e-12)
        assert pc.orifice_flow(area, x * up, up, gas) == pytest.approx(-ours, rel=1e-12)  # from the higher pressure
    assert pc.orifice_flow(area, up, up, gas) == 0.0
    assert float(pc.critical_ratio(c.gamma)) == pytest.approx(c.critical, rel=1e-14)


def test_choked_and_unchoked_branches_meet_at_the_critical_ratio():
    """Sanville's two branches are one law: equal at x_cr, and the subsonic one peaks there (so the
    flow is continuous with a continuous slope in the downstream pressure)."""
    c = REF[0]
    gas, area, up = _gas(c), 3.0e-7, 6.0e5
    assert c.subsonic(area, up, c.critical * up) == pytest.approx(c.choked(area, up), rel=1e-13)
    h = 1e-6 * up
    slope = lambda x: (pc.orifice_flow(area, up, x * up + h, gas) - pc.orifice_flow(area, up, x * up - h, gas)) / (2 * h)
    scale = c.choked(area, up) / up  # flow per pascal
    assert abs(slope(c.critical * (1 + 1e-4))) < 1e-3 * scale  # flat where it meets the choked branch
    assert abs(slope(0.8)) > 0.3 * scale  # and not elsewhere
    assert slope(0.3) == 0.0  # choked: the downstream pressure does not matter


def test_valve_mass_balance_and_mirror():
    """Mass: what leaves the supply is what the chambers gain plus what reaches the exhaust; the
    valve is mirrored (chamber N at i sees what chamber P sees at -i); at the null point no chamber
    gains mass; past the clip the areas stop growing."""
    c, p = REF[0], SimpleNamespace(**{n: v for n, v in zip(pc.PHYSICAL_NAMES, (
        REF[0].D, REF[0].V0, REF[0].gamma, REF[0].r, REF[0].T, REF[0].Ps, REF[0].Pe, REF[0].au, REF[0].k))})
    rng = np.random.default_rng(SEED)
    for _ in range(50):
        i, pp, pn = rng.uniform(-0.03, 0.03), *rng.uniform(c.Pe, c.Ps, 2)
        mp, mn = pc.chamber_flows(p, i, pp, pn, c.i_max)
        wide, narrow = c.areas(i)
        supplied = c.flow(wide, c.Ps, pp) + c.flow(narrow, c.Ps, pn)
        exhausted = c.flow(narrow, pp, c.Pe) + c.flow(wide, pn, c.Pe)
        assert mp + mn == pytest.approx(supplied - exhausted, rel=1e-12)
        assert pc.chamber_flows(p, -i, pn, pp, c.i_max)[0] == pytest.approx(mn, rel=1e-12)
    p0 = c.null_pressure()
    assert all(abs(m) < 1e-9 * c.choked(c.au, c.Ps) for m in pc.chamber_flows(p, 0.0, p0, p0, c.i_max))
    # Beyond i_max (0.02 A) the opening areas stop at a_u + k i_max, beyond a_u / k (0.038 A) the
    # closing ones are shut: past both, more current changes nothing.
    assert c.au / c.k > c.i_max
    beyond = [pc.chamber_flows(p, i, p0, p0, c.i_max)[0] for i in (0.04, 0.05, 1.0)]
    assert beyond == pytest.approx([beyond[0]] * 3, rel=1e-14)
    assert pc.chamber_flows(p, 0.03, p0, p0, c.i_max)[0] < beyond[0] * (1 - 1e-3)  # P -> exhaust still open


# --------------------------------------------------------------------------- null point, linearisation


def test_null_point_and_linearisation_against_finite_differences():
    desc = smcgen.load_description(PNEUMATIC_LEG_CYLINDER)
    q = np.array([0.0, 0.2, -0.5, 0.8, -1.2])
    for joint, ref in zip(desc.joints, REF):
        ours = pc.linearise(joint, q)
        for k, qk in enumerate(q):
            fd = ref.linearised(qk)
            assert ours["P0"][k] == pytest.approx(fd["P0"], rel=1e-12)
            for name in ("J", "B", "E"):
                assert ours[name][k] == pytest.approx(fd[name], rel=2e-6), (joint.name, qk, name)
    # A7 prints P0 = 4.843 bar for 6 bar supply, 1.013 bar exhaust.
    assert REF[0].null_pressure() == pytest.approx(4.843e5, abs=50.0)


def test_sizing_linearises_to_a1():
    """A7's sizing: A1's J, B, E at the null point, within 1-3 % along A1's stroke (|q| <= 0.2)."""
    for ref, jbe in zip(REF, A1_JBE):
        for q, tol in ((0.0, 1e-3), (0.2, 0.03), (-0.2, 0.03)):
            lin = ref.linearised(q)
            for name, want in zip(("J", "B", "E"), jbe):
                assert lin[name] == pytest.approx(want, rel=tol), (q, name)


def test_law_nominal_null_point_and_position(robot):
    desc = robot.description
    nominal = actuators.true_nominal(desc)
    scale = A1["controller"]["nominal"]["scale"]
    params = robot.default_params()
    for k, (joint, ref) in enumerate(zip(desc.joints, REF)):
        kind = actuators.kind_of(joint)
        fd0 = ref.linearised(0.0)
        for name in ("J", "B", "E"):  # the run-time nominal: the null-point value x the file's factor
            assert params[name][k] == pytest.approx(fd0[name] * scale[name], rel=2e-6)
        position = SimpleNamespace(actuator=joint.actuator.model_copy(update={"linearisation": "position"}))
        for q in (0.0, 0.6, -1.1):
            fd = ref.linearised(q)
            b, e = kind.b_e(position, nominal[k], q, 0.3)
            assert (float(kind.input_gain(position, nominal[k], q, 1.0, 1.0)), float(b), float(e)) == pytest.approx(
                (fd["J"], fd["B"], fd["E"]), rel=2e-6)
            b, e = kind.b_e(joint, nominal[k], q, 0.3)  # null_point: the constants everywhere
            assert (float(kind.input_gain(joint, nominal[k], q, 1.0, 1.0)), float(b), float(e)) == pytest.approx(
                (fd0["J"], fd0["B"], fd0["E"]), rel=2e-6)


# --------------------------------------------------------------------------- the plant


def _states(rng: np.random.Generator, count: int) -> np.ndarray:
    """(count, 8): q in the range, qd, chamber pressures from below exhaust to above supply."""
    ps, pe = REF[0].Ps, REF[0].Pe
    return np.hstack([rng.uniform(-1.2, 1.2, (count, 2)), rng.uniform(-3, 3, (count, 2)),
                      rng.uniform(0.8 * pe, 1.05 * ps, (count, 4))])


def test_plant_pressure_rates_and_torque_against_reference(robot):
    rng = np.random.default_rng(SEED)
    plant, p = robot.plant, robot.plant.defaults
    assert [s for s, _ in plant.state[4:]] == ["P_p[hip]", "P_n[hip]", "P_p[knee]", "P_n[knee]"]
    for x in _states(rng, 60):
        u = rng.uniform(-0.03, 0.03, 2)  # beyond i_max too: the area clip
        xd = plant.rhs(x, u, p).full()[:, 0]
        tau = plant.signals(x, u, p)[3].full()[:, 0]
        for k, ref in enumerate(REF):
            pp, pn = x[4 + 2 * k], x[5 + 2 * k]
            want = ref.pressure_rates(x[k], x[2 + k], pp, pn, u[k])
            assert xd[4 + 2 * k : 6 + 2 * k] == pytest.approx(want, rel=1e-9, abs=1e-6)
            assert tau[k] == pytest.approx(ref.D * (pp - pn), rel=1e-12)


def test_rest_state_is_the_null_point_balancing_gravity(robot):
    q0 = np.array([0.4, -0.3])
    x0 = robot.plant.rest(q0, robot.plant.defaults).full()[:, 0]
    g = robot.G(q0)
    for k, ref in enumerate(REF):
        pp, pn = x0[4 + 2 * k], x0[5 + 2 * k]
        assert 0.5 * (pp + pn) == pytest.approx(ref.null_pressure(), rel=1e-12)
        assert ref.D * (pp - pn) == pytest.approx(g[k], rel=1e-12)


def _energy(leg: legref.Leg, x: np.ndarray, gamma: float) -> float:
    """Kinetic + potential + the gas's internal energy sum P V / (gamma - 1)."""
    q, qd = x[:2], x[2:4]
    gas = sum((x[4 + 2 * k] * (c.V0 + c.D * q[k]) + x[5 + 2 * k] * (c.V0 - c.D * q[k])) for k, c in enumerate(REF))
    return leg.kinetic_energy(q, qd) + leg.potential_energy(q) + gas / (gamma - 1.0)


def _integrate(robot, p: np.ndarray, x0: np.ndarray, u: np.ndarray, t_end: float):
    return solve_ivp(lambda _t, x: robot.plant.rhs(x, u, p).full()[:, 0], (0.0, t_end), x0, method="DOP853",
                     rtol=1e-11, atol=1e-9 * robot.plant.atol_scale, dense_output=True)


def test_sealed_chambers_conserve_energy_and_follow_the_isentrope(robot):
    """No orifice area and no friction: the leg swings on its two gas springs, the total
    energy is conserved and each chamber keeps P V^gamma (adiabatic, no mass exchanged)."""
    plant = robot.plant
    p = plant.params(values={"underlap_area": [0.0, 0.0], "valve_area_gain": [0.0, 0.0], "viscous": [0.0, 0.0]})
    leg = legref.Leg(legref.params_from_file(PNEUMATIC_LEG_CYLINDER))
    x0 = plant.rest(np.array([0.3, -0.4]), p).full()[:, 0]
    x0[4] += 2e4  # off balance: it swings
    sol = _integrate(robot, p, x0, np.zeros(2), 0.6)
    assert sol.success
    g = REF[0].gamma
    e0 = _energy(leg, x0, g)
    t = np.linspace(0.0, 0.6, 61)
    xs = sol.sol(t).T
    assert np.ptp(xs[:, 0]) > 0.01  # it moved
    for x in xs:
        assert _energy(leg, x, g) == pytest.approx(e0, rel=1e-9)
        for k, c in enumerate(REF):
            for j, v in ((4 + 2 * k, c.V0 + c.D * x[k]), (5 + 2 * k, c.V0 - c.D * x[k])):
                v0 = c.V0 + (1 if j % 2 == 0 else -1) * c.D * x0[k]
                assert x[j] * v**g == pytest.approx(x0[j] * v0**g, rel=1e-9)


def test_open_valve_energy_ledger(robot):
    """With the valve open: the change of total energy is the enthalpy brought in, gamma/(gamma-1)
    r T sum m_dot (reference flows), less the viscous dissipation, along the plant's own motion."""
    plant = robot.plant
    p = plant.defaults
    leg = legref.Leg(legref.params_from_file(PNEUMATIC_LEG_CYLINDER))
    x0 = plant.rest(np.array([0.1, 0.2]), p).full()[:, 0]
    u = np.array([0.004, -0.003])
    sol = _integrate(robot, p, x0, u, 0.2)
    g, rt = REF[0].gamma, REF[0].r * REF[0].T
    t = np.linspace(0.0, 0.2, 4001)
    xs = sol.sol(t).T
    power = []
    for x in xs:
        flows = sum(sum(c.mass_flows(u[k], x[4 + 2 * k], x[5 + 2 * k])) for k, c in enumerate(REF))
        power.append(g / (g - 1.0) * rt * flows - float(leg.p.viscous @ x[2:4] ** 2))
    gained = float(np.sum(0.5 * (np.array(power[1:]) + power[:-1]) * np.diff(t)))
    change = _energy(leg, xs[-1], g) - _energy(leg, x0, g)
    assert abs(change) > 0.1  # the ledger is not trivially zero (0.36 J)
    assert change == pytest.approx(gained, rel=1e-5)


# --------------------------------------------------------------------------- closed loops (generated C)


@pytest.fixture(scope="module")
def position_ctl(tmp_path_factory):
    """The example with the position-dependent nominal model on both joints."""
    data = yaml.safe_load(PNEUMATIC_LEG_CYLINDER.read_text(encoding="utf-8"))
    for j in data["joints"]:
        j["actuator"]["linearisation"] = "position"
    data["name"] = "leg_cylinder_position"
    folder = tmp_path_factory.mktemp("cylinder-position")
    path = folder / "leg_cylinder_position.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return smcgen.load_controller(smcgen.build(path, out=folder / "out"))


def _run(ctl, amplitude: float, duration: float = 3.0, record=("q", "u")):
    return simulate_batch(ctl, Sine(amplitude, np.pi), duration, runs=1, record=record)


def test_small_stroke_closed_loop_matches_the_linear_plant(builds):
    """A1 (0.2 sin(pi t), 3 s): the same law on the cylinder plant and on A1's linear plant."""
    lin, cyl = _run(builds.controller("pneumatic_leg"), 0.2), _run(builds.controller("pneumatic_leg_cylinder"), 0.2)
    e_lin, e_cyl = metrics(lin, after=1.0).max_error[0], metrics(cyl, after=1.0).max_error[0]  # (n,)
    assert np.all(e_cyl <= 0.002)  # A1's requirement, 1 % of the amplitude
    assert e_cyl == pytest.approx(e_lin, rel=0.05)
    # A7's independent first-principles plant (case-studies.md, its table): 0.40 / 0.09 % of the amplitude.
    assert np.round(e_cyl / 0.2 * 100, 2).tolist() == [0.40, 0.09]
    after = lin.t >= 1.0
    gap = np.max(np.abs(cyl.q[0][after] - lin.q[0][after]), axis=0)
    assert np.all(gap < 0.05 * e_lin)  # measured 1.5e-5 / 2.0e-6 rad against 8.1e-4 / 1.8e-4


def test_c_plant_is_the_python_plant(builds, robot):
    ctl = builds.controller("pneumatic_leg_cylinder")
    ref = simulate(robot, ctl, Sine(0.2, np.pi), 0.4)
    batch = _run(ctl, 0.2, 0.4)
    assert np.max(np.abs(batch.q[0] - ref.q)) < 1e-9  # RK4 at 1 ms / 4 against DOP853: 3e-11 rad


def _model_error(robot, res, q_range: float) -> dict[str, np.ndarray]:
    """max |tau_dot - model| / max |tau_dot| (n,) after 1 s, for the null-point and position models
    (true, unscaled J, B, E), along a recorded batch run of the cylinder plant."""
    x, u = res.x[0], res.u[0]
    xd = np.asarray(robot.plant.rhs.map(x.shape[0])(x.T, u.T, robot.plant.defaults).full()).T
    after = res.t >= 1.0
    out = {"null_point": [], "position": []}
    for k, (joint, ref) in enumerate(zip(robot.description.joints, REF)):
        lin = pc.linearise(joint, np.zeros(1))
        q, qd = x[after, k], x[after, 2 + k]
        tau = ref.D * (x[after, 4 + 2 * k] - x[after, 5 + 2 * k])
        tau_dot = ref.D * (xd[after, 4 + 2 * k] - xd[after, 5 + 2 * k])
        model = lin["J"][0] * u[after, k] - lin["B"][0] * tau - lin["E"][0] * qd
        h = ref.V0**2 / (ref.V0**2 - (ref.D * q) ** 2)
        for name, pred in (("null_point", model), ("position", h * model)):
            out[name].append(np.max(np.abs(tau_dot - pred)) / np.max(np.abs(tau_dot)))
    return {k: np.array(v) for k, v in out.items()}


def test_large_stroke_linear_model_errs_and_both_laws_track(builds, robot, position_ctl):
    """±0.8 rad: the load pressure and the volumes move the plant off its null point. The
    linearisation's torque-rate error (measured, docs/pneumatic_cylinder.md) is many times A1's;
    the position-dependent model removes the volume part; both laws keep 1 % of the amplitude."""
    small = _model_error(robot, _run(builds.controller("pneumatic_leg_cylinder"), 0.2, record=("q", "u", "x")), 0.2)
    big_run = _run(builds.controller("pneumatic_leg_cylinder"), 0.8, record=("q", "u", "x"))
    big = _model_error(robot, big_run, 0.8)
    assert np.all(small["null_point"] < 0.03)  # A7: within 1-3 % along A1's stroke
    assert np.all(big["null_point"] > 0.1) and np.all(big["null_point"] > 4 * small["null_point"])
    assert np.all(big["position"] < big["null_point"])
    pos_run = _run(position_ctl, 0.8)
    for run in (big_run, pos_run):
        assert np.all(metrics(run, after=1.0).max_error[0] <= 0.01 * 0.8)


# --------------------------------------------------------------------------- validation and check


def _error(data: dict, tmp_path: Path, full: bool = False) -> smcgen.DescriptionError:
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    with pytest.raises(smcgen.DescriptionError) as info:
        (smcgen.load if full else smcgen.load_description)(path)
    assert "\n" not in str(info.value) and "bad.yaml" in str(info.value)
    return info.value


@pytest.mark.parametrize("joint, key, value, where, words", [
    (0, "exhaust_pressure", 6.5e5, "exhaust_pressure", "not below the supply pressure"),
    (1, "chamber_volume", 1.7e-5, "chamber_volume", "would reach zero"),
    (0, "gamma", 1.0, "gamma", "must be > 1"),
    (0, "underlap_area", -1e-7, "underlap_area", "must be > 0"),
    (1, "linearisation", "linear", "linearisation", "null_point"),
    (0, "piston_area", 1e-4, "piston_area", "unknown key"),
])
def test_bad_values_give_one_clear_line(tmp_path, joint, key, value, where, words):
    data = yaml.safe_load(PNEUMATIC_LEG_CYLINDER.read_text(encoding="utf-8"))
    data["joints"][joint]["actuator"][key] = value
    e = _error(data, tmp_path)
    assert e.key == f"joints[{joint}].actuator.{where}" and words in e.reason, (e.key, e.reason)


def test_joint_type_and_range_and_supply_against_gravity(tmp_path):
    data = yaml.safe_load(PNEUMATIC_LEG_CYLINDER.read_text(encoding="utf-8"))
    data["joints"][0]["type"] = "continuous"
    e = _error(data, tmp_path)
    assert e.key == "joints[0].actuator.type" and "continuous joints are not supported" in e.reason
    data = yaml.safe_load(PNEUMATIC_LEG_CYLINDER.read_text(encoding="utf-8"))
    data["joints"][0]["actuator"]["supply_pressure"] = 3.5e5  # D (P_s - P_e) = 4.97 N m < max |G_hip| 5.9 N m
    e = _error(data, tmp_path, full=True)
    assert e.key == "joints[0].actuator.supply_pressure" and "too low to hold the robot" in e.reason


def test_check_reports_the_linearisation(tmp_path):
    desc = smcgen.load_description(PNEUMATIC_LEG_CYLINDER)
    values = linearisation_check(desc).values["linearisation"]
    for k, ref in enumerate(REF):
        fd0, ends = ref.linearised(0.0), [ref.linearised(q) for q in (-1.2, 1.2)]
        for name in ("J", "B", "E"):
            assert values[name][k] == pytest.approx(fd0[name], rel=2e-6)
            lo, hi = values[f"{name}_range"][k]  # h(q) grows with |q|: the ends of the range hold the top
            assert lo == pytest.approx(fd0[name], rel=2e-6)
            assert hi == pytest.approx(max(e[name] for e in ends), rel=2e-6)
    proc = subprocess.run([sys.executable, "-m", "smcgen.cli", "check", str(PNEUMATIC_LEG_CYLINDER), "--json",
                           "--samples", "20"], capture_output=True, text=True)
    report = json.loads(proc.stdout)
    found = [c["values"]["linearisation"] for c in report["checks"] if "linearisation" in c["values"]]
    assert len(found) == 1 and found[0]["J"] == pytest.approx(values["J"], rel=1e-12)
    assert linearisation_check(smcgen.load_description(PNEUMATIC_LEG)).status == "n/a"


def test_kinds_mix_in_one_robot(tmp_path):
    """A1's identified hip with a cylinder knee: J, B, E are one run-time field over both joints,
    the plant has tau for the hip and P_p, P_n for the knee."""
    data = yaml.safe_load(PNEUMATIC_LEG_CYLINDER.read_text(encoding="utf-8"))
    data["joints"][0]["actuator"] = A1["joints"][0]["actuator"]
    data["name"] = "leg_mixed"
    path = tmp_path / "leg_mixed.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    mixed = smcgen.load(path)
    assert [s for s, _ in mixed.plant.state[4:]] == ["tau[hip]", "P_p[knee]", "P_n[knee]"]
    params, scale = mixed.default_params(), A1["controller"]["nominal"]["scale"]
    knee = REF[1].linearised(0.0)
    for k, name in enumerate(("J", "B", "E")):
        assert params[name] == pytest.approx([A1_JBE[0][k] * scale[name], knee[name] * scale[name]], rel=2e-6)
    rng = np.random.default_rng(SEED)
    for _ in range(10):
        x = np.r_[rng.uniform(-1, 1, 2), rng.uniform(-2, 2, 2), rng.uniform(-3, 3), rng.uniform(2e5, 6e5, 2)]
        u = rng.uniform(-0.02, 0.02, 2)
        xd = mixed.plant.rhs(x, u, mixed.plant.defaults).full()[:, 0]
        j, b, e = A1_JBE[0]
        assert xd[4] == pytest.approx(j * u[0] - b * x[4] - e * x[2], rel=1e-12)
        assert xd[5:] == pytest.approx(REF[1].pressure_rates(x[1], x[3], x[5], x[6], u[1]), rel=1e-9)
