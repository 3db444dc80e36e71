"""What works where: every command's options against the kinds of scenario.

A scenario is of one of four kinds (`kind_of`), by its format and engine:

- "paper": the booster / payload format (`paper`, `wake`, `wake-spring`);
- "two-stage vehicle": a `[[bodies]]` vehicle that the two-stage engine flies
  exactly (`paper-vehicle`; `sepmj.core.twostage`);
- "vehicle": a vehicle on the general engine, with dispersions (`staging`,
  `fairing`, `strapon`);
- "undispersed vehicle": a vehicle with no `[[dispersions]]` (`single`, the
  `nesc-*` check cases): one run; every study has nothing to disperse.

`OPTIONS` names, for every command and every option of `sepmj --help`, where
the option is refused (exit 2, with the reason); everywhere else it works.
`tests/test_option_matrix.py` holds this against the command line: it fails
for an option missing here, and runs each option on each kind, asserting that
the option has an effect where it works and exits 2 where it is refused. The
reference page's table (`tools/gen_reference.py`) is made from it.
"""

from __future__ import annotations

from types import MappingProxyType

__all__ = ["COMMAND_REFUSED", "KINDS", "OPTIONS", "kind_of", "support"]

KINDS = MappingProxyType(
    {
        "paper": "booster / payload format (paper, wake, wake-spring)",
        "two-stage vehicle": "vehicle format the two-stage engine flies (paper-vehicle)",
        "vehicle": "vehicle format on the general engine (staging, fairing, strapon)",
        "undispersed vehicle": "a vehicle with no [[dispersions]] (single, nesc-*)",
    }
)
VEHICLES = ("vehicle", "undispersed vehicle")  # the general engine's kinds

_NOTHING = "the scenario has no [[dispersions]]: nothing to disperse"
_NO_CAMPAIGN = "no campaign of an undispersed scenario exists (no [[dispersions]])"
NO_CURVES = (
    "a vehicle campaign keeps no d_rel curves to draw (its recording holds per-pair "
    "histograms and the min-clearance sample)"
)
RENDER_PAPER = (
    "a vehicle scenario's render takes --out, --set, --width, --height, --fps and --end: "
    "--from, --keyframes, --compare-nominal and --start are the paper format's"
)

# A whole command refused on a kind: (command, kind) -> the reason.
COMMAND_REFUSED = MappingProxyType(
    {
        **{(c, "undispersed vehicle"): _NOTHING for c in ("fosm", "mc", "sweep", "sensitivity")},
        ("reliability", "undispersed vehicle"): "the scenario has no [[dispersions]]: "
        "nothing is random",
        ("record", "undispersed vehicle"): _NO_CAMPAIGN,
        ("compare", "undispersed vehicle"): _NO_CAMPAIGN,
    }
)

_ALL: dict = {}  # works on every kind the command runs on
_LIVE = (
    "--headless", "--connect", "--serve", "--url", "--save", "--stdout", "--spawn", "--serve-bind",
)  # fmt: skip
_CLUSTER = ("--scheduler", "--workers", "--connect-timeout")
_COMMON = ("--out", "--set", "--strict-tables", "--threads", "--quiet")


def _only(kinds: tuple[str, ...], reason: str) -> dict:
    """Refused on every kind but `kinds`, with reason."""
    return {k: reason for k in KINDS if k not in kinds}


_REPLAY = {"undispersed vehicle": _NO_CAMPAIGN}
_RENDER_ONLY_PAPER = _only(("paper", "two-stage vehicle"), RENDER_PAPER)

# command -> option -> {kind: why it is refused there}; absent kinds: it works.
OPTIONS = MappingProxyType(
    {
        "simulate": {
            **{o: _ALL for o in ("--out", "--set", "--strict-tables", "--quiet", "--frames")},
            "--from": _REPLAY,
            "--sample": _REPLAY,
            "--worst": _REPLAY,
            "--design-point": _REPLAY,
            **{o: _ALL for o in _LIVE},
        },
        "fosm": {o: _ALL for o in _COMMON},
        "mc": {
            **{o: _ALL for o in _COMMON},
            **{
                o: _ALL
                for o in (
                    "--runs",
                    "--until",
                    "--sampler",
                    "--replicates",
                    "--min-runs",
                    "--seed",
                    "--chunk-size",
                    "--resume",
                    "--no-progress",
                    "--rrd",
                )  # fmt: skip
            },
            **{o: _ALL for o in _CLUSTER},
            **{o: _ALL for o in _LIVE},
        },
        "sweep": {
            **{o: _ALL for o in _COMMON},
            **{
                o: _ALL
                for o in (
                    "--grid",
                    "--event",
                    "--method",
                    "--runs",
                    "--seed",
                    "--chunk-size",
                    "--target",
                    "--resume",
                    "--no-progress",
                )  # fmt: skip
            },
            **{o: _ALL for o in _CLUSTER},
        },
        "reliability": {
            **{o: _ALL for o in _COMMON},
            **{
                o: _ALL
                for o in (
                    "--event",
                    "--method",
                    "--runs",
                    "--level-probability",
                    "--runs-per-level",
                    "--seed",
                )  # fmt: skip
            },
            **{o: _ALL for o in _CLUSTER},
        },
        "sensitivity": {
            **{o: _ALL for o in _COMMON},
            **{o: _ALL for o in ("--runs", "--seed", "--output")},
        },
        "record": {
            "--out": _ALL,
            "--trajectories": _only(("paper", "two-stage vehicle"), NO_CURVES),
            "--quiet": _ALL,
        },
        "render": {
            **{o: _ALL for o in ("--out", "--set", "--strict-tables", "--width", "--height")},
            **{o: _ALL for o in ("--fps", "--end", "--quiet")},
            **{
                o: {**_REPLAY, **_RENDER_ONLY_PAPER}
                for o in ("--from", "--sample", "--worst", "--design-point", "--compare-nominal")
            },
            **{o: _RENDER_ONLY_PAPER for o in ("--start", "--keyframes", "--keyframe-at")},
        },
        "compare": {o: _ALL for o in ("--reliability", "--out", "--quiet")},
        "init": {o: _ALL for o in ("--scenario", "--list", "--force")},
    }
)


def kind_of(sc) -> str:
    """The kind of a loaded scenario (module docstring)."""
    from sepmj.core.vschema import VehicleScenario

    if isinstance(sc, VehicleScenario):
        return "vehicle" if sc.dispersions else "undispersed vehicle"
    return "two-stage vehicle" if sc.origin.vehicle_format else "paper"


def support(command: str, option: str, kind: str) -> str | None:
    """Why option of command is refused on kind; None where it works."""
    whole = COMMAND_REFUSED.get((command, kind))
    if whole is not None:
        return whole
    return OPTIONS[command][option].get(kind)
