"""Inertial force term f_I of the distributed blade mass (paper Eq. 6-10).

``f_I = integral rho a . dR/dq`` over the span, with the absolute acceleration of a section
point in the rotating hub frame (hinges, pitch, rotor speed; ``docs/solver-conventions.md``),
integrated with Gauss points over every element. The section kernels are generated
(`solver._inertia_generated`, by `solver._codegen_inertia`): the residual kernel uses the
force-only ones (the hinge-angle trigonometry once per evaluation), the tangent kernel the
ones with ``M = dr/dq_ddot`` (Eq. 8), ``C = dr/dq_dot`` (Eq. 9, Coriolis) and ``K = dr/dq``
(Eq. 10). With all three hinges locked (the hingeless rotor) both take the ``_hingeless``
kernels (the same f, M, C, K, half to a third of the operations). Units: N, N m.

Reads the step block: pitch and its rates, rotor speed (`solver.terms._packing`). The point
masses and the absorber's mass are terms of their own (`point_masses`, `absorber`). An element
term (`solver.terms._elements`): its residual kernel loops over the elements itself, its
tangent kernel adds into the element loop's local vectors of one element, the hinges
(entries 0-2) and the element's DOFs (3-17).
"""

from __future__ import annotations

import numba
import numpy as np

from solver._inertia_generated import (
    section_inertia_kernel,
    section_inertia_kernel_hingeless,
    section_inertia_residual_kernel,
    section_inertia_residual_kernel_hingeless,
)
from solver._jit import JIT, JIT_NO_REFCOUNT
from solver.structure.element import N_DOF, N_VAR, _shape_matrix
from solver.structure.quadrature import gauss_legendre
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
from solver.terms._section import (
    J_COL0,
    J_NCOL,
    accumulate,
    add_force,
    hinge_trig,
    scatter_force,
    z_from_local,
    z_jacobian,
)

# The packed data of this term (its slots): pack() fills them, the kernels read them.
GEOMETRY = 0  # (5,) element length, precone (rad), hinge offsets d_of, d_fl, d_lp (m)
GAUSS_W = 1  # (g,) Gauss weights (sum 1)
STATION = 2  # (n_el, g) span station x of each Gauss point (m)
JACOBIAN = 3  # (g, 9, 18) dz/d[hinges, q_e] at each Gauss point (the same for every element)
PROPS = 4  # (n_el, g, 6) m, S_eta, S_zeta, I_eta_eta, I_zeta_zeta, I_eta_zeta (kg/m, kg, kg m)
TWIST = 5  # (n_el, g) pretwist (rad)
HINGE_DOFS = 6  # int (3,): global index of beta, zeta, theta_h (-1: locked)
ELEMENT_DOFS = 7  # int (n_el, 15)
LOCAL = 8  # work (3, 19): the element's local values, rates and accelerations
Z = 9  # work (3, 10): z, z_dot, z_ddot of a section
F_Z = 10  # work (10,): the section force
X_Z = 11  # work (3, 10, 10): the section M, C, K
F_LOCAL = 12  # work (19,)
T = 13  # work (3, 10, 19): `accumulate`'s scratch
LOCAL_DOFS = 14  # int work (19,): the element's global indices

ELEMENT_TERM = True


def pack(setup: TermSetup) -> dict[int, np.ndarray]:
    """The Gauss points, section mass moments and hinge geometry of ``setup.model``."""
    model, length = setup.model, setup.element_length_m
    n_el, g = model.n_elements, setup.n_gauss_inertia
    xi, w = gauss_legendre(g)
    x = setup.x_start[:, None] + length * xi[None, :]
    _, props, twist = setup.section_rows(x.ravel())
    # dz/d[hinges, q_e] per Gauss point: the same for every element (equal lengths), so one
    # (g, 9, 18) array (5 kB for 4 points) that stays in the L1 cache
    jacobian = np.zeros((g, 9, 18))
    shape = np.zeros((N_VAR, N_DOF))
    for k in range(g):
        _shape_matrix(float(xi[k]), length, shape)
        z_jacobian(shape, jacobian[k])
    h = model.hinges
    return {
        GEOMETRY: np.array([length, h.precone_rad, h.d_of_m, h.d_fl_m, h.d_lp_m]),
        GAUSS_W: w,
        STATION: x,
        JACOBIAN: jacobian,
        PROPS: props.reshape(n_el, g, 6),
        TWIST: twist.reshape(n_el, g),
        HINGE_DOFS: np.asarray(setup.dofs.hinge_index, dtype=np.int64),
        ELEMENT_DOFS: np.asarray(setup.dofs.element_dofs, dtype=np.int64),
        LOCAL: np.zeros((3, 19)),
        Z: np.zeros((3, 10)),
        F_Z: np.zeros(10),
        X_Z: np.zeros((3, 10, 10)),
        F_LOCAL: np.zeros(19),
        T: np.zeros((3, 10, 19)),
        LOCAL_DOFS: np.zeros(19, dtype=np.int64),
    }


@numba.njit(**JIT_NO_REFCOUNT)
def residual(f, i, step, q, qd, qdd, r):  # pragma: no cover - numba
    """r += f_I of the blade mass (N, N m).

    One gather of q, q_dot, q_ddot per element, z, z_dot, z_ddot of a Gauss point in one pass
    over the nonzeros of its precomputed J, the hinge-angle trigonometry once per call.
    """
    geometry = floats_1d(f, i, GEOMETRY)
    length, precone, d_of, d_fl, d_lp = (
        geometry[0], geometry[1], geometry[2], geometry[3], geometry[4]
    )  # fmt: skip
    in_w, in_x = floats_1d(f, i, GAUSS_W), floats_2d(f, i, STATION)
    in_J, in_props = floats_3d(f, i, JACOBIAN), floats_3d(f, i, PROPS)
    in_twist = floats_2d(f, i, TWIST)
    hinge_idx, emap = ints_1d(i, HINGE_DOFS), ints_2d(i, ELEMENT_DOFS)
    local, zs = floats_2d(f, i, LOCAL), floats_2d(f, i, Z)
    loc, loc_d, loc_dd = local[0], local[1], local[2]
    z, zd, zdd = zs[0], zs[1], zs[2]
    fz, f_loc, loc_idx = floats_1d(f, i, F_Z), floats_1d(f, i, F_LOCAL), ints_1d(i, LOCAL_DOFS)
    th_p, th_p_d, th_p_dd = step[STEP_PITCH], step[STEP_PITCH_RATE], step[STEP_PITCH_ACCEL]
    Omega, Omega_dot = step[STEP_OMEGA], step[STEP_OMEGA_RATE]
    hingeless = hinge_idx[0] < 0 and hinge_idx[1] < 0 and hinge_idx[2] < 0
    for h in range(3):  # the hinge variables, the same at every section
        loc[h] = q[hinge_idx[h]] if hinge_idx[h] >= 0 else 0.0
    loc[0] += precone
    loc[2] += th_p
    ht = hinge_trig(loc)
    for e in range(emap.shape[0]):
        for a in range(18):
            ga = hinge_idx[a] if a < 3 else emap[e, a - 3]
            loc_idx[a] = ga
            if ga >= 0:
                loc[a] = q[ga]
                loc_d[a] = qd[ga]
                loc_dd[a] = qdd[ga]
            else:
                loc[a] = 0.0
                loc_d[a] = 0.0
                loc_dd[a] = 0.0
            f_loc[a] = 0.0
        loc[0] += precone
        loc[2] += th_p
        loc_d[2] += th_p_d
        loc_dd[2] += th_p_dd
        for g in range(in_w.shape[0]):
            Jg = in_J[g]
            for k in range(3):  # the unit hinge rows of J (z[0:3] enter only through ht)
                z[k] = loc[k]
                zd[k] = loc_d[k]
                zdd[k] = loc_dd[k]
            for k in range(3, 9):
                s0 = 0.0
                s1 = 0.0
                s2 = 0.0
                for a in range(J_COL0[k], J_COL0[k] + J_NCOL[k]):
                    jka = Jg[k, a]
                    s0 += jka * loc[a]
                    s1 += jka * loc_d[a]
                    s2 += jka * loc_dd[a]
                z[k] = s0
                zd[k] = s1
                zdd[k] = s2
            p = in_props[e, g]
            if hingeless:
                section_inertia_residual_kernel_hingeless(
                    z[:9], zd[:9], zdd[:9], ht, in_x[e, g], d_of, d_fl, d_lp, in_twist[e, g],
                    p[0], p[1], p[2], p[3], p[4], p[5], Omega, Omega_dot, fz[:9],
                )  # fmt: skip
            else:
                section_inertia_residual_kernel(
                    z[:9], zd[:9], zdd[:9], ht, in_x[e, g], d_of, d_fl, d_lp, in_twist[e, g],
                    p[0], p[1], p[2], p[3], p[4], p[5], Omega, Omega_dot, fz[:9],
                )  # fmt: skip
            add_force(Jg, 9, in_w[g] * length, fz, f_loc)  # rows 0-2: the unit hinge rows
        scatter_force(loc_idx, 18, f_loc, r)


@numba.njit(**JIT)
def element_residual_tangent(
    f, i, step, e, q, qd, qdd, local, local_dofs, f_loc, X_loc
):  # pragma: no cover - numba
    """f_loc += f_I and X_loc += its tangents (Eq. 8-10) of element e's blade mass.

    With all three hinges locked the sections take `section_inertia_kernel_hingeless` (the
    same f, M, C, K on the beam variables, a third of the operations; the hinge rows are
    skipped in `accumulate`).
    """
    geometry = floats_1d(f, i, GEOMETRY)
    length, d_of, d_fl, d_lp = geometry[0], geometry[2], geometry[3], geometry[4]
    in_w, in_x = floats_1d(f, i, GAUSS_W), floats_2d(f, i, STATION)
    in_J, in_props = floats_3d(f, i, JACOBIAN), floats_3d(f, i, PROPS)
    in_twist, zs, X_z = floats_2d(f, i, TWIST), floats_2d(f, i, Z), floats_3d(f, i, X_Z)
    fz, Tw = floats_1d(f, i, F_Z), floats_3d(f, i, T)
    loc, loc_d, loc_dd = local[0], local[1], local[2]
    z, zd, zdd = zs[0], zs[1], zs[2]
    Mz, Cz, Kz = X_z[0], X_z[1], X_z[2]
    M_loc, C_loc, K_loc = X_loc[0], X_loc[1], X_loc[2]
    Omega, Omega_dot = step[STEP_OMEGA], step[STEP_OMEGA_RATE]
    hinge_idx = ints_1d(i, HINGE_DOFS)
    hingeless = hinge_idx[0] < 0 and hinge_idx[1] < 0 and hinge_idx[2] < 0
    i0 = 3 if hingeless else 0
    for g in range(in_w.shape[0]):
        Jg = in_J[g]  # z_jacobian of the Gauss point, precomputed
        z_from_local(Jg, loc, 9, z)
        z_from_local(Jg, loc_d, 9, zd)
        z_from_local(Jg, loc_dd, 9, zdd)
        p = in_props[e, g]
        if hingeless:
            section_inertia_kernel_hingeless(
                z[:9], zd[:9], zdd[:9], hinge_trig(loc), in_x[e, g], d_of, d_fl, d_lp,
                in_twist[e, g], p[0], p[1], p[2], p[3], p[4], p[5], Omega, Omega_dot,
                fz[:9], Mz[:9, :9], Cz[:9, :9], Kz[:9, :9],
            )  # fmt: skip
        else:
            section_inertia_kernel(
                z[:9], zd[:9], zdd[:9], in_x[e, g], d_of, d_fl, d_lp, in_twist[e, g],
                p[0], p[1], p[2], p[3], p[4], p[5], Omega, Omega_dot,
                fz[:9], Mz[:9, :9], Cz[:9, :9], Kz[:9, :9],
            )  # fmt: skip
        accumulate(
            Jg, 9, in_w[g] * length, fz, Mz, Cz, Kz, True, f_loc, M_loc, C_loc, K_loc, Tw, i0
        )
