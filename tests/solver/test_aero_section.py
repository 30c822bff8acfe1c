"""Quasi-steady section loads (`solver.aero.section.section_loads`).

1. Their derivatives with respect to (u_t, u_p) match central finite differences of the loads
   inside a table cell (relative 1e-6 of the largest entry), forward and reverse flow.
2. Against thin-airfoil strip theory at small angles: with the air from slightly below
   (u_p = -u_t tan(alpha)), the normal force is q c (c_l cos(alpha) + c_d sin(alpha)) and
   the lift q c c_l with c_l the table's (exact, 1e-12), and for 1 deg at M = 0.3 within 7 %
   of q c 2 pi alpha / sqrt(1 - M^2) (the table's lift slope check, tests/solver/
   test_aero_c81.py).
3. Lift is at right angles to the relative wind and drag along it: F . (u_t, u_p) = -q c c_d U
   (drag does negative work on the moving section, lift none), at any angle including reverse
   flow (1e-12).
4. No flow, no load; the moment scales with the chord squared (M_x = q c^2 c_m).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.aero.airfoil import load_airfoil
from solver.aero.section import pack_airfoil, section_loads

RHO, CHORD, A = 1.225, 0.4, 340.3


@pytest.fixture(scope="module")
def packed():
    return pack_airfoil(load_airfoil("naca0012"))


def _loads(u_t: float, u_p: float, packed, chord: float = CHORD) -> np.ndarray:
    out = np.zeros(9)
    section_loads(u_t, u_p, RHO, chord, A, packed, out)
    return out


@pytest.mark.parametrize(
    ("u_t", "u_p"), [(120.0, -4.0), (150.0, 9.0), (60.0, -13.0), (-40.0, 3.0), (-90.0, -20.0)]
)
def test_derivatives_match_finite_differences(packed, u_t: float, u_p: float) -> None:
    out = _loads(u_t, u_p, packed)
    h = 1e-5
    for j, (dt, dp) in enumerate(((h, 0.0), (0.0, h))):
        plus = _loads(u_t + dt, u_p + dp, packed)[:3]
        minus = _loads(u_t - dt, u_p - dp, packed)[:3]
        fd = (plus - minus) / (2 * h)
        analytic = out[[3 + j, 5 + j, 7 + j]]
        np.testing.assert_allclose(analytic, fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(fd)))


def test_small_angle_strip_theory(packed) -> None:
    af = load_airfoil("naca0012")
    u_t, alpha = 0.3 * A, math.radians(1.0)
    u_p = -u_t * math.tan(alpha)
    out = _loads(u_t, u_p, packed)
    speed = math.hypot(u_t, u_p)
    cl, cd, cm = af.coefficients(alpha, speed / A)
    q = 0.5 * RHO * speed**2
    assert out[1] == pytest.approx(
        q * CHORD * (cl * math.cos(alpha) + cd * math.sin(alpha)), rel=1e-12
    )
    lift = out[1] * math.cos(alpha) + out[0] * math.sin(alpha)  # F . l, l = (sin a, cos a)
    assert lift == pytest.approx(q * CHORD * cl, rel=1e-12)
    thin = q * CHORD * 2 * math.pi * alpha / math.sqrt(1 - 0.09)
    assert lift == pytest.approx(thin, rel=0.07)
    assert out[2] == pytest.approx(q * CHORD**2 * cm, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("angle_deg", [-170.0, -95.0, -30.0, -3.0, 0.0, 7.0, 45.0, 120.0, 179.0])
def test_lift_does_no_work_drag_opposes_motion(packed, angle_deg: float) -> None:
    af = load_airfoil("naca0012")
    speed = 150.0
    u_t = speed * math.cos(math.radians(angle_deg))
    u_p = -speed * math.sin(math.radians(angle_deg))
    out = _loads(u_t, u_p, packed)
    _, cd, _ = af.coefficients(math.atan2(-u_p, u_t), speed / A)
    power = out[0] * u_t + out[1] * u_p
    assert power == pytest.approx(-0.5 * RHO * speed**2 * CHORD * cd * speed, rel=1e-12)


def test_no_flow_no_load_and_moment_scaling(packed) -> None:
    assert not np.any(_loads(0.0, 0.0, packed))
    a, b = _loads(100.0, -5.0, packed, chord=0.4), _loads(100.0, -5.0, packed, chord=0.8)
    assert b[2] == pytest.approx(4.0 * a[2], rel=1e-12)
    assert b[1] == pytest.approx(2.0 * a[1], rel=1e-12)
