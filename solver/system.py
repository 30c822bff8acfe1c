"""Assembly of the blade-absorber equations of motion (paper Eq. 15).

The residual of ``docs/solver-conventions.md``,

    r(q, q_dot, q_ddot, t) = f_I + f_E + f_a + f_h + C_s q_dot - Q_applied = 0,

is summed here from

- ``f_E``: the elastic beam elements (Eq. 1-4, `solver.structure.element`);
- ``f_I``: the inertial forces of the distributed blade mass and of the absorber mass
  (Eq. 6-10, 14, `solver.inertia`), integrated with Gauss points over every element, and of
  the point (tip) masses fixed to sections (``model.point_masses``);
- ``f_a``: the absorber spring and damper ``k_a y_a + c_a y_a_dot`` (Sec. II-D);
- ``f_h``: hinge springs and dampers of sprung or free hinges;
- ``C_s q_dot``: structural damping, modal on chosen modes of the nonrotating blade;
- ``Q_applied``: applied generalized forces (a tip shaker, for Sec. III), from a callback.

Aerodynamic forces (Eq. 11-13) are not part of this module yet.

The pitch angle of the pitch frame is ``theta_p(t) + theta_h`` with the swashplate input
``theta_p = theta_0 + theta_1c cos(psi) + theta_1s sin(psi)`` and ``psi = psi_0 + Omega t``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np

from solver._inertia_generated import (
    absorber_inertia_kernel,
    absorber_inertia_residual_kernel,
    section_inertia_kernel,
    section_inertia_kernel_hingeless,
    section_inertia_residual_kernel,
    section_inertia_residual_kernel_hingeless,
)
from solver._jit import JIT
from solver._loads_kernel import _packed_loads
from solver.damping import structural_damping_matrix
from solver.dofs import DofMap, build_dof_map
from solver.inertia import point_mass_inertia_kernel
from solver.newmark import _neg_matvec, compiled_newton
from solver.params import BladeModel
from solver.structure.element import (
    N_DOF,
    N_VAR,
    _element_elastic,
    _element_elastic_force,
    _element_elastic_force_trig,
    _shape_matrix,
    element_work,
)
from solver.structure.quadrature import gauss_legendre

# Rows of the element shape matrix that give the beam part of the inertial variables
# z[3:9] = [u, v, w, v', w', phi], and the element-DOF block each of those rows uses.
_Z_ROWS = np.array([0, 2, 5, 3, 6, 8], dtype=np.int64)
_Z_COL0 = np.array([0, 4, 8, 4, 8, 12], dtype=np.int64)
_Z_NCOL = np.array([4, 4, 4, 4, 4, 3], dtype=np.int64)
# The nonzero columns of each row of J = dz/d[hinges(3), q_e(15), y_a]: rows 0-2 (hinges) and
# row 9 (y_a) are unit rows, rows 3-8 the blocks above shifted by the 3 hinge columns.
_J_COL0 = np.array([0, 1, 2, 3, 7, 11, 7, 11, 15, 18], dtype=np.int64)
_J_NCOL = np.array([1, 1, 1, 4, 4, 4, 4, 4, 3, 1], dtype=np.int64)

AppliedForce = Callable[[float, np.ndarray], None]
"""``force(t, out)``: add the applied generalized forces at time ``t`` (s) into ``out`` (n,)."""


@dataclass
class Controls:
    """Inputs that may change between steps (SI units, angles in rad).

    Attributes
    ----------
    collective_rad, lateral_cyclic_rad, longitudinal_cyclic_rad : float
        theta_0, theta_1c, theta_1s of the swashplate.
    """

    collective_rad: float = 0.0
    lateral_cyclic_rad: float = 0.0
    longitudinal_cyclic_rad: float = 0.0


# ------------------------------------------------------------------------------------ kernels
@numba.njit(**JIT)
def _gather(q, idx, out):  # pragma: no cover - numba
    for a in range(idx.shape[0]):
        out[a] = q[idx[a]] if idx[a] >= 0 else 0.0


@numba.njit(**JIT)
def _hinge_trig(loc):  # pragma: no cover - numba
    """(cos, sin) of the hinge angles loc[0], loc[1], loc[2] (rad): the ``hinge_trig`` tuple
    of `section_inertia_residual_kernel`."""
    return (
        math.cos(loc[0]), math.sin(loc[0]), math.cos(loc[1]), math.sin(loc[1]),
        math.cos(loc[2]), math.sin(loc[2]),
    )  # fmt: skip


@numba.njit(**JIT)
def _absorber_local(q, qd, qdd, ab_idx, ab_S, J, loc, loc_d, loc_dd, loc_idx, z, zd, zdd):
    """Extend the local vectors of the absorber's element by y_a (entry 18) and fill the
    absorber variables z_a = [hinges, beam at x_a, y_a] (10,) and their rates (Eq. 14)."""
    loc_idx[18] = ab_idx
    loc[18] = q[ab_idx]
    loc_d[18] = qd[ab_idx]
    loc_dd[18] = qdd[ab_idx]
    _z_jacobian(ab_S, J[:9, :18])
    J[:, 18] = 0.0
    J[9, :] = 0.0
    J[9, 18] = 1.0
    _z_from_local(J[:10, :19], loc, 10, z)
    _z_from_local(J[:10, :19], loc_d, 10, zd)
    _z_from_local(J[:10, :19], loc_dd, 10, zdd)


@numba.njit(**JIT)
def _gather_element(
    e, q, qd, qdd, emap, precone, th_p, th_p_d, th_p_dd, tangents,
    loc, loc_d, loc_dd, loc_idx, f_loc, M_loc, C_loc, K_loc,
):  # fmt: skip  # pragma: no cover - numba
    """Local [hinges(3), q_e(15)] values, rates and accelerations of element ``e``.

    ``loc_idx[:3]`` must hold the hinge indices. The hinge variables of a section get the
    precone and the swashplate pitch added; the local force and tangents are zeroed.
    """
    for a in range(N_DOF):
        loc_idx[3 + a] = emap[e, a]
    _gather(q, loc_idx[:18], loc)
    _gather(qd, loc_idx[:18], loc_d)
    _gather(qdd, loc_idx[:18], loc_dd)
    loc[0] += precone
    loc[2] += th_p
    loc_d[2] += th_p_d
    loc_dd[2] += th_p_dd
    f_loc[:18] = 0.0
    if tangents:
        M_loc[:18, :18] = 0.0
        C_loc[:18, :18] = 0.0
        K_loc[:18, :18] = 0.0


@numba.njit(**JIT)
def _z_jacobian(S, J):  # pragma: no cover - numba
    """J (9, 18): dz/d[hinges(3), q_e(15)] at a section with shape matrix S (10, 15)."""
    J[:, :] = 0.0
    for h in range(3):
        J[h, h] = 1.0
    for k in range(6):
        row = _Z_ROWS[k]
        for c in range(_Z_COL0[k], _Z_COL0[k] + _Z_NCOL[k]):
            J[3 + k, 3 + c] = S[row, c]


@numba.njit(**JIT)
def _z_from_local(J, loc, n_z, out):  # pragma: no cover - numba
    """out[:n_z] = J[:n_z] loc over the nonzero columns of each row of J (_J_COL0, _J_NCOL)."""
    for i in range(n_z):
        acc = 0.0
        for a in range(_J_COL0[i], _J_COL0[i] + _J_NCOL[i]):
            acc += J[i, a] * loc[a]
        out[i] = acc


@numba.njit(**JIT)
def _accumulate(J, n_z, wl, fz, Mz, Cz, Kz, tangents, f_loc, M_loc, C_loc, K_loc, T, i0=0):
    """f_loc += wl J^T fz; X_loc += J^T (wl Xz J) over the nonzero blocks of J only.

    Row i of J (n_z, n_loc) is nonzero in columns _J_COL0[i] .. _J_COL0[i] + _J_NCOL[i] - 1.
    The tangents go in two stages through the scratch T (3, >= n_z, >= n_loc): T_x = wl Xz J,
    then X_loc += J^T T_x (about 3 n_z n_loc flops per matrix instead of (nnz J)^2). Rows and
    columns below ``i0`` of fz and Xz are zero and skipped (``i0 = 3``: the hingeless kernels).
    """
    for i in range(i0, n_z):
        fi = wl * fz[i]
        if fi != 0.0:
            for a in range(_J_COL0[i], _J_COL0[i] + _J_NCOL[i]):
                f_loc[a] += fi * J[i, a]
    if not tangents:
        return
    n_loc = J.shape[1]
    for i in range(i0, n_z):
        for b in range(n_loc):
            T[0, i, b] = 0.0
            T[1, i, b] = 0.0
            T[2, i, b] = 0.0
        for j in range(i0, n_z):
            m = wl * Mz[i, j]
            c = wl * Cz[i, j]
            k = wl * Kz[i, j]
            for b in range(_J_COL0[j], _J_COL0[j] + _J_NCOL[j]):
                jb = J[j, b]
                T[0, i, b] += m * jb
                T[1, i, b] += c * jb
                T[2, i, b] += k * jb
    for i in range(i0, n_z):
        for a in range(_J_COL0[i], _J_COL0[i] + _J_NCOL[i]):
            ja = J[i, a]
            for b in range(n_loc):
                M_loc[a, b] += ja * T[0, i, b]
                C_loc[a, b] += ja * T[1, i, b]
                K_loc[a, b] += ja * T[2, i, b]


@numba.njit(**JIT)
def _scatter(idx, f_loc, M_loc, C_loc, K_loc, tangents, r, M, C, K):  # pragma: no cover
    n = idx.shape[0]
    for a in range(n):
        ga = idx[a]
        if ga < 0:
            continue
        r[ga] += f_loc[a]
        if tangents:
            for b in range(n):
                gb = idx[b]
                if gb < 0:
                    continue
                M[ga, gb] += M_loc[a, b]
                C[ga, gb] += C_loc[a, b]
                K[ga, gb] += K_loc[a, b]


@numba.njit(**JIT)
def _assemble(
    q, qd, qdd, hinge_idx, precone, th_p, th_p_d, th_p_dd,
    emap, length, x_start,
    el_xi, el_w, el_S, el_wl, el_props, el_twist,
    in_w, in_x, in_J, in_props, in_twist,
    d_of, d_fl, d_lp, Omega, Omega_dot,
    ab_elem, ab_S, ab_x, ab_idx, ab_y0, ab_m, ab_twist,
    tangents, r, M, C, K,
    work, loc, loc_d, loc_dd, z, zd, zdd, fz, Mz, Cz, Kz, J,
    f_loc, M_loc, C_loc, K_loc, fe, Ke, loc_idx, T,
):  # fmt: skip  # pragma: no cover - numba
    """Add elastic and inertial contributions of all elements (and the absorber mass).

    With all three hinges locked the tangents of the sections come from
    `section_inertia_kernel_hingeless` (the same f, M, C, K on the beam variables, a third of
    the operations; the hinge rows are skipped in `_accumulate`).
    """
    n_el = emap.shape[0]
    hingeless = hinge_idx[0] < 0 and hinge_idx[1] < 0 and hinge_idx[2] < 0
    for h in range(3):
        loc_idx[h] = hinge_idx[h]
    for e in range(n_el):
        _gather_element(
            e, q, qd, qdd, emap, precone, th_p, th_p_d, th_p_dd, tangents,
            loc, loc_d, loc_dd, loc_idx, f_loc, M_loc, C_loc, K_loc,
        )  # fmt: skip
        # elastic, Eq. 4
        if tangents:
            _element_elastic(loc[3:18], length, el_xi, el_w, el_props[e], el_twist[e], fe, Ke, work)
            for a in range(N_DOF):
                f_loc[3 + a] += fe[a]
                for b in range(N_DOF):
                    K_loc[3 + a, 3 + b] += Ke[a, b]
        else:
            _element_elastic_force(loc[3:18], el_S, el_wl, el_props[e], el_twist[e], fe, z, fz)
            for a in range(N_DOF):
                f_loc[3 + a] += fe[a]
        # inertial, Eq. 7-10
        for g in range(in_w.shape[0]):
            Jg = in_J[g]  # _z_jacobian of the Gauss point, precomputed
            _z_from_local(Jg, loc, 9, z)
            _z_from_local(Jg, loc_d, 9, zd)
            _z_from_local(Jg, loc_dd, 9, zdd)
            p = in_props[e, g]
            if tangents and hingeless:
                section_inertia_kernel_hingeless(
                    z[:9], zd[:9], zdd[:9], _hinge_trig(loc), in_x[e, g], d_of, d_fl, d_lp,
                    in_twist[e, g], p[0], p[1], p[2], p[3], p[4], p[5], Omega, Omega_dot,
                    fz[:9], Mz[:9, :9], Cz[:9, :9], Kz[:9, :9],
                )  # fmt: skip
            elif tangents:
                section_inertia_kernel(
                    z[:9], zd[:9], zdd[:9], in_x[e, g], d_of, d_fl, d_lp, in_twist[e, g],
                    p[0], p[1], p[2], p[3], p[4], p[5], Omega, Omega_dot,
                    fz[:9], Mz[:9, :9], Cz[:9, :9], Kz[:9, :9],
                )  # fmt: skip
            else:
                section_inertia_residual_kernel(
                    z[:9], zd[:9], zdd[:9], _hinge_trig(loc), in_x[e, g], d_of, d_fl, d_lp,
                    in_twist[e, g], p[0], p[1], p[2], p[3], p[4], p[5], Omega, Omega_dot,
                    fz[:9],
                )  # fmt: skip
            _accumulate(
                Jg, 9, in_w[g] * length, fz, Mz, Cz, Kz, tangents,
                f_loc, M_loc, C_loc, K_loc, T, 3 if tangents and hingeless else 0,
            )  # fmt: skip
        # the absorber mass, Eq. 14 (its element's DOFs plus y_a)
        if e == ab_elem:
            _absorber_local(q, qd, qdd, ab_idx, ab_S, J, loc, loc_d, loc_dd, loc_idx, z, zd, zdd)
            f_loc[18] = 0.0
            if tangents:
                M_loc[18, :] = 0.0
                M_loc[:, 18] = 0.0
                C_loc[18, :] = 0.0
                C_loc[:, 18] = 0.0
                K_loc[18, :] = 0.0
                K_loc[:, 18] = 0.0
            if tangents:
                absorber_inertia_kernel(
                    z, zd, zdd, ab_x, d_of, d_fl, d_lp, ab_twist, ab_y0, ab_m, Omega, Omega_dot,
                    fz, Mz, Cz, Kz,
                )  # fmt: skip
            else:
                absorber_inertia_residual_kernel(
                    z, zd, zdd, ab_x, d_of, d_fl, d_lp, ab_twist, ab_y0, ab_m, Omega, Omega_dot,
                    fz,
                )  # fmt: skip
            _accumulate(
                J[:10, :19], 10, 1.0, fz, Mz, Cz, Kz, tangents, f_loc, M_loc, C_loc, K_loc, T
            )
            _scatter(loc_idx[:19], f_loc[:19], M_loc, C_loc, K_loc, tangents, r, M, C, K)
        else:
            _scatter(loc_idx[:18], f_loc[:18], M_loc, C_loc, K_loc, tangents, r, M, C, K)


@numba.njit(**JIT)
def _assemble_residual(
    q, qd, qdd, hinge_idx, precone, th_p, th_p_d, th_p_dd, emap, length,
    el_S, el_wl, el_props, el_trig, in_w, in_x, in_J, in_props, in_twist,
    d_of, d_fl, d_lp, Omega,
    ab_elem, ab_S, ab_x, ab_idx, ab_y0, ab_m, ab_twist,
    r, loc, loc_d, loc_dd, z, zd, zdd, fz, J, f_loc, fe, loc_idx,
):  # fmt: skip  # pragma: no cover - numba
    """r += f_E + f_I of all elements and the absorber mass: `_assemble` without tangents.

    The same floating-point operations for r as ``_assemble(..., tangents=False, ...)``, in
    fewer passes: one gather of q, q_dot, q_ddot per element, and z, z_dot, z_ddot of a Gauss
    point in one pass over the nonzeros of its precomputed J, the hinge-angle trigonometry
    once (the time step evaluates this residual two to three times). With all three hinges
    locked (the hingeless rotor) the sections use `section_inertia_residual_kernel_hingeless`
    (the same f, half the operations).
    """
    n_el = emap.shape[0]
    hingeless = hinge_idx[0] < 0 and hinge_idx[1] < 0 and hinge_idx[2] < 0
    for h in range(3):  # the hinge variables, the same at every section
        loc[h] = q[hinge_idx[h]] if hinge_idx[h] >= 0 else 0.0
    loc[0] += precone
    loc[2] += th_p
    ht = _hinge_trig(loc)
    for e in range(n_el):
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
        _element_elastic_force_trig(loc[3:18], el_S, el_wl, el_props[e], el_trig[e], fe, z, fz)
        for a in range(N_DOF):
            f_loc[3 + a] += fe[a]
        for g in range(in_w.shape[0]):
            Jg = in_J[g]
            for i in range(3):  # the unit hinge rows of J (z[0:3] enter only through ht)
                z[i] = loc[i]
                zd[i] = loc_d[i]
                zdd[i] = loc_dd[i]
            for i in range(3, 9):
                s0 = 0.0
                s1 = 0.0
                s2 = 0.0
                for a in range(_J_COL0[i], _J_COL0[i] + _J_NCOL[i]):
                    jia = Jg[i, a]
                    s0 += jia * loc[a]
                    s1 += jia * loc_d[a]
                    s2 += jia * loc_dd[a]
                z[i] = s0
                zd[i] = s1
                zdd[i] = s2
            p = in_props[e, g]
            if hingeless:
                section_inertia_residual_kernel_hingeless(
                    z[:9], zd[:9], zdd[:9], ht, in_x[e, g], d_of, d_fl, d_lp, in_twist[e, g],
                    p[0], p[1], p[2], p[3], p[4], p[5], Omega, 0.0, fz[:9],
                )  # fmt: skip
            else:
                section_inertia_residual_kernel(
                    z[:9], zd[:9], zdd[:9], ht, in_x[e, g], d_of, d_fl, d_lp, in_twist[e, g],
                    p[0], p[1], p[2], p[3], p[4], p[5], Omega, 0.0, fz[:9],
                )  # fmt: skip
            wl = in_w[g] * length
            for i in range(3):
                f_loc[i] += wl * fz[i]
            for i in range(3, 9):
                fi = wl * fz[i]
                if fi != 0.0:
                    for a in range(_J_COL0[i], _J_COL0[i] + _J_NCOL[i]):
                        f_loc[a] += fi * Jg[i, a]
        n_loc = 18
        if e == ab_elem:  # the absorber mass, Eq. 14 (its element's DOFs plus y_a)
            n_loc = 19
            _absorber_local(q, qd, qdd, ab_idx, ab_S, J, loc, loc_d, loc_dd, loc_idx, z, zd, zdd)
            f_loc[18] = 0.0
            absorber_inertia_residual_kernel(
                z, zd, zdd, ab_x, d_of, d_fl, d_lp, ab_twist, ab_y0, ab_m, Omega, 0.0, fz
            )
            for i in range(10):
                fi = fz[i]
                if fi != 0.0:
                    for a in range(_J_COL0[i], _J_COL0[i] + _J_NCOL[i]):
                        f_loc[a] += fi * J[i, a]
        for a in range(n_loc):
            ga = loc_idx[a]
            if ga >= 0:
                r[ga] += f_loc[a]


@numba.njit(**JIT)
def _add_point_masses(
    q, qd, qdd, hinge_idx, precone, th_p, th_p_d, th_p_dd, emap,
    pm_elem, pm_S, pm_x, pm_eta, pm_m, pm_twist,
    d_of, d_fl, d_lp, Omega, Omega_dot,
    tangents, r, M, C, K,
    loc, loc_d, loc_dd, z, zd, zdd, fz, Mz, Cz, Kz, J, f_loc, M_loc, C_loc, K_loc, loc_idx, T,
):  # fmt: skip  # pragma: no cover - numba
    """Add the inertial forces of point masses fixed to sections (on their element's DOFs)."""
    for h in range(3):
        loc_idx[h] = hinge_idx[h]
    for p in range(pm_elem.shape[0]):
        _gather_element(
            pm_elem[p], q, qd, qdd, emap, precone, th_p, th_p_d, th_p_dd, tangents,
            loc, loc_d, loc_dd, loc_idx, f_loc, M_loc, C_loc, K_loc,
        )  # fmt: skip
        _z_jacobian(pm_S[p], J[:9, :18])
        _z_from_local(J[:9, :18], loc, 9, z)
        _z_from_local(J[:9, :18], loc_d, 9, zd)
        _z_from_local(J[:9, :18], loc_dd, 9, zdd)
        point_mass_inertia_kernel(
            z[:9], zd[:9], zdd[:9], pm_x[p], d_of, d_fl, d_lp, pm_twist[p], pm_eta[p], 0.0,
            pm_m[p], Omega, Omega_dot, fz[:9], Mz[:9, :9], Cz[:9, :9], Kz[:9, :9],
        )  # fmt: skip
        _accumulate(J[:9, :18], 9, 1.0, fz, Mz, Cz, Kz, tangents, f_loc, M_loc, C_loc, K_loc, T)
        _scatter(loc_idx[:18], f_loc[:18], M_loc, C_loc, K_loc, tangents, r, M, C, K)


# ------------------------------------------------------------------ packed residual and step
# The compiled residual takes the model as one float and one int
# array (numba dispatch costs ~0.15 us per argument; ~50 separate arrays would cost ~8 us per
# call). Layout, written by `BladeSystem._pack` and read by `_unpack_model`:
#   packed_ints[0:10]: n_el, n_gauss_elastic, n_gauss_inertia, n_point_masses, n_dof,
#     absorber element, absorber DOF (or 0), absorber DOF (or -1: no absorber), has C_s,
#     rank m of the factored C_s (0: packed dense);
#   then the offsets in packed_floats of the _N_FLOAT_ARRAYS arrays (order of
#   `_unpack_model`), hinge_index (3), element_dofs (n_el * 15), point-mass elements (n_pm);
#   packed_floats[0:9]: length, precone, d_of, d_fl, d_lp, and the absorber's x, y0, m and
#     twist (SI); then the arrays; the packed C_s (last) is either its factors C_s = A^T B as
#     A (m, n) then B (m, n) (`_low_rank_factors`: the modal C_s has rank = number of damped
#     modes, so C_s q_dot costs 2 m n instead of n^2 flops), or, for m = 0, the dense
#     transpose C_s^T (unit-stride columns in `_blade_residual`).
# The inputs at t_{n+1} travel in a step block (indices _STEP_*): swashplate pitch and its
# rates, Omega, k_a, c_a, whether ``applied`` is subtracted. The compiled residual of the
# Newton iterations (`_blade_compiled_residual`) takes one float and one int array: the step
# block, the applied force (n), the work buffer (_WORK_SIZE + n) and packed_floats; the index
# buffer (19) and packed_ints.
_N_FLOAT_ARRAYS = 21
_INT_HEADER = 10
_STEP_PITCH, _STEP_PITCH_RATE, _STEP_PITCH_ACCEL, _STEP_OMEGA = 0, 1, 2, 3
_STEP_ABSORBER_K, _STEP_ABSORBER_C, _STEP_HAS_APPLIED = 4, 5, 6
_N_STEP = 7
_N_INDEX = 19
# Work buffer (float): element_work (10 x 27), loc, loc_d, loc_dd (19), z, zd, zdd, fz (10),
# Mz, Cz, Kz (10 x 10), J (10 x 19), f_loc (19), M_loc, C_loc, K_loc (19 x 19), fe (15),
# Ke (15 x 15), T (3 x 10 x 19); then n_dof for the C_s q_dot accumulator.
_WORK_SIZES = (270, 19, 19, 19, 10, 10, 10, 10, 100, 100, 100, 190, 19, 361, 361, 361, 15, 225)
_WORK_SIZE = sum(_WORK_SIZES) + 570


@numba.njit(**JIT)
def _unpack_model(packed_floats, packed_ints):  # pragma: no cover - numba
    """Views of the packed model arrays (see the layout above)."""
    n_el, n_ge, n_gi, n_pm = packed_ints[0], packed_ints[1], packed_ints[2], packed_ints[3]
    o = packed_ints[_INT_HEADER : _INT_HEADER + _N_FLOAT_ARRAYS]
    x_start = packed_floats[o[0] : o[0] + n_el]
    el_xi = packed_floats[o[1] : o[1] + n_ge]
    el_w = packed_floats[o[2] : o[2] + n_ge]
    el_S = packed_floats[o[3] : o[3] + n_ge * 150].reshape((n_ge, 10, 15))
    el_wl = packed_floats[o[4] : o[4] + n_ge]
    el_props = packed_floats[o[5] : o[5] + n_el * n_ge * 5].reshape((n_el, n_ge, 5))
    el_trig = packed_floats[o[6] : o[6] + n_el * n_ge * 2].reshape(
        (n_el, n_ge, 2)
    )  # cos, sin pretwist
    in_w = packed_floats[o[7] : o[7] + n_gi]
    in_x = packed_floats[o[8] : o[8] + n_el * n_gi].reshape((n_el, n_gi))
    in_J = packed_floats[o[9] : o[9] + n_gi * 162].reshape((n_gi, 9, 18))
    in_props = packed_floats[o[10] : o[10] + n_el * n_gi * 6].reshape((n_el, n_gi, 6))
    in_twist = packed_floats[o[11] : o[11] + n_el * n_gi].reshape((n_el, n_gi))
    ab_S = packed_floats[o[12] : o[12] + 150].reshape((10, 15))
    pm_S = packed_floats[o[13] : o[13] + n_pm * 150].reshape((n_pm, 10, 15))
    pm_x = packed_floats[o[14] : o[14] + n_pm]
    pm_eta = packed_floats[o[15] : o[15] + n_pm]
    pm_m = packed_floats[o[16] : o[16] + n_pm]
    pm_twist = packed_floats[o[17] : o[17] + n_pm]
    hinge_k = packed_floats[o[18] : o[18] + 3]
    hinge_c = packed_floats[o[19] : o[19] + 3]
    Cs = packed_floats[o[20] :]  # C_s factors or dense C_s^T (see the layout above)
    i0 = _INT_HEADER + _N_FLOAT_ARRAYS
    hinge_idx = packed_ints[i0 : i0 + 3]
    emap = packed_ints[i0 + 3 : i0 + 3 + n_el * 15].reshape((n_el, 15))
    pm_elem = packed_ints[i0 + 3 + n_el * 15 : i0 + 3 + n_el * 15 + n_pm]
    return (
        x_start, el_xi, el_w, el_S, el_wl, el_props, el_trig,
        in_w, in_x, in_J, in_props, in_twist, ab_S,
        pm_S, pm_x, pm_eta, pm_m, pm_twist, hinge_k, hinge_c, Cs, hinge_idx, emap, pm_elem,
    )  # fmt: skip


@numba.njit(**JIT)
def _blade_residual(
    packed_floats, packed_ints, work_buffer, index_buffer, step, applied, q, qd, qdd, r
):  # pragma: no cover
    """r (N, N m) of `BladeSystem.evaluate` without tangents, in one compiled call.

    ``packed_floats, packed_ints`` the packed model, ``work_buffer`` (float) and
    ``index_buffer`` (int, 19) work buffers, ``step`` the step inputs (pitch, Omega, k_a,
    c_a, whether ``applied`` (n,) is subtracted).
    """
    (
        _x_start, _el_xi, _el_w, el_S, el_wl, el_props, el_trig,
        in_w, in_x, in_J, in_props, in_twist, ab_S,
        pm_S, pm_x, pm_eta, pm_m, pm_twist, hinge_k, hinge_c, Cs, hinge_idx, emap, pm_elem,
    ) = _unpack_model(packed_floats, packed_ints)  # fmt: skip
    o = 270  # element_work: used by the tangent path only
    loc = work_buffer[o : o + 19]
    loc_d = work_buffer[o + 19 : o + 38]
    loc_dd = work_buffer[o + 38 : o + 57]
    o += 57
    z = work_buffer[o : o + 10]
    zd = work_buffer[o + 10 : o + 20]
    zdd = work_buffer[o + 20 : o + 30]
    fz = work_buffer[o + 30 : o + 40]
    o += 40
    Mz = work_buffer[o : o + 100].reshape((10, 10))
    Cz = work_buffer[o + 100 : o + 200].reshape((10, 10))
    Kz = work_buffer[o + 200 : o + 300].reshape((10, 10))
    o += 300
    J = work_buffer[o : o + 190].reshape((10, 19))
    o += 190
    f_loc = work_buffer[o : o + 19]
    o += 19
    M_loc = work_buffer[o : o + 361].reshape((19, 19))
    C_loc = work_buffer[o + 361 : o + 722].reshape((19, 19))
    K_loc = work_buffer[o + 722 : o + 1083].reshape((19, 19))
    o += 1083
    fe = work_buffer[o : o + 15]
    o += 15 + 225  # Ke: tangent path only
    T = work_buffer[o : o + 570].reshape((3, 10, 19))
    length, precone, d_of, d_fl, d_lp = (
        packed_floats[0],
        packed_floats[1],
        packed_floats[2],
        packed_floats[3],
        packed_floats[4],
    )
    ab_x, ab_y0, ab_m, ab_twist = (
        packed_floats[5],
        packed_floats[6],
        packed_floats[7],
        packed_floats[8],
    )
    ab_elem, ab_idx, ia, has_cs, cs_rank = (
        packed_ints[5],
        packed_ints[6],
        packed_ints[7],
        packed_ints[8],
        packed_ints[9],
    )
    th, th_d, th_dd, Omega = (
        step[_STEP_PITCH],
        step[_STEP_PITCH_RATE],
        step[_STEP_PITCH_ACCEL],
        step[_STEP_OMEGA],
    )
    for i in range(r.shape[0]):
        r[i] = 0.0
    _assemble_residual(
        q, qd, qdd, hinge_idx, precone, th, th_d, th_dd, emap, length,
        el_S, el_wl, el_props, el_trig, in_w, in_x, in_J, in_props, in_twist,
        d_of, d_fl, d_lp, Omega,
        ab_elem, ab_S, ab_x, ab_idx, ab_y0, ab_m, ab_twist,
        r, loc, loc_d, loc_dd, z, zd, zdd, fz, J, f_loc, fe, index_buffer,
    )  # fmt: skip
    if pm_elem.shape[0] > 0:
        _add_point_masses(
            q, qd, qdd, hinge_idx, precone, th, th_d, th_dd, emap,
            pm_elem, pm_S, pm_x, pm_eta, pm_m, pm_twist,
            d_of, d_fl, d_lp, Omega, 0.0,
            False, r, Mz, Mz, Mz,
            loc, loc_d, loc_dd, z, zd, zdd, fz, Mz, Cz, Kz, J, f_loc, M_loc, C_loc, K_loc,
            index_buffer, T,
        )  # fmt: skip
    for h in range(3):
        i = hinge_idx[h]
        if i >= 0:
            r[i] += hinge_k[h] * q[i] + hinge_c[h] * qd[i]
    if ia >= 0:
        r[ia] += step[_STEP_ABSORBER_K] * q[ia] + step[_STEP_ABSORBER_C] * qd[ia]
    if has_cs and cs_rank > 0:  # r += A^T (B q_dot), C_s = A^T B with A, B (m, n)
        n = r.shape[0]
        A = Cs[: cs_rank * n].reshape((cs_rank, n))
        B = Cs[cs_rank * n : 2 * cs_rank * n].reshape((cs_rank, n))
        for j in range(cs_rank):
            y = 0.0
            for i in range(n):
                y += B[j, i] * qd[i]
            for i in range(n):
                r[i] += A[j, i] * y
    elif has_cs:  # r += C_s q_dot; Cs holds C_s^T (C order), i.e. C_s in Fortran order
        n = r.shape[0]
        acc = work_buffer[_WORK_SIZE : _WORK_SIZE + n]
        _neg_matvec(Cs[: n * n].reshape((n, n)).T, qd, acc)  # acc = -C_s q_dot
        for i in range(n):
            r[i] -= acc[i]
    if step[_STEP_HAS_APPLIED] != 0.0:
        for i in range(r.shape[0]):
            r[i] -= applied[i]


@numba.njit(**JIT)
def _blade_compiled_residual(floats, ints, q, qd, qdd, r):  # pragma: no cover - numba
    """`_blade_residual` from the two arrays of `BladeSystem.compiled_arguments` (layout
    above `_unpack_model`): the residual of the compiled Newton iterations."""
    n = r.shape[0]
    o = _N_STEP + n
    _blade_residual(
        floats[o + _WORK_SIZE + n :], ints[_N_INDEX:], floats[o : o + _WORK_SIZE + n],
        ints[:_N_INDEX], floats[:_N_STEP], floats[_N_STEP:o], q, qd, qdd, r,
    )  # fmt: skip


@numba.njit(**JIT)
def _blade_accept(floats, ints, q, loads_floats, loads_ints, deflections):  # pragma: no cover
    """The loads of `solver._loads_kernel` at the converged iterate q when attached
    (`BladeSystem.attach_loads`; ``loads_ints`` empty: none); False if not finite."""
    if loads_ints.shape[0] == 0:
        return True
    return _packed_loads(q, loads_floats, loads_ints, floats[_STEP_PITCH], deflections)


_BLADE_NEWTON = compiled_newton("blade", _blade_compiled_residual, _blade_accept)
"""The compiled reuse-Newton iterations of the blade (`solver.newmark.compiled_newton`)."""


def _low_rank_factors(C: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """``(A, B)``, both (m, n), with ``C = A^T B`` to round-off, or None if C is not low rank.

    From the SVD ``C = U diag(s) V^T``: ``A = (U diag(s))^T``, ``B = V^T`` over the singular
    values above ``1e-13 s_max``. None when C is zero, when m > n / 4 (the dense product is
    then as cheap) or when the factors miss C by more than ``1e-12 max|C|``.
    """
    n = C.shape[0]
    if n == 0 or not np.any(C):
        return None
    U, s, Vt = np.linalg.svd(C)
    m = int(np.count_nonzero(s > 1e-13 * s[0]))
    if m > n // 4:
        return None
    A = np.ascontiguousarray((U[:, :m] * s[:m]).T)
    B = np.ascontiguousarray(Vt[:m])
    if float(np.max(np.abs(A.T @ B - C))) > 1e-12 * float(np.max(np.abs(C))):
        return None  # pragma: no cover - SVD round-off is ~1e-16
    return A, B


# ------------------------------------------------------------------------------------ system
class BladeSystem:
    """The assembled blade-absorber structure: a `solver.newmark.System`.

    Parameters
    ----------
    model : BladeModel
    applied_force : callable, optional
        ``force(t, out)`` adding applied generalized forces (N, N m) into ``out`` (n_dof,).
    structural_damping : ndarray (n_dof, n_dof), optional
        ``C_s``; by default built from ``model.damping`` on the nonrotating blade without
        absorber (see :func:`solver.damping.structural_damping_matrix`); an empty array means
        none.
    n_gauss_inertia : int
        Gauss points per element for the inertial forces (4 integrates the consistent mass
        matrix of the undeformed element exactly).

    Attributes
    ----------
    dofs : DofMap
    controls : Controls
        Swashplate pitch, changeable between steps.
    rotor_speed_rad_s : float
        Omega (rad/s), changeable between steps with :meth:`set_rotor_speed`.
    absorber_stiffness_n_m, absorber_damping_ns_m : float
        k_a, c_a, changeable between steps (retuning in flight).
    """

    is_linear = False

    def __init__(
        self,
        model: BladeModel,
        *,
        applied_force: AppliedForce | None = None,
        structural_damping: np.ndarray | None = None,
        n_gauss_inertia: int = 4,
        n_gauss_elastic: int = 6,
    ) -> None:
        self.model = model
        self.dofs: DofMap = build_dof_map(model)
        self.n_dof = self.dofs.n_dof
        self.applied_force = applied_force
        self.controls = Controls()
        self.rotor_speed_rad_s = model.rotor.rotor_speed_rad_s
        self._psi0 = 0.0
        self._t0 = 0.0
        n_el = model.n_elements
        self.element_length_m = model.length_m / n_el
        self._x_start = np.arange(n_el) * self.element_length_m
        self._setup_quadrature(n_gauss_elastic, n_gauss_inertia)
        self._setup_hinges()
        self._setup_absorber()
        self._setup_point_masses()
        self._setup_scratch()
        if structural_damping is None:
            structural_damping = structural_damping_matrix(model, self.dofs, BladeSystem)
        elif structural_damping.size == 0:  # explicitly none
            structural_damping = np.zeros((self.n_dof, self.n_dof))
        if structural_damping.shape != (self.n_dof, self.n_dof):
            raise ValueError(
                f"structural_damping must have shape {(self.n_dof, self.n_dof)}, "
                f"got {structural_damping.shape}"
            )
        self.structural_damping = np.ascontiguousarray(structural_damping, dtype=np.float64)
        self._has_structural_damping = bool(np.any(self.structural_damping))
        self._pack()
        self._loads_packed = (np.zeros(0), np.zeros(0, dtype=np.int64))
        self.loads_deflections = np.zeros((0, 0))
        self.compiled_newton = _BLADE_NEWTON

    # --- set-up ------------------------------------------------------------------------------
    def _section_rows(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Elastic props (n, 5), inertial props (n, 6) and pretwist (n,) at stations x (m)."""
        elastic = np.empty((x.size, 5))
        inertial = np.zeros((x.size, 6))
        twist = np.empty(x.size)
        for i, xi in enumerate(x.ravel()):
            s = self.model.segment_at(float(xi))
            elastic[i] = (s.ea_n, s.ei_flap_nm2, s.ei_lag_nm2, s.gj_nm2, s.ea_ka2_nm2)
            # m, S_eta, S_zeta, I_eta_eta (lagwise), I_zeta_zeta (flapwise), I_eta_zeta
            inertial[i, :5] = (
                s.mass_kg_m,
                s.mass_kg_m * s.cg_offset_m,
                0.0,
                s.i_lag_kg_m,
                s.i_flap_kg_m,
            )
            twist[i] = s.pretwist_rad
        return elastic, inertial, twist

    def _setup_quadrature(self, n_elastic: int, n_inertia: int) -> None:
        n_el, length = self.model.n_elements, self.element_length_m
        self._el_xi, self._el_w = (np.ascontiguousarray(a) for a in gauss_legendre(n_elastic))
        self._el_wl = self._el_w * length  # as in _element_elastic: gauss_w[k] * length
        self._el_S = np.zeros((n_elastic, N_VAR, N_DOF))  # same for every element (equal L)
        for k in range(n_elastic):
            _shape_matrix(float(self._el_xi[k]), length, self._el_S[k])
        in_xi, in_w = gauss_legendre(n_inertia)
        self._in_w = np.ascontiguousarray(in_w)
        x_el = self._x_start[:, None] + length * self._el_xi[None, :]
        x_in = self._x_start[:, None] + length * in_xi[None, :]
        el_props, _, el_twist = self._section_rows(x_el.ravel())
        _, in_props, in_twist = self._section_rows(x_in.ravel())
        self._el_props = el_props.reshape(n_el, n_elastic, 5).copy()
        self._el_twist = el_twist.reshape(n_el, n_elastic).copy()
        # cos, sin of the pretwist at the elastic Gauss points (the residual-only path)
        self._el_trig = np.array(  # libm, as np.cos/np.sin in the compiled tangent path
            [[math.cos(t), math.sin(t)] for t in self._el_twist.ravel()]
        ).reshape(n_el, n_elastic, 2)
        self._in_props = in_props.reshape(n_el, n_inertia, 6).copy()
        self._in_twist = in_twist.reshape(n_el, n_inertia).copy()
        self._in_x = x_in.copy()
        # dz/d[hinges, q_e] per Gauss point: the same for every element (equal lengths), so one
        # (n_inertia, 9, 18) array (5 kB for 4 points) that stays in the L1 cache
        self._in_J = np.zeros((n_inertia, 9, 18))
        S_g = np.zeros((N_VAR, N_DOF))
        for g in range(n_inertia):
            _shape_matrix(float(in_xi[g]), length, S_g)
            _z_jacobian(S_g, self._in_J[g])

    def _setup_hinges(self) -> None:
        h = self.model.hinges
        self._hinge_k = np.zeros(3)
        self._hinge_c = np.zeros(3)
        for i, hinge in enumerate((h.flap, h.lag, h.pitch)):
            if hinge.mode == "sprung":
                self._hinge_k[i] = hinge.stiffness_nm_rad
            if hinge.is_dof:
                self._hinge_c[i] = hinge.damping_nms_rad

    def _setup_absorber(self) -> None:
        a = self.model.absorber
        self._ab_S = np.zeros((N_VAR, N_DOF))
        if a is None:
            self._ab_elem, self._ab_idx = -1, 0
            self._ab_x = self._ab_y0 = self._ab_m = self._ab_twist = 0.0
            self.absorber_stiffness_n_m = self.absorber_damping_ns_m = 0.0
            return
        length = self.element_length_m
        e = min(int(a.station_m / length), self.model.n_elements - 1)
        xi = (a.station_m - e * length) / length
        _shape_matrix(xi, length, self._ab_S)
        self._ab_elem, self._ab_idx = e, self.dofs.absorber_index
        self._ab_x, self._ab_y0, self._ab_m = a.station_m, a.initial_offset_m, a.mass_kg
        self._ab_twist = self.model.segment_at(a.station_m).pretwist_rad
        self.absorber_stiffness_n_m = a.stiffness_n_m
        self.absorber_damping_ns_m = a.damping_ns_m

    def _setup_point_masses(self) -> None:
        points = self.model.point_masses
        n_p, length = len(points), self.element_length_m
        self._pm_elem = np.zeros(n_p, dtype=np.int64)
        self._pm_S = np.zeros((n_p, N_VAR, N_DOF))
        self._pm_x = np.array([p.station_m for p in points], dtype=np.float64)
        self._pm_eta = np.array([p.eta_m for p in points], dtype=np.float64)
        self._pm_m = np.array([p.mass_kg for p in points], dtype=np.float64)
        self._pm_twist = np.array(
            [self.model.segment_at(p.station_m).pretwist_rad for p in points], dtype=np.float64
        )
        for i, p in enumerate(points):
            e = min(int(p.station_m / length), self.model.n_elements - 1)
            self._pm_elem[i] = e
            _shape_matrix((p.station_m - e * length) / length, length, self._pm_S[i])

    def _setup_scratch(self) -> None:
        n = self.n_dof
        self._work = element_work()
        self._loc = np.zeros(19)
        self._loc_d = np.zeros(19)
        self._loc_dd = np.zeros(19)
        self._z = np.zeros(10)
        self._zd = np.zeros(10)
        self._zdd = np.zeros(10)
        self._fz = np.zeros(10)
        self._Mz = np.zeros((10, 10))
        self._Cz = np.zeros((10, 10))
        self._Kz = np.zeros((10, 10))
        self._J = np.zeros((10, 19))
        self._f_loc = np.zeros(19)
        self._M_loc = np.zeros((19, 19))
        self._C_loc = np.zeros((19, 19))
        self._K_loc = np.zeros((19, 19))
        self._fe = np.zeros(N_DOF)
        self._Ke = np.zeros((N_DOF, N_DOF))
        self._loc_idx = np.zeros(19, dtype=np.int64)
        self._T = np.zeros((3, 10, 19))  # Xz J products of `_accumulate`
        self._damping_force = np.zeros(n)
        self._dummy = np.zeros((1, 1))
        self._tangent_scratch: np.ndarray | None = None

    def _pack(self) -> None:
        """The packed model of the compiled residual (layout above `_unpack_model`)."""
        h = self.model.hinges
        factors = _low_rank_factors(self.structural_damping)
        if factors is None:
            cs_rank, cs_packed = 0, np.ascontiguousarray(self.structural_damping.T)
        else:
            cs_rank, cs_packed = factors[0].shape[0], np.concatenate([f.ravel() for f in factors])
        floats = [
            self._x_start, self._el_xi, self._el_w, self._el_S, self._el_wl, self._el_props,
            self._el_trig, self._in_w, self._in_x, self._in_J, self._in_props, self._in_twist,
            self._ab_S, self._pm_S, self._pm_x, self._pm_eta, self._pm_m, self._pm_twist,
            self._hinge_k, self._hinge_c, cs_packed,
        ]  # fmt: skip
        assert len(floats) == _N_FLOAT_ARRAYS
        head = [self.element_length_m, h.precone_rad, h.d_of_m, h.d_fl_m, h.d_lp_m]
        head += [self._ab_x, self._ab_y0, self._ab_m, self._ab_twist]
        offsets, pos = [], len(head)
        for a in floats:
            offsets.append(pos)
            pos += a.size
        self._packed_floats = np.concatenate(
            [np.asarray(head, dtype=np.float64)] + [a.ravel() for a in floats]
        )
        ints = [
            self.model.n_elements, self._el_xi.size, self._in_w.size, self._pm_elem.size,
            self.n_dof, self._ab_elem, self._ab_idx, self.dofs.absorber_index,
            int(self._has_structural_damping), cs_rank,
        ]  # fmt: skip
        assert len(ints) == _INT_HEADER
        self._packed_ints = np.concatenate(
            [
                np.asarray(ints + offsets, dtype=np.int64),
                np.asarray(self.dofs.hinge_index, dtype=np.int64),
                np.asarray(self.dofs.element_dofs, dtype=np.int64).ravel(),
                self._pm_elem,
            ]
        )
        self._packed_damping = self.structural_damping
        # the two arrays of the compiled residual (layout above `_unpack_model`)
        n = self.n_dof
        o = _N_STEP + n
        all_floats = np.zeros(o + _WORK_SIZE + n + self._packed_floats.size)
        all_floats[o + _WORK_SIZE + n :] = self._packed_floats
        all_ints = np.concatenate([np.zeros(_N_INDEX, dtype=np.int64), self._packed_ints])
        self._floats, self._ints = all_floats, all_ints
        self._step = all_floats[:_N_STEP]
        self._applied = all_floats[_N_STEP:o]
        self._work_buffer = all_floats[o : o + _WORK_SIZE + n]  # + the C_s q_dot accumulator
        self._packed_floats = all_floats[o + _WORK_SIZE + n :]
        self._index_buffer = all_ints[:_N_INDEX]
        self._packed_ints = all_ints[_N_INDEX:]

    def _step_inputs(self, t: float) -> None:
        """The step block with the inputs at time t (s): pitch, Omega, k_a, c_a, applied
        force."""
        if self._packed_damping is not self.structural_damping:
            self._has_structural_damping = bool(np.any(self.structural_damping))
            self._pack()
        c = self._step
        c[_STEP_PITCH], c[_STEP_PITCH_RATE], c[_STEP_PITCH_ACCEL] = self.pitch(t)
        c[_STEP_OMEGA] = self.rotor_speed_rad_s
        c[_STEP_ABSORBER_K] = self.absorber_stiffness_n_m
        c[_STEP_ABSORBER_C] = self.absorber_damping_ns_m
        if self.applied_force is not None:
            self._applied.fill(0.0)
            self.applied_force(t, self._applied)
            c[_STEP_HAS_APPLIED] = 1.0
        else:
            c[_STEP_HAS_APPLIED] = 0.0

    def compiled_arguments(
        self, t1: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The arrays of :attr:`compiled_newton` with the inputs at ``t1`` (s): the packed
        model with the step inputs, the packed loads and the deflections they fill
        (`solver.newmark`'s protocol of compiled iterations)."""
        self._step_inputs(t1)
        loads_floats, loads_ints = self._loads_packed
        return self._floats, self._ints, loads_floats, loads_ints, self.loads_deflections

    @property
    def structural_damping_rank(self) -> int:
        """Rank m of the factored C_s in the compiled residual (0: dense or none)."""
        return int(self._packed_ints[9])

    @property
    def has_structural_damping(self) -> bool:
        """Whether C_s is nonzero."""
        return bool(self._packed_ints[8])

    def attach_loads(self, packed: tuple[np.ndarray, np.ndarray]) -> None:
        """Evaluate the loads of a `solver.loads.CompiledLoads` (its ``packed()`` arrays; the
        loads land in its ``values``) at every iterate the compiled Newton iterations accept,
        before committing it, the deflections into :attr:`loads_deflections` (4, n_nodes)
        (a step they accepted has ``NewmarkIntegrator.last_step_compiled``; after a step
        solved by the Python iterations evaluate the loads yourself). Non-finite loads fail
        the step."""
        self._loads_packed = packed
        self.loads_deflections = np.zeros((4, int(packed[1][1])))

    def residual_scale(self, force_n: float) -> np.ndarray:
        """Residual weights ``r_scale`` (n_dof,) for a typical generalized force ``force_n`` (N).

        ``force_n`` (N) on the force DOFs (u, v, w, y_a) and ``force_n`` times the element
        length (N m) on the moment DOFs (slopes, twist, hinge angles): a nodal moment of
        ``F l_e`` deflects an element about as much as a force ``F``, so ``max |r_i| /
        r_scale_i <= tol`` bounds every DOF's residual by the same force ``tol * force_n``.
        """
        if not (math.isfinite(force_n) and force_n > 0.0):
            raise ValueError(f"force_n must be finite and positive, got {force_n}")
        moment = np.array([k not in ("u", "v", "w", "y_a") for k in self.dofs.kinds])
        return np.where(moment, force_n * self.element_length_m, force_n)

    # --- inputs ------------------------------------------------------------------------------
    def azimuth(self, t: float) -> float:
        """Blade azimuth psi (rad) at time t (s): psi_0 + Omega (t - t_0), unwrapped."""
        return self._psi0 + self.rotor_speed_rad_s * (t - self._t0)

    @property
    def azimuth_origin(self) -> tuple[float, float]:
        """``(psi_0, t_0)`` (rad, s) of :meth:`azimuth`."""
        return self._psi0, self._t0

    def set_azimuth_origin(self, psi0_rad: float, t0_s: float) -> None:
        """Set ``psi_0`` (rad) and ``t_0`` (s) of :meth:`azimuth` (restoring a saved state)."""
        self._psi0, self._t0 = float(psi0_rad), float(t0_s)

    def set_rotor_speed(self, omega_rad_s: float, t: float) -> None:
        """Change Omega (rad/s) from time ``t`` (s) on, keeping the azimuth continuous."""
        if not (math.isfinite(omega_rad_s) and omega_rad_s >= 0.0):
            raise ValueError(f"rotor speed must be finite and >= 0 rad/s, got {omega_rad_s}")
        self._psi0 = self.azimuth(t)
        self._t0 = t
        self.rotor_speed_rad_s = float(omega_rad_s)

    def pitch(self, t: float) -> tuple[float, float, float]:
        """Swashplate pitch theta_p and its first two time derivatives (rad, rad/s, rad/s^2)."""
        c, om = self.controls, self.rotor_speed_rad_s
        a, b = c.lateral_cyclic_rad, c.longitudinal_cyclic_rad
        if a == 0.0 and b == 0.0:  # collective only: no azimuth dependence (saves the trig)
            return c.collective_rad, 0.0, 0.0
        psi = self.azimuth(t)
        cs, sn = math.cos(psi), math.sin(psi)
        theta = c.collective_rad + a * cs + b * sn
        theta_d = om * (-a * sn + b * cs)
        theta_dd = -om * om * (a * cs + b * sn)
        return theta, theta_d, theta_dd

    # --- the System protocol -----------------------------------------------------------------
    def evaluate(
        self,
        t: float,
        q: np.ndarray,
        q_dot: np.ndarray,
        q_ddot: np.ndarray,
        r_out: np.ndarray,
        M_out: np.ndarray | None,
        C_out: np.ndarray | None,
        K_out: np.ndarray | None,
    ) -> None:
        """Residual r (N, N m) and, when the outputs are given, the tangents M, C, K.

        Without any tangent output only r is computed (residual-only kernels, much cheaper);
        if some but not all are given, the missing ones go to internal scratch.
        """
        tangents = M_out is not None or C_out is not None or K_out is not None
        if not tangents:
            self._step_inputs(t)
            _blade_compiled_residual(self._floats, self._ints, q, q_dot, q_ddot, r_out)
            return
        if tangents and (M_out is None or C_out is None or K_out is None):
            if self._tangent_scratch is None:
                self._tangent_scratch = np.zeros((3, self.n_dof, self.n_dof))
            M_out = self._tangent_scratch[0] if M_out is None else M_out
            C_out = self._tangent_scratch[1] if C_out is None else C_out
            K_out = self._tangent_scratch[2] if K_out is None else K_out
        M = M_out if tangents else self._dummy
        C = C_out if tangents else self._dummy
        K = K_out if tangents else self._dummy
        r_out[:] = 0.0
        if tangents:
            M[:, :] = 0.0
            C[:, :] = 0.0
            K[:, :] = 0.0
        th, th_d, th_dd = self.pitch(t)
        _assemble(
            q, q_dot, q_ddot, self.dofs.hinge_index, self.model.hinges.precone_rad,
            th, th_d, th_dd,
            self.dofs.element_dofs, self.element_length_m, self._x_start,
            self._el_xi, self._el_w, self._el_S, self._el_wl, self._el_props, self._el_twist,
            self._in_w, self._in_x, self._in_J, self._in_props, self._in_twist,
            self.model.hinges.d_of_m, self.model.hinges.d_fl_m, self.model.hinges.d_lp_m,
            self.rotor_speed_rad_s, 0.0,
            self._ab_elem, self._ab_S, self._ab_x, self._ab_idx, self._ab_y0, self._ab_m,
            self._ab_twist,
            tangents, r_out, M, C, K,
            self._work, self._loc, self._loc_d, self._loc_dd, self._z, self._zd, self._zdd,
            self._fz, self._Mz, self._Cz, self._Kz, self._J,
            self._f_loc, self._M_loc, self._C_loc, self._K_loc, self._fe, self._Ke,
            self._loc_idx, self._T,
        )  # fmt: skip
        if self._pm_elem.size:
            _add_point_masses(
                q, q_dot, q_ddot, self.dofs.hinge_index, self.model.hinges.precone_rad,
                th, th_d, th_dd, self.dofs.element_dofs,
                self._pm_elem, self._pm_S, self._pm_x, self._pm_eta, self._pm_m, self._pm_twist,
                self.model.hinges.d_of_m, self.model.hinges.d_fl_m, self.model.hinges.d_lp_m,
                self.rotor_speed_rad_s, 0.0,
                tangents, r_out, M, C, K,
                self._loc, self._loc_d, self._loc_dd, self._z, self._zd, self._zdd,
                self._fz, self._Mz, self._Cz, self._Kz, self._J,
                self._f_loc, self._M_loc, self._C_loc, self._K_loc, self._loc_idx, self._T,
            )  # fmt: skip
        for h in range(3):
            i = self.dofs.hinge_index[h]
            if i >= 0:
                r_out[i] += self._hinge_k[h] * q[i] + self._hinge_c[h] * q_dot[i]
                if tangents:
                    K[i, i] += self._hinge_k[h]
                    C[i, i] += self._hinge_c[h]
        ia = self.dofs.absorber_index
        if ia >= 0:
            r_out[ia] += (
                self.absorber_stiffness_n_m * q[ia] + self.absorber_damping_ns_m * q_dot[ia]
            )
            if tangents:
                K[ia, ia] += self.absorber_stiffness_n_m
                C[ia, ia] += self.absorber_damping_ns_m
        if self._has_structural_damping:
            np.dot(self.structural_damping, q_dot, out=self._damping_force)
            r_out += self._damping_force
            if tangents:
                C += self.structural_damping
        if self.applied_force is not None:
            self._applied[:] = 0.0
            self.applied_force(t, self._applied)
            r_out -= self._applied

    # --- outputs -----------------------------------------------------------------------------
    def elastic_quadrature(
        self, element: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The elastic Gauss points of ``element`` (read-only views): shape matrices (g, 10,
        15), weights times length (g,) (m), section properties (g, 5) (`PROPS_COLUMNS`: N,
        N m^2) and cos, sin of the pretwist (g, 2)."""
        views = (self._el_S, self._el_wl, self._el_props[element], self._el_trig[element])
        out = []
        for a in views:
            v = a.view()
            v.flags.writeable = False
            out.append(v)
        return out[0], out[1], out[2], out[3]

    def element_elastic_force(self, q: np.ndarray, element: int) -> np.ndarray:
        """Elastic generalized force f_E (15,) of one element at state q (N, N m)."""
        q_e = np.zeros(N_DOF)
        idx = self.dofs.element_dofs[element]
        q_e[idx >= 0] = q[idx[idx >= 0]]
        fe = np.zeros(N_DOF)
        Ke = np.zeros((N_DOF, N_DOF))
        _element_elastic(
            q_e,
            self.element_length_m,
            self._el_xi,
            self._el_w,
            self._el_props[element],
            self._el_twist[element],
            fe,
            Ke,
            self._work,
        )
        return fe
