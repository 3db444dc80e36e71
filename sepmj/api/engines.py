"""Which engine flies a scenario, and the notice when its overrides change that.

A vehicle-format file (`[[bodies]]`) with `integration.engine = "auto"` is
flown by the two-stage engine when that engine flies it exactly
(`sepmj.core.twostage.lower`), else by the general one. An override can move
it from one to the other (`paper-vehicle` with `--set bodies.booster.aero.cd=0.4`:
the two-stage engine takes no drag coefficient), and the engines differ by
their integration (d_rel(+0.6 s) of `paper-vehicle`: 32.639 m against 32.939 m
at its 4 ms step), so a run
that moved says so: every command prints `engine_change`'s notice on stderr,
and summary.json names the engine (`engine`, and `engine_note` when moved).
"""

from __future__ import annotations

from sepmj.core import scenario as scn
from sepmj.core.errors import SepmjError
from sepmj.core.vschema import VehicleScenario

__all__ = ["TWO_STAGE", "GENERAL", "engine_change", "engine_name"]

TWO_STAGE, GENERAL = "two-stage", "general"


def engine_name(sc) -> str:
    """ "general" for a `VehicleScenario` (`sepmj.sim.nbody`), else "two-stage"."""
    return GENERAL if isinstance(sc, VehicleScenario) else TWO_STAGE


def engine_change(sc) -> str | None:
    """The notice when sc's overrides move it to another engine than its file
    alone is flown by; None when they do not (or sc has no overrides, is not in
    the vehicle format, or sets integration.engine itself, which is asked for)."""
    o = getattr(sc, "origin", None)
    if o is None or not o.overrides:
        return None
    if not (isinstance(sc, VehicleScenario) or o.vehicle_format):
        return None
    if any(x.split("=", 1)[0].strip() == "integration.engine" for x in o.overrides):
        return None
    try:
        base = scn.load(o.file)
    except (SepmjError, OSError):  # the file alone does not load: nothing to compare
        return None
    if type(base) is type(sc):
        return None
    from sepmj.core import twostage

    why = twostage.lower(sc if isinstance(sc, VehicleScenario) else base)
    return (
        f"this run is flown by the {engine_name(sc)} engine and the scenario without its "
        f"overrides by the {engine_name(base)} one ({why}); the engines' results differ, so "
        "compare like with like: --set integration.engine=general flies both on the general "
        "engine"
    )
