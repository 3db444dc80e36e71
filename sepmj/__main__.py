import sys

from sepmj.cli.entry import run

sys.exit(run())
