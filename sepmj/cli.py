"""The `sepmj` command line.

Every error a user can cause (bad scenario, bad option, missing file,
unwritable output) is reported as one paragraph on stderr with exit code 2 and
no traceback, and leaves no partial output behind.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

from sepmj.errors import SepmjError

DEFAULT_OUT = "sepmj-out"


def _check_writable(out: Path) -> None:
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


class _Staging:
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


def cmd_simulate(args: argparse.Namespace) -> int:
    from sepmj import engine, plots, record, scenario, summary

    sc = scenario.load(args.scenario, args.set)
    out = Path(args.out)
    _check_writable(out)
    eng = engine.Engine(sc, 1, nthread=1)
    res = eng.run(trace=True)
    s = summary.summarize(res, sc)
    tr = res.trace.arrays()
    with _Staging(out) as tmp:
        (tmp / "summary.json").write_text(json.dumps(s, indent=2) + "\n")
        record.write_recording(tmp / "separation.rrd", res, eng.vehicle, sc)
        plots.relative_distance(tr, tmp / "relative_distance.png", sc.analysis.safe_distance_m)
        plots.inertial_positions(tr, tmp / "inertial_positions.png")
    if not args.quiet:
        print(summary.format_text(s))
        print(
            f"  wrote {out}/: separation.rrd, summary.json, relative_distance.png, "
            "inertial_positions.png"
        )
    return 1 if res.failed[0] else 0


def cmd_init(args: argparse.Namespace) -> int:
    from sepmj import scenario

    dest = Path(args.path)
    if dest.is_dir():
        dest = dest / "paper.toml"
    if dest.exists() and not args.force:
        raise SepmjError(f"{dest} exists; use --force to overwrite it")
    src = scenario.packaged_scenario_path()
    try:
        dest.write_text(src.read_text(encoding="utf-8"), encoding="utf-8")
    except OSError as e:
        raise SepmjError(f"cannot write {dest}: {e.strerror}") from None
    print(f"wrote {dest} (the paper case; edit it and run `sepmj simulate {dest}`)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="sepmj",
        description="Stage separation analysis on MuJoCo: 15-DOF simulation of a booster, "
        "a payload and its parachute, after Samani & Pourtakdoust.",
    )
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser(
        "simulate",
        help="run one separation and write a Rerun recording, summary and plots",
        description="Simulate one separation. Writes DIR/separation.rrd (Rerun recording), "
        "DIR/summary.json, DIR/relative_distance.png and DIR/inertial_positions.png, and "
        "prints a one-screen summary. Exit code 0 on success, 1 if the simulation "
        "diverged, 2 on bad input.",
    )
    p.add_argument(
        "scenario",
        nargs="?",
        default=None,
        metavar="SCENARIO",
        help="scenario TOML file (default: the packaged paper case; `sepmj init` writes it out)",
    )
    p.add_argument(
        "--out",
        default=DEFAULT_OUT,
        metavar="DIR",
        help=f"output directory, created if needed (default: ./{DEFAULT_OUT})",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override one scenario value, e.g. --set spring.stiffness_n_m=25000 "
        "(VALUE is parsed as TOML; repeatable)",
    )
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser(
        "init",
        help="write the packaged paper case as an editable TOML file",
        description="Write the packaged paper-case scenario, with its comments, to PATH.",
    )
    p.add_argument(
        "path",
        nargs="?",
        default="paper.toml",
        metavar="PATH",
        help="file or directory to write (default: ./paper.toml)",
    )
    p.add_argument("--force", action="store_true", help="overwrite an existing file")
    p.set_defaults(func=cmd_init)
    return ap


def _quiet_mujoco() -> None:
    """MuJoCo warnings are counted per world and reported in the results; keep
    them off the console and out of a MUJOCO_LOG.TXT in the working directory."""
    import mujoco

    cfg = mujoco.MjLogConfig.get()
    cfg.logto_console = False
    cfg.logto_file = False
    cfg.set()


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    _quiet_mujoco()
    try:
        return args.func(args)
    except SepmjError as e:
        print(f"sepmj: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("sepmj: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
