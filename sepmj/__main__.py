import sys

from sepmj.cli import main

sys.exit(main())
