"""Inertial force term of point masses fixed to blade sections (``model.point_masses``).

A mass ``m`` (kg) at section coordinates ``(eta, 0)`` of station x moves with its section:
its inertial force is the section kernel's with the moments of a point mass
(`solver.inertia.point_mass_inertia_kernel`, Eq. 7-10), on its element's DOFs and the hinges.
Both kernels evaluate the full section kernel (point masses are few); units N, N m. Reads
the step block: pitch and its rates, rotor speed. Inactive without point masses.
"""

from __future__ import annotations

import numba
import numpy as np

from solver._jit import JIT, JIT_NO_REFCOUNT
from solver.inertia import point_mass_inertia_kernel
from solver.structure.element import N_DOF, N_VAR, _shape_matrix
from solver.terms._packing import (
    STEP_OMEGA,
    STEP_OMEGA_RATE,
    STEP_PITCH,
    STEP_PITCH_ACCEL,
    STEP_PITCH_RATE,
    TermSetup,
    floats_1d,
    floats_2d,
    floats_3d,
    ints_1d,
    ints_2d,
)
from solver.terms._section import accumulate, gather_element, scatter, z_from_local, z_jacobian

# The packed data of this term (its slots): pack() fills them, the kernels read them.
GEOMETRY = 0  # (4,) precone (rad), hinge offsets d_of, d_fl, d_lp (m)
SHAPE = 1  # (n_pm, 10, 15) shape matrix at each mass's station
STATION = 2  # (n_pm,) span station x (m)
ETA = 3  # (n_pm,) chordwise offset eta (m)
MASS = 4  # (n_pm,) mass (kg)
TWIST = 5  # (n_pm,) pretwist at the station (rad)
ELEMENT = 6  # int (n_pm,): the element each mass sits on
HINGE_DOFS = 7  # int (3,)
ELEMENT_DOFS = 8  # int (n_el, 15)
LOCAL = 9  # work (3, 19)
Z = 10  # work (3, 10)
F_Z = 11  # work (10,)
X_Z = 12  # work (3, 10, 10)
J = 13  # work (9, 18)
F_LOCAL = 14  # work (19,)
X_LOCAL = 15  # work (3, 19, 19)
T = 16  # work (3, 10, 19)
LOCAL_DOFS = 17  # int work (19,)


def pack(setup: TermSetup) -> dict[int, np.ndarray] | None:
    """The point masses of ``setup.model`` (None: there are none)."""
    model, length = setup.model, setup.element_length_m
    points = model.point_masses
    if not points:
        return None
    n_p = len(points)
    element = np.zeros(n_p, dtype=np.int64)
    shape = np.zeros((n_p, N_VAR, N_DOF))
    for k, p in enumerate(points):
        element[k], xi = setup.element_at(p.station_m)
        _shape_matrix(xi, length, shape[k])
    h = model.hinges
    return {
        GEOMETRY: np.array([h.precone_rad, h.d_of_m, h.d_fl_m, h.d_lp_m]),
        SHAPE: shape,
        STATION: np.array([p.station_m for p in points], dtype=np.float64),
        ETA: np.array([p.eta_m for p in points], dtype=np.float64),
        MASS: np.array([p.mass_kg for p in points], dtype=np.float64),
        TWIST: np.array([model.segment_at(p.station_m).pretwist_rad for p in points]),
        ELEMENT: element,
        HINGE_DOFS: np.asarray(setup.dofs.hinge_index, dtype=np.int64),
        ELEMENT_DOFS: np.asarray(setup.dofs.element_dofs, dtype=np.int64),
        LOCAL: np.zeros((3, 19)),
        Z: np.zeros((3, 10)),
        F_Z: np.zeros(10),
        X_Z: np.zeros((3, 10, 10)),
        J: np.zeros((9, 18)),
        F_LOCAL: np.zeros(19),
        X_LOCAL: np.zeros((3, 19, 19)),
        T: np.zeros((3, 10, 19)),
        LOCAL_DOFS: np.zeros(19, dtype=np.int64),
    }


@numba.njit(**JIT)
def _point_masses(f, i, step, q, qd, qdd, tangents, r, M, C, K):  # pragma: no cover - numba
    geometry = floats_1d(f, i, GEOMETRY)
    precone, d_of, d_fl, d_lp = geometry[0], geometry[1], geometry[2], geometry[3]
    pm_S, pm_x, pm_eta = floats_3d(f, i, SHAPE), floats_1d(f, i, STATION), floats_1d(f, i, ETA)
    pm_m, pm_twist, pm_elem = floats_1d(f, i, MASS), floats_1d(f, i, TWIST), ints_1d(i, ELEMENT)
    hinge_idx, emap = ints_1d(i, HINGE_DOFS), ints_2d(i, ELEMENT_DOFS)
    local, zs, X_z = floats_2d(f, i, LOCAL), floats_2d(f, i, Z), floats_3d(f, i, X_Z)
    loc, loc_d, loc_dd = local[0], local[1], local[2]
    z, zd, zdd = zs[0], zs[1], zs[2]
    Mz, Cz, Kz = X_z[0], X_z[1], X_z[2]
    fz, Jp, f_loc = floats_1d(f, i, F_Z), floats_2d(f, i, J), floats_1d(f, i, F_LOCAL)
    X_loc, Tw, loc_idx = floats_3d(f, i, X_LOCAL), floats_3d(f, i, T), ints_1d(i, LOCAL_DOFS)
    M_loc, C_loc, K_loc = X_loc[0], X_loc[1], X_loc[2]
    th_p, th_p_d, th_p_dd = step[STEP_PITCH], step[STEP_PITCH_RATE], step[STEP_PITCH_ACCEL]
    Omega, Omega_dot = step[STEP_OMEGA], step[STEP_OMEGA_RATE]
    for h in range(3):
        loc_idx[h] = hinge_idx[h]
    for p in range(pm_elem.shape[0]):
        gather_element(
            pm_elem[p], q, qd, qdd, emap, precone, th_p, th_p_d, th_p_dd, tangents,
            loc, loc_d, loc_dd, loc_idx, f_loc, M_loc, C_loc, K_loc,
        )  # fmt: skip
        z_jacobian(pm_S[p], Jp)
        z_from_local(Jp, loc, 9, z)
        z_from_local(Jp, loc_d, 9, zd)
        z_from_local(Jp, loc_dd, 9, zdd)
        point_mass_inertia_kernel(
            z[:9], zd[:9], zdd[:9], pm_x[p], d_of, d_fl, d_lp, pm_twist[p], pm_eta[p], 0.0,
            pm_m[p], Omega, Omega_dot, fz[:9], Mz[:9, :9], Cz[:9, :9], Kz[:9, :9],
        )  # fmt: skip
        accumulate(Jp, 9, 1.0, fz, Mz, Cz, Kz, tangents, f_loc, M_loc, C_loc, K_loc, Tw)
        scatter(loc_idx[:18], f_loc[:18], M_loc, C_loc, K_loc, tangents, r, M, C, K)


@numba.njit(**JIT_NO_REFCOUNT)
def residual(f, i, step, q, qd, qdd, r):  # pragma: no cover - numba
    """r += the inertial forces of the point masses (N, N m)."""
    X_loc = floats_3d(f, i, X_LOCAL)  # not written without tangents
    _point_masses(f, i, step, q, qd, qdd, False, r, X_loc[0], X_loc[1], X_loc[2])


@numba.njit(**JIT)
def residual_tangent(f, i, step, q, qd, qdd, r, M, C, K):  # pragma: no cover - numba
    """r += the inertial forces of the point masses; M, C, K += their tangents."""
    _point_masses(f, i, step, q, qd, qdd, True, r, M, C, K)
