"""Loads at mid-step velocities: the leapfrog reading of MuJoCo's semi-implicit Euler.

MuJoCo's Euler step (and implicitfast's and implicit's, which only add the
damping's implicit part) is v' = v + a dt, then x' = x + v' dt. Read as a
leapfrog, the stored qvel is the velocity half a step back, v(t - dt/2); the
velocity at the step's time is then v(t) = qvel + a dt/2, with a the last
step's acceleration, (qvel - qvel before it) / dt. Loads that depend on the
velocity (drag, damping derivatives, the apparent accelerations, the riser's
damping) evaluated there, rather than at qvel, make the positions second-order
accurate; a thruster then gives each step its impulse over the kick's window
[t - dt/2, t + dt/2] (`Kicks.thrust_window`).

Where the acceleration jumps at a step's time (t = 0; a weld released or a
joint engaged or released; a mortar's impulse), the leapfrog across the jump
would leave a velocity error dt/2 (a+ - a-) in everything after; `restart`
gives those worlds the half kick instead: the stored velocity becomes
v(t) - a(t+) dt/2, a(t+) from `mj_forward` with this step's loads, so that the
step lands on v(t + dt/2); v(t) itself is then qvel + a(t-) dt/2 with a(t-)
from `mj_forward` before the events, so that both accelerations are at x(t)
(and internal forces keep the momentum across the restart). A thruster's
part of both is its impulse over [t - dt/2, t] (`restart`).

RK4 holds the stored qvel at v(t): its loads are read there and held over its
four stages (first order in the loads), as before.

MuJoCo's own velocity terms (the constraints' stabilisation, the gyroscopic
bias) still read the stored qvel.
"""

from __future__ import annotations

from collections.abc import Callable

import numba
import numpy as np

# MuJoCo integrators whose step is v' = v + a dt, x' = x + v' dt.
STAGGERED = frozenset({"euler", "implicitfast", "implicit"})


@numba.njit(cache=True, nogil=True)
def _after_step(qvel, before, v_t):
    """v_t = qvel + a dt / 2 with a = (qvel - before) / dt, then before = qvel, in place."""
    for w in range(qvel.shape[0]):
        for i in range(qvel.shape[1]):
            v = qvel[w, i]
            v_t[w, i] = v + 0.5 * (v - before[w, i])
            before[w, i] = v


def _finite(a: np.ndarray) -> np.ndarray:
    """a with its non-finite entries zero (a world MuJoCo could not accelerate)."""
    return np.where(np.isfinite(a), a, 0.0)


class Kicks:
    """The velocities the loads are read at, for N worlds of nv velocities.

    Args:
        integrator: the scenario's MuJoCo integrator (`integration.integrator`).
        qvel: (N, nv) the start state's velocities, v(0).
        dt: the step, s.
    """

    def __init__(self, integrator: str, qvel: np.ndarray, dt: float) -> None:
        self.staggered = integrator in STAGGERED
        self.dt = dt
        self.v_t = np.array(qvel, dtype=float, copy=True)  # (N, nv) the velocities at t
        self._before = np.zeros_like(self.v_t)  # (N, nv) the stored qvel before the step

    def velocities(self, qvel: np.ndarray) -> np.ndarray:
        """(N, nv) the velocities at the step's time: v_t (writable, the events' kicks
        go into it), or for RK4 the stored qvel itself."""
        return self.v_t if self.staggered else qvel

    def thrust_window(self, t: float) -> tuple[float, float]:
        """(start s, length s) of the window a thruster's impulse is taken over."""
        if self.staggered:
            return t - 0.5 * self.dt, self.dt
        return t, self.dt

    def restart(self, sim, ids: np.ndarray | None, half_loads: Callable[[], None], before) -> None:
        """The half kick in worlds ids (None: all): stored qvel = v(t) - a(t+) dt/2.

        a(t+) comes from `mj_forward` at v(t) with half_loads(), which writes the
        loads after this step's events (a thruster's mean over [t - dt/2, t]).
        Past t = 0, v(t) is first made the leapfrog's own, qvel + a(t-) dt/2 with
        a(t-) from `mj_forward` at the state before the events, plus the events'
        kicks (the mortars'): with a(t-) and a(t+) both at x(t), a restart keeps
        the momentum that internal forces keep.

        Args:
            sim: the batch (`sims.BatchSim` or `sims.LoopSim`).
            ids: the worlds, or None for all (t = 0).
            half_loads: writes the loads after the events into xfrc_applied.
            before: None at t = 0, else (eq_active (N, neq) before the events,
                the velocities at t before the events' kicks (N, nv), a callable
                writing the loads before the events).

        The worlds' position and velocity stages are left computed at the new
        qvel (the persistent batch's step continues from them); the caller then
        writes the step's loads.
        """
        if not self.staggered:
            return
        rows = slice(None) if ids is None else ids
        h = 0.5 * self.dt
        if before is not None:
            eq_before, v_before, loads_before = before
            stored = np.array(sim.qvel[rows], copy=True)
            kick = self.v_t[rows] - v_before[rows]  # the events' own velocity changes
            eq_now = np.array(sim.eq_active[rows], copy=True)
            sim.eq_active[rows] = eq_before[rows]
            sim.qvel[rows] = v_before[rows]
            loads_before()
            sim.forward(acc=True, ids=ids)
            self.v_t[rows] = stored + h * _finite(sim.qacc[rows]) + kick
            sim.eq_active[rows] = eq_now
        sim.qvel[rows] = self.v_t[rows]
        half_loads()
        sim.forward(acc=True, ids=ids)
        sim.qvel[rows] = self.v_t[rows] - h * _finite(sim.qacc[rows])
        self._before[rows] = sim.qvel[rows]
        sim.forward(ids=ids)

    def after_step(self, qvel: np.ndarray) -> None:
        """After mj_step: the new v_t from the step's acceleration."""
        if self.staggered:
            _after_step(qvel, self._before, self.v_t)
