"""Running minima of a sensed series that do not depend on where the steps fall.

A clearance is sensed at the steps; its minimum between two steps is missed by
up to |c''| dt^2 / 8, and its time by up to dt / 2. Each minimum here is kept
as the smallest reading, refined by the vertex of the parabola through the
three consecutive readings around every local minimum of the readings once the
reading after it arrives: an O(dt^3) estimate of the value and O(dt^2) of the
time. Every local minimum, not only a new running minimum: in a fast pass the
curve dips between two readings that both stay above the minimum so far. A minimum at the edge of
its span, or one whose neighbours were not sensed (inf), stays the reading.

A clearance is never below zero. A reading <= 0 is a contact: the geoms touch
(clearance 0), and how deep they overlap is the soft contact's compliance under
the load pressing them together, not a distance between surfaces. It moves with
the step and the contact parameters (wake, a stack pressed shut for 3 s: -3.1 mm
at 4 ms, -5.1 mm at 0.25 ms), so it is not reported as a clearance. The minimum
becomes 0 at the first contact, timed where the line through the last reading
before it and the first in contact crosses zero (`touch`).
"""

from __future__ import annotations

import numba
import numpy as np

# Each function takes world w's minimum m (m), its time mt (s) and at_prev (the
# minimum is the last reading) as scalars and returns the three updated: a
# kernel writes them back. Passing the arrays instead cost about 40 ns a call
# even when nothing changed (numba 0.68 increments and decrements each array's
# reference count around an inlined call), 5x the rest of a recorder's work.


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def refine(m, mt, at_prev, c, c1, c2, t1, dt, t_lo, t_hi):
    """Refine m by the parabola through the readings c2, c1, c at t1 - dt, t1,
    t1 + dt (s) when c1 is the minimum (at_prev) or any local minimum of the
    readings (c2 >= c1 <= c): a fast pass can dip below the running minimum between
    two readings that stay above it. A vertex outside [t_lo, t_hi] is not taken.

    Returns:
        (m, mt, False): at_prev is cleared.
    """
    local = at_prev or c1 <= c2
    if local and c >= c1 and c < np.inf and c1 < np.inf and c2 < np.inf:
        a = 0.5 * (c - 2.0 * c1 + c2)
        b = 0.5 * (c - c2)
        if a > 0.0:
            x = -b / (2.0 * a)
            tx = t1 + x * dt
            if -1.0 <= x <= 1.0 and t_lo <= tx <= t_hi:
                # a vertex below zero: the readings say the geoms touched between steps
                p = max(c1 - b * b / (4.0 * a), 0.0)
                if p < m:
                    m = p
                    mt = tx
    return m, mt, False


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def take(m, mt, at_prev, c, t, reading):
    """A value c at t (s) into the running minimum; reading: c is a step's reading
    (a candidate parabola centre), not a value interpolated to a span's edge.

    Returns:
        (m, mt, at_prev), updated.
    """
    if c < m:
        return c, t, reading
    return m, mt, at_prev


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def touch(m, mt, at_prev, c, c1, t, dt, t_lo):
    """A reading c <= 0 (m) at t (s): contact. The minimum m becomes 0, at the
    zero crossing of the line from the reading before, c1 (m, one step dt (s)
    earlier; inf where not sensed), not before t_lo (s, the span's start), unless
    it already is 0 or NaN.

    Returns:
        (m, mt, False): at_prev is cleared.
    """
    if m > 0.0:
        t0 = t
        if 0.0 < c1 < np.inf:
            t0 = max(t - dt + dt * c1 / (c1 - c), t_lo)
        m = 0.0
        mt = t0
    return m, mt, False


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def update(m, mt, at_prev, c, c1, c2, t, dt, nan_propagates):
    """One reading c at time t (s) into the running minimum m, its time mt (s)
    and at_prev (the minimum is the previous step's reading).

    Args:
        c1, c2: the readings one and two steps before (inf where not sensed), m.
        dt: the step, s; nan_propagates: a NaN reading makes the minimum NaN.

    Returns:
        (m, mt, at_prev), updated.
    """
    if c != c or m != m:
        if nan_propagates:
            m = np.nan
        return m, mt, at_prev
    if c <= 0.0:
        return touch(m, mt, at_prev, c, c1, t, dt, -np.inf)
    m, mt, at_prev = refine(m, mt, at_prev, c, c1, c2, t - dt, dt, -np.inf, np.inf)
    return take(m, mt, at_prev, c, t, True)
