"""The `sepmj` command line.

Every error a user can cause (bad scenario, bad option, missing file,
unwritable output) is reported as one paragraph on stderr with exit code 2 and
no traceback, and leaves no partial output behind. Each command is one module
of this package with `add_parser(sub)` and `run(args)`.
"""

from __future__ import annotations

import argparse
import os
import sys

from sepmj.cli import (
    compare,
    fosm,
    init,
    mc,
    record,
    reliability,
    render,
    sensitivity,
    simulate,
    sweep,
)
from sepmj.core.errors import SepmjError
from sepmj.sim.mjlog import quiet_mujoco

COMMANDS = (simulate, fosm, mc, sweep, reliability, sensitivity, record, render, compare, init)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="sepmj",
        description="Stage separation analysis on MuJoCo: 15-DOF simulation of a booster, "
        "a payload and its parachute, after Samani & Pourtakdoust.",
    )
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    for cmd in COMMANDS:
        cmd.add_parser(sub)
    return ap


def _where(args: argparse.Namespace, e: SepmjError) -> str:
    """'scenario FILE: ' before an error of a run's tables (`tablerange`), which
    the engine raises without knowing the file; '' for any other error."""
    from sepmj.sim.tablerange import TablesOutsideGrid

    if not isinstance(e, TablesOutsideGrid):
        return ""
    from sepmj.cli.common import scenario_file

    f = scenario_file(args)
    return f"scenario {f}: " if f else ""


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except KeyboardInterrupt:
        print("sepmj: interrupted", file=sys.stderr)
        return 130
    try:
        if args.command == "render" or getattr(args, "frames", False):
            from sepmj.views.render import select_gl_backend

            select_gl_backend()  # before mujoco is imported: it binds GL at import
        elif "mujoco" not in sys.modules:
            # physics needs no OpenGL; a broken MUJOCO_GL must not stop it
            os.environ["MUJOCO_GL"] = "disable"
        if getattr(args, "quiet", False):
            os.environ["SEPMJ_COMPILE_NOTICE"] = "0"  # sim.jitnotice: --quiet prints nothing
        quiet_mujoco()
        return args.func(args)
    except SepmjError as e:
        print(f"sepmj: error: {_where(args, e)}{e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("sepmj: interrupted", file=sys.stderr)
        return 130
