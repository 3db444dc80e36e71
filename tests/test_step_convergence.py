"""Second-order convergence of the whole run in the timestep.

The engine reads MuJoCo's semi-implicit Euler as leapfrog; a jump of the
acceleration at a grid point (bag ejection: the stowage hold goes, the mortar
kick and the bag's drag come) needs the half kick again there, or it leaves a
velocity error dt/2 (a+ - a-) and so a first-order error in everything after:
without that restart d_rel(+3 s) moved 12.8 cm from 4 ms to 2 ms, and line
stretch 0.6 ms.
"""

from __future__ import annotations

import numpy as np
import pytest

from sepmj.core import scenario
from sepmj.sim import engine

# The project's rule (tools/convergence.py): halving the step moves d_rel by
# less than 0.1%, or less than 2 cm.
CONVERGED_REL = 1e-3
CONVERGED_ABS_M = 0.02
# Line stretch is interpolated within a step and the bag phase is smooth: with
# the restart it converges to well under a microsecond; a first-order error
# would move it by ~0.15 ms per ms of step.
LINE_STRETCH_TOL_S = 1e-5


@pytest.fixture(scope="module")
def runs():
    out = {}
    for dt in (0.004, 0.002, 0.001):
        sc = scenario.load(None, [f"integration.timestep_s={dt}"])
        out[dt] = engine.simulate(sc, trace=False)
    return out


def test_halving_4_ms_meets_the_convergence_rule(runs):
    d4, d2 = runs[0.004].d_rel_m[0], runs[0.002].d_rel_m[0]
    ch = np.abs(d2 - d4)
    assert np.all((ch < CONVERGED_REL * d2) | (ch < CONVERGED_ABS_M)), (d4, d2)


def test_no_first_order_error_left(runs):
    # first order: the change on halving halves; here each halving's change is
    # far below what the 4 -> 2 ms change (12.8 cm before the fix) would imply
    d = np.array([runs[dt].d_rel_m[0, -1] for dt in (0.004, 0.002, 0.001)])
    assert abs(d[0] - d[2]) < CONVERGED_ABS_M, d
    ls = np.array([runs[dt].line_stretch_s[0] for dt in (0.004, 0.002, 0.001)])
    assert np.ptp(ls) < LINE_STRETCH_TOL_S, ls
