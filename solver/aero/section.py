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
from solver.aero.airfoil import Airfoil, _bilinear, _bracket, _interpolate
from solver.aero.c81 import COEFFICIENTS

FloatArray = NDArray[np.float64]

SPEED_OF_SOUND_M_S = 340.3
"""Speed of sound (m/s) of the Mach numbers of the loads: sea level, standard atmosphere (the
one value the solver uses; the table generator keeps its own)."""

MIN_SPEED_M_S = 1e-9
"""Section speed (m/s) below which the loads are zero."""


def pack_airfoil(airfoil: Airfoil) -> FloatArray:
    """The three tables of ``airfoil`` in one float array for the kernels: a header of 4
    entries (the offsets of the three tables, then 1 if they share their angle and Mach
    grids, 0 if not), then per table ``n_alpha, n_mach``, the angles (deg), the Mach numbers
    and the values (row-major)."""
    parts: list[FloatArray] = []
    grids = []
    offsets, o = [], 4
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
    return np.concatenate([np.array([*offsets, float(shared)]), *parts])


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


@numba.njit(**JIT)
def _coefficients(packed, alpha, mach):  # pragma: no cover - numba
    """cl, cd, cm and their derivatives in alpha (1/rad) and Mach: `_interpolate` of each
    table, or one bracket search for the three when they share their grids."""
    a0, m0, v0 = _table(packed, 0)
    a1, m1, v1 = _table(packed, 1)
    a2, m2, v2 = _table(packed, 2)
    if packed[3] == 0.0:
        cl, cl_a, cl_m = _interpolate(a0, m0, v0, alpha, mach)
        cd, cd_a, cd_m = _interpolate(a1, m1, v1, alpha, mach)
        cm, cm_a, cm_m = _interpolate(a2, m2, v2, alpha, mach)
        return cl, cl_a, cl_m, cd, cd_a, cd_m, cm, cm_a, cm_m
    i, ta, j, j1, tm, inside = _bracket(a0, m0, alpha, mach)
    cl, cl_a, cl_m = _bilinear(a0, m0, v0, i, ta, j, j1, tm, inside)
    cd, cd_a, cd_m = _bilinear(a0, m0, v1, i, ta, j, j1, tm, inside)
    cm, cm_a, cm_m = _bilinear(a0, m0, v2, i, ta, j, j1, tm, inside)
    return cl, cl_a, cl_m, cd, cd_a, cd_m, cm, cm_a, cm_m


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
