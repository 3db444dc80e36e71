"""The `sepmj` console script.

`run` imports the commands itself, so a Ctrl-C while they load (a second or
two on a cold machine) ends as quietly as one later: "sepmj: interrupted",
exit code 130, no traceback.
"""

from __future__ import annotations

import sys


def run() -> int:
    """`sepmj` on the command line: main(sys.argv[1:]); 130 when interrupted."""
    try:
        from sepmj.cli.main import main
    except KeyboardInterrupt:
        print("sepmj: interrupted", file=sys.stderr)
        return 130
    return main()
