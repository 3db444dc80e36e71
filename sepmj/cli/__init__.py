"""The `sepmj` command line: one module per command (see `sepmj.cli.main`)."""

from sepmj.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
