import sys

from sepmj.cli.main import main

sys.exit(main())
