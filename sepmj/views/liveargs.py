"""The live-viewer options of `sepmj simulate` and `sepmj mc`, without Rerun.

`add_live_args` is what `views.live` documents; it lives here so that building
the command line's parser (`sepmj --help`) does not import rerun (a third of a
second). `script_add_args` is Rerun\'s `rr.script_add_args` (rerun-sdk 0.41)
written out; tests/test_startup.py checks that the two add the same options.
"""

from __future__ import annotations

import argparse

LOOPBACK = "127.0.0.1"  # where the servers listen unless --serve-bind says otherwise


def script_add_args(parser) -> None:
    """Rerun\'s script options (`rr.script_add_args`) on parser (a parser or group)."""
    parser.add_argument("--headless", action="store_true", help="Don't show GUI")
    parser.add_argument(
        "--connect", dest="connect", action="store_true", help="Connect to an external viewer"
    )
    parser.add_argument(
        "--serve",
        dest="serve",
        action="store_true",
        help="Host a GRPC & web server and open a web viewer connecting to it.",
    )
    parser.add_argument("--url", type=str, default=None, help="Connect to this Rerun URL")
    parser.add_argument(
        "--save", type=str, default=None, help="Save data to a .rrd file at this path"
    )
    parser.add_argument(
        "--stdout",
        dest="stdout",
        action="store_true",
        help="Log data to standard output, to be piped into a Rerun Viewer",
    )


def add_live_args(parser: argparse.ArgumentParser) -> None:
    """Add Rerun's live-viewer options to parser, in a group of their own."""
    g = parser.add_argument_group(
        "live Rerun viewer",
        "Rerun's usual script options. The .rrd file is written in any case (the "
        "default, for headless machines); these also send the recording elsewhere.",
    )
    script_add_args(g)
    g.add_argument(
        "--spawn", action="store_true", help="start a Rerun Viewer and stream the recording to it"
    )
    g.add_argument(
        "--serve-bind",
        metavar="ADDR",
        help=f"the IP address the servers of --serve and --spawn listen on (default {LOOPBACK}: "
        "this machine only). Another address shares the recording with anyone who can reach "
        "it (0.0.0.0: every interface), and a warning says so",
    )
