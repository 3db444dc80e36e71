"""Tests for sepmj.views.campaign_record: a small campaign's .rrd verifies and holds its results."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
import rerun.blueprint as rrb

from sepmj.core.errors import SepmjError
from sepmj.uq import envelope, runner, store
from sepmj.views import campaign_record
from tests.rrd_helpers import assert_verifies, recording_names, series
from tests.rrd_helpers import chunks as read_chunks

SHORT = ["analysis.end_after_release_s=0.6", "analysis.times_after_release_s=[0.3, 0.6]"]
RUNS, SEED, CHUNK = 12, 3, 6

WORST_ENTITIES = (
    "worst",
    "worst/world",
    "worst/world/booster",
    "worst/world/payload",
    "worst/world/chute",
    "worst/world/riser",
    "worst/world/trajectory/booster",
    "worst/world/trajectory/payload",
    "worst/world/booster/geom/booster_visual",
    "worst/world/payload/geom/payload_visual",
    "worst/world/booster/collision/booster_body",
    "worst/plots/d_rel/d_rel",
    "worst/plots/clearance",
    "worst/world/payload/relative/booster",
    "worst/events",
)


@pytest.fixture(scope="module")
def mc(tmp_path_factory) -> Path:
    """A complete 12-sample Monte Carlo campaign of the short paper case."""
    out = tmp_path_factory.mktemp("mc") / "camp"
    store.prepare(out, None, SHORT, "mc", RUNS, SEED, CHUNK)
    assert runner.run_mc(out, threads=1, progress=False)
    return out


@pytest.fixture(scope="module")
def stats(mc) -> dict:
    return json.loads((mc / store.STATS).read_text())


@pytest.fixture(scope="module")
def samples(mc) -> dict:
    with np.load(mc / store.SAMPLES_NPZ) as z:
        return {k: z[k] for k in z.files}


@pytest.fixture(scope="module")
def rrd(mc, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rrd") / "sub" / "campaign.rrd"
    out = campaign_record.write_campaign_recording(path, mc)
    assert out == path
    return path


def _static(chunks: list[rr.chunk.Chunk], component: str) -> list:
    """The value (one row's list) of a static component, wherever it was logged."""
    found = [
        rb.column(component).to_pylist()[0]
        for rb in (c.to_record_batch() for c in chunks if c.is_static)
        if component in rb.schema.names
    ]
    assert len(found) == 1, f"{component}: {len(found)} static rows"
    return found[0]


def _tensor(row: list) -> np.ndarray:
    """A 1-D TensorData component value as an array."""
    (tensor,) = row
    assert len(tensor["shape"]) == 1
    return np.array(tensor["buffer"], dtype=float)


def _shown(path: Path) -> np.ndarray:
    return np.array(
        _static(read_chunks(path)["plots/trajectories"], "sample_index"), dtype=np.int64
    )


def _good(samples: dict) -> np.ndarray:
    return samples["index"][~samples["failed"].astype(bool)]


def test_file_is_written_and_closed(rrd):
    assert rrd.is_file() and rrd.stat().st_size > 0


def test_rrd_verify(rrd):
    assert_verifies(rrd)


def test_blueprint_stored(rrd):
    assert len(rr.chunk.RrdReader(rrd).blueprints()) == 1


def test_entities_present(rrd, stats):
    chunks = read_chunks(rrd)
    expected = [
        campaign_record.MEAN_PATH,
        campaign_record.MEDIAN_PATH,
        campaign_record.LOW_PATH,
        campaign_record.HIGH_PATH,
        campaign_record.SAFE_PATH,
        campaign_record.TRAJECTORIES_PATH,
        campaign_record.SUMMARY_PATH,
        *WORST_ENTITIES,
        *(f"histograms/d_rel_at_{t:g}s" for t in stats["analysis_times_s"]),
    ]
    missing = [e for e in expected if e not in chunks]
    assert not missing, f"missing entities: {missing}; found {sorted(chunks)}"
    # the single-run layout lives under worst/ only
    assert not [e for e in chunks if e.startswith("world")]


def test_envelope_is_the_empirical_percentiles(rrd, stats, samples):
    chunks = read_chunks(rrd)
    grid = stats["grid"]
    t_grid = np.array(grid["t_s"])
    ok = ~samples["failed"].astype(bool)
    env = envelope.percentile_envelope(samples["d_rel_grid_m"][ok])
    low, median, high = env.values
    for path, expected in (
        (campaign_record.MEAN_PATH, np.array(grid["mean"])),
        (campaign_record.LOW_PATH, low),
        (campaign_record.MEDIAN_PATH, median),
        (campaign_record.HIGH_PATH, high),
    ):
        t, vals = series(chunks[path], "Scalars:scalars")
        assert len(vals) == len(t_grid) == 13  # 0 .. 0.6 s every 50 ms
        np.testing.assert_allclose(t, t_grid, rtol=0, atol=1e-9)
        # Scalars are float64: the values come back exactly
        np.testing.assert_array_equal(np.array([v[0] for v in vals]), expected)
    # no normal-law band in a Monte Carlo recording
    assert not [e for e in chunks if "sigma" in e]
    # with 12 samples the median has a 95 % interval, the 0.135 % quantile no lower bound
    _, lo = series(chunks[f"{campaign_record.CI_ROOT}/p50/lower"], "Scalars:scalars")
    np.testing.assert_array_equal([v[0] for v in lo], env.lower[1])
    assert f"{campaign_record.CI_ROOT}/p0.135/lower" not in chunks


def test_safe_distance_line(rrd, mc, stats):
    sc = store.campaign_scenario(mc, store.CampaignConfig.load(mc))
    t, vals = series(read_chunks(rrd)[campaign_record.SAFE_PATH], "Scalars:scalars")
    assert [v[0] for v in vals] == [sc.analysis.safe_distance_m] * 2
    np.testing.assert_allclose(t, [0.0, stats["grid"]["t_s"][-1]], atol=1e-9)


def test_trajectories(rrd, stats, samples):
    good = _good(samples)
    shown = _shown(rrd)
    assert len(shown) == min(len(good), 200)
    np.testing.assert_array_equal(
        shown, np.sort(np.random.default_rng(stats["seed"]).choice(good, len(shown), replace=False))
    )
    t, vals = series(read_chunks(rrd)[campaign_record.TRAJECTORIES_PATH], "Scalars:scalars")
    np.testing.assert_allclose(t, stats["grid"]["t_s"], atol=1e-9)
    curves = np.array(vals)  # (G, K): one instance per curve
    assert curves.shape == (len(t), len(shown))
    rows = np.searchsorted(samples["index"], shown)
    np.testing.assert_array_equal(curves.T, samples["d_rel_grid_m"][rows])


def test_max_trajectories_reproducible(mc, stats, samples, tmp_path):
    a = campaign_record.write_campaign_recording(tmp_path / "a.rrd", mc, max_trajectories=5)
    b = campaign_record.write_campaign_recording(tmp_path / "b.rrd", mc, max_trajectories=5)
    ia, ib = _shown(a), _shown(b)
    assert len(ia) == 5
    np.testing.assert_array_equal(ia, ib)
    expected = np.sort(
        np.random.default_rng(stats["seed"]).choice(_good(samples), 5, replace=False)
    )
    np.testing.assert_array_equal(ia, expected)
    _, vals = series(read_chunks(a)[campaign_record.TRAJECTORIES_PATH], "Scalars:scalars")
    assert {len(v) for v in vals} == {5}


def test_trajectory_sample_skips_failed():
    index = np.arange(10)
    failed = np.zeros(10, bool)
    failed[[2, 5]] = True
    got = campaign_record.trajectory_sample(index, failed, 7, 100)
    np.testing.assert_array_equal(got, [0, 1, 3, 4, 6, 7, 8, 9])
    got = campaign_record.trajectory_sample(index, failed, 7, 3)
    assert len(got) == 3 and not set(got) & {2, 5} and np.all(np.diff(got) > 0)
    assert len(campaign_record.trajectory_sample(index, failed, 7, 0)) == 0


def test_no_trajectories(mc, tmp_path):
    p = campaign_record.write_campaign_recording(tmp_path / "x.rrd", mc, max_trajectories=0)
    assert campaign_record.TRAJECTORIES_PATH not in read_chunks(p)


def test_worst_sample(rrd, stats, samples):
    chunks = read_chunks(rrd)
    k = stats["worst_clearance_sample"]
    assert _static(chunks["worst"], "sample_index") == [k]
    assert _static(chunks["worst"], "reproduces_stored_outputs_exactly") == [True]
    _, trans = series(chunks["worst/world/payload"], "Transform3D:translation")
    assert len(trans) > 100
    t, d = series(chunks["worst/plots/d_rel/d_rel"], "Scalars:scalars")
    # the traced d_rel at the analysis end equals the stored grid's last value
    row = int(np.searchsorted(samples["index"], k))
    j = int(np.argmin(np.abs(t - stats["grid"]["t_s"][-1])))
    assert d[j][0] == pytest.approx(samples["d_rel_grid_m"][row, -1], rel=1e-9)
    origin = _static(chunks["worst/world"], "origin_m")
    assert len(origin) == 3
    # its smallest clearance after the stroke, marked where it happens
    t, c = series(chunks[campaign_record.WORST_MIN_PATH], "Scalars:scalars")
    assert len(t) == 1 and 0 < t[0] < 0.6
    tc, clear = series(chunks["worst/plots/clearance"], "Scalars:scalars")
    # the stored minimum (refined between steps: README "Recontact"), at its time,
    # and no traced clearance after it is smaller
    assert c[0][0] == samples["min_clearance_after_stroke_m"][row]
    assert t[0] == pytest.approx(samples["min_clearance_after_stroke_time_s"][row], abs=1e-9)
    later = np.array([x[0] for x in clear])[np.asarray(tc) >= t[0]]
    assert later.min() >= c[0][0] - 1e-9


def test_hist_bins():
    assert campaign_record.hist_bins(0) == campaign_record.HIST_MIN_BINS
    assert campaign_record.hist_bins(400) == 20
    assert campaign_record.hist_bins(20_000) == campaign_record.HIST_BINS


def test_recording_name(rrd):
    names = recording_names(rrd)
    assert any(n.startswith("campaign: ") for n in names), names


def test_histograms(rrd, stats, samples):
    chunks = read_chunks(rrd)
    ok = ~samples["failed"].astype(bool)
    for j, t in enumerate(stats["analysis_times_s"]):
        c = chunks[campaign_record.histogram_path(t)]
        values = _tensor(_static(c, "BarChart:values"))
        centres = _tensor(_static(c, "BarChart:abscissa"))
        widths = np.ravel(_static(c, "BarChart:widths"))
        edges = np.array(_static(c, "bin_edges_m"))
        d = samples["d_rel_m"][ok, j]
        bins = campaign_record.hist_bins(len(d))
        assert bins == campaign_record.HIST_MIN_BINS  # 12 samples
        counts, expected_edges = np.histogram(d, bins=bins)
        assert len(values) == len(centres) == len(widths) == bins
        np.testing.assert_array_equal(values, counts)
        np.testing.assert_array_equal(edges, expected_edges)
        np.testing.assert_allclose(centres, 0.5 * (edges[:-1] + edges[1:]), rtol=0, atol=1e-12)
        np.testing.assert_allclose(widths, np.diff(edges), rtol=1e-6)
        assert values.sum() == ok.sum()
        # the safe distance as one red bar, as tall as the highest bin
        m = chunks[f"{campaign_record.histogram_path(t)}/safe_distance"]
        assert _tensor(_static(m, "BarChart:values")).tolist() == [counts.max()]
        assert _tensor(_static(m, "BarChart:abscissa")).tolist() == [15.0]


def test_summary(rrd, stats):
    (text,) = _static(read_chunks(rrd)[campaign_record.SUMMARY_PATH], "TextDocument:text")
    assert f"runs: {RUNS}, failed: {stats['failed']}, seed: {SEED}" in text
    for t in stats["analysis_times_s"]:
        key = f"{t:g}"
        m = stats["outputs"]["d_rel_m"][key]
        assert f"| {key} | {m['n']} | {m['mean']:.4g} | {m['std']:.4g} |" in text
    assert f"sample {stats['worst_clearance_sample']}" in text
    assert "reproduces the stored outputs exactly: yes" in text


def test_not_a_campaign(tmp_path):
    with pytest.raises(SepmjError, match="campaign"):
        campaign_record.write_campaign_recording(tmp_path / "x.rrd", tmp_path)


def test_incomplete_campaign(tmp_path):
    out = tmp_path / "camp"
    store.prepare(out, None, SHORT, "mc", RUNS, SEED, CHUNK)
    with pytest.raises(SepmjError, match="complete"):
        campaign_record.write_campaign_recording(tmp_path / "x.rrd", out)
    assert not (tmp_path / "x.rrd").exists()


def test_campaign_blueprint():
    assert isinstance(campaign_record.campaign_blueprint(), rrb.Blueprint)
    assert isinstance(campaign_record.campaign_blueprint([0.6, 3.0]), rrb.Blueprint)
    assert isinstance(campaign_record.campaign_blueprint([0.6], worst_index=3), rrb.Blueprint)
