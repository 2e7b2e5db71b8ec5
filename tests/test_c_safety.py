"""Safe on bad input, no interference between controllers, and clean under sanitizers.

The step's contract (the header's status section): the command is always finite, and within
[u_min, u_max] whenever the limits are valid; non-finite y or ref -> STATUS_BAD_INPUT, a
non-finite law result (overflow from huge finite inputs or gains) -> STATUS_NUMERIC, invalid
parameters (non-finite, u_min > u_max, NaN limits) -> STATUS_BAD_PARAM; on any of these the law's
command is replaced by the last one returned (clipped to each joint's current limits when those
are valid, even when another parameter is bad; unchanged otherwise), and the first good sample
afterwards gives the law's command again.

Checked here through the Python binding (every signal and parameter, double and float builds),
then in C: two threads (tests/c/threads.c, also under ThreadSanitizer), 100,000 fuzzed steps
under AddressSanitizer + UndefinedBehaviorSanitizer (tests/c/fuzz.c: random, +-1e300, NaN, Inf
inputs and parameters, the batch simulator included), and a valgrind memcheck run.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from c_support import build_driver, check, float_controller, require, robot_name, run
from robots import FULL_STATE

import smcgen
from smcgen import STATUS_BAD_INPUT, STATUS_BAD_PARAM, STATUS_ERROR_MASK, STATUS_NUMERIC, STATUS_SATURATED, naming

# -O0: the model files of the big robots compile three times faster than at -O1 (HyQ's fuzz build
# 15 s against 44 s) and nothing is optimised away before the sanitizers see it; the run is ~1 s.
SANITIZE = ["-O0", "-g", "-fno-omit-frame-pointer", "-fsanitize=address,undefined", "-fno-sanitize-recover=all",
            "-fsanitize=float-cast-overflow"]
FUZZ_STEPS = 100_000
VALGRIND_STEPS = 20_000
BAD_VALUES = (np.nan, np.inf, -np.inf)


@pytest.fixture(params=[(name, prec) for name in sorted(FULL_STATE) for prec in ("double", "float")],
                ids=lambda p: f"{p[0]}-{p[1]}")
def ctl(request, builds, tmp_path_factory):
    name, prec = request.param
    c = builds.controller(name) if prec == "double" else float_controller(builds, tmp_path_factory, name)
    c.init()
    yield c
    c.init()


def ordinary(ctl, rng):
    """A moderate (y, ref) pair: the law is finite there."""
    return rng.uniform(-0.3, 0.3, ctl.ny), rng.uniform(-0.3, 0.3, ctl.nref)


def within(ctl, u):
    return np.all(np.isfinite(u)) and np.all(u >= ctl.params.u_min) and np.all(u <= ctl.params.u_max)


def test_non_finite_signal_holds_the_last_command_and_recovers(ctl):
    rng = np.random.default_rng(1)
    # The twin sees the good samples only: a law with state (super-twisting's w) must have frozen
    # it on the bad ones, so the two agree exactly after every recovery.
    twin = smcgen.load_controller(ctl.folder)
    for which, size in (("y", ctl.ny), ("ref", ctl.nref)):
        for i in range(size):
            for bad in BAD_VALUES:
                y, ref = ordinary(ctl, rng)
                held = ctl.step(y, ref).copy()
                twin.step(y, ref)
                assert ctl.status & STATUS_ERROR_MASK == 0
                args = {"y": y.copy(), "ref": ref.copy()}
                args[which][i] = bad
                u = ctl.step(args["y"], args["ref"])
                assert ctl.status & STATUS_BAD_INPUT, (which, i, bad)
                assert np.array_equal(u, held) and within(ctl, u)
                y2, ref2 = ordinary(ctl, rng)  # recovery: the law's own command at once
                u2 = ctl.step(y2, ref2)
                assert ctl.status & STATUS_ERROR_MASK == 0
                assert np.array_equal(u2, twin.step(y2, ref2))


def test_huge_finite_inputs_overflow_to_numeric_and_hold(ctl):
    rng = np.random.default_rng(2)
    held = ctl.step(*ordinary(ctl, rng)).copy()
    # Near the largest finite value, so that even a law linear in the state overflows (a reduced
    # nominal model, e.g. hydraulic_arm_b2's H-hat = 0 with C-hat at q_med = 0, has no product of
    # states: 1e300 only gives 1e305 there, finite); s = edd + lambda1 ed + lambda2 e overflows.
    huge = 1e308 if ctl.precision == "double" else 3e38
    u = ctl.step(np.full(ctl.ny, huge), np.zeros(ctl.nref))
    assert ctl.status & STATUS_NUMERIC and not ctl.status & STATUS_BAD_INPUT
    assert not np.all(np.isfinite(ctl.u_raw))  # the intermediate really was non-finite
    assert np.array_equal(u, held) and within(ctl, u)
    # Any extreme value in any one place: finite, within the limits, a defined status.
    for i in range(ctl.ny):
        for v in (huge, -huge):
            y, ref = ordinary(ctl, rng)
            y[i] = v
            u = ctl.step(y, ref)
            assert within(ctl, u) and ctl.status in range(16)


def test_huge_gain_overflows_to_numeric(ctl):
    held = ctl.step(np.zeros(ctl.ny), np.zeros(ctl.nref)).copy()
    # The implicit law is bounded in F (|u_fb| <= |M-hat s| / T_s, equations.md §6.1): its huge
    # gain is the surface's instead, which makes s itself overflow.
    gain = "F" if ctl.manifest["switching"] != "implicit" else ("lambda2" if "lambda2" in ctl.params.names() else "lambda")
    setattr(ctl.params, gain, 1e308 if ctl.precision == "double" else 3e38)
    u = ctl.step(np.full(ctl.ny, 10.0), np.zeros(ctl.nref))  # |s| >> 1: F s (or s) overflows
    assert ctl.status & STATUS_NUMERIC and np.array_equal(u, held)


def test_non_finite_parameters_hold_and_recover(ctl):
    rng = np.random.default_rng(3)
    defaults = ctl.params.as_dict()
    for name in ctl.params.names():
        for k in range(len(defaults[name])):
            for bad in BAD_VALUES:
                limit = name in ("u_min", "u_max")
                if limit and (bad == -np.inf if name == "u_min" else bad == np.inf):
                    continue  # an infinite limit on its own side is allowed (no limit)
                held = ctl.step(*ordinary(ctl, rng)).copy()
                getattr(ctl.params, name)[k] = bad
                u = ctl.step(*ordinary(ctl, rng))
                assert ctl.status & STATUS_BAD_PARAM, (name, k, bad)
                assert np.array_equal(u, held) and np.all(np.isfinite(u))
                ctl.params.__setattr__(name, defaults[name])
                ctl.step(*ordinary(ctl, rng))
                assert ctl.status & STATUS_ERROR_MASK == 0, (name, k, bad)


def test_block_sums_that_overflow_or_cancel_are_looked_at_closely(ctl):
    """The step tests each block (parameters, y, ref) by one sum first: a sum that overflows on
    finite entries must not be taken for a bad entry, and opposite infinities must not cancel."""
    rng = np.random.default_rng(6)
    big = 1e308 if ctl.precision == "double" else 3e38
    defaults = ctl.params.as_dict()
    gain = "K" if "K" in defaults else "k2"  # super-twisting has no K
    setattr(ctl.params, gain, np.full(ctl.n, big))  # the parameter sum overflows; every entry is finite
    ctl.params.F = np.full(ctl.n, big)
    u = ctl.step(*ordinary(ctl, rng))
    assert not ctl.status & STATUS_BAD_PARAM and within(ctl, u)
    setattr(ctl.params, gain, defaults[gain])
    ctl.params.F = defaults["F"]
    for which in ("y", "ref"):
        y, ref = ordinary(ctl, rng)
        (y if which == "y" else ref)[:2] = big  # the signal's sum overflows
        u = ctl.step(y, ref)
        assert not ctl.status & STATUS_BAD_INPUT and within(ctl, u), which
        (y if which == "y" else ref)[:2] = (np.inf, -np.inf)  # their sum is NaN, not finite
        u = ctl.step(y, ref)
        assert ctl.status & STATUS_BAD_INPUT and within(ctl, u), which
    held = ctl.step(*ordinary(ctl, rng)).copy()
    setattr(ctl.params, gain, np.full(ctl.n, np.inf))
    ctl.params.F = np.full(ctl.n, -np.inf)
    u = ctl.step(*ordinary(ctl, rng))
    assert ctl.status & STATUS_BAD_PARAM and np.array_equal(u, held)
    setattr(ctl.params, gain, defaults[gain])
    ctl.params.F = defaults["F"]


def test_inverted_limits_are_bad_params_and_open_limits_are_allowed(ctl):
    rng = np.random.default_rng(4)
    held = ctl.step(*ordinary(ctl, rng)).copy()
    lo, hi = ctl.params.u_min.copy(), ctl.params.u_max.copy()
    ctl.params.u_min, ctl.params.u_max = hi, lo
    u = ctl.step(*ordinary(ctl, rng))
    assert ctl.status & STATUS_BAD_PARAM and np.array_equal(u, held)
    ctl.reset()  # reset with invalid limits still gives a finite held command
    assert np.all(np.isfinite(ctl.u))
    ctl.params.u_min, ctl.params.u_max = -np.inf, np.inf
    # Errors large enough to command beyond the old limits (a hydraulic valve's gain is high:
    # hydraulic_arm_b2 needs e of a few rad for more than 1 V).
    for size in (0.3, 3.0, 30.0):
        y, ref = np.full(ctl.ny, size), np.full(ctl.nref, -size)
        u = ctl.step(y, ref)
        assert ctl.status == 0 and np.array_equal(u, ctl.u_raw) and np.all(np.isfinite(u))
        if np.max(np.abs(u)) > np.max(np.abs(hi)):
            break
    assert np.max(np.abs(u)) > np.max(np.abs(hi))  # really beyond the old limits
    # limits tightened while the inputs are bad: the held command is clipped into them
    ctl.params.u_min, ctl.params.u_max = lo / 4, hi / 4
    u = ctl.step(np.full(ctl.ny, np.nan), ref)
    assert ctl.status & STATUS_BAD_INPUT and within(ctl, u)


def test_new_limits_with_a_bad_parameter_clip_the_held_command(ctl):
    """Issue 23's fuzz finding: limits moved (valid, finite) in the same write as a non-finite
    parameter. The step is BAD_PARAM, the law does not run, and the held command must still be
    brought inside the new limits of every joint whose limits are valid; a joint whose own limit is
    the bad parameter keeps its held command."""
    rng = np.random.default_rng(7)
    defaults = ctl.params.as_dict()
    gain = "K" if "K" in defaults else "k2"
    for bad in BAD_VALUES:
        held = ctl.step(*ordinary(ctl, rng)).copy()
        # Limits that exclude the held command: a band just above it (above zero when it is zero).
        lo = held + np.maximum(np.abs(held), 1e-3) * 0.5
        hi = lo + np.abs(lo) + 1e-3
        ctl.params.u_min, ctl.params.u_max = lo, hi
        getattr(ctl.params, gain)[0] = bad
        for y, ref in (ordinary(ctl, rng), (np.full(ctl.ny, np.nan), np.zeros(ctl.nref))):
            before = ctl.u.copy()
            u = ctl.step(y, ref)
            assert ctl.status & STATUS_BAD_PARAM, bad
            assert within(ctl, u), (bad, u, lo, hi, ctl.status)
            assert np.array_equal(u, ctl.params.u_min), bad  # the held command clipped up to u_min
            # SATURATED says whether this step clipped it (the first does; the second holds it).
            assert bool(ctl.status & STATUS_SATURATED) == (not np.array_equal(before, u)), bad
            assert np.array_equal(ctl.u, u)
        # The bad parameter is one joint's limit: that joint holds, the others are clipped.
        setattr(ctl.params, gain, defaults[gain])
        held = ctl.u.copy()
        ctl.params.u_min = np.abs(lo) * 4 + 1.0  # moves every joint's band above the held command
        ctl.params.u_max = np.abs(lo) * 8 + 2.0
        ctl.params.u_max[0] = np.nan
        u = ctl.step(*ordinary(ctl, rng))
        assert ctl.status & STATUS_BAD_PARAM and ctl.status & STATUS_SATURATED
        assert u[0] == held[0]
        assert np.array_equal(u[1:], ctl.params.u_min[1:])
        ctl.params.__setattr__("u_min", defaults["u_min"])
        ctl.params.__setattr__("u_max", defaults["u_max"])
        ctl.reset()


def test_observer_build_clips_the_held_command_and_keeps_no_nan_estimate(builds):
    """The same finding on a position-only build, and its estimate: a non-finite estimate is reset
    (zero, restarting from the next measurement), never kept in ctl.xhat."""
    ctl = builds.controller("pneumatic_leg_observer")
    ctl.init()
    try:
        ctl.step(np.array([0.01, 0.0]), np.zeros(ctl.nref))
        held = ctl.u.copy()
        ctl.params.u_min = np.abs(held) + 1e-3
        ctl.params.u_max = np.abs(held) + 2e-3
        ctl.params.F[1] = np.nan
        u = ctl.step(np.array([0.01, 0.0]), np.zeros(ctl.nref))
        assert ctl.status & STATUS_BAD_PARAM and ctl.status & STATUS_SATURATED
        assert np.array_equal(u, ctl.params.u_min)
        ctl.init()
        ctl.reset(np.array([0.0, 0.0, 1.0, 1.0, 1.0, 1.0]))
        ctl.step(np.zeros(ctl.n), np.zeros(ctl.nref))
        ctl.params.Gamma3 = 1e308  # finite, but the estimate overflows
        ctl.step(np.array([0.01, 0.0]), np.zeros(ctl.nref))
        assert ctl.status & STATUS_NUMERIC and ctl._c.xhat_phase == 0
        assert np.array_equal(ctl.xhat, np.zeros(3 * ctl.n))
    finally:
        ctl.init()


def test_random_abuse_never_leaves_the_limits(ctl):
    rng = np.random.default_rng(5)
    specials = np.array([np.nan, np.inf, -np.inf, 1e300, -1e300, 1e-300, 0.0])
    if ctl.precision == "float":
        specials[3:5] = (3e38, -3e38)
    for _ in range(3000):
        y, ref = ordinary(ctl, rng)
        for v in (y, ref):
            mask = rng.random(v.shape) < 0.2
            v[mask] = rng.choice(specials, mask.sum())
        u = ctl.step(y, ref)
        assert within(ctl, u), (y, ref, u, ctl.status)


def test_two_controllers_in_one_process_do_not_interfere(builds):
    """Two instances with different gains, stepped interleaved, give what each gives alone."""
    folder = builds.controller("pneumatic_leg").folder
    a, b, a_alone, b_alone = (smcgen.load_controller(folder) for _ in range(4))
    for c in (b, b_alone):
        c.params.K = [1.0, 2.0]
        c.params.F = [20.0, 10.0]
    rng = np.random.default_rng(6)
    inputs = [(rng.uniform(-0.2, 0.2, 6), rng.uniform(-0.2, 0.2, 8)) for _ in range(500)]
    inputs[100][0][0] = np.nan
    together = [(a.step(*ia).copy(), a.status, b.step(*ib).copy(), b.status) for ia, ib in zip(inputs, inputs[::-1])]
    alone_a = [(a_alone.step(*ia).copy(), a_alone.status) for ia in inputs]
    alone_b = [(b_alone.step(*ib).copy(), b_alone.status) for ib in inputs[::-1]]
    for (ua, sa, ub, sb), (va, ta), (vb, tb) in zip(together, alone_a, alone_b):
        assert np.array_equal(ua, va) and sa == ta and np.array_equal(ub, vb) and sb == tb
    assert any(not np.array_equal(t[0], t[2]) for t in together)


@pytest.mark.parametrize("name", sorted(FULL_STATE))
def test_two_threads_give_the_sequential_results(builds, tmp_path, name):
    folder = builds.controller(name).folder
    exe = build_driver(folder, "threads.c", tmp_path / "threads", ["-O2", "-Wall", "-Wextra", "-pthread"])
    out = check(run([exe, "200000"])).stdout
    assert "sequential == interleaved == threaded: yes" in out


@pytest.mark.slow
def test_two_threads_under_thread_sanitizer(builds, tmp_path):
    folder = builds.controller("pneumatic_leg").folder
    exe = build_driver(folder, "threads.c", tmp_path / "threads-tsan", ["-O1", "-g", "-fsanitize=thread", "-pthread"])
    proc = run([exe, "20000"], env={"TSAN_OPTIONS": "halt_on_error=1"})
    assert proc.returncode == 0 and "ThreadSanitizer" not in proc.stderr, proc.stderr[-3000:]


def _fuzz_counts(stdout: str) -> dict[str, int]:
    m = re.search(r"steps (\d+) ok (\d+) saturated (\d+) bad_input (\d+) numeric (\d+) bad_param (\d+) "
                  r"failures (\d+)", stdout)
    assert m, stdout
    return dict(zip(("steps", "ok", "saturated", "bad_input", "numeric", "bad_param", "failures"),
                    map(int, m.groups())))


def _folder(builds, tmp_path_factory, name, prec):
    return builds.controller(name).folder if prec == "double" else float_controller(
        builds, tmp_path_factory, name).folder


@pytest.mark.slow
@pytest.mark.parametrize("prec", ("double", "float"))
@pytest.mark.parametrize("name", sorted(FULL_STATE))
def test_fuzz_under_address_and_undefined_sanitizers(builds, tmp_path_factory, tmp_path, name, prec,
                                                     record_property):
    folder = _folder(builds, tmp_path_factory, name, prec)
    exe = build_driver(folder, "fuzz.c", tmp_path / "fuzz", [*SANITIZE, "-Wall", "-Wextra"], batch=True)
    proc = run([exe, str(FUZZ_STEPS), "1"], env={"ASAN_OPTIONS": "detect_leaks=1:abort_on_error=0",
                                                 "UBSAN_OPTIONS": "print_stacktrace=1"})
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-3000:]
    assert "runtime error" not in proc.stderr and "Sanitizer" not in proc.stderr, proc.stderr[-3000:]
    counts = _fuzz_counts(proc.stdout)
    assert counts["steps"] == FUZZ_STEPS and counts["failures"] == 0
    for what in ("ok", "saturated", "bad_input", "numeric", "bad_param"):  # every path was exercised
        assert counts[what] >= 20, counts
    text = f"{name} ({prec}) ASan+UBSan fuzz: " + ", ".join(f"{k} {v}" for k, v in counts.items())
    record_property("figures", text + "; sanitizer reports: none")


@pytest.mark.slow
@pytest.mark.parametrize("prec", ("double", "float"))
@pytest.mark.parametrize("name", sorted(FULL_STATE))
def test_fuzz_under_valgrind_memcheck(builds, tmp_path_factory, tmp_path, name, prec, record_property):
    valgrind = require("valgrind")
    folder = _folder(builds, tmp_path_factory, name, prec)
    exe = build_driver(folder, "fuzz.c", tmp_path / "fuzz", ["-O1", "-g"], batch=True)
    proc = run([valgrind, "--error-exitcode=99", "--leak-check=full", "--errors-for-leak-kinds=all",
                "--track-origins=yes", exe, str(VALGRIND_STEPS), "2"])
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-3000:]
    summary = re.search(r"ERROR SUMMARY: (\d+) errors", proc.stderr)
    assert summary and summary.group(1) == "0", proc.stderr[-3000:]
    counts = _fuzz_counts(proc.stdout)
    assert counts["failures"] == 0
    record_property("figures", f"{name} ({prec}) valgrind memcheck, {VALGRIND_STEPS} fuzzed steps + batch: "
                               f"{summary.group(0)}")


def test_sanitizer_flags_do_catch_errors(tmp_path):
    """The flags used above abort on a real error (a heap overflow, a signed overflow)."""
    src = tmp_path / "bug.c"
    src.write_text("#include <stdlib.h>\n#include <limits.h>\n"
                   "int main(int argc, char **argv) { int *a = malloc(4 * sizeof(int)); int r;\n"
                   "  (void)argv; if (argc > 1) { int big = INT_MAX; r = big + argc; } else { a[4] = 1; r = a[4]; }\n"
                   "  free(a); return r; }\n")
    exe = tmp_path / "bug"
    check(run([require("gcc"), "-std=c99", *SANITIZE, src, "-o", exe]), quiet=False)
    heap = run([exe])
    assert heap.returncode != 0 and ("heap-buffer-overflow" in heap.stderr or "insufficient space" in heap.stderr)
    ub = run([exe, "x"])
    assert ub.returncode != 0 and "signed integer overflow" in ub.stderr


def test_fuzz_driver_detects_a_broken_hold(builds, tmp_path):
    """The fuzz checks can fail: a core that forgets to hold the last command is caught (its
    command stays finite, since fmax(NaN, u_min) = u_min, but it is not the held one)."""
    folder = builds.controller("pneumatic_leg").folder
    source = (folder / naming.files("pneumatic_leg").source).read_text()
    broken = source.replace("((status & (uint32_t)PNEUMATIC_LEG_STATUS_ERROR_MASK) != 0u) ? c->u[i] : u_raw[i];", "u_raw[i];", 1)
    assert broken != source
    mutant = tmp_path / naming.files("pneumatic_leg").source
    mutant.write_text(broken)
    exe = build_driver(folder, "fuzz.c", tmp_path / "fuzz", ["-O1"], sources=[mutant])
    proc = run([exe, "20000", "3"])
    assert proc.returncode != 0 and _fuzz_counts(proc.stdout)["failures"] > 0
    assert robot_name(folder) == "pneumatic_leg"
