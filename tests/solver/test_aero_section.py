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
5. The look-up block of `pack_airfoil` (uniform cells, the interval computed, not searched)
   finds the interval of `np.searchsorted` at random angles and Mach numbers, on the grid
   points and just beside them, at +-180 deg and outside the Mach grid, on the NACA 0012
   table and on a grid whose points are not multiples of its smallest step (and whose cells,
   capped at 16 a grid point, hold several points); so cl, cd, cm
   and their derivatives equal those of `solver.aero.airfoil.Airfoil` (the bracket search)
   to rounding (1e-12 absolute; measured 9e-15). Tables on grids of their own take the
   search; `section_loads_values` is `section_loads` without the derivatives (to the bit).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.aero.airfoil import Airfoil, load_airfoil
from solver.aero.c81 import C81Table, CoefficientTable
from solver.aero.section import (
    SPEED_OF_SOUND_M_S,
    _coefficients,
    _locate,
    pack_airfoil,
    section_loads,
    section_loads_values,
)
from tests.stated import DOCS, stated

RHO, CHORD, A = 1.225, 0.4, SPEED_OF_SOUND_M_S


def test_the_speed_of_sound_the_docs_state() -> None:
    (speed,) = stated(
        DOCS / "solver-conventions.md", "`solver.aero.section.SPEED_OF_SOUND_M_S`, (N) m/s"
    )
    assert speed == SPEED_OF_SOUND_M_S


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


def _odd_grid_airfoil() -> Airfoil:
    """A table on a grid with points off the multiples of its smallest step (0.05 deg, 0.07),
    the angle cells (360 / 176 deg) holding up to three points."""
    alpha = np.array([-180.0, -61.7, -7.3, -7.25, -6.0, 0.1, 1.4, 1.5, 11.9, 100.05, 180.0])
    mach = np.array([0.13, 0.2, 0.45, 0.52, 0.9])
    rng = np.random.default_rng(7)
    cl = rng.uniform(-1.0, 1.0, (alpha.size, mach.size))
    cl[-1] = cl[0]
    tables = [CoefficientTable(alpha, mach, k * cl) for k in (1.0, 0.1, -0.2)]
    return Airfoil("odd", C81Table("odd", tables[0], tables[1], tables[2]))


def _probe_points(alpha_deg: np.ndarray, mach: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(11)
    a = [rng.uniform(-180.0, 180.0, 3000), alpha_deg, np.nextafter(alpha_deg, -np.inf)]
    a.append(np.nextafter(alpha_deg, np.inf))
    a_deg = np.clip(np.concatenate(a), -180.0, 180.0)
    m = rng.uniform(0.0, 1.2 * mach[-1], a_deg.size)
    m[: 3 * mach.size] = np.concatenate(
        [mach, np.nextafter(mach, -np.inf), np.nextafter(mach, np.inf)]
    )
    return np.radians(a_deg), np.maximum(m, 0.0)


@pytest.mark.parametrize("name", ["naca0012", "odd"])
def test_lookup_block_is_the_bracket_search(name: str) -> None:
    af = load_airfoil("naca0012") if name == "naca0012" else _odd_grid_airfoil()
    packed = pack_airfoil(af)
    assert packed[3] == 1.0 and packed[4] > 0.0  # shared grids: the look-up block
    grid_a, grid_m = af.table.cl.alpha_deg, af.table.cl.mach
    b = int(packed[4])
    n_a, n_m = int(packed[b]), int(packed[b + 1])
    inv_ha, n_ca, inv_hm, n_cm = (
        packed[b + 2],
        int(packed[b + 3]),
        packed[b + 4],
        int(packed[b + 5]),
    )
    ga = b + 6
    gm = ga + 2 * n_a - 1 + n_ca
    for grid, o, inv_h, cells, n_c in (
        (grid_a, ga, inv_ha, ga + 2 * n_a - 1, n_ca),
        (grid_m, gm, inv_hm, gm + 2 * n_m - 1, n_cm),
    ):
        rng = np.random.default_rng(5)
        x = np.concatenate(
            [rng.uniform(grid[0] - 1.0, grid[-1] + 1.0, 2000), grid, np.nextafter(grid, -np.inf)]
        )
        x = np.concatenate([x, np.nextafter(grid, np.inf)])
        expected = np.clip(np.searchsorted(grid, x, side="right") - 1, 0, grid.size - 2)
        found = [_locate(packed, o, grid.size, inv_h, cells, n_c, float(v)) for v in x]
        np.testing.assert_array_equal(found, expected)
    alpha, mach = _probe_points(grid_a, grid_m)
    values, derivatives = af.coefficients_and_derivatives(alpha, mach)
    reference = np.stack(
        [x for c in range(3) for x in (values[c], derivatives[c, 0], derivatives[c, 1])]
    )
    fast = np.array([_coefficients(packed, a, m) for a, m in zip(alpha, mach, strict=True)]).T
    np.testing.assert_allclose(fast, reference, rtol=0, atol=1e-12)


def test_tables_on_grids_of_their_own_take_the_search() -> None:
    af = load_airfoil("naca0012")
    cd = af.table.cd
    coarse = CoefficientTable(cd.alpha_deg[::2], cd.mach, cd.values[::2])
    other = Airfoil("other", C81Table("other", af.table.cl, coarse, af.table.cm))
    packed = pack_airfoil(other)
    assert packed[3] == 0.0 and packed[4] == 0.0
    alpha, mach = np.radians([-170.0, -3.3, 0.4, 7.7, 95.0]), np.array([0.1, 0.35, 0.6, 0.8, 1.0])
    values, derivatives = other.coefficients_and_derivatives(alpha, mach)
    for k in range(alpha.size):
        got = np.array(_coefficients(packed, alpha[k], mach[k]))
        np.testing.assert_allclose(got[[0, 3, 6]], values[:, k], rtol=0, atol=1e-12)
        np.testing.assert_allclose(got[[1, 4, 7]], derivatives[:, 0, k], rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["naca0012", "odd"])
def test_section_loads_values_are_the_loads(name: str) -> None:
    af = load_airfoil("naca0012") if name == "naca0012" else _odd_grid_airfoil()
    packed = pack_airfoil(af)
    rng = np.random.default_rng(2)
    for u_t, u_p in [(0.0, 0.0), *rng.uniform(-200.0, 200.0, (200, 2))]:
        full = _loads(float(u_t), float(u_p), packed)
        values = section_loads_values(float(u_t), float(u_p), RHO, CHORD, A, packed)
        assert values == tuple(full[:3])
