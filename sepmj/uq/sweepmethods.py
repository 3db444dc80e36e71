"""The methods a sweep runs at each point, for `sepmj sweep`'s parser.

Imports nothing, so that `sepmj sweep --help` lists them without loading the
sweep (numpy, scipy, the store); `uq.sweep` uses and re-exports them.
"""

from __future__ import annotations

METHODS = ("fosm", "mc")
