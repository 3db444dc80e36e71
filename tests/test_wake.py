"""The wake kernel (`sepmj.physics.wake`) against its source, Schlichting.

Schlichting (Boundary-Layer Theory, free turbulent flows) solves the plane and
the axisymmetric far wake with Prandtl's mixing length l = beta b and prints,
for the plane wake with his beta = 0.18, b = 0.57 (C_D d x)^(1/2) and
u1/U = 0.98 (x / (C_D d))^(-1/2), both with the profile (1 - eta^(3/2))^2. The
module's axisymmetric constants come from the same analysis; checked here:

* the same analysis reproduces the printed plane-wake constants, to
  PRINTED_TOL (half a unit in the last printed digit);
* the profile is Schlichting's (1 - eta^(3/2))^2 at his eta, to EXACT_TOL;
* the momentum integral of the defect returns the drag C_D A q at every
  distance (what fixes the constants), to QUAD_TOL (the quadrature's error);
* the ratio is 1 ahead of the body and outside the wake, tends to 1 far
  downstream as x^(-2/3), and keeps to its floor.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate

from sepmj.physics import wake

# Schlichting prints two digits: 0.57 and 0.98 stand for +-0.005.
PRINTED_TOL = 0.005
# Closed forms evaluated two ways: rounding only.
EXACT_TOL = 1e-12
# scipy.integrate.quad of a smooth profile, at its default 1.5e-8 relative
# accuracy, with margin.
QUAD_TOL = 1e-6
BETA = wake.BETA_SCHLICHTING


def _defect(xi, rad, cd=1.0, **kw):
    """u1/U = 1 - sqrt(q ratio), with no floor."""
    r = wake.q_ratio(np.atleast_1d(xi).astype(float), np.atleast_1d(rad).astype(float), cd,
                     1.5, beta=BETA, min_q_ratio=0.0, **kw)  # fmt: skip
    return 1.0 - np.sqrt(r)


def test_same_analysis_gives_schlichtings_printed_plane_wake_constants():
    k2, c2 = wake.plane_wake_constants(BETA)
    assert abs(k2 - 0.57) <= PRINTED_TOL
    assert abs(c2 - 0.98) <= PRINTED_TOL


def test_axisymmetric_constants():
    """K = (105 beta^2 / 2 pi)^(1/3), C = K / (27 beta^2): 0.815 and 0.932 at 0.18."""
    assert abs(wake.spread_constant(BETA) - 0.815) <= PRINTED_TOL
    assert abs(wake.defect_constant(BETA) - 0.932) <= PRINTED_TOL


@pytest.mark.parametrize("xi", [10.0, 40.0, 200.0])
def test_profile_is_schlichtings(xi):
    cd = 0.9
    b = wake.spread_constant(BETA) * (np.pi / 4 * cd * xi) ** (1 / 3)  # diameters
    eta = np.array([0.0, 0.2, 0.4, 0.5, 0.6, 0.8, 0.9])
    d = _defect(np.full(eta.size, xi), eta * b, cd)
    # centreline: C (C_D A / x^2)^(1/3), A and x in diameters
    d0 = wake.defect_constant(BETA) * (np.pi / 4 * cd / xi**2) ** (1 / 3)
    np.testing.assert_allclose(d, d0 * (1 - eta**1.5) ** 2, rtol=EXACT_TOL, atol=0)


@pytest.mark.parametrize("xi, cd", [(20.0, 0.5), (60.0, 1.0), (300.0, 1.3)])
def test_momentum_deficit_is_the_drag(xi, cd):
    """2 pi int u1 r dr U rho = C_D A rho U^2 / 2, in diameters (A = pi / 4)."""
    b = wake.spread_constant(BETA) * (np.pi / 4 * cd * xi) ** (1 / 3)
    got, _ = integrate.quad(lambda r: 2 * np.pi * r * _defect(xi, r, cd)[0], 0.0, b,
                            epsabs=0, epsrel=1e-10)  # fmt: skip
    assert got == pytest.approx(0.5 * cd * np.pi / 4, rel=QUAD_TOL)


def test_ratio_is_one_ahead_and_outside_and_recovers_far_downstream():
    cd = 1.0
    ahead = wake.AHEAD_BLEND_DIAMETERS
    assert np.all(wake.q_ratio(np.array([-10.0, -ahead]), np.zeros(2), cd, 1.5) == 1.0)
    # no virtual origin: at the base itself the wake has no width
    assert wake.q_ratio(np.array([0.0]), np.zeros(1), cd, 1.5)[0] == 1.0
    b = wake.spread_constant(BETA) * (np.pi / 4 * cd * 50.0) ** (1 / 3)
    assert np.all(wake.q_ratio(np.full(3, 50.0), b * np.array([1.0, 1.5, 10.0]), cd, 1.5) == 1)
    xi = np.geomspace(10.0, 1e6, 9)
    d = _defect(xi, np.zeros_like(xi), cd)
    assert np.all(np.diff(d) < 0) and d[-1] < 1e-3
    np.testing.assert_allclose(d * xi ** (2 / 3), d[0] * xi[0] ** (2 / 3), rtol=EXACT_TOL)


def test_ratio_is_continuous_across_the_base_plane():
    """A step to 1 at the plane put a jump in the trailing body's drag at the contact
    surface: each millimetre of contact overlap kicked a pressed stack apart. Ahead of
    the plane the ratio returns linearly to 1 over AHEAD_BLEND_DIAMETERS."""
    ahead, x0 = wake.AHEAD_BLEND_DIAMETERS, 2.0
    rad = np.zeros(5)
    eps = 1e-9
    xi = np.array([eps, 0.0, -eps, -0.5 * ahead, -ahead])
    r = wake.q_ratio(xi, rad, 1.0, 1.5, virtual_origin_diameters=x0)
    base = r[1]
    assert base < 0.9  # the base is in the wake
    # continuous at the plane: the change over 2e-9 diameters is of that order
    assert abs(r[0] - base) < 1e-7 and abs(r[2] - base) < 1e-7
    np.testing.assert_allclose(r[3], 1.0 - 0.5 * (1.0 - base), rtol=EXACT_TOL)
    assert r[4] == 1.0


def test_virtual_origin_floor_and_spread_factor():
    cd, xi = 1.0, np.array([5.0])
    d_x0 = _defect(xi, [0.0], cd, virtual_origin_diameters=3.0)
    assert d_x0[0] == pytest.approx(_defect(xi + 3.0, [0.0], cd)[0], rel=EXACT_TOL)
    # k = 2 doubles the half-width and quarters the defect (momentum kept)
    d1 = _defect(np.array([100.0]), [0.0], cd)
    d2 = _defect(np.array([100.0]), [0.0], cd, mach_grid=[0.0, 3.0], spread_factor=[2.0, 2.0])
    assert d2[0] == pytest.approx(d1[0] / 4, rel=EXACT_TOL)
    # the floor, and the defect capped at 1 (no rebound of (1 - d)^2)
    r = wake.q_ratio(np.array([0.01]), np.zeros(1), 5.0, 1.5, min_q_ratio=0.3)
    assert r[0] == 0.3
    r = wake.q_ratio(np.array([0.01]), np.zeros(1), 50.0, 1.5, min_q_ratio=0.0)
    assert r[0] == 0.0


def test_offsets_and_canopy_diameter():
    p = np.array([[0.0, 3.0, -10.0], [0.0, 0.0, 5.0]])
    base = np.zeros((2, 3))
    v = np.array([[0.0, 0.0, 100.0], [0.0, 0.0, 100.0]])  # flying up: the wake is below
    ax, rad = wake.offsets(p, base, v, 2.0)
    np.testing.assert_allclose(ax, [5.0, -2.5])
    np.testing.assert_allclose(rad, [1.5, 0.0])
    # views/video/canopy.py's D0 = sqrt(4 S C_D / (C_D0 pi)), C_D0 = 0.5
    assert wake.canopy_diameter_m(0.65) == pytest.approx(np.sqrt(4 * 0.65 / (0.5 * np.pi)))
