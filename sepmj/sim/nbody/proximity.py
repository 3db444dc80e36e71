"""The vehicle engine's wakes and covered faces: what the force pass needs of them.

A wake (`sepmj.core.vparts.WakePair`) multiplies every aerodynamic load of its
follower by the dynamic-pressure ratio of its leader's far wake at the
follower's site (`sepmj.physics.wake.q_ratio_at`, the two-stage engine's
formula). `Proximity` packs the wakes once per run, and each step says which act
(`Proximity.step`): a wake acts while no weld, nor a parachute's stowage, holds
its two bodies together, and a canopy's wake from line stretch on, at the
canopy's drag area of the step. A weld's covered face (`Weld.covered_body`)
multiplies its body's table C_A by covered_ca_factor while the weld holds, per
world. `follower_ratio` is the force pass's kernel (`kernel.force_pass`), read
in the pass's order (`Proximity.order`: every leader before its followers), so
that each leader's air-relative velocity, Mach number and drag coefficient of
the step are known when its follower is loaded.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from sepmj.core.vwakes import default_wake_sites, wake_order
from sepmj.physics import wake
from sepmj.physics.parachute import drag_area

# Per-wake integers, columns of w_int (W, len(WAKE_INTS)): leader and follower as
# indices into the force pass's bodies, their sites' ids, whether the leader is a
# parachute's canopy, and the size of the half-width table.
WAKE_INTS = ("leader", "follower", "leader_site", "follower_site", "canopy", "n_mach")
# Per-wake per-world parameters, columns of w_prm (N, W, len(WAKE_COLUMNS)).
WAKE_COLUMNS = ("beta", "virtual_origin_diameters", "min_q_ratio")


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def follower_ratio(
    w, k, site_xpos, w_int, w_prm, w_tab, w_on, w_cds, lead_v, lead_m, lead_cd, lead_d
):
    """q_wake / q_inf on body k of world w: the product over the wakes that act on it.

    Args:
        site_xpos (N, nsite, 3) m; w_int, w_prm, w_tab (W, 2, K) the Mach grid and
            half-width factor; w_on (N, W) the wakes acting; w_cds (N, W) a canopy
            leader's drag area, m^2.
        lead_v (B, 3) m/s, lead_m (B,), lead_cd (B,), lead_d (B,) m: each body's
            air-relative velocity, Mach number, drag coefficient on its reference
            area and its base diameter in world w (the leaders' already written).
    """
    r = 1.0
    for j in range(w_int.shape[0]):
        if w_int[j, 1] != k or not w_on[w, j]:
            continue
        lk, ls, fs, nm = w_int[j, 0], w_int[j, 2], w_int[j, 3], w_int[j, 5]
        if w_int[j, 4]:  # a canopy: its nominal diameter from S C_D, and C_D0 on it
            cd = wake.CANOPY_CD0
            d = np.sqrt(4.0 * w_cds[w, j] / (wake.CANOPY_CD0 * np.pi))
        else:
            cd, d = lead_cd[lk], lead_d[lk]
        xi, rad = wake.offset_at(
            site_xpos[w, fs, 0], site_xpos[w, fs, 1], site_xpos[w, fs, 2],
            site_xpos[w, ls, 0], site_xpos[w, ls, 1], site_xpos[w, ls, 2],
            lead_v[lk, 0], lead_v[lk, 1], lead_v[lk, 2], d,
        )  # fmt: skip
        r *= wake.q_ratio_at(
            xi, rad, cd, lead_m[lk], w_prm[w, j, 0], w_prm[w, j, 1], w_prm[w, j, 2],
            w_tab[j, 0, :nm], w_tab[j, 1, :nm],
        )  # fmt: skip
    return r


@dataclass(frozen=True)
class Proximity:
    """The wakes and covered faces of a run (module docstring).

    Attributes:
        order: (B,) int64, the force pass's body order.
        w_int: (W, len(WAKE_INTS)) int64; w_prm: (N, W, len(WAKE_COLUMNS));
            w_tab: (W, 2, K) each wake's Mach grid and half-width factor, padded.
        held: per wake, the equality ids (welds, stowage pins) that hold its bodies
            together.
        canopy: per wake, the parachute index of a canopy leader, or -1.
        covered: per covered face, (body index, weld equality id, (N,) factor).
        chute_body: (C,) each parachute's canopy as an index into the bodies.
        plain: `step`'s arrays when there is no wake and no covered face (they do
            not change), else None.
    """

    order: np.ndarray
    w_int: np.ndarray
    w_prm: np.ndarray
    w_tab: np.ndarray
    held: tuple[tuple[int, ...], ...]
    canopy: tuple[int, ...]
    covered: tuple[tuple[int, int, np.ndarray], ...]
    chute_body: np.ndarray
    plain: tuple | None = None

    @classmethod
    def build(cls, sc, compiled, n: int, value) -> Proximity:
        """From the scenario, its compiled model and value(path) -> (N,) per world."""
        names = list(sc.body_names)
        chutes = [p.body for p in sc.parachutes]
        order = wake_order(names, [(w.leader, w.follower) for w in sc.wakes])
        nk = max([len(w.mach) for w in sc.wakes] + [2])
        w_int = np.zeros((len(sc.wakes), len(WAKE_INTS)), np.int64)
        w_prm = np.zeros((n, len(sc.wakes), len(WAKE_COLUMNS)))
        w_tab = np.zeros((len(sc.wakes), 2, nk))
        held, canopy = [], []
        for j, w in enumerate(sc.wakes):
            ls, fs = default_wake_sites(sc, w)
            pc = chutes.index(w.leader) if w.leader in chutes else -1
            w_int[j] = (
                names.index(w.leader), names.index(w.follower), compiled.site[ls],
                compiled.site[fs], pc >= 0, len(w.mach),
            )  # fmt: skip
            for c, col in enumerate(WAKE_COLUMNS):
                w_prm[:, j, c] = value(f"wakes.{w.name}.{col}")
            w_tab[j, 0, : len(w.mach)], w_tab[j, 1, : len(w.mach)] = w.mach, w.spread_factor
            pair = {w.leader, w.follower}
            held.append(
                tuple(compiled.eq[x.name][0] for x in sc.welds if {x.body_a, x.body_b} == pair)
                + tuple(
                    compiled.eq[p.name][0] for p in sc.parachutes if {p.body, p.carrier} == pair
                )
            )
            canopy.append(pc)
        covered = tuple(
            (names.index(x.covered_body), compiled.eq[x.name][0],
             value(f"welds.{x.name}.covered_ca_factor"))
            for x in sc.welds if x.covered_body
        )  # fmt: skip
        return cls(
            order=np.array(order if order is not None else range(len(names)), np.int64),
            w_int=w_int,
            w_prm=w_prm,
            w_tab=w_tab,
            held=tuple(held),
            canopy=tuple(canopy),
            covered=covered,
            chute_body=np.array([names.index(b) for b in chutes], np.int64),
            plain=None
            if sc.wakes or covered
            else (np.ones((n, len(names))), np.ones((n, 0), bool), np.zeros((n, 0))),
        )

    def step(self, t_s: float, eq_active: np.ndarray, t_ls: np.ndarray, c_prm: np.ndarray):
        """(ca_f (N, B), w_on (N, W) bool, w_cds (N, W) m^2) at run time t_s.

        Args:
            eq_active: (N, neq) the constraints of the step (after its events).
            t_ls: (N, C) each parachute's line-stretch time, inf before.
            c_prm: (N, C, len(kernel.CHUTE_COLUMNS)) the parachutes' parameters.
        """
        n, nb = len(eq_active), len(self.order)
        if self.plain is not None:  # no wake, no covered face: the same every step
            return self.plain
        ca_f = np.ones((n, nb))
        for k, e, f in self.covered:
            ca_f[:, k] = np.where(eq_active[:, e], f, ca_f[:, k])
        w_on = np.ones((n, len(self.held)), bool)
        w_cds = np.zeros((n, len(self.held)))
        for j, (eqs, pc) in enumerate(zip(self.held, self.canopy, strict=True)):
            for e in eqs:
                w_on[:, j] &= ~eq_active[:, e].astype(bool)
            if pc >= 0:  # a canopy's wake from line stretch on
                p = c_prm[:, pc]
                stretched = t_s >= t_ls[:, pc]
                cds, _ = drag_area(
                    t_s, stretched, t_ls[:, pc], p[:, 7], p[:, 0], p[:, 1], p[:, 2], p[:, 3],
                    p[:, 4], p[:, 5], p[:, 6],
                )  # fmt: skip
                w_cds[:, j] = np.where(stretched, cds, 0.0)
                w_on[:, j] &= stretched & (w_cds[:, j] > 0.0)
        return ca_f, w_on, w_cds

    def args(self, t_s, eq_active, t_ls, c_prm, wake_out) -> tuple:
        """The force pass's `prox` argument at run time t_s (`kernel.force_pass`);
        wake_out (N, B) receives each body's q_wake / q_inf."""
        ca_f, w_on, w_cds = self.step(t_s, eq_active, t_ls, c_prm)
        return (self.order, ca_f, self.w_int, self.w_prm, self.w_tab, w_on, w_cds, wake_out)


def none(n: int, nb: int) -> tuple:
    """A force pass's `prox` argument with no wake and no covered face (N worlds,
    nb bodies): every body loaded in its listed order, at its whole C_A."""
    return (
        np.arange(nb, dtype=np.int64), np.ones((n, nb)), np.zeros((0, len(WAKE_INTS)), np.int64),
        np.zeros((n, 0, len(WAKE_COLUMNS))), np.zeros((0, 2, 2)), np.zeros((n, 0), bool),
        np.zeros((n, 0)), np.ones((n, nb)),
    )  # fmt: skip
