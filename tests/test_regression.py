"""Behaviour pinned across refactors: a fixed 2,000-run campaign keeps every bit.

The fixture (tests/data/regression_mc2000.json) holds the SHA-256 of every
array of the campaign's samples.npz, made by `tools/make_regression.py` at the
commit before the package move (bd07347). A change meant to move the numbers
regenerates it with that tool, and says so in its commit.
"""

from __future__ import annotations

import json

import pytest

from tests.conftest import load_tool


def _tool():
    return load_tool("make_regression")


# None: the packaged paper case; "paper-vehicle": the same case written in the
# vehicle format (tools/make_paper_vehicle.py), which the two-stage engine flies
# (`sepmj.core.twostage`): issue #18's "the paper case is unchanged, bit for bit".
@pytest.mark.slow
@pytest.mark.parametrize("scenario", [None, "paper-vehicle"])
def test_samples_npz_is_bit_identical_to_the_fixture(tmp_path, scenario):
    tool = _tool()
    want = json.loads(tool.FIXTURE.read_text())["arrays"]
    got = tool.campaign_digests(tmp_path, scenario)
    assert sorted(got) == sorted(want)
    differ = [k for k in want if got[k] != want[k]]
    assert not differ, f"arrays no longer bit-identical to the fixture: {differ}"


def test_digest_sees_a_one_bit_change(tmp_path):
    """The comparison can fail: flipping one bit of one value changes its digest."""
    import numpy as np

    tool = _tool()
    a = np.linspace(0.0, 1.0, 11)
    np.savez(tmp_path / "a.npz", x=a)
    b = a.copy()
    b.view(np.uint64)[5] ^= 1
    np.savez(tmp_path / "b.npz", x=b)
    assert tool.digests(tmp_path / "a.npz") != tool.digests(tmp_path / "b.npz")
