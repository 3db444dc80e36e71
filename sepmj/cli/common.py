"""What the commands share: output staging and checks, common arguments, printing."""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
from pathlib import Path

from sepmj.core.errors import SepmjError
from sepmj.core.files import SCENARIO_COPY
from sepmj.exec.cluster import DEFAULT_CONNECT_TIMEOUT_S

DEFAULT_OUT = "sepmj-out"
DEFAULT_MC_OUT = "sepmj-mc"
DEFAULT_SWEEP_OUT = "sepmj-sweep"


def engine_notice(sc):
    """Print on stderr the notice of `sepmj.api.engines.engine_change` when sc's
    overrides move it to another engine than its file alone; returns sc."""
    import sys

    from sepmj.api.engines import engine_change

    note = engine_change(sc)
    if note:
        print(f"sepmj: note: {note}", file=sys.stderr)
    return sc


def load_scenario(args: argparse.Namespace):
    """The scenario of SCENARIO with the --set overrides (`scenario.load`), after
    `engine_notice`."""
    from sepmj.core import scenario

    return engine_notice(scenario.load(args.scenario, args.set))


def check_writable(out: Path) -> None:
    """Fail early, before any work, if `out` cannot become a writable directory."""
    if out.exists() and not out.is_dir():
        raise SepmjError(f"output path {out} exists and is not a directory")
    probe = out
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise SepmjError(f"cannot create output directory {out}: {probe} is not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise SepmjError(f"output directory {out} is not writable (checked {probe})")


class Staging:
    """Write outputs into a hidden directory, then move them into place together."""

    def __init__(self, out: Path) -> None:
        self.out = out

    def __enter__(self) -> Path:
        try:
            self.out.mkdir(parents=True, exist_ok=True)
            self.tmp = Path(tempfile.mkdtemp(prefix=".sepmj-partial-", dir=self.out))
        except OSError as e:
            raise SepmjError(f"cannot create output directory {self.out}: {e.strerror}") from None
        return self.tmp

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            if exc_type is None:
                for f in sorted(self.tmp.iterdir()):
                    os.replace(f, self.out / f.name)
        finally:
            shutil.rmtree(self.tmp, ignore_errors=True)


def replay(args: argparse.Namespace):
    """Scenario, overrides and stored outputs of one Monte Carlo sample."""
    import numpy as np

    from sepmj.uq import mcstats, store, uncertainty, vehicle

    src = Path(args.from_dir)
    cfg = store.CampaignConfig.load(src)
    sc = engine_notice(store.campaign_scenario(src, cfg))
    table = store.load_samples(src)
    is_vehicle = vehicle.is_vehicle(sc)
    chosen = None
    if args.worst and is_vehicle:  # the good sample with the smallest clearance of any pair
        from sepmj.views.vcampaign_record import worst_sample

        w = worst_sample(table)
        if w is None:
            raise SepmjError(f"{src}: every sample failed; no worst-clearance sample")
        k, chosen = w.index, w.as_dict()
    elif args.worst:
        k = mcstats.worst_sample(table)
        if k is None:
            raise SepmjError(f"{src}: every sample failed; no worst-clearance sample")
    else:
        k = args.sample
    if k is None or not 0 <= k < cfg.runs:
        raise SepmjError(f"--sample must be in [0, {cfg.runs - 1}]")
    params = uncertainty.resolve(sc)
    x = table["inputs"][k]
    ov = {q.path: np.array([x[i]]) for i, q in enumerate(params)}
    if is_vehicle:  # stored: how --worst chose the sample
        return sc, ov, k, None if chosen is None else {"worst": chosen}
    return (
        sc,
        ov,
        k,
        {key: table[key][k] for key in ("d_rel_m", "rel_pos_m", "min_clearance_m", "failed")},
    )


def table_warnings(st: dict) -> list[str]:
    """A warning line per table axis of stats.json that some sample queried
    outside its grid; none when every sample stayed inside."""
    from sepmj.sim.tablerange import describe

    lines = []
    what_ = "points" if st.get("method") == "fosm" else "samples"
    for key, e in st.get("tables_outside_grid", {}).items():
        w = e["worst_sample"]
        if w is None:
            continue
        what = describe(key, e["grid"], w["queried"], w["fraction_of_steps"], e["unit"])
        lines.append(
            f"warning: {e['samples_affected']} of {e['n']} {what_} "
            f"({100 * e['share_of_samples']:.3g}%) queried {key} outside its grid; the worst, "
            f"{what_[:-1]} {w['index']}: {what}; --strict-tables makes this an error"
        )
    return lines


def print_stats(st: dict) -> None:
    print(f"{st['method'].upper()} of {st['scenario']}: {st['runs']} runs, {st['failed']} failed")
    if "stopping" in st:
        s = st["stopping"]
        verdict = "all targets met" if s["all_met"] else "cap reached, not every target met"
        print(f"  stopped at {s['runs_used']} of at most {s['cap']} runs: {verdict}")
        for e in s["targets"]:
            rel = "-" if e["rel_halfwidth"] is None else f"{100 * e['rel_halfwidth']:.3g}%"
            met = "met" if e["met"] else "NOT met"
            print(f"    {e['target']}: relative 95% half-width {rel}, {met}")
    print(f"  {'output':10s} {'t':>6s} {'E-3s':>9s} {'E':>9s} {'E+3s':>9s} {'sigma':>8s}")
    for name, per_t in st["outputs"].items():
        for t, o in per_t.items():
            print(
                f"  {name:10s} {t:>5s}s {o['minus3sigma']:9.3f} {o['mean']:9.3f} "
                f"{o['plus3sigma']:9.3f} {o['std']:8.3f}"
            )
    for t, p in st["p_unsafe"].items():
        ci = f" [{p['ci95'][0]:.3g}, {p['ci95'][1]:.3g}]" if p.get("ci95") else ""
        print(f"  P(d_rel < safe distance) at +{t} s: {p['p']:.3g}{ci}")
    for name, e in st.get("pairs", {}).items():  # a vehicle: per pair
        m, p = e["min_clearance_m"], e["p_recontact"]
        mc = "-" if m["mean"] is None else f"{m['mean']:.3f} (sigma {m['std']:.3f})"
        pr = "-" if p["p"] is None else f"{p['p']:.3g}"
        if p.get("ci95"):
            pr += f" [{p['ci95'][0]:.3g}, {p['ci95'][1]:.3g}]"
        print(f"  {name}: min_clearance {mc} m, P(recontact) {pr}")
        for t, q in e.get("p_unsafe", {}).items():  # against each sample's own safe distance
            ci = f" [{q['ci95'][0]:.3g}, {q['ci95'][1]:.3g}]" if q.get("ci95") else ""
            pu = "-" if q["p"] is None else f"{q['p']:.3g}"
            print(f"    P({e['safe_measure']} < safe distance) at +{t} s: {pu}{ci}")
    if "p_recontact" in st:
        what = "P(recontact of any pair)" if "pairs" in st else "P(recontact)"
        p = st["p_recontact"]
        if p["p"] is None:
            print(f"  {what}: not measured")
        elif p.get("ci95"):
            print(f"  {what}: {p['p']:.3g} [{p['ci95'][0]:.3g}, {p['ci95'][1]:.3g}]")
        else:
            print(f"  {what}: {p['p']:.3g} (normal approximation)")


def open_cluster(args: argparse.Namespace):
    """The Dask client of --scheduler / --workers (a context manager; None without them)."""
    from sepmj.exec import cluster

    on_cluster = bool(args.scheduler or args.workers)
    if args.connect_timeout is not None and not on_cluster:
        raise SepmjError("--connect-timeout bounds the wait for --scheduler or --workers: give one")
    if on_cluster and getattr(args, "threads", 0):
        raise SepmjError(
            f"--threads {args.threads} sets this machine's processes; with --scheduler or "
            "--workers the cluster's workers run the batches"
        )
    timeout = DEFAULT_CONNECT_TIMEOUT_S if args.connect_timeout is None else args.connect_timeout
    return cluster.open_client(
        scheduler=args.scheduler, workers=args.workers, connect_timeout_s=timeout
    )


def check_live(args: argparse.Namespace) -> None:
    """Refuse a live option that would do nothing: --url names where --connect streams."""
    if getattr(args, "url", None) and not getattr(args, "connect", False):
        raise SepmjError(
            f"--url {args.url} is where --connect streams the recording: give --connect"
        )


def scenario_arg(p: argparse.ArgumentParser) -> None:
    """The optional SCENARIO positional, defaulting to the packaged paper case."""
    p.add_argument(
        "scenario",
        nargs="?",
        default=None,
        metavar="SCENARIO",
        help="scenario TOML file, or the name of a packaged scenario (`sepmj init --list`; "
        "default: the packaged paper case; `sepmj init` writes it out)",
    )


# What --strict-tables adds to the --set overrides.
STRICT_TABLES_SET = "analysis.strict_tables=true"


class _StrictTables(argparse.Action):
    """--strict-tables: sets strict_tables, and adds STRICT_TABLES_SET to the
    --set overrides, where every command reads its scenario from."""

    def __init__(self, option_strings, dest, **kw) -> None:
        super().__init__(option_strings, dest, nargs=0, default=False, **kw)

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        setattr(namespace, self.dest, True)
        namespace.set = [*(getattr(namespace, "set", None) or []), STRICT_TABLES_SET]


def set_arg(p: argparse.ArgumentParser) -> None:
    """Repeatable --set SECTION.KEY=VALUE overrides, and --strict-tables (one of them)."""
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override one scenario value, e.g. --set spring.stiffness_n_m=25000 "
        "(VALUE is parsed as TOML; repeatable)",
    )
    p.add_argument(
        "--strict-tables",
        action=_StrictTables,
        help="a run that queries a table (aerodynamic Mach or incidence, wind altitude, wake "
        "Mach) outside its grid is an error (exit 2, nothing written) instead of a warning: "
        f"--set {STRICT_TABLES_SET}",
    )


def scenario_file(args: argparse.Namespace) -> str | None:
    """The scenario file a command's run reads, where known (for error messages)."""
    for d in ("from_dir", "resume"):
        if getattr(args, d, None):
            return str(Path(getattr(args, d)) / SCENARIO_COPY)
    if not hasattr(args, "scenario"):
        return None
    from sepmj.core import scenario

    try:
        return str(scenario.resolve(args.scenario))
    except SepmjError:
        return None


def cluster_args(p: argparse.ArgumentParser) -> None:
    """--scheduler ADDR | --workers N, and --connect-timeout: run on a Dask cluster."""
    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--scheduler",
        metavar="ADDR",
        help="run the chunks on the Dask distributed cluster of this scheduler, e.g. "
        "tcp://127.0.0.1:8786 (workers need sepmj, same version); results are identical "
        "to the in-process engine",
    )
    g.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="start a local Dask cluster of N single-threaded worker processes on "
        "127.0.0.1 and run on it",
    )
    p.add_argument(
        "--connect-timeout",
        type=float,
        default=None,
        metavar="S",
        help="give up on an unreachable scheduler, or one with no workers, after S seconds "
        f"(default {DEFAULT_CONNECT_TIMEOUT_S:g})",
    )


def sample_args(p: argparse.ArgumentParser, verb: str) -> None:
    """--from MC_DIR with --sample K or --worst: one Monte Carlo sample alone."""
    p.add_argument(
        "--from",
        dest="from_dir",
        metavar="MC_DIR",
        help=f"{verb} one sample of a Monte Carlo campaign directory",
    )
    p.add_argument("--sample", type=int, metavar="K", help=f"the sample index to {verb} (--from)")
    p.add_argument(
        "--worst",
        action="store_true",
        help=f"{verb} the sample with the smallest clearance after the spring stroke (a "
        "vehicle campaign: the smallest minimum clearance of any pair, failed samples left "
        "out; summary.json's replay.worst says which value chose it and how many share it)",
    )
    p.add_argument(
        "--design-point",
        action="store_true",
        help=f"{verb} the design point of a `sepmj reliability` directory (--from DIR): the "
        "most probable failure, in physical units",
    )


def run_inputs(args: argparse.Namespace):
    """Scenario, per-world overrides, sample index and stored outputs of a run:
    the scenario (with --set), or one campaign sample (--from)."""
    if STRICT_TABLES_SET in args.set and (args.from_dir or getattr(args, "design_point", False)):
        # a replay takes no --set, but may be strict: its scenario, made strict
        from sepmj.core.schema import replace_path

        rest = [x for x in args.set if x != STRICT_TABLES_SET]
        sc, ov, k, stored = run_inputs(argparse.Namespace(**{**vars(args), "set": rest}))
        return replace_path(sc, "analysis.strict_tables", True), ov, k, stored
    if getattr(args, "design_point", False):
        if not args.from_dir:
            raise SepmjError("--design-point needs --from DIR, a `sepmj reliability` directory")
        if args.scenario or args.set or args.sample is not None or args.worst:
            raise SepmjError("--design-point replays a design point: give no SCENARIO, --set, "
                             "--sample or --worst")  # fmt: skip
        return design_point(Path(args.from_dir))
    if args.from_dir:
        if args.scenario or args.set:
            raise SepmjError("--from runs a campaign sample: give no SCENARIO or --set")
        if args.sample is None and not args.worst:
            raise SepmjError("--from needs --sample K or --worst")
        return replay(args)
    if args.sample is not None or args.worst:
        raise SepmjError("--sample and --worst need --from MC_DIR")
    return load_scenario(args), {}, None, None


def common_args(p: argparse.ArgumentParser, out_default: str) -> None:
    """SCENARIO, --out, --set, --threads and --quiet of fosm, mc and sweep."""
    scenario_arg(p)
    p.add_argument(
        "--out",
        default=out_default,
        metavar="DIR",
        help=f"output directory (default: ./{out_default})",
    )
    set_arg(p)
    p.add_argument(
        "--threads",
        type=int,
        default=0,
        metavar="T",
        help="parallelism (default 0: all CPUs): batch threads for fosm, worker "
        "processes for mc; results do not depend on it",
    )
    p.add_argument(
        "--quiet", action="store_true", help="print nothing on success (no progress bar either)"
    )


RELIABILITY_JSON = "reliability.json"


def design_point(src: Path):
    """Scenario and per-world overrides of the design point stored by `sepmj reliability`."""
    import json

    import numpy as np

    from sepmj.core import scenario

    f = src / RELIABILITY_JSON
    try:
        rel = json.loads(f.read_text())
    except FileNotFoundError:
        raise SepmjError(f"{src} is not a `sepmj reliability` directory (no {f.name})") from None
    except (OSError, ValueError) as e:
        raise SepmjError(f"cannot read {f}: {e}") from None
    dp = rel.get("design_point")
    if not dp:
        why = (
            f"--method {rel.get('method')} searches none"
            if rel.get("method") in ("subset", "nais")
            else "the search did not converge"
        )
        raise SepmjError(f"{f}: no design point ({why}: {rel.get('event')})")
    if "overrides" not in rel or not (src / SCENARIO_COPY).exists():
        raise SepmjError(f"{src} keeps no scenario copy: rerun `sepmj reliability` to replay it")
    sc = engine_notice(scenario.load(src / SCENARIO_COPY, rel["overrides"]))
    return sc, {path: np.array([float(v)]) for path, v in dp.items()}, None, None
