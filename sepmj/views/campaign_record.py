"""A Rerun recording of a Monte Carlo campaign: envelope, sampled runs, worst run, histograms.

`write_campaign_recording` turns a complete Monte Carlo campaign directory
(`samples.npz`, `stats.json`, `campaign.json`, `scenario.toml`; see
`sepmj.uq.runner`) into one `.rrd` file that the Rerun Viewer opens with
`campaign_blueprint()`'s layout. Everything goes through an explicit
`rr.RecordingStream`; the global recording is never touched.

Layout of the recording (timeline "sim_time", a duration: s after clamp
release, as in `sepmj.views.record`):

- `plots/envelope/mean`, `plots/envelope/plus3sigma`, `plots/envelope/minus3sigma`:
  Scalars, E[d_rel] and E +- 3 sigma on the campaign's 50 ms grid (stats.json
  `grid`, exact float64); `plots/envelope/safe_distance`: the scenario's
  (nominal) safe distance as a constant line over the grid.
- `plots/trajectories`: the d_rel(t) curves of up to `max_trajectories` good
  samples (`samples.npz` `d_rel_grid_m`), chosen reproducibly by
  `trajectory_sample`. They are logged as ONE entity holding a batch of scalars
  per grid time (instance k is curve k), not one entity per curve: a batch is
  one chunk (about 0.1 MB for 200 curves of 61 points against about 1.2 MB and
  400 chunks for 200 entities) and one query in the viewer. Static on the entity:
  SeriesLines (thin grey, one legend name "sample <index>" per curve) and
  AnyValues `sample_index`, the campaign sample index of each instance, in
  instance order (ascending).
- `worst/...`: the worst-clearance sample (stats.json `worst_clearance_sample`)
  re-run alone with trace and written by `sepmj.views.record.write_recording`, exactly
  the single-run recording, every entity moved under `worst/`:
  `worst/world/booster`, `worst/world/payload` (with `geom/...`, `collision/...`),
  `worst/world/chute`, `worst/world/riser`, `worst/world/trajectory/...`,
  `worst/plots/...`, `worst/events`. `worst` itself holds static AnyValues:
  the sample index and whether the re-run reproduced the stored outputs exactly.
- `histograms/d_rel_at_<t>s` (t as `f"{t:g}"`, e.g. `d_rel_at_0.6s`): static
  BarChart of d_rel at each analysis time over the good samples, `HIST_BINS`
  equal bins; `abscissa` is the bin centres and `widths` the bin widths, so the
  x axis is d_rel in m; static AnyValues `bin_edges_m`, `time_after_release_s`.
- `summary`: static TextDocument (markdown): runs, failures, seed, the d_rel
  moments and P(d_rel < safe) at each analysis time, the worst sample.
"""

from __future__ import annotations

import json
import tempfile
import uuid
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from sepmj.core.errors import SepmjError
from sepmj.sim.engine import Engine
from sepmj.uq import store, uncertainty
from sepmj.views.campaign_summary import summary_markdown
from sepmj.views.record import STAGES, TIMELINE, durations, write_recording

ENVELOPE = "plots/envelope"
MEAN_PATH = f"{ENVELOPE}/mean"
PLUS_PATH = f"{ENVELOPE}/plus3sigma"
MINUS_PATH = f"{ENVELOPE}/minus3sigma"
SAFE_PATH = f"{ENVELOPE}/safe_distance"
TRAJECTORIES_PATH = "plots/trajectories"
WORST_ROOT = "worst"
HISTOGRAM_ROOT = "histograms"
SUMMARY_PATH = "summary"
HIST_BINS = 60

MEAN_RGB = (20, 20, 20)
SIGMA_RGB = (230, 120, 20)
SAFE_RGB = (200, 40, 40)
TRAJECTORY_RGBA = (140, 140, 140, 110)
HIST_RGB = (60, 110, 220)


def histogram_path(t_s: float) -> str:
    """Entity path of the d_rel histogram at t_s s after release."""
    return f"{HISTOGRAM_ROOT}/d_rel_at_{t_s:g}s"


def trajectory_sample(
    index: np.ndarray, failed: np.ndarray, seed: int, max_trajectories: int
) -> np.ndarray:
    """The sample indices whose d_rel curves are recorded, ascending.

    `np.random.default_rng(seed).choice(good, size, replace=False)`, sorted, with
    `good` the indices of the samples that did not fail and
    size = min(max_trajectories, len(good)): the same campaign and
    max_trajectories always give the same curves.
    """
    good = np.asarray(index)[~np.asarray(failed, dtype=bool)]
    size = int(min(max(int(max_trajectories), 0), len(good)))
    if size == 0:
        return np.zeros(0, dtype=np.int64)
    chosen = np.random.default_rng(seed).choice(good, size, replace=False)
    return np.sort(chosen).astype(np.int64)


def campaign_blueprint(
    analysis_times_s: Sequence[float] = (),
    *,
    tracking_entity: str | None = f"{WORST_ROOT}/world/payload",
) -> rrb.Blueprint:
    """The viewer layout of a campaign recording.

    Left: the d_rel time series (E, E +- 3 sigma, safe distance, the sampled
    curves and the worst sample's d_rel; no legend, the 200 curves would bury
    it: the view's name gives the colours) above one bar chart per analysis time.
    Right: the worst sample's 3D scene (collision geoms hidden; the eye follows
    tracking_entity unless None) above tabs with the summary text and the worst
    sample's events.

    Args:
        analysis_times_s: the campaign's analysis times (one histogram view each).
        tracking_entity: entity path the 3D eye follows, or None for a free eye.
    """
    envelope = rrb.TimeSeriesView(
        name="d_rel [m]: E (black), E±3σ (orange), safe (red), samples (grey), worst (blue)",
        origin="/",
        contents=[
            TRAJECTORIES_PATH,
            MEAN_PATH,
            PLUS_PATH,
            MINUS_PATH,
            SAFE_PATH,
            f"{WORST_ROOT}/plots/d_rel/d_rel",
        ],
        plot_legend=rrb.PlotLegend(visible=False),
    )
    hist_views = [
        rrb.BarChartView(name=f"d_rel at {t:g} s [m]", origin=histogram_path(t), contents="$origin")
        for t in analysis_times_s
    ]
    left = (
        rrb.Vertical(envelope, rrb.Horizontal(*hist_views), row_shares=[3, 2])
        if hist_views
        else envelope
    )
    eye = rrb.EyeControls3D(tracking_entity=tracking_entity) if tracking_entity else None
    scene = rrb.Spatial3DView(
        name="worst-clearance sample",
        origin=f"{WORST_ROOT}/world",
        contents="$origin/**",
        eye_controls=eye,
        overrides={
            f"{WORST_ROOT}/world/{s}/collision": rrb.EntityBehavior(visible=False) for s in STAGES
        },
    )
    texts = rrb.Tabs(
        rrb.TextDocumentView(name="summary", origin=SUMMARY_PATH, contents="$origin"),
        rrb.TextLogView(name="worst sample events", origin=f"{WORST_ROOT}/events"),
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            left,
            rrb.Vertical(scene, texts, row_shares=[3, 2]),
            column_shares=[1, 1],
        ),
        rrb.TimePanel(timeline=TIMELINE),
    )


def _read_stats(campaign_dir: Path) -> dict:
    p = campaign_dir / store.STATS
    try:
        st = json.loads(p.read_text())
    except FileNotFoundError:
        raise SepmjError(
            f"{campaign_dir} has no {store.STATS}: is the campaign complete?"
        ) from None
    except (OSError, json.JSONDecodeError) as e:
        raise SepmjError(f"cannot read {p}: {e}") from None
    if st.get("method") != "mc":
        raise SepmjError(
            f"{campaign_dir} is not a Monte Carlo campaign (method {st.get('method')!r})"
        )
    return st


def _log_worst(rec: rr.RecordingStream, sc, params, table: dict, k: int, tmpdir: Path) -> dict:
    """Re-run sample k alone, traced, and send its single-run recording under `worst/`."""
    row = int(np.searchsorted(table["index"], k))
    if row >= len(table["index"]) or int(table["index"][row]) != k:
        raise SepmjError(f"sample {k} is not in {store.SAMPLES_NPZ}")
    x = table["inputs"][row]
    ov = {q.path: np.array([x[i]]) for i, q in enumerate(params)}
    eng = Engine(sc, 1, ov, nthread=1)
    res = eng.run(trace=True)
    same = bool(
        np.array_equal(res.d_rel_m[0], table["d_rel_m"][row], equal_nan=True)
        and np.array_equal(res.d_rel_grid_m[0], table["d_rel_grid_m"][row], equal_nan=True)
        and bool(res.failed[0]) == bool(table["failed"][row])
    )
    single = write_recording(tmpdir / "worst.rrd", res, eng.vehicle, sc)
    chunks = [
        c.with_entity_path(f"/{WORST_ROOT}/{c.entity_path.lstrip('/')}")
        for c in rr.chunk.RrdReader(single).stream().to_chunks()
        if not c.entity_path.lstrip("/").startswith("__")  # recording properties
    ]
    rec.send_chunks(chunks)
    rec.log(
        WORST_ROOT,
        rr.AnyValues(sample_index=k, reproduces_stored_outputs_exactly=same),
        static=True,
    )
    return {
        "index": k,
        "reproduces": same,
        "min_clearance_m": float(res.min_clearance_after_stroke_m[0]),
        "inputs": {q.path: float(x[i]) for i, q in enumerate(params)},
    }


def write_campaign_recording(
    path: str | Path,
    campaign_dir: str | Path,
    *,
    max_trajectories: int = 200,
    application_id: str = "sepmj-campaign",
) -> Path:
    """Write a complete Monte Carlo campaign to an .rrd file (see the module docstring).

    Args:
        path: the .rrd file to write (its folder is created; an existing file is replaced).
        campaign_dir: a complete Monte Carlo campaign directory (samples.npz, stats.json).
        max_trajectories: at most this many sampled d_rel curves (0: none).
        application_id: the Rerun application id (the viewer keys blueprints on it).

    Returns:
        The path written, once the file is complete (flushed and closed).

    Raises:
        SepmjError: not a complete Monte Carlo campaign directory.
    """
    campaign_dir = Path(campaign_dir)
    path = Path(path)
    cfg = store.CampaignConfig.load(campaign_dir)
    st = _read_stats(campaign_dir)
    sc = store.campaign_scenario(campaign_dir, cfg)
    params = uncertainty.resolve(sc)
    npz = campaign_dir / store.SAMPLES_NPZ
    if not npz.is_file():
        raise SepmjError(f"{campaign_dir} has no {store.SAMPLES_NPZ}: is the campaign complete?")
    with np.load(npz) as z:
        table = {
            k: z[k]
            for k in ("index", "inputs", "failed", "d_rel_m", "d_rel_grid_m", "input_paths")
            if k in z.files
        }
    if "input_paths" in table and [str(p) for p in table["input_paths"]] != [
        q.path for q in params
    ]:
        raise SepmjError(f"{npz}: its inputs do not match the campaign scenario's dispersions")
    if np.any(np.diff(table["index"]) <= 0):
        raise SepmjError(f"{npz}: sample indices are not ascending")
    failed = table["failed"].astype(bool)
    ok = ~failed
    times_s = [float(t) for t in st["analysis_times_s"]]
    grid = st["grid"]
    t_grid = np.asarray(grid["t_s"], dtype=float)
    safe = float(sc.analysis.safe_distance_m)

    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(application_id, recording_id=uuid.uuid4())
    rec.save(path, default_blueprint=campaign_blueprint(times_s))
    try:
        grid_times = [rr.TimeColumn(TIMELINE, duration=durations(t_grid))]

        # ------------------------------------------------ envelope and safe line
        mean = np.asarray(grid["mean"], dtype=float)
        std = np.asarray(grid["std"], dtype=float)
        series = []
        if len(mean) == len(t_grid) and len(t_grid):
            series.append((MEAN_PATH, "E[d_rel] [m]", MEAN_RGB, 2.0, mean))
        if len(std) == len(t_grid) and len(t_grid):
            series.append((PLUS_PATH, "E+3σ [m]", SIGMA_RGB, 1.5, mean + 3 * std))
            series.append((MINUS_PATH, "E−3σ [m]", SIGMA_RGB, 1.5, mean - 3 * std))
        for entity, name, rgb, width, values in series:
            rec.log(entity, rr.SeriesLines(names=name, colors=[rgb], widths=width), static=True)
            rec.send_columns(entity, indexes=grid_times, columns=rr.Scalars.columns(scalars=values))
        if len(t_grid):
            rec.log(
                SAFE_PATH,
                rr.SeriesLines(names="safe distance [m]", colors=[SAFE_RGB], widths=1.5),
                static=True,
            )
            rec.send_columns(
                SAFE_PATH,
                indexes=[rr.TimeColumn(TIMELINE, duration=durations(t_grid[[0, -1]]))],
                columns=rr.Scalars.columns(scalars=[safe, safe]),
            )

        # ------------------------------------------------ sampled trajectories
        shown = trajectory_sample(table["index"], failed, int(st["seed"]), max_trajectories)
        if len(shown) and len(t_grid):
            rows = np.searchsorted(table["index"], shown)
            curves = table["d_rel_grid_m"][rows]  # (K, G)
            n = len(shown)
            rec.log(
                TRAJECTORIES_PATH,
                rr.SeriesLines(
                    names=[f"sample {i}" for i in shown],
                    colors=[TRAJECTORY_RGBA] * n,
                    widths=[0.5] * n,
                ),
                rr.AnyValues(sample_index=shown),
                static=True,
            )
            rec.send_columns(
                TRAJECTORIES_PATH,
                indexes=grid_times,
                columns=rr.Scalars.columns(scalars=np.ascontiguousarray(curves.T)),  # (G, K)
            )

        # ------------------------------------------------ histograms
        for j, t in enumerate(times_s):
            d = table["d_rel_m"][ok, j]
            d = d[np.isfinite(d)]
            if not len(d):
                continue
            counts, edges = np.histogram(d, bins=HIST_BINS)
            rec.log(
                histogram_path(t),
                rr.BarChart(
                    counts.astype(np.float64),
                    color=HIST_RGB,
                    abscissa=0.5 * (edges[:-1] + edges[1:]),
                    widths=np.diff(edges),
                ),
                rr.AnyValues(bin_edges_m=edges, time_after_release_s=t),
                static=True,
            )

        # ------------------------------------------------ worst-clearance sample
        worst = None
        k = st.get("worst_clearance_sample")
        if k is not None:
            with tempfile.TemporaryDirectory(prefix="sepmj-worst-") as tmp:
                worst = _log_worst(rec, sc, params, table, int(k), Path(tmp))

        # ------------------------------------------------ summary
        text = summary_markdown(st, campaign_dir, safe, params, shown, int(ok.sum()), worst)
        rec.log(SUMMARY_PATH, rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
    finally:
        rec.flush()
        rec.disconnect()  # drops the file sink: footer written, file closed
    return path
