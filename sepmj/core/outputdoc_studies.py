# ruff: noqa: E501  (a table of descriptions: one entry a line reads best)
"""The output files of the studies (fosm, mc, reliability, sensitivity, sweep,
compare) and what each key means: part of `sepmj.core.outputdoc.OUTPUTS`."""

from __future__ import annotations

from sepmj.core.outputkeys import (
    _DISPERSION_TABLE,
    _PARAMETERS,
    _REFERENCE,
    _RELIABILITY,
    _TABLES_BATCH,
    OutputFile,
    _proportion,
    _stat_block,
)

# A vehicle campaign's stats.json: per pair and per mechanism (`sepmj.uq.vmcstats`).
_VEHICLE_MC = {
    "pairs.<pair>.a": "a vehicle: each pair's first body",
    "pairs.<pair>.b": "its second body",
    "pairs.<pair>.safe_measure": "d_rel or clearance",
    "pairs.<pair>.safe_distance_m": "the scenario's safe distance of the pair (nominal)",
    **_stat_block(
        "pairs.<pair>.safe_distance", "the samples' own safe distances (dispersed: varied)"
    ),
    **_stat_block(
        "pairs.<pair>.<output>.<t>",
        "d_rel_m, clearance_m, rel_angle_deg (deg) and rel_rate_deg_s (deg/s) at an analysis time",
    ),
    **_stat_block(
        "pairs.<pair>.<output>", "min_clearance_m, d_rel_end_m, clearance_end_m, t_reach_safe_s"
    ),
    **_stat_block(
        "pairs.<pair>.t_reach_s.<distance>", "when d_rel reached each analysis.reach_distances_m, s"
    ),
    **_proportion(
        "pairs.<pair>.<reach>.never", "for a reach time: the share that never reached it"
    ),
    **_proportion(
        "pairs.<pair>.p_unsafe.<t>",
        "P(the safe measure < the safe distance) at a time, each sample against its own",
    ),
    **_proportion("pairs.<pair>.p_recontact", "P(the pair recontacts)"),
    **_stat_block(
        "mechanisms.<mechanism>.<event>",
        "each spring's stroke_end_s and each parachute's line_stretch_s, s from the run's start",
    ),
    **_proportion(
        "mechanisms.<mechanism>.<event>.never", "the share of samples where it never happened"
    ),
}

STUDY_FILES: tuple[OutputFile, ...] = (
    OutputFile(
        "stats.json",
        "`sepmj fosm`, and each point of `sepmj sweep --method fosm`",
        "FOSM statistics: E and σ at each analysis time, Eq. 7.1's second-order term, "
        "gradients and importance factors, P(unsafe) from the normal law.",
        {
            "method": "`fosm`",
            "scenario": "the scenario's name",
            "analysis_times_s": "the analysis times",
            "times_relative_to": "a vehicle's clock of the analysis times: `run` (from the run's start) or `open` (after each pair's opening)",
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
            "times_relative_to": "a vehicle's clock of the analysis times: `run` (from the run's start) or `open` (after each pair's opening)",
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
            **_VEHICLE_MC,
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
            "<pair>.<field>": (
                "a vehicle campaign: each pair's fields (safe_distance_m: the sample's own, "
                "opened_time_s, min_clearance_m, t_reach_safe_s, ...; at a time or a reach "
                "distance D: <field>@T, t_reach_s@D)"
            ),
            "stroke_end_s:<spring>": "a vehicle: when each spring reached its free length, s (inf: never)",
            "line_stretch_s:<parachute>": "a vehicle: when each riser first went taut, s (inf: never)",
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
        "The campaign's Rerun recording: envelope, trajectories, the min-clearance sample, histograms "
        "(a vehicle campaign: per pair, histograms of d_rel at each analysis time and of the minimum "
        "clearance, the min-clearance sample and a summary).",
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
            "times_relative_to": "a vehicle's clock of the analysis times: `run` (from the run's start) or `open` (after each pair's opening)",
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
            "times_relative_to": "a vehicle's clock of the analysis times: `run` (from the run's start) or `open` (after each pair's opening)",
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
)
