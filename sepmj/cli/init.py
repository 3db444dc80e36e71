"""`sepmj init`: write a packaged scenario as an editable TOML file, or list them."""

from __future__ import annotations

import argparse
from pathlib import Path

from sepmj.core.errors import SepmjError


def add_parser(sub) -> None:
    p = sub.add_parser(
        "init",
        help="write a packaged scenario (default: the paper case) as an editable TOML file",
        description="Write a packaged scenario, with its comments, to PATH; --list lists "
        "them. Any command's SCENARIO argument also takes a packaged name (e.g. "
        "`sepmj simulate wake`).",
    )
    p.add_argument(
        "path",
        nargs="?",
        default=None,
        metavar="PATH",
        help="file or directory to write (default: ./NAME.toml)",
    )
    p.add_argument(
        "--scenario",
        default="paper",
        metavar="NAME",
        help="the packaged scenario to write (default: paper; see --list)",
    )
    p.add_argument("--list", action="store_true", help="list the packaged scenarios and exit")
    p.add_argument("--force", action="store_true", help="overwrite an existing file")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sepmj.core import scenario

    if args.list:
        if args.path is not None or args.scenario != "paper" or args.force:
            raise SepmjError(
                "--list lists the packaged scenarios: give no PATH, --scenario or --force"
            )
        for name in scenario.packaged_names():
            sc = scenario.load(scenario.packaged_scenario_path(name))
            print(f"{name:8s} {sc.description}")
        return 0
    src = scenario.packaged_scenario_path(args.scenario)
    dest = Path(args.path if args.path is not None else f"{args.scenario}.toml")
    if dest.is_dir():
        dest = dest / f"{args.scenario}.toml"
    if dest.exists() and not args.force:
        raise SepmjError(f"{dest} exists; use --force to overwrite it")
    try:
        dest.write_text(src.read_text(encoding="utf-8"), encoding="utf-8")
    except OSError as e:
        raise SepmjError(f"cannot write {dest}: {e.strerror}") from None
    what = "the paper case" if args.scenario == "paper" else f"the {args.scenario} scenario"
    print(f"wrote {dest} ({what}; edit it and run `sepmj simulate {dest}`)")
    return 0
