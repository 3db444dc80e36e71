"""A Rerun recording of a vehicle's Monte Carlo campaign (`sepmj record`, `sepmj mc --rrd`).

A vehicle campaign (`sepmj.uq.vehicle`) keeps per pair the d_rel at each
analysis time and the minimum clearance, not d_rel curves on a time grid, so
its recording has no envelope and no sampled curves. What it holds (timeline
"sim_time", as `sepmj.views.vehicle_record`):

- `histograms/<pair>/d_rel_at_<t>s`: static BarChart of the pair's d_rel at
  each analysis time over the good samples, with its `safe_distance` bar (as
  `sepmj.views.campaign_series.log_histogram`); `histograms/<pair>/min_clearance`:
  the same of the pair's minimum clearance (samples whose minimum is infinite,
  a pair that never came near, are left out).
- `worst/...`: the min-clearance sample (`worst_sample`) re-run alone with its
  trace and written by `write_vehicle_recording`, every entity moved under
  `worst/`. `worst` holds static AnyValues: the sample index, the quantity it
  was chosen by, and whether the re-run reproduced the stored outputs exactly.
- `summary`: static TextDocument (markdown): runs, failures, seed, per pair the
  minimum clearance and P(recontact), P(d_rel < safe) at each analysis time, and
  the min-clearance sample.
"""

from __future__ import annotations

import json
import tempfile
import uuid
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from sepmj.core.errors import SepmjError
from sepmj.uq import store, uncertainty
from sepmj.views.campaign_record import hist_bins
from sepmj.views.campaign_series import HIST_RGB, SAFE_RGB
from sepmj.views.record_blueprint import TIMELINE

__all__ = ["WORST_BY", "WorstSample", "worst_sample", "write_vehicle_campaign_recording"]

WORST_ROOT = "worst"
HISTOGRAM_ROOT = "histograms"
SUMMARY_PATH = "summary"
# The column the min-clearance sample is chosen by: per sample, the smallest of
# its pairs' minimum clearances (`sepmj.uq.vehicle.columns`).
WORST_BY = "any.min_clearance_m"


@dataclass(frozen=True)
class WorstSample:
    """The good sample with the smallest clearance of any pair.

    index: its sample index; clearance_m: that clearance, m; by: the column
    (WORST_BY); failed_excluded: samples left out because they failed; ties:
    how many good samples share the smallest value (1: it is unique; when more,
    the first is taken).
    """

    index: int
    clearance_m: float
    by: str
    failed_excluded: int
    ties: int

    def as_dict(self) -> dict:
        return {
            "chosen_by": self.by,
            "value_m": self.clearance_m,
            "failed_excluded": self.failed_excluded,
            "samples_sharing_the_value": self.ties,
        }


def worst_sample(table: dict) -> WorstSample | None:
    """The min-clearance sample of a vehicle samples table; None if every sample failed."""
    ok = ~np.asarray(table["failed"], dtype=bool)
    if not ok.any():
        return None
    c = np.where(ok, np.asarray(table[WORST_BY], dtype=float), np.inf)
    row = int(np.argmin(c))
    return WorstSample(
        index=int(table["index"][row]),
        clearance_m=float(c[row]),
        by=WORST_BY,
        failed_excluded=int((~ok).sum()),
        ties=int(np.sum(ok & (c == c[row]))),
    )


def _part(name: str) -> str:
    return rr.escape_entity_path_part(name)


def _hist(pair: str, what: str) -> str:
    """Entity path of a pair's histogram: `histograms/<pair>/<what>`."""
    return f"{HISTOGRAM_ROOT}/{_part(pair)}/{what}"


def _histogram(rec, path: str, v: np.ndarray, safe_m: float | None) -> bool:
    """A static BarChart of the finite values of v at path (and a safe bar); False if none."""
    v = np.asarray(v, dtype=float)
    v = v[np.isfinite(v)]
    if not len(v):
        return False
    counts, edges = np.histogram(v, bins=hist_bins(len(v)))
    mid, w = 0.5 * (edges[:-1] + edges[1:]), np.diff(edges)
    rec.log(
        path,
        rr.BarChart(counts.astype(np.float64), color=HIST_RGB, abscissa=mid, widths=w),
        rr.AnyValues(bin_edges_m=edges),
        static=True,
    )
    if safe_m is not None:
        top = [float(counts.max())]
        bar = rr.BarChart(top, color=SAFE_RGB, abscissa=[safe_m], widths=[0.5 * float(w.mean())])
        rec.log(f"{path}/safe_distance", bar, static=True)
    return True


def _rerun_worst(sc, params, table: dict, w: WorstSample, tmp: Path) -> tuple[list, bool]:
    """Sample w re-run alone, traced: its recording's chunks under `worst/`, and
    whether it reproduced the stored pair outputs and failure exactly."""
    from sepmj.sim.nbody.engine import VehicleEngine
    from sepmj.uq.vehicle import columns
    from sepmj.views import vehicle
    from sepmj.views.vehicle_record import write_vehicle_recording

    row = int(np.searchsorted(table["index"], w.index))
    x = table["inputs"][row]
    ov = {q.path: np.array([x[i]]) for i, q in enumerate(params)}
    res = VehicleEngine(sc, 1, ov).run(trace=True)
    cols = columns(res)
    same = all(
        np.array_equal(np.asarray(cols[k])[0], np.asarray(table[k])[row], equal_nan=True)
        for k in cols
        if k in table and k != "fail_reason"
    )
    model, bodies, pairs, trace, events = vehicle.from_result(res)
    single = write_vehicle_recording(
        tmp / "worst.rrd", model, bodies, pairs, trace, events,
        title=f"sample {w.index}", safe_distance_m=sc.analysis.safe_distance_m,
    )  # fmt: skip
    chunks = [
        c.with_entity_path(f"/{WORST_ROOT}/{c.entity_path.lstrip('/')}")
        for c in rr.chunk.RrdReader(single).stream().to_chunks()
        if not c.entity_path.lstrip("/").startswith("__")  # recording properties
    ]
    return chunks, same


def _summary(st: dict, w: WorstSample | None, same: bool) -> str:
    lines = [
        f"# Monte Carlo of {st.get('scenario')}",
        "",
        f"{st['runs']} runs, {st['failed']} failed, seed {st['seed']}.",
        "",
        "| pair | min clearance mean [m] | sigma [m] | P(recontact) |",
        "|---|---|---|---|",
    ]
    for name, e in st.get("pairs", {}).items():
        m, p = e["min_clearance_m"], e["p_recontact"]

        def f(x) -> str:
            return "-" if x is None else f"{x:.4g}"

        lines.append(f"| {name} | {f(m['mean'])} | {f(m['std'])} | {f(p['p'])} |")
    lines += ["", "P(d_rel < safe distance):", ""]
    for t, p in st.get("p_unsafe", {}).items():
        lines.append(f"- +{t} s: {p['p']:.3g}")
    if w is not None:
        lines += [
            "",
            f"Min-clearance sample: {w.index}, {w.by} = {w.clearance_m:.6g} m "
            f"({w.ties} good samples share it, {w.failed_excluded} failed left out); "
            f"its re-run reproduces the stored outputs exactly: {'yes' if same else 'NO'}.",
        ]
    return "\n".join(lines) + "\n"


def _blueprint(pairs: Sequence[str], times_s: Sequence[float], w: WorstSample | None):
    who = f"sample {w.index}" if w is not None else "min-clearance sample"
    hists = [
        rrb.BarChartView(name=f"{p}: d_rel at +{t:g} s", origin=_hist(p, f"d_rel_at_{t:g}s"))
        for p in pairs
        for t in times_s
    ]
    hists += [
        rrb.BarChartView(name=f"{p}: min clearance", origin=_hist(p, "min_clearance"))
        for p in pairs
    ]
    scene = rrb.Spatial3DView(
        name=f"{who}: bodies",
        origin=f"{WORST_ROOT}/world",
        contents=["$origin/**", f"- {WORST_ROOT}/world/bodies/*/collision/**"],
    )
    plots = rrb.TimeSeriesView(name=f"{who}: d_rel and clearance [m]", origin=f"{WORST_ROOT}/plots")
    texts = rrb.Tabs(
        rrb.TextDocumentView(name="summary", origin=SUMMARY_PATH, contents="$origin"),
        rrb.TextLogView(name=f"{who}: events", origin=f"{WORST_ROOT}/events"),
    )
    left = rrb.Tabs(*hists) if hists else texts
    return rrb.Blueprint(
        rrb.Horizontal(left, rrb.Vertical(scene, plots, texts), column_shares=[1, 1]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline=TIMELINE, state="collapsed"),
    )


def write_vehicle_campaign_recording(
    path: str | Path,
    campaign_dir: str | Path,
    *,
    application_id: str = "sepmj-campaign",
    sinks: Sequence[rr.GrpcSink] = (),
) -> Path:
    """Write a complete vehicle Monte Carlo campaign to an .rrd file (module docstring).

    Args:
        path: the .rrd file (its folder is created; an existing file is replaced).
        campaign_dir: a complete vehicle campaign directory (samples.npz, stats.json).
        application_id: the Rerun application id.
        sinks: live Rerun sinks (see `sepmj.views.live`) that get the same stream.

    Returns:
        The path written, once the file is complete.

    Raises:
        SepmjError: not a complete campaign directory.
    """
    campaign_dir, path = Path(campaign_dir), Path(path)
    cfg = store.CampaignConfig.load(campaign_dir)
    sc = store.campaign_scenario(campaign_dir, cfg)
    params = uncertainty.resolve(sc)
    try:
        st = json.loads((campaign_dir / store.STATS).read_text())
        with np.load(campaign_dir / store.SAMPLES_NPZ) as z:
            table = {k: z[k] for k in z.files}
    except FileNotFoundError as e:
        what = Path(e.filename).name
        raise SepmjError(f"{campaign_dir}: no {what}: is the campaign complete?") from None
    pairs = list(st.get("pairs", {}))
    times_s = [float(t) for t in st["analysis_times_s"]]
    safe = float(sc.analysis.safe_distance_m)
    ok = ~table["failed"].astype(bool)
    w = worst_sample(table)
    chunks, same = [], False
    if w is not None:
        with tempfile.TemporaryDirectory(prefix="sepmj-worst-") as tmp:
            chunks, same = _rerun_worst(sc, params, table, w, Path(tmp))
    blueprint = _blueprint(pairs, times_s, w)
    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(application_id, recording_id=uuid.uuid4())
    if sinks:
        rec.set_sinks(rr.FileSink(path), *sinks, default_blueprint=blueprint)
    else:
        rec.save(path, default_blueprint=blueprint)
    try:
        rec.send_recording_name(f"campaign: {st.get('scenario', sc.name)} ({st['runs']} runs)")
        for p in pairs:
            d = table[f"{p}.d_rel_m"][ok]
            for j, t in enumerate(times_s):
                _histogram(rec, _hist(p, f"d_rel_at_{t:g}s"), d[:, j], safe)
            _histogram(rec, _hist(p, "min_clearance"), table[f"{p}.min_clearance_m"][ok], None)
        if w is not None:
            rec.send_chunks(chunks)
            rec.log(
                WORST_ROOT,
                rr.AnyValues(
                    sample_index=w.index,
                    chosen_by=w.by,
                    min_clearance_m=w.clearance_m,
                    reproduces_stored_outputs_exactly=same,
                ),  # fmt: skip
                static=True,
            )
        text = _summary(st, w, same)
        rec.log(SUMMARY_PATH, rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
    finally:
        rec.flush()
        rec.disconnect()
    return path
