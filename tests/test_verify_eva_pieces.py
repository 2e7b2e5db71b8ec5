"""The EVA harness's pieces of the estimate's angle (templates/eva.c.j2, docs/verification.md) are a
case split, so nothing is assumed: the step runs only where c.xhat[i] lies in the current piece,
and every double (NaN and the infinities included) lies in exactly one. Checked on the emitted
harnesses themselves: the test below takes the cut array and the test of the step out of each
checked-in <robot>_eva.c, compiles them with a driver that counts, for every value tried (each cut,
its neighbours, the midpoints, +-DBL_MAX, +-Inf, NaN), the pieces that accept it. And the
estimator's widening hints are exactly the faces of the box its step clamps the estimate into.
No frama-c needed."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest
from c_support import require
from robots import ROOT

GENERATED = ROOT / "generated"
# the checked-in controllers whose harness cuts the estimate's angle (observer and estimator builds
# of two joints: eva.SPLIT_JOINTS)
PIECED = ["pneumatic_leg_observer", "pneumatic_leg_reduced", "hydraulic_arm_observer", "pneumatic_leg_tau",
          "pneumatic_leg_rig"]
ESTIMATORS = ["pneumatic_leg_tau", "pneumatic_leg_rig"]

DRIVER = r"""
#include <float.h>
#include <math.h>
#include <stdio.h>
typedef double real;
struct {{ real xhat[64]; }} c;
static const real cuts{i}[{size}] = {{ {cuts} }};
static int accepts(int any, int piece{i}, real x)
{{
    c.xhat[{i}] = x;
    {test}
        return 1;
    }}
    return 0;
}}
int main(void)
{{
    real xs[4 * {size} + 5];
    int m = 0, k, p, bad = 0;
    for (k = 0; k < {size}; ++k) {{
        xs[m++] = cuts{i}[k];
        xs[m++] = nextafter(cuts{i}[k], -INFINITY);
        xs[m++] = nextafter(cuts{i}[k], INFINITY);
        if (k + 1 < {size}) {{
            xs[m++] = 0.5 * (cuts{i}[k] + cuts{i}[k + 1]);
        }}
    }}
    xs[m++] = -DBL_MAX; xs[m++] = DBL_MAX; xs[m++] = -INFINITY; xs[m++] = INFINITY; xs[m++] = NAN;
    for (k = 0; k < m; ++k) {{
        int n = 0;
        for (p = 0; p < {pieces}; ++p) {{
            n += accepts(0, p, xs[k]);
        }}
        if (n != 1) {{
            printf("x = %.17g in %d pieces\n", xs[k], n);
            bad = 1;
        }}
        if (accepts(1, 0, xs[k]) != 1) {{
            printf("x = %.17g: not analysed with arbitrary inputs\n", xs[k]);
            bad = 1;
        }}
    }}
    printf("%d values\n", m);
    return bad;
}}
"""


def _harness(name: str) -> str:
    return (GENERATED / name / f"{name}_eva.c").read_text()


@pytest.mark.parametrize("name", PIECED)
def test_the_estimates_pieces_are_a_case_split(name, tmp_path):
    cc = require("gcc")
    text = _harness(name)
    m = re.search(r"static const real cuts(\d+)\[(\d+)\] = \{ ([^}]*) \};", text)
    assert m, "no pieces of the estimate's angle in the harness"
    i, size, cuts = m.group(1), int(m.group(2)), m.group(3)
    test = re.search(r"^ *(if \(\(any != 0\)\n.*?\) \{)\n", text, re.S | re.M)
    assert test and f"c.xhat[{i}]" in test.group(1), "no test of the estimate's piece before the step"
    source = tmp_path / "pieces.c"
    source.write_text(DRIVER.format(i=i, size=size, cuts=cuts, test=test.group(1), pieces=size - 1))
    exe = tmp_path / "pieces"
    subprocess.run([cc, "-std=c99", "-O0", str(source), "-lm", "-o", str(exe)], check=True)
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout
    assert run.stdout.strip().endswith(f"{4 * size + 4} values")


def _c_array(text: str, name: str) -> list[float]:
    m = re.search(rf"static const \w+ {name}\[\w+\] = \{{ ([^}}]*) \}};", text)
    assert m, name
    return [float(v) for v in m.group(1).split(", ")]


@pytest.mark.parametrize("name", ESTIMATORS)
def test_the_widening_hints_are_the_faces_of_the_estimates_box(name):
    source = (GENERATED / name / f"{name}.c").read_text()
    lo, hi = _c_array(source, "xhat_min"), _c_array(source, "xhat_max")
    hints = re.findall(r"/\*@ widen_hints c\.xhat\[(\d+)\], (\S+), (\S+); \*/", _harness(name))
    assert [(int(k), float(a), float(b)) for k, a, b in hints] == [(k, a, b) for k, (a, b) in enumerate(zip(lo, hi))]
    assert _harness(name).count("/*@ slevel 0; */") == 1


def test_other_controllers_keep_the_default_slevel():
    for folder in sorted(p for p in GENERATED.iterdir() if (p / f"{p.name}_eva.c").exists()):
        if folder.name not in ESTIMATORS:
            assert "slevel" not in _harness(folder.name) and "widen_hints" not in _harness(folder.name), folder.name
