"""Where a run queried its tables outside their grids (held at the end value there).

Every table of a scenario is held constant outside its grid: the stages'
aerodynamic tables in Mach and total incidence, the wind profile in altitude,
the wake's half-width factor in Mach. A query beyond a grid end is not an
error, but the answer there is an extrapolation nobody checked. This module
counts, per world, the steps in which each table's axis was queried outside
its grid, and the range of the values queried; a value exactly at a grid end
is inside.

The axes (`axes`) are built once from the scenario: the four aerodynamic axes
always, the wind profile's altitude when the wind is on (a step is outside if
any of the three mass points' altitudes is), the wake's Mach table when the
wake is on (against the payload's Mach, the Mach of the wake the booster and
the parachute fly in). Values come from the force pass's diagnostics
(`stepforces.OUT_COLUMNS`), compared in the table's own units (incidence in
rad); reports give them in the scenario key's units (incidence in deg).

A vehicle scenario (`sepmj.sim.nbody`) has its own axes (`vehicle_axes`: per
body with tables its Mach and incidence, and the wind profile's altitude),
counted by `sepmj.sim.nbody.tablecount` into the same results.

`Counter.update` runs once per engine step, after the force pass, over the
worlds still live; `Counter.result` gives the fractions and queried ranges a
`RunResult` carries, and `check_strict` turns them into the error of
`analysis.strict_tables`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numba
import numpy as np

from sepmj.core.errors import SepmjError
from sepmj.core.schema import Scenario
from sepmj.sim.stepforces import OUT


@dataclass(frozen=True)
class Axis:
    """One grid axis of one table.

    Attributes:
        key: the scenario key of the grid, e.g. "aero.payload.mach".
        columns: the diagnostics columns (`stepforces.OUT_COLUMNS`) of the values
            the force pass queried it with; a step is outside if any is (a
            vehicle's: the names of the bodies whose values count).
        lo, hi: the grid's ends, in the table's own units (incidence in rad).
        grid: the same ends as the scenario gives them, in the key's units.
        unit: the key's unit ("" for Mach, "deg", "m").
        scale: the factor from the table's units to the key's (deg per rad, or 1).
    """

    key: str
    columns: tuple[str, ...]
    lo: float
    hi: float
    grid: tuple[float, float]
    unit: str = ""
    scale: float = 1.0


def axes(sc: Scenario) -> tuple[Axis, ...]:
    """The table axes a run of scenario sc queries, in a fixed order (a vehicle
    scenario's: `vehicle_axes`)."""
    if hasattr(sc, "bodies"):
        return vehicle_axes(sc)
    out = []
    deg = math.degrees(1.0)
    for stage in ("booster", "payload"):
        a = getattr(sc.aero, stage)
        m = (a.mach[0], a.mach[-1])
        out.append(Axis(f"aero.{stage}.mach", (f"mach_{stage}",), *m, m))
        # in rad as `AeroTable` holds it, so that the comparison is the lookup's own
        al = np.radians(np.asarray(a.alpha_deg, dtype=float))
        g = (a.alpha_deg[0], a.alpha_deg[-1])
        out.append(
            Axis(
                f"aero.{stage}.alpha_deg", (f"alpha_{stage}_rad",),
                float(al[0]), float(al[-1]), g, "deg", deg,
            )
        )  # fmt: skip
    if sc.environment.wind:
        w = sc.environment.wind_profile.altitude_m
        alts = ("alt_booster_m", "alt_payload_m", "alt_chute_m")
        g = (w[0], w[-1])
        out.append(Axis("environment.wind_profile.altitude_m", alts, *g, g, "m"))
    if sc.aero.wake.enabled:
        m = (sc.aero.wake.mach[0], sc.aero.wake.mach[-1])
        out.append(Axis("aero.wake.mach", ("mach_payload",), *m, m))
    return tuple(out)


def vehicle_axes(sc) -> tuple[Axis, ...]:
    """The table axes a vehicle run (`sepmj.sim.nbody`) queries, in a fixed order.

    With the atmosphere on: per body with tables, in the scenario's order,
    "bodies.NAME.aero.mach" and "bodies.NAME.aero.alpha_deg" (its columns: the
    body's name; values from `sepmj.sim.nbody.tablecount`); with the wind on,
    the wind profile's altitude, outside in a step if any body that flies in the
    air (one with [bodies.aero], or a parachute's canopy) is. No atmosphere: no
    aerodynamics, nothing queried.
    """
    if not sc.environment.atmosphere:
        return ()
    out = []
    deg = math.degrees(1.0)
    for b in sc.bodies:
        a = b.aero
        if a is None or not len(a.mach):
            continue
        key = f"bodies.{b.name}.aero"
        m = (a.mach[0], a.mach[-1])
        out.append(Axis(f"{key}.mach", (b.name,), *m, m))
        al = np.radians(np.asarray(a.alpha_deg, dtype=float))
        g = (a.alpha_deg[0], a.alpha_deg[-1])
        out.append(Axis(f"{key}.alpha_deg", (b.name,), float(al[0]), float(al[-1]), g, "deg", deg))
    if sc.environment.wind:
        canopies = {p.body for p in sc.parachutes}
        flying = tuple(b.name for b in sc.bodies if b.aero is not None or b.name in canopies)
        w = sc.environment.wind_profile.altitude_m
        g = (w[0], w[-1])
        if flying:
            out.append(Axis("environment.wind_profile.altitude_m", flying, *g, g, "m"))
    return tuple(out)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _count(diag, cols, lo, hi, failed, outside, qmin, qmax, steps):
    """One step's queries of every live world into the counters, in place.

    Args:
        diag: (N, len(OUT_COLUMNS)) the force pass's diagnostics.
        cols: (n_axes, C) int64 diagnostics columns per axis, -1 past its last.
        lo, hi: (n_axes,) grid ends; failed: (N,) bool, worlds not counted.
        outside: (N, n_axes) int64 steps outside; qmin, qmax: (N, n_axes)
            queried extremes; steps: (N,) int64 steps counted.
    """
    na, nc = cols.shape
    for w in range(diag.shape[0]):
        if failed[w]:
            continue
        steps[w] += 1
        for a in range(na):
            lo_a, hi_a = lo[a], hi[a]
            mn, mx = qmin[w, a], qmax[w, a]
            off = 0
            for c in range(nc):
                j = cols[a, c]
                if j < 0:
                    break
                v = diag[w, j]
                mn = min(mn, v)  # a NaN (a diverging world) leaves them as they are
                mx = max(mx, v)
                off |= (v < lo_a) | (v > hi_a)  # a grid end is inside
            qmin[w, a], qmax[w, a] = mn, mx
            outside[w, a] += off


class Counter:
    """Per-world counts of the steps each table axis was queried outside its grid.

    Args:
        sc: the scenario (its axes: `axes`).
        n: number of worlds.
    """

    def __init__(self, sc: Scenario, n: int) -> None:
        self.axes = axes(sc)
        na = len(self.axes)
        width = max((len(a.columns) for a in self.axes), default=1)
        self._cols = np.full((na, width), -1, dtype=np.int64)
        for i, a in enumerate(self.axes):
            self._cols[i, : len(a.columns)] = [OUT[c] for c in a.columns]
        self._start_counts(n)

    def _start_counts(self, n: int) -> None:
        """Each axis's grid ends and the zeroed counts of n worlds: outside and
        queried minimum and maximum (N, len(axes)), steps (N,)."""
        na = len(self.axes)
        self._lo = np.array([a.lo for a in self.axes], dtype=float)
        self._hi = np.array([a.hi for a in self.axes], dtype=float)
        self.outside = np.zeros((n, na), dtype=np.int64)
        self.qmin = np.full((n, na), np.inf)
        self.qmax = np.full((n, na), -np.inf)
        self.steps = np.zeros(n, dtype=np.int64)

    def update(self, diag: np.ndarray, failed: np.ndarray) -> None:
        """Count one step's force pass (diag, (N, len(OUT_COLUMNS))) of the
        worlds not failed ((N,) bool)."""
        _count(
            diag, self._cols, self._lo, self._hi, failed,
            self.outside, self.qmin, self.qmax, self.steps,
        )  # fmt: skip

    def result(self) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        """(key -> (N,) fraction of counted steps outside the grid, in [0, 1];
        key -> (N, 2) queried min and max, in the key's units; NaN for a
        world with no step counted)."""
        frac, rng = {}, {}
        steps = np.maximum(self.steps, 1)
        none = self.steps == 0
        for i, a in enumerate(self.axes):
            f = self.outside[:, i] / steps
            frac[a.key] = np.where(none, np.nan, f)
            r = np.stack([self.qmin[:, i], self.qmax[:, i]], axis=1) * a.scale
            r[none | ~np.isfinite(r).all(axis=1)] = np.nan
            rng[a.key] = r
        return frac, rng


class TablesOutsideGrid(SepmjError):
    """`analysis.strict_tables`: a live world queried a table outside its grid."""


_WORLD = re.compile(r"\(world (\d+) of \d+\)")


def name_worlds(message: str, first: int) -> str:
    """A `check_strict` message with "(world w of n)" as "(sample first + w)":
    a campaign chunk's worlds are its samples from `first` on."""
    return _WORLD.sub(lambda m: f"(sample {first + int(m.group(1))})", message)


def describe(key: str, grid, queried, fraction: float, unit: str = "") -> str:
    """One axis's use outside its grid in words: the extreme, the grid, the share.

    Args:
        key: the axis's scenario key; unit: its unit ("" for none).
        grid: (lo, hi) the grid's ends; queried: (min, max) the values queried,
            both in the key's units.
        fraction: the fraction of steps outside, in [0, 1].
    """
    lo, hi = float(grid[0]), float(grid[1])
    qlo, qhi = float(queried[0]), float(queried[1])
    u = f" {unit}" if unit else ""
    if qhi > hi and not qlo < lo:
        where = f"up to {qhi:.4g}{u}"
    elif qlo < lo and not qhi > hi:
        where = f"down to {qlo:.4g}{u}"
    else:
        where = f"from {qlo:.4g} to {qhi:.4g}{u}"
    pct = 100.0 * fraction
    share = f"{pct:.3g}%" if pct >= 0.1 else f"{pct:.2g}%"
    return (
        f"{key} queried {where} outside its grid [{lo:.4g}, {hi:.4g}]{u} "
        f"in {share} of steps (held at the end value)"
    )


def check_strict(
    sc: Scenario, fraction: dict[str, np.ndarray], queried: dict[str, np.ndarray], failed
) -> None:
    """With `analysis.strict_tables`, raise if a live world used a table outside its grid.

    Args:
        fraction, queried: `Counter.result`; failed: (N,) bool, worlds ignored.

    Raises:
        TablesOutsideGrid: naming, per axis used outside, the world with the
            largest fraction, its queried extreme, the grid and the fraction.
    """
    if not sc.analysis.strict_tables:
        return
    live = ~np.asarray(failed, dtype=bool)
    parts = []
    for ax in axes(sc):
        f = np.where(live, np.nan_to_num(fraction[ax.key]), 0.0)
        if not (f > 0).any():
            continue
        w = int(np.argmax(f))
        who = f" (world {w} of {len(f)})" if len(f) > 1 else ""  # see name_worlds
        text = describe(ax.key, ax.grid, queried[ax.key][w], float(f[w]), ax.unit)
        parts.append(text + who)
    if parts:
        raise TablesOutsideGrid(
            "analysis.strict_tables: " + "; ".join(parts) + ". Extend the table, or run "
            "without --strict-tables (analysis.strict_tables = false) to accept the held values"
        )
