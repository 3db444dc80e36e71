"""The API's default sizes and method names, for the command line's parsers.

Imports nothing, so that `sepmj COMMAND --help` states these defaults without
loading the studies (numpy, scipy, the engine). `api.studies` and `api.risk`
use and re-export them.
"""

from __future__ import annotations

# Replicates of a randomized-QMC design when none is given: enough degrees of
# freedom (15) for a Student t interval within 6% of the normal one.
DEFAULT_REPLICATES = 16

# Importance-sampling worlds of reliability's "is" method when none is given.
DEFAULT_IS_RUNS = 2000

# reliability's rare-event methods (subset simulation, NAIS).
RARE = ("subset", "nais")
