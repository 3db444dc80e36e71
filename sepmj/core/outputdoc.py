# ruff: noqa: E501  (a table of descriptions: one entry a line reads best)
"""What each output file is, and what each of its keys means: the data the output
reference page (docs/reference/outputs.md, `tools/gen_reference.py`) is made of.

A key is a dotted path into a JSON file (`[]`: each element of a list of
objects) or a CSV column. `<name>` stands for one or more path segments whose
names vary: an analysis time, a table axis, a dispersed parameter's path, a
quantity. tests/test_docs_commands.py runs the tutorial and the how-to guides and
fails when a file they write, or a key in it, matches no entry here.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path


@dataclass(frozen=True)
class OutputFile:
    """One output file.

    Attributes:
        file: its name, or its path's tail with `<name>` parts (chunks/<range>.npz).
        by: the commands that write it.
        what: what it holds.
        keys: each key (or column) pattern and its meaning.
    """

    file: str
    by: str
    what: str
    keys: dict[str, str] = field(default_factory=dict)


def _stat_block(prefix: str, what: str) -> dict[str, str]:
    """The keys of one Monte Carlo statistics block (`sepmj.uq.stats`)."""
    return {
        f"{prefix}.mean": f"{what}: the sample mean",
        f"{prefix}.std": "the sample standard deviation σ",
        f"{prefix}.min": "the smallest sample",
        f"{prefix}.max": "the largest sample",
        f"{prefix}.n": "good samples it is taken over (failed samples excluded)",
        f"{prefix}.minus3sigma": "mean − 3σ",
        f"{prefix}.plus3sigma": "mean + 3σ",
        f"{prefix}.ci95_mean": "the 95% confidence interval of the mean [lo, hi]",
        f"{prefix}.ci95_std": "the 95% confidence interval of σ [lo, hi]",
        f"{prefix}.percentiles.<p>": "the 0.135, 2.5, 50, 97.5 and 99.865 percentiles (keys p0.135 ...)",
        f"{prefix}.order_statistic_bounds.<bound>.<field>": (
            "Hanson & Beard distribution-free bounds: the 99.865th-percentile upper and "
            "0.135th-percentile lower bound at 90% confidence (`side`, `p`, `confidence`, "
            "`n`, the order statistic's `rank` and its `value`; null where n is too small)"
        ),
    }


def _proportion(prefix: str, what: str) -> dict[str, str]:
    """A Monte Carlo proportion with its Clopper-Pearson interval."""
    return {
        f"{prefix}.p": f"{what}: the sample proportion",
        f"{prefix}.count": "samples in which it happened",
        f"{prefix}.n": "good samples",
        f"{prefix}.ci95": "its 95% interval [lo, hi]",
        f"{prefix}.ci_method": "how the interval is computed (Clopper–Pearson, or across QMC replicates)",
        f"{prefix}.failed_counted_as_event.p": "the proportion with every failed sample counted in",
        f"{prefix}.failed_counted_as_event.ci95": "its 95% interval",
    }


_DISPERSION_TABLE = {
    "dispersions[].path": "the dispersed key",
    "dispersions[].label": "its label",
    "dispersions[].law": "normal, truncnormal or uniform",
    "dispersions[].nominal": "the law's centre",
    "dispersions[].sigma": "its standard deviation (of the truncated law for truncnormal)",
    "dispersions[].lo": "the lower bound of a bounded law (null: none)",
    "dispersions[].hi": "the upper bound of a bounded law (null: none)",
    "dispersions[].spread": "the spread as declared (e.g. ±30% at 3σ)",
    "dispersions[].source": "where the law and spread come from",
}

_PARAMETERS = {
    "parameters[].path": "a dispersed parameter's key",
    "parameters[].label": "its label",
    "parameters[].law": "its law",
    "parameters[].nominal": "its nominal",
    "parameters[].sigma": "its σ",
    "parameters[].scale": "the scale of its law (σ, or the half-width of a uniform)",
    "parameters[].lo": "its lower bound (null: none)",
    "parameters[].hi": "its upper bound (null: none)",
}

_REFERENCE = {
    "reference.label": "the scenario's `[reference]`: its label (null: no reference)",
    "reference.source": "the citation",
    "reference.values[].<field>": "each published value, as in the scenario's `[[reference.values]]`",
    "reference.agreement[].<field>": "the source's FOSM-MC agreement (`[[reference.agreement]]`)",
    "reference.figures.<figure>": "the source's figures ours are analogues of",
}

_TABLES_SUMMARY = {
    "tables_outside_grid.<axis>.fraction_of_steps": (
        "per table axis (e.g. aero.booster.mach): the fraction of the run's steps it "
        "was queried outside its grid (held at the end value there)"
    ),
    "tables_outside_grid.<axis>.grid": "the grid's ends",
    "tables_outside_grid.<axis>.queried": "the range queried [min, max]",
    "tables_outside_grid.<axis>.unit": "the axis' unit",
}

_TABLES_BATCH = {
    "tables_outside_grid.<axis>.share_of_samples": (
        "per table axis: the share of the good samples (or FOSM points) that queried it "
        "outside its grid"
    ),
    "tables_outside_grid.<axis>.samples_affected": "how many of them",
    "tables_outside_grid.<axis>.n": "of how many",
    "tables_outside_grid.<axis>.grid": "the grid's ends",
    "tables_outside_grid.<axis>.queried": "the range queried over them",
    "tables_outside_grid.<axis>.unit": "the axis' unit",
    "tables_outside_grid.<axis>.worst_sample": (
        "the sample that went furthest: its index, fraction of steps and queried range"
    ),
}

_RELIABILITY = {
    "event": "the event, as given to --event",
    "method": "form, sorm, is, subset or nais",
    "p": "the probability of the event (null where the method gives none)",
    "ci95": "its 95% interval (null for FORM and SORM)",
    "cov": "its coefficient of variation",
    "beta": "the reliability index β = −Φ⁻¹(P)",
    "beta_is_generalized": "true where β is the generalized index −Φ⁻¹(P) of a sampled P (subset, nais)",
    "seed": "the importance-sampling or OpenTURNS seed",
    "design_point": "null for subset and nais (no design point)",
    "design_point.<param>": "the design point in physical units, by parameter",
    "design_point_u.<param>": "the design point in standard normal space",
    "alpha.<param>": "the unit vector α towards the design point, by parameter",
    "importance.<param>": "importance factors α², by parameter",
    "runs": "every world run",
    "runs_by_stage.<stage>": "worlds run by each stage (form, sorm, is, ...)",
    "failed": "failed worlds",
    "form.<field>": "the FORM search: β, P, iterations, the design points' β found by probes, a message",
    "sorm.<field>": "SORM: Breitung, Hohenbichler and Tvedt's P and the curvatures",
    "is.<field>": "importance sampling: its runs, seed, estimate and failed-world counts",
    "subset.<field>": (
        "subset simulation: levels, runs_per_level, level_probability, thresholds, "
        "conditional_p, gamma, cov_correlated_levels"
    ),
    "nais.<field>": "NAIS: levels, runs_per_level, level_probability, thresholds",
    "failed_counted_as_safe": "P from the same worlds with failed worlds counted safe",
    "parameters": "the dispersed parameters' labels, in order",
    "scenario": "the scenario's name",
    "overrides": "the --set overrides applied",
    "warnings": "anything the method warns about (e.g. a FORM search that did not converge)",
    "wall_s": "wall-clock time, s",
}

OUTPUTS: tuple[OutputFile, ...] = (
    OutputFile(
        "summary.json",
        "`sepmj simulate` (booster / payload format)",
        "One run's numbers: the distances at each analysis time, the clearance, "
        "recontact, when the safe distance was reached, the events. Times count from "
        "clamp release. `notes` says what each quantity is.",
        {
            "scenario": "the scenario's name",
            "description": "its description",
            "analysis_times[].t_after_release_s": "an analysis time",
            "analysis_times[].d_rel_m": "d_rel, CG to CG (paper Eq. 5.12), there",
            "analysis_times[].rel_pos_m.<axis>": "the payload's CG relative to the booster's, x, y, z, launch-site frame",
            "analysis_times[].safe": "d_rel ≥ the safe distance",
            "analysis_times[].clearance_m": "the surface-to-surface clearance",
            "analysis_times[].rel_angle_deg": "the angle between the stages' body x axes",
            "analysis_times[].rel_rate_deg_s": "the magnitude of their relative angular velocity",
            "safe_distance_m": "the safe distance",
            "min_clearance_m": "the smallest clearance (refined between steps)",
            "min_clearance_time_s": "when",
            "min_clearance_after_stroke_m": "the smallest clearance after the spring stroke",
            "min_clearance_after_stroke_time_s": "when",
            "recontact": "the clearance fell back to the recontact threshold after opening",
            "clearance_windows": "the minimum clearance over each `analysis.clearance_windows_s` window",
            "clearance_windows[].<field>": "a window's bounds, its minimum clearance and its time",
            "t_reach.<name>.distance_m": "a distance to reach (`safe`, and each `analysis.reach_distances_m`)",
            "t_reach.<name>.t_s": "when d_rel first reached it (null: never within the run)",
            "spring_stroke_end_s": "when the spring stroke ended",
            "line_stretch_s": "line stretch: the riser first taut",
            "mach_at_separation": "the Mach number at separation",
            "payload_axial_force_at_separation_n": "the payload's aerodynamic axial force at separation, N",
            "failed": "the run diverged",
            "fail_reason": "why (empty when it did not)",
            **_TABLES_SUMMARY,
            "notes.<quantity>": "what each quantity above is",
            "replay.from": "`simulate --from DIR --sample K | --worst`: the campaign directory",
            "replay.sample": "the sample's index",
            "replay.inputs.<param>": "its inputs",
            "replay.reproduces_stored_outputs_exactly": "the replay gave the stored outputs bit for bit",
            "design_point.from": "`simulate --from DIR --design-point`: the reliability directory",
            "design_point.inputs.<param>": "the design point's inputs",
        },
    ),
    OutputFile(
        "summary.json",
        "`sepmj simulate` (vehicle format)",
        "A vehicle run's numbers: each body, each pair's distances, each mechanism's release.",
        {
            "scenario": "the scenario's name",
            "description": "its description",
            "format": "`vehicle`",
            "earth": "the Earth model (flat or wgs84)",
            "end_s": "when the run ended, s from its start",
            "failed": "the run diverged",
            "fail_reason": "why (empty when it did not)",
            "fail_time_s": "when (null when it did not)",
            "bodies[].name": "each body's name",
            "bodies[].dof": "6 or 3",
            "bodies[].mass_kg": "its mass",
            "bodies[].final.<field>": "its final state: t_s, pos_m, vel_m_s (launch-site frame), mach",
            "pairs[].name": "each sensed pair, `a-b`",
            "pairs[].a": "its first body",
            "pairs[].b": "its second body",
            "pairs[].analysis_times_s": "the analysis times, s from the run's start",
            "pairs[].d_rel_m": "d_rel (CG to CG) at each analysis time",
            "pairs[].clearance_at_m": "the clearance at each analysis time",
            "pairs[].d_rel_end_m": "d_rel at the end",
            "pairs[].clearance_end_m": "the clearance at the end",
            "pairs[].min_clearance_m": "the clearance minimum after the pair first opened (refined between steps)",
            "pairs[].min_clearance_time_s": "when",
            "pairs[].opened_time_s": "when the pair first opened beyond the recontact threshold",
            "pairs[].recontact": "the clearance fell back to the threshold after opening",
            "pairs[].recontact_threshold_m": "the threshold",
            "pairs[].safe_distance_m": "the pair's safe distance",
            "pairs[].safe_measure": "d_rel or clearance",
            "pairs[].t_reach_safe_s": "when safe_measure reached the safe distance (null: never)",
            "releases_s.<mechanism>": "each weld's, joint's and parachute's release (or ejection) time",
        },
    ),
    OutputFile(
        "trajectory.csv",
        "`sepmj simulate` (vehicle format)",
        "One row per trace time; every column is listed in `sepmj/views/trajectory.py`.",
        {
            "t_s": "time, s from the run's start",
            "<body>.<state>": (
                "each body's position x_m, y_m, z_m and velocity vx_m_s ... (launch-site "
                "frame), attitude yaw_deg, pitch_deg, roll_deg (3-2-1) and quaternion "
                "qw ... qz, body rates p_deg_s, q_deg_s, r_deg_s, Mach and q"
            ),
            "<pair>.d_rel_m": "each pair's CG-to-CG distance",
            "<pair>.clearance_m": "each pair's surface-to-surface clearance",
        },
    ),
    OutputFile("vehicle.xml", "`sepmj simulate` (vehicle format)", "The generated MJCF model."),
    OutputFile(
        "separation.rrd",
        "`sepmj simulate`",
        "The run's Rerun recording: the geometry moving in 3D, every time series, the "
        "events and an embedded blueprint ([Seeing the separation](../explanation/seeing.md)).",
    ),
    OutputFile(
        "relative_distance.png",
        "`sepmj simulate`",
        "d_rel and clearance against time, with the safe line.",
    ),
    OutputFile(
        "inertial_positions.png",
        "`sepmj simulate`",
        "Downrange against altitude of both stages and the parachute.",
    ),
    OutputFile(
        "pair_distances.png",
        "`sepmj simulate` (vehicle format)",
        "Each pair's d_rel and clearance against time.",
    ),
    OutputFile("trajectories.png", "`sepmj simulate` (vehicle format)", "Every body's path."),
    OutputFile(
        "stats.json",
        "`sepmj fosm`, and each point of `sepmj sweep --method fosm`",
        "FOSM statistics: E and σ at each analysis time, Eq. 7.1's second-order term, "
        "gradients and importance factors, P(unsafe) from the normal law.",
        {
            "method": "`fosm`",
            "scenario": "the scenario's name",
            "analysis_times_s": "the analysis times",
            "failed": "FOSM points that failed",
            "outputs.<output>.<t>.mean": "the second-order mean (Eq. 7.1) of an output (d_rel_m, rel_x_m ...) at a time",
            "outputs.<output>.<t>.first_order_mean": "the value at the nominal",
            "outputs.<output>.<t>.second_order_term": "½ Σ var(xᵢ) ∂²Φ/∂xᵢ²",
            "outputs.<output>.<t>.std": "the first-order σ",
            "outputs.<output>.<t>.minus3sigma": "mean − 3σ",
            "outputs.<output>.<t>.plus3sigma": "mean + 3σ",
            "outputs.<output>.<t>.gradient.<param>": "∂Φ/∂xᵢ by parameter, per the key's unit",
            "outputs.<output>.<t>.importance.<param>": "importance factor (∂Φ/∂xᵢ)²σᵢ²/Σ by parameter",
            "quantities.<quantity>.<field>": (
                "each quantity of the grammar (clearance@T, rel_angle@T, ...): mean, std, "
                "minus3sigma, plus3sigma, importance, unit"
            ),
            "step_sigma": "the central differences' step h, in σ (1)",
            "safe_distance_m.mean": "the (dispersed) safe distance's mean",
            "safe_distance_m.std": "its σ",
            "min_clearance_m.mean": "the FOSM mean of the minimum clearance",
            "min_clearance_m.std": "its σ",
            "p_unsafe.<t>.p": "P(d_rel < safe distance) at a time, from the normal law",
            "p_unsafe.<t>.z": "its standard normal margin",
            "p_recontact.p": "P(recontact), from the minimum clearance's normal law",
            "p_recontact.z": "its margin",
            "p_recontact.basis": "what it is computed from",
            "grid.t_s": "the envelope's time grid (50 ms)",
            "grid.mean": "E(d_rel) on it",
            "grid.std": "σ(d_rel) on it",
            "grid.nominal": "the nominal d_rel on it",
            "points.inputs": "the 2P + 1 points' inputs",
            "points.d_rel_m": "their d_rel at each analysis time",
            **_PARAMETERS,
            **_DISPERSION_TABLE,
            **_REFERENCE,
            **_TABLES_BATCH,
        },
    ),
    OutputFile(
        "stats.json",
        "`sepmj mc`, and each point of `sepmj sweep --method mc`",
        "Monte Carlo statistics of every output at every analysis time, the "
        "probabilities with their intervals, and (with --until) the stopping record.",
        {
            "method": "`mc`",
            "scenario": "the scenario's name",
            "analysis_times_s": "the analysis times",
            "runs": "samples run",
            "seed": "the campaign seed",
            "chunk_size": "samples per chunk",
            "failed": "failed samples",
            "failed_samples": "the failed samples (empty: none)",
            "failed_samples[].<field>": "each failed sample: index, reason, inputs",
            "design.sampler": "random, sobol or lhs",
            "design.replicates": "QMC replicates (null for random)",
            "design.intervals": "how the intervals are computed (i.i.d., or across replicates)",
            **_stat_block("outputs.<output>.<t>", "an output (d_rel_m, rel_x_m ...) at a time"),
            **_stat_block("min_clearance_after_stroke_m", "the minimum clearance after the stroke"),
            **_stat_block(
                "quantities.<quantity>", "each quantity of the grammar (clearance@T, ...)"
            ),
            "quantities.<quantity>.unit": "its unit",
            **_proportion(
                "quantities.<quantity>.never", "for t_reach: the share that never reached it"
            ),
            **_proportion("p_unsafe.<t>", "P(d_rel < safe distance) at a time"),
            **_proportion("p_recontact", "P(recontact) over the run"),
            "worst_clearance_sample": "the sample with the smallest clearance after the stroke",
            "grid.t_s": "the envelope's time grid",
            "grid.mean": "E(d_rel) on it",
            "grid.std": "σ(d_rel) on it",
            "grid.<field>": "the empirical percentile envelope on it, with order-statistic intervals",
            "stopping.<field>": "with --until: the record of stop.json (below)",
            **_PARAMETERS,
            **_DISPERSION_TABLE,
            **_REFERENCE,
            **_TABLES_BATCH,
        },
    ),
    OutputFile(
        "envelope.png",
        "`sepmj fosm`, `sepmj mc`",
        "E and E ± 3σ of d_rel (FOSM), or the empirical 0.135–99.865% band with the median (Monte Carlo).",
    ),
    OutputFile(
        "importance.png", "`sepmj fosm`", "Importance factors of d_rel at each analysis time."
    ),
    OutputFile(
        "convergence.png", "`sepmj mc`", "The running mean with its 95% band (the paper's Fig. 3)."
    ),
    OutputFile(
        "histograms.png", "`sepmj mc`", "Histograms of d_rel at the analysis times (Fig. 4)."
    ),
    OutputFile("payload_drag_pdf.png", "`sepmj mc`", "The payload drag's distribution (Fig. 5)."),
    OutputFile(
        "campaign.json",
        "`sepmj mc`",
        "The campaign's settings, for --resume and replays.",
        {
            "format_version": "the directory format's version",
            "method": "`mc`",
            "runs": "samples (the cap, with --until)",
            "seed": "the seed",
            "chunk_size": "samples per chunk",
            "sampler": "random, sobol or lhs",
            "replicates": "QMC replicates",
            "until": "the --until targets",
            "min_runs": "the --min-runs first look",
            "overrides": "the --set overrides",
        },
    ),
    OutputFile(
        "scenario.toml",
        "`sepmj mc`, `sepmj reliability`",
        "The scenario as run, overrides applied, for replays.",
    ),
    OutputFile(
        "chunks/<range>.npz",
        "`sepmj mc`",
        "One finished chunk of samples (first-last index), written atomically: what --resume keeps.",
    ),
    OutputFile(
        "samples.npz",
        "`sepmj mc`",
        "The samples table in exact float64: the columns of samples.csv.",
    ),
    OutputFile(
        "samples.csv",
        "`sepmj mc`",
        "One row per sample, 17 significant digits.",
        {
            "index": "the sample index i (its inputs draw from Philox(seed, i))",
            "failed": "1 if the sample failed",
            "fail_reason": "why",
            "in:<param>": "each dispersed input",
            "model:<field>": "model values read back from the compiled model (masses, inertias, spring, riser)",
            "<output>@<t>": "each output (d_rel_m, rel_x_m, ..., clearance, rel_angle, rel_rate) at each analysis time",
            "t_reach@<name>": "when d_rel first reached a distance",
            "min_clearance_m": "the minimum clearance",
            "min_clearance_after_stroke_m": "the minimum clearance after the stroke",
            "recontact": "1 if the stages recontacted",
            "stroke_end_s": "the spring stroke's end",
            "line_stretch_s": "line stretch",
            "mach_at_sep": "Mach at separation",
            "payload_axial_n_at_sep": "the payload's axial force at separation",
            "d_rel_grid@<t>": "d_rel on the envelope's time grid",
            "<pair>:<quantity>": "a vehicle campaign: each pair's outputs",
            "table_outside:<axis>": "the fraction of steps a table axis was queried outside its grid",
            "table_queried:<axis>:<end>": "the range queried (min, max)",
        },
    ),
    OutputFile(
        "stop.json",
        "`sepmj mc --until`",
        "The sequential stopping record.",
        {
            "runs_used": "the runs the campaign stopped at",
            "cap": "the most it could run (--runs)",
            "min_runs": "the first look (--min-runs)",
            "all_met": "every target was met (false: it ran to the cap)",
            "targets[].target": "a target, as given",
            "targets[].runs": "the runs it was judged on",
            "targets[].estimate": "the estimate",
            "targets[].ci95": "its 95% interval",
            "targets[].rel_halfwidth": "the interval's half-width relative to the estimate",
            "targets[].met": "the half-width is within the target",
            "looks[].runs": "each check point",
            "looks[].met": "whether every target was met there",
            "rule": "the stopping rule, in words",
        },
    ),
    OutputFile(
        "campaign.rrd",
        "`sepmj record`, `sepmj mc --rrd`",
        "The campaign's Rerun recording: envelope, trajectories, the min-clearance sample, histograms.",
    ),
    OutputFile(
        "reliability.json", "`sepmj reliability`", "The rare-event probability.", dict(_RELIABILITY)
    ),
    OutputFile(
        "sensitivity.json",
        "`sepmj sensitivity`",
        "First-order and total Sobol' indices with bootstrap intervals, beside FOSM's importance factors.",
        {
            "method": "the method",
            "estimator": "scipy's estimator",
            "scenario": "the scenario's name",
            "runs": "worlds run",
            "n_base": "the base sample size n (runs = n (P + 2))",
            "seed": "the design and bootstrap seed",
            "failed": "failed worlds",
            "message": "a note on the result",
            "inputs_correlated": "whether the inputs are correlated (the indices then assume independence)",
            "fosm_runs": "FOSM's runs for its importance factors",
            "parameters": "the parameters, in order",
            "labels.<param>": "each parameter's label",
            "outputs.<quantity>.first_order.<param>": "first-order index Sᵢ of a quantity, by parameter",
            "outputs.<quantity>.first_order_ci95.<param>": "its bootstrap 95% interval",
            "outputs.<quantity>.total_order.<param>": "total index Sₜᵢ",
            "outputs.<quantity>.total_order_ci95.<param>": "its bootstrap 95% interval",
            "outputs.<quantity>.fosm_importance": "FOSM's importance factors (null where FOSM has none)",
            "outputs.<quantity>.fosm_importance.<param>": "by parameter",
        },
    ),
    OutputFile(
        "sobol.png", "`sepmj sensitivity`", "Sobol' indices beside FOSM's importance factors."
    ),
    OutputFile(
        "sweep.json",
        "`sepmj sweep`",
        "One row per grid point.",
        {
            "scenario": "the scenario's name",
            "method": "fosm or mc",
            "analysis_times_s": "the critical times",
            "grid[].key": "each grid key",
            "grid[].values": "its values",
            "overrides": "the --set overrides",
            "target": "the --target requirement (null: none)",
            "target.p": "the required probability",
            "target.criterion": "what a point must meet (each probability ≤ p; for Monte Carlo its 95% upper bound)",
            "target.meeting": "the points that meet it",
            "seed": "the Monte Carlo seed shared by every point",
            "runs_per_point": "Monte Carlo runs per point (null for FOSM)",
            "p_basis": "what the probabilities are (sample proportions, or FOSM's normal law)",
            "points[].point": "the point's index",
            "points[].dir": "its directory under points/",
            "points[].values.<key>": "its grid values",
            "points[].ok": "it ran (false: failed, see its error)",
            "points[].error": "why it failed",
            "points[].runs": "runs at the point",
            "points[].failed_samples": "failed samples (Monte Carlo)",
            "points[].d_rel_m.<t>.<stat>": "E − 3σ (minus3sigma), E (mean), σ (std), E + 3σ (plus3sigma) of d_rel at a time",
            "points[].p_unsafe.<t>.p": "P(d_rel < safe distance) at a time",
            "points[].p_unsafe.<t>.ci95": "its 95% interval (Monte Carlo; null for FOSM)",
            "points[].p_unsafe.<t>.ci95_failed_as_unsafe": "the interval with failed samples counted unsafe",
            "points[].p_recontact.ci95_failed_as_unsafe": "the same for P(recontact)",
            "points[].p_recontact.p": "P(recontact)",
            "points[].p_recontact.ci95": "its 95% interval",
            "points[].p_events": "with --event: P(EVENT) by event (empty: none)",
            "points[].p_events.<event>.<field>": "P(EVENT) and its interval",
            "points[].meets_target": "the point meets --target",
        },
    ),
    OutputFile(
        "sweep.csv",
        "`sepmj sweep`",
        "sweep.json's rows as a table.",
        {
            "point": "the point's index",
            "<section>.<key>": "each grid key's value (a dotted scenario key)",
            "d_rel_<stat>@<t>": "minus3sigma, mean, plus3sigma of d_rel at a time",
            "p_unsafe@<t>": "P(d_rel < safe distance) at a time",
            "p_unsafe_lo95@<t>": "its 95% interval's lower end",
            "p_unsafe_hi95@<t>": "its upper end",
            "p_recontact": "P(recontact)",
            "p_recontact_lo95": "its 95% interval's lower end",
            "p_recontact_hi95": "its upper end",
            "p_event:<event>": "with --event: P(EVENT)",
            "failed_samples": "failed samples",
            "meets_target": "the point meets --target",
            "error": "why a point failed",
        },
    ),
    OutputFile(
        "sweep_config.json",
        "`sepmj sweep`",
        "The sweep's settings, for --resume.",
        {
            "format_version": "the directory format's version",
            "method": "fosm or mc",
            "axes[].key": "each grid key",
            "axes[].values": "its values",
            "runs": "Monte Carlo runs per point",
            "seed": "the seed",
            "chunk_size": "samples per chunk",
            "events": "the --event events",
            "overrides": "the --set overrides",
        },
    ),
    OutputFile(
        "p_unsafe.png", "`sepmj sweep`", "P(unsafe) against the grid key with the most values."
    ),
    OutputFile(
        "failed.json",
        "`sepmj sweep`",
        "A FOSM point that failed, with its reason.",
        {"error": "why"},
    ),
    OutputFile(
        "comparison.json",
        "`sepmj compare`",
        "FOSM against Monte Carlo (and the reference, and reliability results).",
        {
            "scenario": "the scenario's name",
            "mc_runs": "the campaign's runs",
            "mc_failed": "its failed samples",
            "times.<t>.<field>": (
                "at each analysis time: fosm and mc E − 3σ / E / E + 3σ, mean_diff_pct, "
                "FOSM's second-order term, MC's skew hint, P(unsafe) from both, the "
                "reference's agreement"
            ),
            **_proportion("p_recontact_mc", "P(recontact), Monte Carlo"),
            "relative_position.time": "the time of the relative-position table",
            "relative_position.rows.<output>.<field>": "x, y, z: FOSM, MC and the reference",
            "reliability[].<field>": "each --reliability directory's reliability.json",
            **_DISPERSION_TABLE,
            "reference.label": "the scenario's reference (null: none)",
            "reference.source": "its citation",
        },
    ),
    OutputFile(
        "report.md",
        "`sepmj compare`",
        "The report: dispersion table, FOSM against MC, the reference's values, reliability.",
    ),
    OutputFile(
        "envelope_compare.png", "`sepmj compare`", "E and E ± 3σ of d_rel from both methods."
    ),
    OutputFile("<name>.mp4", "`sepmj render`", "The video (H.264); `.gif` also works."),
    OutputFile("<time>s_<event>.png", "`sepmj render --keyframes DIR`", "One frame per event."),
    OutputFile(
        "<time>s.png", "`sepmj render --keyframe-at S`", "The frame at S s after separation."
    ),
)


def _regex(pattern: str) -> re.Pattern:
    parts = re.split(r"(<[^>]+>)", pattern)
    return re.compile("".join(".+" if p.startswith("<") else re.escape(p) for p in parts) + r"\Z")


def entries(path: Path) -> list[OutputFile]:
    """The entries a file's path matches (by its name, or its path's tail)."""
    out = []
    for o in OUTPUTS:
        n = o.file.count("/") + 1
        tail = "/".join(Path(path).parts[-n:])
        if _regex(o.file).match(tail):
            out.append(o)
    return out


def documented(path: Path, key: str) -> bool:
    """Whether a key (or column) of the file at path matches a documented pattern."""
    return any(_regex(k).match(key) for o in entries(path) for k in o.keys)
