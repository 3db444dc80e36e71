"""The physical checks of a loaded scenario, beyond its types.

Each failure raises `ScenarioError` naming the file, the dotted key and the
reason: non-physical values (mass <= 0, stroke <= 0, inertia violating the
triangle inequality), tables not strictly increasing, dispersions that cannot
be sampled.
"""

from __future__ import annotations

from sepmj.core.errors import ScenarioError
from sepmj.core.reference import REFERENCE_METHODS, REFERENCE_OUTPUTS
from sepmj.core.schema import (
    EARTHS,
    INTEGRATORS,
    LAWS,
    Aero,
    Scenario,
    Stage,
    Table1,
    scalar_paths,
)


def _increasing(seq: Table1) -> bool:
    return all(b > a for a, b in zip(seq, seq[1:], strict=False))


def validate_earth(earth: str, fname: str) -> None:
    """environment.earth names a known Earth model (`schema.EARTHS`)."""
    if earth not in EARTHS:
        raise ScenarioError(
            fname,
            "environment.earth",
            f"unknown Earth model {earth!r}: must be one of {', '.join(map(repr, EARTHS))}",
        )


def validate(sc: Scenario, fname: str) -> None:
    """Cross-field checks that a single field's range cannot express."""
    for sname in ("booster", "payload"):
        st: Stage = getattr(sc, sname)
        i = (st.ixx_kg_m2, st.iyy_kg_m2, st.izz_kg_m2)
        for a, b, c, ax in ((0, 1, 2, "izz"), (1, 2, 0, "ixx"), (0, 2, 1, "iyy")):
            if i[a] + i[b] < i[c]:
                raise ScenarioError(
                    fname,
                    f"{sname}.{ax}_kg_m2",
                    "principal inertias violate the triangle inequality "
                    f"(Ixx={i[0]}, Iyy={i[1]}, Izz={i[2]}): no rigid body has them",
                )
    if sc.parachute.mass_kg >= sc.payload.mass_kg:
        raise ScenarioError(fname, "parachute.mass_kg", "must be less than payload.mass_kg")
    if sc.environment.atmosphere_model not in ("us76", "constant"):
        raise ScenarioError(fname, "environment.atmosphere_model", 'must be "us76" or "constant"')
    validate_earth(sc.environment.earth, fname)
    if sc.environment.earth != "flat":
        raise ScenarioError(
            fname,
            "environment.earth",
            f'"{sc.environment.earth}" needs the vehicle format ([[bodies]] and [geodetic]); '
            'the booster / payload / parachute format flies the "flat" Earth only',
        )
    if sc.integration.engine not in ("auto", "two-stage"):
        raise ScenarioError(
            fname,
            "integration.engine",
            'must be "auto" or "two-stage" in the booster / payload format (the general '
            "engine flies the vehicle format: tools/make_paper_vehicle.py writes the paper "
            "case in it)",
        )
    if sc.integration.integrator not in INTEGRATORS:
        raise ScenarioError(
            fname, "integration.integrator", f"must be one of {', '.join(INTEGRATORS)}"
        )
    p = sc.parachute
    if not p.reefed_start_launch_s > p.launch_clock_at_release_s:
        raise ScenarioError(
            fname, "parachute.reefed_start_launch_s", "bag ejection must come after clamp release"
        )
    if not p.full_start_launch_s > p.reefed_start_launch_s:
        raise ScenarioError(
            fname, "parachute.full_start_launch_s", "full inflation must come after reefed"
        )
    a = sc.analysis
    if not a.times_after_release_s:
        raise ScenarioError(fname, "analysis.times_after_release_s", "needs at least one time")
    if not _increasing(a.times_after_release_s) or a.times_after_release_s[0] <= 0:
        raise ScenarioError(
            fname, "analysis.times_after_release_s", "must be positive and strictly increasing"
        )
    if a.times_after_release_s[-1] > a.end_after_release_s:
        raise ScenarioError(
            fname, "analysis.end_after_release_s", "must not come before the last analysis time"
        )
    if a.times_relative_to != "run":
        raise ScenarioError(
            fname, "analysis.times_relative_to",
            'the booster / payload format takes "run" only: its times already count from '
            'the clamp release ("open" is a [[bodies]] vehicle\'s, after each pair\'s opening)',
        )  # fmt: skip
    for w in a.clearance_windows_s:
        if len(w) != 2 or not 0 <= w[0] < w[1] <= a.end_after_release_s:
            raise ScenarioError(
                fname, "analysis.clearance_windows_s",
                f"each window is [t0, t1] with 0 <= t0 < t1 <= end_after_release_s, got {list(w)}",
            )  # fmt: skip
    if a.reach_distances_m and (
        not _increasing(a.reach_distances_m) or a.reach_distances_m[0] <= 0
    ):
        raise ScenarioError(
            fname, "analysis.reach_distances_m", "must be positive and strictly increasing"
        )
    for sname in ("booster", "payload"):
        _validate_aero(getattr(sc.aero, sname), f"aero.{sname}", fname)
    _validate_wake(sc, fname)
    _validate_dispersions(sc, fname)
    _validate_reference(sc, fname)
    w = sc.environment.wind_profile
    wk = "environment.wind_profile"
    n = len(w.altitude_m)
    if n < 2 or not _increasing(w.altitude_m):
        raise ScenarioError(fname, f"{wk}.altitude_m", "needs >= 2 strictly increasing values")
    for k in ("speed_m_s", "direction_from_deg"):
        if len(getattr(w, k)) != n:
            raise ScenarioError(fname, f"{wk}.{k}", f"needs {n} values, one per altitude")
    if any(s < 0 for s in w.speed_m_s):
        raise ScenarioError(fname, f"{wk}.speed_m_s", "wind speeds must be >= 0")


def _validate_dispersions(sc: Scenario, fname: str, known: set[str] | None = None) -> None:
    """Dispersions and correlations; known: the numeric paths (default: today's format's)."""
    known = set(scalar_paths()) if known is None else known
    seen: set[str] = set()
    u = sc.uncertainty
    if u.mc_runs < 1:
        raise ScenarioError(fname, "uncertainty.mc_runs", "must be >= 1")
    if u.chunk_size < 1:
        raise ScenarioError(fname, "uncertainty.chunk_size", "must be >= 1")
    if u.seed < 0:
        raise ScenarioError(fname, "uncertainty.seed", "must be >= 0")
    for i, d in enumerate(sc.dispersions):
        key = f"dispersions[{i}]"
        if d.path not in known:
            close = [p for p in known if p.endswith(d.path.split(".")[-1])][:1]
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise ScenarioError(fname, f"{key}.path", f"'{d.path}' is not a numeric key{hint}")
        if d.path in seen:
            raise ScenarioError(fname, f"{key}.path", f"'{d.path}' is dispersed twice")
        seen.add(d.path)
        if d.law not in LAWS:
            raise ScenarioError(fname, f"{key}.law", f"must be one of {', '.join(LAWS)}")
        spreads = {
            k: getattr(d, k)
            for k in ("three_sigma", "three_sigma_pct", "half_width", "half_width_pct")
            if getattr(d, k) is not None
        }
        want = (
            ("half_width", "half_width_pct")
            if d.law == "uniform"
            else ("three_sigma", "three_sigma_pct")
        )
        if len(spreads) != 1 or next(iter(spreads)) not in want:
            raise ScenarioError(
                fname, key, f"a {d.law} law needs exactly one of {' or '.join(want)}"
            )
        ((k, v),) = spreads.items()
        if not v > 0:
            raise ScenarioError(fname, f"{key}.{k}", f"must be > 0, got {v!r}")
    disp = {d.path for d in sc.dispersions}
    for i, c in enumerate(sc.correlations):
        for side in ("a", "b"):
            if getattr(c, side) not in disp:
                raise ScenarioError(
                    fname, f"correlations[{i}].{side}", "must name a dispersed parameter's path"
                )
        if c.a == c.b:
            raise ScenarioError(fname, f"correlations[{i}]", "a and b must differ")
    if sc.correlations:
        import numpy as np

        paths = [d.path for d in sc.dispersions]
        r = np.eye(len(paths))
        for c in sc.correlations:
            i, j = paths.index(c.a), paths.index(c.b)
            r[i, j] = r[j, i] = c.rho
        if np.linalg.eigvalsh(r).min() <= 1e-12:
            raise ScenarioError(
                fname, "correlations", "correlation matrix is not positive definite"
            )


def _validate_aero(a: Aero, key: str, fname: str) -> None:
    nm, na = len(a.mach), len(a.alpha_deg)
    if nm < 2 or not _increasing(a.mach) or a.mach[0] < 0:
        raise ScenarioError(fname, f"{key}.mach", "needs >= 2 non-negative, strictly increasing")
    if na < 2 or not _increasing(a.alpha_deg) or a.alpha_deg[0] != 0 or a.alpha_deg[-1] > 180:
        raise ScenarioError(
            fname, f"{key}.alpha_deg", "needs >= 2 strictly increasing values from 0 to <= 180"
        )
    for t in ("ca", "cn", "cm"):
        tab = getattr(a, t)
        if len(tab) != nm or any(len(r) != na for r in tab):
            raise ScenarioError(
                fname, f"{key}.{t}", f"must be {nm} rows (Mach) of {na} values (alpha)"
            )
    for t in ("cmq", "clp", "cl0"):
        if len(getattr(a, t)) != nm:
            raise ScenarioError(fname, f"{key}.{t}", f"needs {nm} values, one per Mach")
    below_90 = [j for j, al in enumerate(a.alpha_deg) if al < 90]
    if any(row[j] < 0 for row in a.ca for j in below_90):
        raise ScenarioError(fname, f"{key}.ca", "axial force must be >= 0 below 90 deg incidence")


def _validate_wake(sc: Scenario, fname: str) -> None:
    validate_wake_tables(sc.aero.wake, "aero.wake", fname)


def validate_wake_tables(w, key: str, fname: str) -> None:
    """A wake's half-width factor against Mach (`schema.Wake`, `vparts.WakePair`)."""
    if len(w.mach) < 1 or not _increasing(w.mach) or w.mach[0] < 0:
        raise ScenarioError(
            fname, f"{key}.mach", "needs >= 1 non-negative, strictly increasing values"
        )
    if len(w.spread_factor) != len(w.mach):
        raise ScenarioError(
            fname, f"{key}.spread_factor", f"needs {len(w.mach)} values, one per Mach"
        )
    if any(not f > 0 for f in w.spread_factor):
        raise ScenarioError(fname, f"{key}.spread_factor", "half-width factors must be > 0")


def _validate_reference(sc: Scenario, fname: str) -> None:
    """[reference]: each value of a known output and method, given once.

    A value at a time the scenario does not analyse (e.g. after --set
    analysis.times_after_release_s) is not an error: the report shows the
    values at the times it has.
    """
    ref = sc.reference
    if ref is None:
        return
    if not ref.label.strip():
        raise ScenarioError(fname, "reference.label", "must not be empty")
    seen = set()
    for i, v in enumerate(ref.values):
        key = f"reference.values[{i}]"
        if v.output not in REFERENCE_OUTPUTS:
            raise ScenarioError(
                fname, f"{key}.output", f"must be one of {', '.join(REFERENCE_OUTPUTS)}"
            )
        if v.method not in REFERENCE_METHODS:
            raise ScenarioError(fname, f"{key}.method", 'must be "fosm", "mc" or ""')
        if len(v.values) != 3 or not v.values[0] <= v.values[1] <= v.values[2]:
            raise ScenarioError(
                fname, f"{key}.values", "must be [E - 3 sigma, E, E + 3 sigma], in that order"
            )
        ident = (v.output, round(v.time_after_release_s, 9), v.method)
        if ident in seen:
            raise ScenarioError(fname, key, "the same output, time and method is given twice")
        seen.add(ident)
