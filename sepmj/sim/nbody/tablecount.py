"""A vehicle run's tables queried outside their grids, counted per world and step.

The vehicle's axes are `sepmj.sim.tablerange.vehicle_axes`: each body's
aerodynamic table in Mach and total incidence, at the values the force pass
looked it up at (`kernel.force_pass`'s tab_out, the lookup's own Mach and
incidence in rad, so a grid end is inside exactly as the lookup sees it), and
the wind profile in altitude at the CG of every body in the air. The counts
and the queried ranges are those of the two-stage engine's
`tablerange.Counter`, and its `result` gives them the same way.
"""

from __future__ import annotations

import numba
import numpy as np

from sepmj.physics.gravity import R_EARTH_M
from sepmj.sim import tablerange

# Kinds of axis: a body's table Mach, its table incidence, the wind altitude.
MACH, ALPHA, ALTITUDE = 0, 1, 2


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _count(tab, xipos, kind, col, ids, lo, hi, failed, outside, qmin, qmax, steps):
    """One step of every live world into the counters, in place.

    Args:
        tab: (N, B, 2) each body's table lookup (Mach, incidence rad), NaN: none.
        xipos: (N, nbody, 3) CG positions, m (the launch-site frame, flat Earth).
        kind, col: (n_axes,) int64, the axis' kind and its body's column in tab.
        ids: (n_axes, C) int64 MuJoCo body ids of an altitude axis, -1 past the last.
        lo, hi: (n_axes,) grid ends; failed: (N,) bool, worlds not counted.
        outside: (N, n_axes) int64 steps outside; qmin, qmax: (N, n_axes)
            queried extremes; steps: (N,) int64 steps counted.
    """
    na = kind.shape[0]
    for w in range(tab.shape[0]):
        if failed[w]:
            continue
        steps[w] += 1
        for a in range(na):
            mn, mx = qmin[w, a], qmax[w, a]
            off = False
            if kind[a] == ALTITUDE:
                for c in range(ids.shape[1]):
                    j = ids[a, c]
                    if j < 0:
                        break
                    cx, cy, cz = xipos[w, j, 0], xipos[w, j, 1], xipos[w, j, 2]
                    v = np.sqrt(cx * cx + cy * cy + (cz + R_EARTH_M) ** 2) - R_EARTH_M
                    mn, mx = min(mn, v), max(mx, v)
                    off |= (v < lo[a]) | (v > hi[a])
            else:
                v = tab[w, col[a], kind[a]]
                mn, mx = min(mn, v), max(mx, v)  # a NaN (no lookup) leaves them
                off = (v < lo[a]) | (v > hi[a])  # a grid end is inside
            qmin[w, a], qmax[w, a] = mn, mx
            outside[w, a] += off


class VehicleCounter:
    """Per-world counts of the steps each vehicle table axis was queried outside
    its grid (`tablerange.vehicle_axes`).

    Args:
        sc: the vehicle scenario as flown; n: number of worlds;
        body_id: body name -> MuJoCo body id (`build.Compiled.body`).
    """

    def __init__(self, sc, n: int, body_id: dict[str, int]) -> None:
        self.axes = tablerange.vehicle_axes(sc)
        col = {b.name: k for k, b in enumerate(sc.bodies)}
        na = len(self.axes)
        self._kind = np.zeros(na, dtype=np.int64)
        self._col = np.zeros(na, dtype=np.int64)
        width = max((len(a.columns) for a in self.axes), default=1)
        self._ids = np.full((na, width), -1, dtype=np.int64)
        for i, a in enumerate(self.axes):
            if a.key.endswith(".mach") or a.key.endswith(".alpha_deg"):
                self._kind[i] = MACH if a.key.endswith(".mach") else ALPHA
                self._col[i] = col[a.columns[0]]
            else:
                self._kind[i] = ALTITUDE
                self._ids[i, : len(a.columns)] = [body_id[b] for b in a.columns]
        self._start_counts(n)

    def update(self, tab: np.ndarray, xipos: np.ndarray, failed: np.ndarray) -> None:
        """Count one step's force pass (tab (N, B, 2), xipos (N, nbody, 3)) of
        the worlds not failed ((N,) bool)."""
        if not self.axes:
            return
        _count(
            tab, xipos, self._kind, self._col, self._ids, self._lo, self._hi, failed,
            self.outside, self.qmin, self.qmax, self.steps,
        )  # fmt: skip

    # the fractions and queried ranges, as the two-stage engine's counter gives them
    _start_counts = tablerange.Counter._start_counts
    result = tablerange.Counter.result
