"""Fly NASA's NESC check cases through sepmj's vehicle engine and compare with NASA.

The cases (1, 2, 3, 6 and 9 of NASA/TM-2015-218675) are the packaged scenarios
`nesc-01` ... `nesc-09`: one body on the rotating WGS-84 Earth with J2 gravity
(`environment.earth = "wgs84"`), integrated by MuJoCo in the Earth-centred
inertial frame. Each case runs through `sepmj.sim.nbody.engine.VehicleEngine`, its
trace goes through `sepmj.physics.wgs84.nesc_outputs` (geodetic position, NED
velocity, Euler angles from local NED, body rates relative to inertial), and
`tools/nesc_data.compare` sets it against the median of NASA's six simulations
with issue #19's tolerances. Per case and variable it prints our largest deviation,
the NASA simulations' own spread, the tolerance and pass/fail, and draws ours over
theirs (docs/nesc_case_NN.png).

    python tools/nesc.py                          # all five cases, table and figures
    python tools/nesc.py --cases 2,3 --no-figures
    python tools/nesc.py --json nesc.json --data ../shared/nesc
    python tools/nesc.py --cases 2 --set integration.integrator=euler \\
        --set integration.timestep_s=0.002       # one integrator and step
    python tools/nesc.py --study --cases 2,3     # the step and integrator study

`--study` flies the cases with each of MuJoCo's integrators (RK4, Euler, implicit,
implicitfast) at 1, 2, 5 and 10 ms and prints, per run, the largest deviation of
each group of variables as a fraction of its tolerance (1 is the tolerance) and
whether every variable passes.

Exit status: 0 if every compared variable passes, 1 if one fails, 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import nesc_data as nd  # noqa: E402

from sepmj.core import scenario  # noqa: E402
from sepmj.core.errors import SepmjError  # noqa: E402
from sepmj.physics import wgs84  # noqa: E402
from sepmj.sim.nbody.engine import VehicleEngine  # noqa: E402

DOCS = Path(__file__).resolve().parents[1] / "docs"


def scenario_name(case: int) -> str:
    """The packaged scenario of a case: nesc-01 ..."""
    return f"nesc-{case:02d}"


def fly(case: int, overrides: tuple[str, ...] = ()) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """One case through the vehicle engine.

    Args:
        case: NESC case number.
        overrides: --set style "section.key=value" strings (e.g. the step, the
            integrator, a shorter analysis.end_after_release_s).

    Returns:
        (t_s (T,), `wgs84.nesc_outputs` of the body's trace).
    """
    sc = scenario.load(scenario_name(case), list(overrides))
    res = VehicleEngine(sc, 1).run(trace=True)
    if res.failed[0]:
        raise SepmjError(f"case {case}: the run failed at {res.fail_time_s[0]} s")
    tr = res.trace
    t = tr["t_s"][:, 0]
    out = wgs84.nesc_outputs(
        t, tr["pos_m"][:, 0, 0], tr["vel_m_s"][:, 0, 0], tr["quat_wxyz"][:, 0, 0],
        tr["rates_rad_s"][:, 0, 0],
    )  # fmt: skip
    return t, out


def run(
    cases: list[int],
    overrides: tuple[str, ...] = (),
    data_dir: Path = nd.DATA_DIR,
    figures: Path | None = DOCS,
) -> list[nd.Row]:
    """Fly and compare each case; write its figure into `figures` unless None."""
    rows: list[nd.Row] = []
    for case in cases:
        t0 = time.perf_counter()
        t, out = fly(case, overrides)
        ref = nd.reference(case, data_dir)
        rows += nd.compare(case, out, t, ref=ref)
        if figures is not None:
            nd.figure(case, out, t, figures / f"nesc_case_{case:02d}.png", ref=ref)
        print(f"  case {case}: flown and compared in {time.perf_counter() - t0:.1f} s")
    return rows


STUDY_INTEGRATORS = ("rk4", "euler", "implicit", "implicitfast")
STUDY_STEPS_S = (0.001, 0.002, 0.005, 0.01)
STUDY_GROUPS = {
    "alt": ("alt_m",),
    "horizontal": ("horizontal_m",),
    "v_ned": ("v_north_m_s", "v_east_m_s", "v_down_m_s"),
    "euler": ("yaw_deg", "pitch_deg", "roll_deg"),
    "rates": ("p_deg_s", "q_deg_s", "r_deg_s"),
}
"""The study's columns: the largest max_dev / tolerance over each group's variables."""


def study(
    cases: list[int],
    data_dir: Path = nd.DATA_DIR,
    integrators: tuple[str, ...] = STUDY_INTEGRATORS,
    steps_s: tuple[float, ...] = STUDY_STEPS_S,
) -> list[dict]:
    """Each case at each integrator and step: per group, the largest deviation as a
    fraction of its tolerance, and whether every variable passes."""
    out = []
    for case in cases:
        ref = nd.reference(case, data_dir)
        for integ in integrators:
            for dt in steps_s:
                ov = (f"integration.integrator={integ}", f"integration.timestep_s={dt}")
                t, ours = fly(case, ov)
                rows = {r.variable: r for r in nd.compare(case, ours, t, ref=ref)}
                entry = {"case": case, "integrator": integ, "timestep_s": dt}
                for g, keys in STUDY_GROUPS.items():
                    entry[g] = max(rows[k].max_dev / rows[k].tolerance for k in keys)
                entry["passed"] = all(r.passed for r in rows.values())
                out.append(entry)
                print(format_study([entry], head=False), flush=True)
    return out


def format_study(entries: list[dict], head: bool = True) -> str:
    """The study as text: one line per case, integrator and step."""
    cols = "".join(f"{g:>11}" for g in STUDY_GROUPS)
    lines = [f"case  integrator    step ms{cols}  pass"] if head else []
    for e in entries:
        vals = "".join(f"{e[g]:>11.3g}" for g in STUDY_GROUPS)
        lines.append(
            f"{e['case']:>4}  {e['integrator']:<12} {1000 * e['timestep_s']:>7g}{vals}  "
            f"{'yes' if e['passed'] else 'NO'}"
        )
    return "\n".join(lines)


def format_table(rows: list[nd.Row]) -> str:
    """The verification table, one line per case and variable."""
    head = f"{'case':>4}  {'variable':<14} {'max dev':>11} {'NASA spread':>11} {'tolerance':>9}  "
    lines = [head + "pass", "-" * (len(head) + 4)]
    for r in rows:
        lines.append(
            f"{r.case:>4}  {r.variable:<14} {r.max_dev:>11.3g} {r.nasa_spread:>11.3g} "
            f"{r.tolerance:>9g}  {'yes' if r.passed else 'NO'}"
        )
    return "\n".join(lines)


def _cases(text: str) -> list[int]:
    try:
        cases = [int(c) for c in text.split(",") if c.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected case numbers such as 1,2, got {text!r}"
        ) from None
    unknown = [c for c in cases if c not in nd.CASES]
    if unknown or not cases:
        raise argparse.ArgumentTypeError(
            f"no case {unknown[0] if unknown else text!r}; the cases are "
            f"{', '.join(map(str, nd.CASES))}"
        )
    return cases


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=_cases, default=sorted(nd.CASES), help="e.g. 1,2 (all)")
    ap.add_argument("--data", type=Path, default=nd.DATA_DIR, help="the Atmos_NN_* folders")
    ap.add_argument("--json", type=Path, help="write the table (rows) as JSON here")
    ap.add_argument("--figures", type=Path, default=DOCS, help="where nesc_case_NN.png go")
    ap.add_argument("--no-figures", action="store_true", help="draw no figures")
    ap.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="scenario override"
    )
    ap.add_argument(
        "--study", action="store_true", help="the integrator and step study (module docstring)"
    )
    args = ap.parse_args(argv)
    if args.study:
        try:
            entries = study(args.cases, args.data)
        except (SepmjError, FileNotFoundError) as e:
            print(f"nesc: {e}", file=sys.stderr)
            return 2
        print(format_study(entries))
        if args.json:
            args.json.write_text(json.dumps(entries, indent=1) + "\n")
        return 0
    try:
        rows = run(
            args.cases, tuple(args.set), args.data, None if args.no_figures else args.figures
        )
    except (SepmjError, FileNotFoundError) as e:
        print(f"nesc: {e}", file=sys.stderr)
        return 2
    print(format_table(rows))
    if args.json:
        args.json.write_text(json.dumps([r.as_dict() for r in rows], indent=1) + "\n")
    failed = [r for r in rows if not r.passed]
    print(f"{len(rows) - len(failed)} of {len(rows)} pass")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
