"""The paper case lands on the paper's nominal figures (tuned by tools/tune_paper.py).

Each assertion prints how far off we are; `pytest -s` shows the table.
"""

from __future__ import annotations

import numpy as np
import pytest

from sepmj.sim import engine

MACH_REL_TOL = 0.02  # the issue: within 2%
AXIAL_REL_TOL = 0.02  # the issue: within 2%
D_REL_TOL = 0.10  # the issue: within 10%
# "near (26.2, 2.5, 19.3)": each component within 5% of |d| = 32.64 m
REL_POS_ABS_TOL_M = 0.05 * 32.64

PAPER = {
    "mach": 1.5,
    "axial_n": 14250.0,
    "d06": 32.64,
    "d3": 63.4,
    "rel06": np.array([26.2, 2.5, 19.3]),
}


@pytest.fixture(scope="module")
def nominal(paper):
    return engine.simulate(paper, trace=False)


def _report(name, ours, theirs):
    diff = 100 * (ours / theirs - 1)
    print(f"{name:28s} ours {ours:10.3f}  paper {theirs:10.3f}  diff {diff:+7.3f}%")


def test_separation_mach_and_payload_drag(nominal):
    _report("Mach at separation", nominal.mach_at_sep[0], PAPER["mach"])
    _report("payload axial force [N]", nominal.payload_axial_n_at_sep[0], PAPER["axial_n"])
    assert nominal.mach_at_sep[0] == pytest.approx(PAPER["mach"], rel=MACH_REL_TOL)
    assert nominal.payload_axial_n_at_sep[0] == pytest.approx(PAPER["axial_n"], rel=AXIAL_REL_TOL)


def test_nominal_relative_distance_at_critical_times(nominal):
    _report("d_rel at +0.6 s [m]", nominal.d_rel_m[0, 0], PAPER["d06"])
    _report("d_rel at +3.0 s [m]", nominal.d_rel_m[0, 1], PAPER["d3"])
    assert nominal.d_rel_m[0, 0] == pytest.approx(PAPER["d06"], rel=D_REL_TOL)
    assert nominal.d_rel_m[0, 1] == pytest.approx(PAPER["d3"], rel=D_REL_TOL)


def test_relative_position_at_inflation(nominal):
    rel = nominal.rel_pos_m[0, 0]
    for c, o, p in zip("xyz", rel, PAPER["rel06"], strict=True):
        print(
            f"rel {c} at +0.6 s [m]          ours {o:10.3f}  paper {p:10.3f}  diff {o - p:+.3f} m"
        )
    assert np.all(np.abs(rel - PAPER["rel06"]) < REL_POS_ABS_TOL_M)


def test_nominal_is_safe_and_clean(nominal, paper):
    assert not nominal.failed[0]
    assert not nominal.recontact[0]
    assert np.all(nominal.d_rel_m[0] > paper.analysis.safe_distance_m)
