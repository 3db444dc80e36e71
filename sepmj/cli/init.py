"""`sepmj init`: write the packaged paper case as an editable TOML file."""

from __future__ import annotations

import argparse
from pathlib import Path

from sepmj.core.errors import SepmjError


def add_parser(sub) -> None:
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
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sepmj.core import scenario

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
