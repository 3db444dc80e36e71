"""Campaigns with randomized-QMC designs (`sepmj mc --sampler sobol|lhs`):
inputs by (seed, replicate, point) whatever the chunking, honest replicate
intervals, and clear errors for designs a campaign cannot use."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sepmj.cli.main import main
from sepmj.uq import runner, samplers, store, uncertainty
from tests.conftest import variant
from tests.test_campaign import SHORT, assert_tables_identical

R = 4


def _campaign(tmp_path, name, sampler, runs=64, chunk=16, threads=1, **kw):
    out = tmp_path / name
    store.prepare(out, None, list(SHORT), "mc", runs, 9, chunk, sampler=sampler, replicates=R, **kw)
    assert runner.run_mc(out, threads=threads, progress=False)
    with np.load(out / store.SAMPLES_NPZ) as z:
        return out, {k: z[k] for k in z.files}


@pytest.mark.parametrize("sampler", ["sobol", "lhs"])
def test_inputs_are_the_designs_points_whatever_the_chunking(tmp_path, sampler):
    _, ref = _campaign(tmp_path, "a", sampler, chunk=16)
    _, other = _campaign(tmp_path, "b", sampler, chunk=5, threads=2)
    assert_tables_identical(ref, other)
    sc = variant(*SHORT)
    params, corr = uncertainty.resolve(sc), uncertainty.correlation_matrix(sc)
    for r in range(R):  # sample i is point i // R of replicate i % R
        want = samplers.physical(sampler, params, corr, seed=9, index=np.arange(64 // R),
                                 replicate=r, n_per_replicate=64 // R)  # fmt: skip
        assert np.array_equal(ref["inputs"][r::R], want)
    # the design is not the random one
    assert not np.array_equal(ref["inputs"], uncertainty.sample(params, corr, 9, np.arange(64)))


def test_rqmc_intervals_come_from_the_replicates(tmp_path):
    out, table = _campaign(tmp_path, "s", "sobol")
    st = json.loads((out / store.STATS).read_text())
    assert st["design"] == {
        "sampler": "sobol",
        "replicates": R,
        "intervals": st["design"]["intervals"],
    }
    o = st["outputs"]["d_rel_m"]["0.6"]
    assert "order_statistic_bounds" not in o  # an i.i.d. bound does not apply to QMC points
    means = np.array([table["d_rel_m"][r::R, 1].mean() for r in range(R)])
    from scipy import stats as sst

    h = sst.t.ppf(0.975, R - 1) * means.std(ddof=1) / np.sqrt(R)
    assert o["ci95_mean"] == pytest.approx([means.mean() - h, means.mean() + h], rel=1e-12)
    p = st["p_unsafe"]["0.3"]  # d_rel(+0.3 s) is below the safe distance in most samples
    assert "replicate" in p["ci_method"] and p["ci95"][0] <= p["p"] <= p["ci95"][1]
    assert st["p_unsafe"]["0.6"]["count"] == 0 and st["p_unsafe"]["0.6"]["ci95"] is None


def test_until_on_sobol_stops_at_a_whole_number_of_points_per_replicate(tmp_path):
    out, table = _campaign(tmp_path, "u", "sobol", runs=256, chunk=12,
                           until=("mean:d_rel_m@0.6=0.2%",), min_runs=32)  # fmt: skip
    stop = json.loads((out / store.STOP).read_text())
    n = stop["runs_used"]
    assert n % R == 0 and n == len(table["index"])
    assert all(x["runs"] % R == 0 for x in stop["looks"])


@pytest.mark.parametrize(
    ("args", "msg"),
    [
        (["--sampler", "lhs", "--until", "mean:d_rel_m@0.6=1%"], "fixed size"),
        (["--sampler", "sobol", "--runs", "30", "--replicates", "4"], "multiple of --replicates"),
        (["--sampler", "sobol", "--replicates", "1"], "R >= 2"),
        (["--replicates", "4"], "sobol or lhs only"),
    ],
)
def test_bad_designs_are_clear_errors_and_write_nothing(tmp_path, capsys, args, msg):
    out = tmp_path / "x"
    sets = [a for s in SHORT for a in ("--set", s)]
    assert main(["mc", *sets, *args, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert msg in err and "Traceback" not in err
    assert not out.exists()
