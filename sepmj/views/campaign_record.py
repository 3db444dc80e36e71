"""A Rerun recording of a Monte Carlo campaign: envelope, sampled runs, min-clearance run.

`write_campaign_recording` turns a complete Monte Carlo campaign directory
(`samples.npz`, `stats.json`, `campaign.json`, `scenario.toml`; see
`sepmj.uq.runner`) into one `.rrd` file that the Rerun Viewer opens with
`campaign_blueprint()`'s layout (`sepmj.views.campaign_blueprint`). Everything
goes through an explicit `rr.RecordingStream`; the global recording is never
touched. The recording is named "campaign: <scenario> (<runs> runs)".

Layout of the recording (timeline "sim_time", a duration: s after clamp
release, as in `sepmj.views.record`):

- `plots/envelope/p0.135`, `plots/envelope/median`, `plots/envelope/p99.865`:
  Scalars, the empirical 0.135 %, 50 % and 99.865 % quantiles of d_rel over the
  good samples on the campaign's 50 ms grid (`samples.npz` `d_rel_grid_m`,
  `sepmj.uq.envelope`), no normal law assumed; `plots/envelope/ci/<p>/lower`
  and `.../upper`: each quantile's distribution-free 95 % interval, logged only
  at the grid times where the sample is large enough for that bound to exist;
  `plots/envelope/mean`: E[d_rel] (stats.json `grid`); `plots/envelope/safe_distance`:
  the scenario's (nominal) safe distance as a constant line over the grid.
- `plots/trajectories`: the d_rel(t) curves of up to `max_trajectories` good
  samples (`samples.npz` `d_rel_grid_m`), chosen reproducibly by
  `trajectory_sample`. They are logged as ONE entity holding a batch of scalars
  per grid time (instance k is curve k), not one entity per curve: a batch is
  one chunk (about 0.1 MB for 200 curves of 61 points against about 1.2 MB and
  400 chunks for 200 entities) and one query in the viewer. Static on the entity:
  SeriesLines (thin grey, one legend name "sample <index>" per curve) and
  AnyValues `sample_index`, the campaign sample index of each instance, in
  instance order (ascending).
- `worst/...`: the min-clearance sample (stats.json `worst_clearance_sample`:
  the smallest clearance after the spring stroke) re-run alone with trace and
  written by `sepmj.views.record.write_recording`, exactly the single-run
  recording, every entity moved under `worst/`: `worst/world/booster`,
  `worst/world/payload` (with `geom/...`, `collision/...`), `worst/world/chute`,
  `worst/world/riser`, `worst/world/trajectory/...`, `worst/world/frames/...`,
  `worst/plots/...`, `worst/events`. `worst` itself holds static AnyValues:
  the sample index and whether the re-run reproduced the stored outputs exactly.
  `plots/worst_clearance/minimum`: SeriesPoints, that smallest clearance after
  the stroke at its time, m.
- `histograms/d_rel_at_<t>s` (t as `f"{t:g}"`, e.g. `d_rel_at_0.6s`): static
  BarChart of d_rel at each analysis time over the good samples, `hist_bins(n)`
  equal bins (sqrt(n), from 10 to `HIST_BINS`); `abscissa` is the bin centres
  and `widths` the bin widths, so the x axis is d_rel in m; static AnyValues
  `bin_edges_m`, `time_after_release_s`.
  Under it, `safe_distance`: one red bar at the safe distance, as tall as the
  highest bin.
- `summary`: static TextDocument (markdown): runs, failures, seed, the d_rel
  percentiles and P(d_rel < safe) at each analysis time, the min-clearance sample.
"""

from __future__ import annotations

import json
import tempfile
import uuid
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import rerun as rr

from sepmj.core.errors import SepmjError
from sepmj.sim.engine import Engine
from sepmj.uq import store, uncertainty
from sepmj.views.campaign_blueprint import (
    CI_ROOT,
    ENVELOPE,
    HIGH_PATH,
    HISTOGRAM_ROOT,
    LOW_PATH,
    MEAN_PATH,
    MEDIAN_PATH,
    SAFE_PATH,
    SUMMARY_PATH,
    TRAJECTORIES_PATH,
    WORST_MIN_PATH,
    WORST_ROOT,
    campaign_blueprint,
    histogram_path,
)
from sepmj.views.campaign_series import MEAN_RGB, SAFE_RGB, log_envelope, log_histogram
from sepmj.views.campaign_summary import summary_markdown
from sepmj.views.record import TIMELINE, durations, view_eyes, write_recording

__all__ = [
    "ENVELOPE",
    "HISTOGRAM_ROOT",
    "HIST_BINS",
    "hist_bins",
    "MEAN_PATH",
    "MEDIAN_PATH",
    "LOW_PATH",
    "HIGH_PATH",
    "CI_ROOT",
    "SAFE_PATH",
    "SUMMARY_PATH",
    "TRAJECTORIES_PATH",
    "WORST_ROOT",
    "WORST_MIN_PATH",
    "campaign_blueprint",
    "histogram_path",
    "trajectory_sample",
    "write_campaign_recording",
]

HIST_BINS = 60  # the most bins; fewer for small campaigns (hist_bins)
HIST_MIN_BINS = 10


def hist_bins(n: int) -> int:
    """Histogram bins for n finite values: sqrt(n), between HIST_MIN_BINS and HIST_BINS."""
    return int(np.clip(np.ceil(np.sqrt(max(n, 1))), HIST_MIN_BINS, HIST_BINS))


TRAJECTORY_RGBA = (140, 140, 140, 110)
WORST_MIN_RGB = (240, 60, 200)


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


def _rerun_worst(sc, params, table: dict, k: int, tmpdir: Path) -> tuple[list, dict]:
    """Re-run sample k alone, traced: its single-run recording's chunks under `worst/`, and facts.

    Returns:
        (chunks, info): info holds "index", "reproduces", "min_clearance_m",
        "min_clearance_t_s" (s after release, NaN if none after the stroke),
        "inputs" and "eyes" (the stage views' eyes, `sepmj.views.record.view_eyes`).
    """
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
    single = write_recording(tmpdir / "worst.rrd", res, eng.vehicle, sc, with_blueprint=False)
    chunks = [
        c.with_entity_path(f"/{WORST_ROOT}/{c.entity_path.lstrip('/')}")
        for c in rr.chunk.RrdReader(single).stream().to_chunks()
        if not c.entity_path.lstrip("/").startswith("__")  # recording properties
    ]
    tr = res.trace.arrays()
    info = {
        "index": k,
        "reproduces": same,
        "min_clearance_m": float(res.min_clearance_after_stroke_m[0]),
        "min_clearance_t_s": float(res.min_clearance_after_stroke_time_s[0]),
        "inputs": {q.path: float(x[i]) for i, q in enumerate(params)},
        "eyes": view_eyes(tr, 0, eng.vehicle),
    }
    return chunks, info


def _clearance_window(worst: dict | None) -> tuple[float, float] | None:
    """The clearance panel's time window: up to 4 x the time of the minimum, >= 0.25 s."""
    if worst is None or not np.isfinite(worst["min_clearance_t_s"]):
        return None
    return (-0.01, max(0.25, 4.0 * worst["min_clearance_t_s"]))


def write_campaign_recording(
    path: str | Path,
    campaign_dir: str | Path,
    *,
    max_trajectories: int = 200,
    application_id: str = "sepmj-campaign",
    sinks: Sequence[rr.FileSink | rr.GrpcSink | rr.GrpcServerSink] = (),
) -> Path:
    """Write a complete Monte Carlo campaign to an .rrd file (see the module docstring).

    Args:
        path: the .rrd file to write (its folder is created; an existing file is replaced).
        campaign_dir: a complete Monte Carlo campaign directory (samples.npz, stats.json).
        max_trajectories: at most this many sampled d_rel curves (0: none).
        application_id: the Rerun application id (the viewer keys blueprints on it).
        sinks: live Rerun sinks (see `sepmj.views.live`) that get the same stream.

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

    # The min-clearance sample first: its eyes go into the blueprint.
    worst, worst_chunks = None, []
    k = st.get("worst_clearance_sample")
    if k is not None:
        with tempfile.TemporaryDirectory(prefix="sepmj-worst-") as tmp:
            worst_chunks, worst = _rerun_worst(sc, params, table, int(k), Path(tmp))
    blueprint = campaign_blueprint(
        times_s,
        worst_index=None if worst is None else worst["index"],
        eyes=None if worst is None else worst["eyes"],
        clearance_window_s=_clearance_window(worst),
    )

    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(application_id, recording_id=uuid.uuid4())
    if sinks:
        rec.set_sinks(rr.FileSink(path), *sinks, default_blueprint=blueprint)
    else:
        rec.save(path, default_blueprint=blueprint)
    try:
        rec.send_recording_name(f"campaign: {st.get('scenario', sc.name)} ({st['runs']} runs)")
        grid_times = [rr.TimeColumn(TIMELINE, duration=durations(t_grid))]
        good_curves = table["d_rel_grid_m"][ok]

        # ------------------------------------------------ envelope and safe line
        if len(t_grid) and good_curves.shape[1:] == t_grid.shape:
            log_envelope(rec, t_grid, good_curves)
        mean = np.asarray(grid["mean"], dtype=float)
        if len(mean) == len(t_grid) and len(t_grid):
            rec.log(
                MEAN_PATH,
                rr.SeriesLines(names="E[d_rel] [m]", colors=[MEAN_RGB], widths=1.5),
                static=True,
            )
            rec.send_columns(
                MEAN_PATH, indexes=grid_times, columns=rr.Scalars.columns(scalars=mean)
            )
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
            log_histogram(rec, t, d, safe, hist_bins(int(np.isfinite(d).sum())))

        # ------------------------------------------------ min-clearance sample
        if worst is not None:
            rec.send_chunks(worst_chunks)
            rec.log(
                WORST_ROOT,
                rr.AnyValues(
                    sample_index=worst["index"],
                    reproduces_stored_outputs_exactly=worst["reproduces"],
                ),
                static=True,
            )
            if np.isfinite(worst["min_clearance_t_s"]):
                rec.log(
                    WORST_MIN_PATH,
                    rr.SeriesPoints(
                        names="smallest after the stroke [m]",
                        colors=[WORST_MIN_RGB],
                        marker_sizes=[4.0],
                    ),
                    static=True,
                )
                rec.send_columns(
                    WORST_MIN_PATH,
                    indexes=[
                        rr.TimeColumn(TIMELINE, duration=durations([worst["min_clearance_t_s"]]))
                    ],
                    columns=rr.Scalars.columns(scalars=[worst["min_clearance_m"]]),
                )

        # ------------------------------------------------ summary
        text = summary_markdown(st, campaign_dir, safe, params, shown, int(ok.sum()), worst)
        rec.log(SUMMARY_PATH, rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
    finally:
        rec.flush()
        rec.disconnect()  # drops the file sink: footer written, file closed
    return path
