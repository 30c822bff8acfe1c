"""Quasi-steady section loads from the table (paper Sec. II-C, the F_A and M_A of Eq. 12-13).

The section moves through the air with velocity components, in the deformed section's axes,
``u_t`` along the chord toward the leading edge and ``u_p`` along the section normal (up);
the spanwise component does not enter (2-D strip theory). The air meets the section at

    alpha = atan2(-u_p, u_t),      U = sqrt(u_t^2 + u_p^2),      M = U / a,

(alpha positive when the air comes from below; the whole circle, so reverse flow, u_t < 0,
is in the table), and the loads per unit span, in the same axes, are

    F = q c (c_l l + c_d d),    d = -(u_t, u_p) / U,    l = (-u_p, u_t) / U,
    M_x = q c^2 c_m            (about the quarter chord, nose up),      q = rho U^2 / 2,

with drag along the air's velocity relative to the section and lift at right angles to it.
`section_loads` also returns their derivatives with respect to ``(u_t, u_p)`` (the Newton
tangent of the aero term), from the table's derivatives (`solver.aero.airfoil`). Below
`MIN_SPEED_M_S` the loads are taken as zero (no flow, no load; avoids the division).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from solver._jit import JIT
from solver.aero.airfoil import Airfoil, _interpolate
from solver.aero.c81 import COEFFICIENTS

FloatArray = NDArray[np.float64]

SPEED_OF_SOUND_M_S = 340.3
"""Speed of sound (m/s) of the Mach numbers of the loads: sea level, standard atmosphere (the
one value the solver uses; the table generator keeps its own)."""

MIN_SPEED_M_S = 1e-9
"""Section speed (m/s) below which the loads are zero."""


HEADER = 5
"""Entries before the tables in `pack_airfoil`: the offsets of the three tables, 1 if they
share their grids (else 0), the offset of the look-up block (0: none, the grids differ)."""


MAX_CELLS_PER_POINT = 16
"""The look-up block has at most this many cells per grid point (`_cell_index`)."""


def _cell_index(grid: FloatArray) -> tuple[float, FloatArray]:
    """The uniform cells of the look-up block over ``grid``: ``(1 / h, first)``, h the
    smallest step of the grid (so a cell holds at most one grid point inside it), or the
    span over `MAX_CELLS_PER_POINT` cells a point if that is larger (a grid with a tiny step
    somewhere: then a cell may hold a few), and ``first[k]`` the interval `np.searchsorted`
    gives for the cell's left edge ``grid[0] + k h`` (clamped to 0 .. n - 2)."""
    steps = np.diff(grid)
    if grid.size < 2 or np.min(steps) <= 0.0:
        raise ValueError("the grid must increase strictly")
    h = max(float(np.min(steps)), float(grid[-1] - grid[0]) / (MAX_CELLS_PER_POINT * grid.size))
    n_cells = math.ceil((grid[-1] - grid[0]) / h) + 1
    edges = grid[0] + h * np.arange(n_cells)
    first = np.searchsorted(grid, edges, side="right") - 1
    return 1.0 / h, np.clip(first, 0, grid.size - 2).astype(np.float64)


def pack_airfoil(airfoil: Airfoil) -> FloatArray:
    """The three tables of ``airfoil`` in one float array for the kernels.

    A header of `HEADER` entries (the offsets of the three tables, 1 if they share their
    angle and Mach grids else 0, the offset of the look-up block or 0), then per table
    ``n_alpha, n_mach``, the angles (deg), the Mach numbers and the values (row-major). When
    the grids are shared, the look-up block the kernels read instead (`_locate`): ``n_alpha,
    n_mach``, for the angle and then the Mach grid ``1 / h`` and the number of cells of the
    uniform cells of step h (the grid's smallest), the grid, the inverse of its steps, the
    first interval of each cell; then the values interleaved, ``(n_alpha, n_mach, 3)``: cl,
    cd, cm of one entry side by side. The look-up gives the interval of the search exactly
    (the cell's first one, moved by at most a grid point), so the interpolant is the table's.
    """
    parts: list[FloatArray] = []
    grids = []
    offsets, o = [], HEADER
    for kind in COEFFICIENTS:
        t = getattr(airfoil.table, kind)
        grids.append((t.alpha_deg, t.mach))
        part = [
            np.array([t.alpha_deg.size, t.mach.size], dtype=np.float64),
            t.alpha_deg,
            t.mach,
            t.values.ravel(),
        ]
        offsets.append(o)
        o += sum(p.size for p in part)
        parts += part
    shared = all(
        np.array_equal(a, grids[0][0]) and np.array_equal(m, grids[0][1]) for a, m in grids
    )
    block = o if shared else 0
    if shared:
        alpha, mach = grids[0]
        values = np.stack([getattr(airfoil.table, k).values for k in COEFFICIENTS], axis=-1)
        inv_ha, cells_a = _cell_index(alpha)
        if mach.size > 1:
            inv_hm, cells_m = _cell_index(mach)
        else:
            inv_hm, cells_m = 0.0, np.zeros(1)
        parts += [
            np.array([alpha.size, mach.size, inv_ha, cells_a.size, inv_hm, cells_m.size]),
            alpha, 1.0 / np.diff(alpha), cells_a,
            mach, 1.0 / np.diff(mach) if mach.size > 1 else np.zeros(0), cells_m,
            values.ravel(),
        ]  # fmt: skip
    return np.concatenate([np.array([*offsets, float(shared), float(block)]), *parts])


@numba.njit(**JIT)
def _table(packed, k):  # pragma: no cover - numba
    """Views (alpha_deg, mach, values) of table k (0 lift, 1 drag, 2 moment) of `pack_airfoil`."""
    o = int(packed[k])
    n_a, n_m = int(packed[o]), int(packed[o + 1])
    o += 2
    alpha = packed[o : o + n_a]
    mach = packed[o + n_a : o + n_a + n_m]
    values = packed[o + n_a + n_m : o + n_a + n_m + n_a * n_m].reshape((n_a, n_m))
    return alpha, mach, values


@numba.njit(inline="always", **JIT)
def _locate(packed, grid, n, inv_h, cells, n_cells, x):  # pragma: no cover - numba
    """The interval i of ``x`` in the ``n`` entries of the grid at ``packed[grid:]``, as
    ``searchsorted(grid, x, side="right") - 1`` clamped to 0 .. n - 2: the first interval of
    x's uniform cell (``packed[cells:]``, step ``1 / inv_h``), moved on over the grid points
    below x and back over those above it (at most one when the cell is no wider than the
    grid's smallest step, `_cell_index`)."""
    k = int((x - packed[grid]) * inv_h)
    k = min(max(k, 0), n_cells - 1)
    i = int(packed[cells + k])
    while i < n - 2 and packed[grid + i + 1] <= x:
        i += 1
    while i > 0 and packed[grid + i] > x:
        i -= 1
    return i


@numba.njit(inline="always", **JIT)
def _lookup(packed, alpha_rad, mach):  # pragma: no cover - numba
    """Where (alpha, M) falls in the look-up block of a shared-grid `pack_airfoil` (as
    `solver.aero.airfoil._bracket`): ``(v00, v01, v10, v11, ta, tm, inv_da, inv_dm)``: the
    offsets of the four corner entries' (cl, cd, cm), the fractions in angle and Mach, the
    inverse steps (1/deg; 0 in Mach when the Mach number is held at an end)."""
    b = int(packed[4])
    n_a, n_m = int(packed[b]), int(packed[b + 1])
    inv_ha, n_ca = packed[b + 2], int(packed[b + 3])
    inv_hm, n_cm = packed[b + 4], int(packed[b + 5])
    ga = b + 6  # angle grid, then its inverse steps, then its cells
    ia = ga + n_a
    ca = ia + n_a - 1
    gm = ca + n_ca  # Mach grid, inverse steps, cells
    im = gm + n_m
    cm = im + n_m - 1
    vals = cm + n_cm
    a = math.degrees(alpha_rad)
    t = a + 180.0
    if not 0.0 <= t < 360.0:  # wrap into [-180, 180) as `_bracket` (atan2 gives 180 at most)
        t = t % 360.0
    a = t - 180.0
    i = _locate(packed, ga, n_a, inv_ha, ca, n_ca, a)
    ta = (a - packed[ga + i]) * packed[ia + i]
    inv_da = packed[ia + i]
    if n_m == 1 or mach <= packed[gm]:
        j, tm, inv_dm = 0, 0.0, 0.0
    elif mach >= packed[gm + n_m - 1]:
        j, tm, inv_dm = n_m - 2, 1.0, 0.0
    else:
        j = _locate(packed, gm, n_m, inv_hm, cm, n_cm, mach)
        inv_dm = packed[im + j]
        tm = (mach - packed[gm + j]) * inv_dm
    j1 = min(j + 1, n_m - 1)
    v00 = vals + 3 * (i * n_m + j)
    v01 = vals + 3 * (i * n_m + j1)
    return v00, v01, v00 + 3 * n_m, v01 + 3 * n_m, ta, tm, inv_da, inv_dm


@numba.njit(inline="always", **JIT)
def _entry(packed, v00, v01, v10, v11, ta, tm, inv_da, inv_dm):  # pragma: no cover - numba
    """``(f, df/dalpha (1/rad), df/dM)`` of the coefficient at offsets v.. (as `_bilinear`)."""
    f00, f10 = packed[v00], packed[v10]
    f01, f11 = packed[v01], packed[v11]
    low = f00 + ta * (f10 - f00)
    high = f01 + ta * (f11 - f01)
    d_alpha = ((1.0 - tm) * (f10 - f00) + tm * (f11 - f01)) * (inv_da * (180.0 / math.pi))
    return low + tm * (high - low), d_alpha, (high - low) * inv_dm


@numba.njit(inline="always", **JIT)
def _value(packed, v00, v01, v10, v11, ta, tm):  # pragma: no cover - numba
    """The coefficient at offsets v.. (the value of `_entry`)."""
    f00, f10 = packed[v00], packed[v10]
    f01, f11 = packed[v01], packed[v11]
    low = f00 + ta * (f10 - f00)
    high = f01 + ta * (f11 - f01)
    return low + tm * (high - low)


@numba.njit(inline="always", **JIT)
def _coefficient_values(packed, alpha_rad, mach):  # pragma: no cover - numba
    """cl, cd, cm at (alpha, M) from the look-up block (no derivatives)."""
    v00, v01, v10, v11, ta, tm, _, _ = _lookup(packed, alpha_rad, mach)
    cl = _value(packed, v00, v01, v10, v11, ta, tm)
    cd = _value(packed, v00 + 1, v01 + 1, v10 + 1, v11 + 1, ta, tm)
    cm = _value(packed, v00 + 2, v01 + 2, v10 + 2, v11 + 2, ta, tm)
    return cl, cd, cm


@numba.njit(inline="always", **JIT)
def _coefficients_indexed(packed, alpha_rad, mach):  # pragma: no cover - numba
    """cl, cd, cm and their derivatives in alpha (1/rad) and Mach from the look-up block."""
    v00, v01, v10, v11, ta, tm, da, dm = _lookup(packed, alpha_rad, mach)
    cl, cl_a, cl_m = _entry(packed, v00, v01, v10, v11, ta, tm, da, dm)
    cd, cd_a, cd_m = _entry(packed, v00 + 1, v01 + 1, v10 + 1, v11 + 1, ta, tm, da, dm)
    cm, cm_a, cm_m = _entry(packed, v00 + 2, v01 + 2, v10 + 2, v11 + 2, ta, tm, da, dm)
    return cl, cl_a, cl_m, cd, cd_a, cd_m, cm, cm_a, cm_m


@numba.njit(**JIT)
def _coefficients(packed, alpha, mach):  # pragma: no cover - numba
    """cl, cd, cm and their derivatives in alpha (1/rad) and Mach: `_interpolate` of each
    table, or the look-up block when the three share their grids."""
    if packed[3] == 0.0:
        a0, m0, v0 = _table(packed, 0)
        a1, m1, v1 = _table(packed, 1)
        a2, m2, v2 = _table(packed, 2)
        cl, cl_a, cl_m = _interpolate(a0, m0, v0, alpha, mach)
        cd, cd_a, cd_m = _interpolate(a1, m1, v1, alpha, mach)
        cm, cm_a, cm_m = _interpolate(a2, m2, v2, alpha, mach)
        return cl, cl_a, cl_m, cd, cd_a, cd_m, cm, cm_a, cm_m
    return _coefficients_indexed(packed, alpha, mach)


@numba.njit(**JIT)
def section_loads(u_t, u_p, rho, chord, speed_of_sound, packed, out):  # pragma: no cover
    """Loads per unit span and their derivatives (module docstring), into ``out`` (9,):
    ``F_t, F_p (N/m), M_x (N m/m), dF_t/du_t, dF_t/du_p, dF_p/du_t, dF_p/du_p, dM_x/du_t,
    dM_x/du_p`` (N s/m^2, N s/m). ``packed`` from `pack_airfoil`; SI units."""
    speed = math.sqrt(u_t * u_t + u_p * u_p)
    for i in range(9):
        out[i] = 0.0
    if speed < MIN_SPEED_M_S:
        return
    alpha = math.atan2(-u_p, u_t)
    mach = speed / speed_of_sound
    cl, cl_a, cl_m, cd, cd_a, cd_m, cm, cm_a, cm_m = _coefficients(packed, alpha, mach)
    # F_t = (rho c / 2) U (-cl u_p - cd u_t),  F_p = (rho c / 2) U (cl u_t - cd u_p)
    k = 0.5 * rho * chord
    ft = k * speed * (-cl * u_p - cd * u_t)
    fp = k * speed * (cl * u_t - cd * u_p)
    mx = k * chord * speed * speed * cm
    # derivatives of U, alpha and M with respect to (u_t, u_p)
    dU = (u_t / speed, u_p / speed)
    da = (u_p / (speed * speed), -u_t / (speed * speed))
    dM = (dU[0] / speed_of_sound, dU[1] / speed_of_sound)
    out[0], out[1], out[2] = ft, fp, mx
    for j in range(2):
        dcl = cl_a * da[j] + cl_m * dM[j]
        dcd = cd_a * da[j] + cd_m * dM[j]
        dcm = cm_a * da[j] + cm_m * dM[j]
        dut = 1.0 if j == 0 else 0.0
        dup = 1.0 - dut
        out[3 + j] = k * (
            dU[j] * (-cl * u_p - cd * u_t) + speed * (-dcl * u_p - cl * dup - dcd * u_t - cd * dut)
        )
        out[5 + j] = k * (
            dU[j] * (cl * u_t - cd * u_p) + speed * (dcl * u_t + cl * dut - dcd * u_p - cd * dup)
        )
        out[7 + j] = k * chord * (2.0 * speed * dU[j] * cm + speed * speed * dcm)


@numba.njit(inline="always", **JIT)
def section_loads_values(u_t, u_p, rho, chord, speed_of_sound, packed):  # pragma: no cover
    """``(F_t, F_p, M_x)`` of `section_loads` without the derivatives (the residual's)."""
    speed2 = u_t * u_t + u_p * u_p
    speed = math.sqrt(speed2)
    if speed < MIN_SPEED_M_S:
        return 0.0, 0.0, 0.0
    alpha = math.atan2(-u_p, u_t)
    mach = speed / speed_of_sound
    if packed[3] == 0.0:
        cl, _, _, cd, _, _, cm, _, _ = _coefficients(packed, alpha, mach)
    else:
        cl, cd, cm = _coefficient_values(packed, alpha, mach)
    k = 0.5 * rho * chord
    ft = k * speed * (-cl * u_p - cd * u_t)
    fp = k * speed * (cl * u_t - cd * u_p)
    mx = k * chord * speed * speed * cm
    return ft, fp, mx
