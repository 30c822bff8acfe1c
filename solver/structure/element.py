"""15-DOF moderate-deflection beam element: shape functions and elastic part (paper Sec. II-A).

Degrees of freedom (docs/solver-conventions.md), element-local ordering of ``q_e`` (15,)::

    [u_1, u_2, u_3, u_4, v_1, v'_1, v_2, v'_2, w_1, w'_1, w_2, w'_2, phi_1, phi_2, phi_3]

u: cubic Lagrange at xi = 0, 1/3, 2/3, 1 (m); v, w: cubic Hermite, nodal values (m) and slopes
d/dx (rad) at xi = 0, 1; phi: quadratic Lagrange at xi = 0, 1/2, 1 (rad); xi = (x - x_start)/L.
The local kinematic variables at a section (rows of `shape_matrix`) are

    z = [u, u', v, v', v'', w, w', w'', phi, phi']      (derivatives d/dx; SI units)

Elastic energy (Eq. 1-4)
------------------------
Eq. 1-3 with the warping term ``(psi phi')'`` of Eq. 1 dropped (warping rigidity neglected) and
the shear strains of Eq. 2-3, integrated over the cross-section under these assumptions:

* tension centre and shear centre on the elastic axis: int E eta dA = int E zeta dA = 0;
* principal bending axes at the undeformed section angle theta_t (pretwist): int E eta zeta = 0;
* third moments int E (eta^2 + zeta^2) eta dA and int E (eta^2 + zeta^2) zeta dA are zero
  (exact for doubly symmetric sections; they would couple phi'^2 to the curvatures);
* the quartic term (1/8) int E (eta^2 + zeta^2)^2 dA phi'^4 is DROPPED (it needs a section
  constant not in the property set, and is of higher order than the rest of the model);
* GJ = int G ((psi_eta - zeta)^2 + (psi_zeta + eta)^2) dA (St Venant torsion constant).

This gives the energy per unit length (J/m) kept here, exactly, with no further truncation::

    U' = EA/2 e0^2 + EA k_A^2/2 e0 phi'^2 + EI_lag/2 k_lag^2 + EI_flap/2 k_flap^2
         + GJ/2 (phi' + v'' w')^2

    e0     = u' + v'^2/2 + w'^2/2
    k_lag  =  vb (1 - phi^2/2) + wb phi          (curvature about the deformed zeta axis)
    k_flap = -vb phi + wb (1 - phi^2/2)          (curvature about the deformed eta axis)
    vb     =  v'' cos(theta_t) + w'' sin(theta_t)
    wb     = -v'' sin(theta_t) + w'' cos(theta_t)

i.e. the curvatures (v'', w'') of the pitch frame are rotated exactly by the pretwist
theta_t into the undeformed principal axes, and then by the elastic twist phi with the
small-angle forms cos(phi) ~ 1 - phi^2/2, sin(phi) ~ phi written in Eq. 1 (for theta_t = 0
this is Eq. 1 term by term, with y, z the undeformed principal section coordinates). Eq. 1 has
no pretwist-rate term theta_t' phi' (kept out, as in the paper), and EA k_A^2 =
int E (eta^2 + zeta^2) dA is an input (the "trapeze" stiffness; 0 when the property rows
have only 4 columns; for a real section referred to its tension centre it equals
EI_lag + EI_flap). Because (1 - phi^2/2)^2 + phi^2 = 1 + phi^4/4, the bending energy of a
section with EI_lag = EI_flap still depends on phi at O(phi^4 kappa^2): a property of Eq. 1 as
written, kept as is.

f_E = dU/dq_e and K_E = d f_E / d q_e are the exact gradient and Hessian of the quadrature
sum of U' (residual convention of docs/solver-conventions.md: f_E enters r with a plus sign).
Section properties are given per Gauss point, in the column order of `PROPS_COLUMNS`.
"""

from __future__ import annotations

import numba
import numpy as np

from solver._jit import JIT
from solver.structure.quadrature import DEFAULT_N_GAUSS, gauss_legendre

N_DOF = 15
"""Number of element degrees of freedom."""
N_VAR = 10
"""Number of local kinematic variables [u, u', v, v', v'', w, w', w'', phi, phi']."""
PROPS_COLUMNS = ("EA", "EI_flap", "EI_lag", "GJ", "EA_kA2")
"""Columns of the section-property arrays: EA (N), EI_flap (N m^2, bending in w),
EI_lag (N m^2, bending in v), GJ (N m^2), EA*k_A^2 (N m^2, trapeze term)."""
N_PROPS = len(PROPS_COLUMNS)
WORK_SHAPE = (N_VAR, N_DOF + N_VAR + 2)
"""Shape of the scratch array of the kernels, see `element_work`."""

# Element DOF block of each local variable: rows 0-1 (u) use DOFs 0-3, rows 2-4 (v) 4-7,
# rows 5-7 (w) 8-11, rows 8-9 (phi) 12-14. Only these entries of the shape matrix are nonzero.
_ROW_START = np.array([0, 0, 4, 4, 4, 8, 8, 8, 12, 12], dtype=np.int64)
_ROW_COUNT = np.array([4, 4, 4, 4, 4, 4, 4, 4, 3, 3], dtype=np.int64)
# Local variables the energy depends on: u', v', v'', w', w'', phi, phi'.
_ACTIVE = np.array([1, 3, 4, 6, 7, 8, 9], dtype=np.int64)


# --------------------------------------------------------------------------- shape functions
@numba.njit(**JIT)
def _shape_matrix(xi, length, S_out):
    """Fill S_out (10, 15) with the shape matrix at xi (see `shape_matrix`). No allocation."""
    S_out[:, :] = 0.0
    L = length
    x2 = xi * xi
    x3 = x2 * xi
    # u: cubic Lagrange at xi = 0, 1/3, 2/3, 1
    S_out[0, 0] = 1.0 - 5.5 * xi + 9.0 * x2 - 4.5 * x3
    S_out[0, 1] = 9.0 * xi - 22.5 * x2 + 13.5 * x3
    S_out[0, 2] = -4.5 * xi + 18.0 * x2 - 13.5 * x3
    S_out[0, 3] = xi - 4.5 * x2 + 4.5 * x3
    S_out[1, 0] = (-5.5 + 18.0 * xi - 13.5 * x2) / L
    S_out[1, 1] = (9.0 - 45.0 * xi + 40.5 * x2) / L
    S_out[1, 2] = (-4.5 + 36.0 * xi - 40.5 * x2) / L
    S_out[1, 3] = (1.0 - 9.0 * xi + 13.5 * x2) / L
    # v and w: cubic Hermite, slopes d/dx
    h0 = 1.0 - 3.0 * x2 + 2.0 * x3
    h1 = L * (xi - 2.0 * x2 + x3)
    h2 = 3.0 * x2 - 2.0 * x3
    h3 = L * (x3 - x2)
    d0 = (6.0 * x2 - 6.0 * xi) / L
    d1 = 1.0 - 4.0 * xi + 3.0 * x2
    d2 = (6.0 * xi - 6.0 * x2) / L
    d3 = 3.0 * x2 - 2.0 * xi
    s0 = (12.0 * xi - 6.0) / (L * L)
    s1 = (6.0 * xi - 4.0) / L
    s2 = (6.0 - 12.0 * xi) / (L * L)
    s3 = (6.0 * xi - 2.0) / L
    for row, col in ((2, 4), (5, 8)):
        S_out[row, col] = h0
        S_out[row, col + 1] = h1
        S_out[row, col + 2] = h2
        S_out[row, col + 3] = h3
        S_out[row + 1, col] = d0
        S_out[row + 1, col + 1] = d1
        S_out[row + 1, col + 2] = d2
        S_out[row + 1, col + 3] = d3
        S_out[row + 2, col] = s0
        S_out[row + 2, col + 1] = s1
        S_out[row + 2, col + 2] = s2
        S_out[row + 2, col + 3] = s3
    # phi: quadratic Lagrange at xi = 0, 1/2, 1
    S_out[8, 12] = 1.0 - 3.0 * xi + 2.0 * x2
    S_out[8, 13] = 4.0 * xi - 4.0 * x2
    S_out[8, 14] = 2.0 * x2 - xi
    S_out[9, 12] = (4.0 * xi - 3.0) / L
    S_out[9, 13] = (4.0 - 8.0 * xi) / L
    S_out[9, 14] = (4.0 * xi - 1.0) / L


@numba.njit(**JIT)
def _local_vars(S, q_e, z_out):
    """z_out (10,) = S (10, 15) @ q_e (15,), using the block sparsity of S."""
    for i in range(N_VAR):
        acc = 0.0
        for a in range(_ROW_START[i], _ROW_START[i] + _ROW_COUNT[i]):
            acc += S[i, a] * q_e[a]
        z_out[i] = acc


# --------------------------------------------------------------------- section energy density
@numba.njit(**JIT)
def _section_energy(z, props, theta_t):
    """Elastic energy per unit length U' (J/m) at local variables z (10,); see module doc."""
    ea, ei_flap, ei_lag, gj, ea_ka2 = props[0], props[1], props[2], props[3], props[4]
    e0, k_lag, k_flap, tau = _section_strains(z, theta_t)
    php = z[9]
    return (
        0.5 * ea * e0 * e0
        + 0.5 * ea_ka2 * e0 * php * php
        + 0.5 * ei_lag * k_lag * k_lag
        + 0.5 * ei_flap * k_flap * k_flap
        + 0.5 * gj * tau * tau
    )


@numba.njit(**JIT)
def _section_strains(z, theta_t):
    """Axial strain e0, lag and flap curvatures in the deformed principal axes, and the twist
    measure tau = phi' + v'' w' at local variables z (10,) (module docstring)."""
    ct, st = np.cos(theta_t), np.sin(theta_t)
    up, vp, vpp, wp, wpp, ph, php = z[1], z[3], z[4], z[6], z[7], z[8], z[9]
    e0 = up + 0.5 * (vp * vp + wp * wp)
    vb = ct * vpp + st * wpp
    wb = -st * vpp + ct * wpp
    c = 1.0 - 0.5 * ph * ph
    return e0, vb * c + wb * ph, -vb * ph + wb * c, php + vpp * wp


@numba.njit(**JIT)
def _section_density(z, props, theta_t, g_out, H_out):
    """U' (J/m), and its gradient g_out (10,) and Hessian H_out (10, 10) with respect to z.

    Hand-derived from the polynomial U' of the module docstring (checked against sympy and
    finite differences in tests/solver/test_element.py). Rows/columns 0, 2, 5 (u, v, w) are 0.
    """
    ea, ei_flap, ei_lag, gj, ea_ka2 = props[0], props[1], props[2], props[3], props[4]
    ct, st = np.cos(theta_t), np.sin(theta_t)
    vp, vpp, wp, ph, php = z[3], z[4], z[6], z[8], z[9]
    IU, IV, IVV, IW, IWW, IP, IPP = 1, 3, 4, 6, 7, 8, 9
    e0, vb, wb, tau, n_ax, m_lag, m_flap, kl_v, kl_w, kl_p, kf_v, kf_w, kf_p = _section_terms(
        z, props, theta_t
    )
    _fill_gradient(
        z, props, e0, tau, n_ax, m_lag, m_flap, kl_v, kl_w, kl_p, kf_v, kf_w, kf_p, g_out
    )
    # second derivatives (the curvatures are linear in v'', w'' at fixed phi)
    kl_vp = -ph * ct - st
    kl_wp = -ph * st + ct
    kl_pp = -vb
    kf_vp = -ct + ph * st
    kf_wp = -st - ph * ct
    kf_pp = -wb

    H_out[:, :] = 0.0

    # axial: EA (de0 de0^T + e0 d2e0) + EA k_A^2 terms; de0 = (u': 1, v': v', w': w')
    H_out[IU, IU] = ea
    H_out[IU, IV] = ea * vp
    H_out[IU, IW] = ea * wp
    H_out[IV, IV] = ea * vp * vp + n_ax
    H_out[IV, IW] = ea * vp * wp
    H_out[IW, IW] = ea * wp * wp + n_ax
    H_out[IU, IPP] = ea_ka2 * php
    H_out[IV, IPP] = ea_ka2 * php * vp
    H_out[IW, IPP] = ea_ka2 * php * wp
    H_out[IPP, IPP] = ea_ka2 * e0
    # bending: EI (dk dk^T + k d2k)
    H_out[IVV, IVV] = ei_lag * kl_v * kl_v + ei_flap * kf_v * kf_v
    H_out[IVV, IWW] = ei_lag * kl_v * kl_w + ei_flap * kf_v * kf_w
    H_out[IWW, IWW] = ei_lag * kl_w * kl_w + ei_flap * kf_w * kf_w
    H_out[IVV, IP] = ei_lag * kl_v * kl_p + ei_flap * kf_v * kf_p + m_lag * kl_vp + m_flap * kf_vp
    H_out[IWW, IP] = ei_lag * kl_w * kl_p + ei_flap * kf_w * kf_p + m_lag * kl_wp + m_flap * kf_wp
    H_out[IP, IP] = ei_lag * kl_p * kl_p + ei_flap * kf_p * kf_p + m_lag * kl_pp + m_flap * kf_pp
    # torsion: GJ (dtau dtau^T + tau d2tau); dtau = (phi': 1, v'': w', w': v''), d2tau_{v'' w'} = 1
    H_out[IPP, IPP] += gj
    H_out[IVV, IPP] = gj * wp
    H_out[IW, IPP] += gj * vpp
    H_out[IVV, IVV] += gj * wp * wp
    H_out[IVV, IW] = gj * (wp * vpp + tau)
    H_out[IW, IW] += gj * vpp * vpp
    # symmetric completion (only the upper triangle was filled above)
    for i in range(N_VAR):
        for j in range(i + 1, N_VAR):
            H_out[j, i] = H_out[i, j]
    return _section_energy(z, props, theta_t)


# ---------------------------------------------------------------------------- element kernels
@numba.njit(**JIT)
def _element_elastic(q_e, length, gauss_xi, gauss_w, props, theta_t, f_out, K_out, work):
    """Elastic force and tangent stiffness of one element, Eq. 4. No allocation.

    Parameters
    ----------
    q_e : ndarray, shape (15,)
        Element DOFs (m, rad), ordering of the module docstring.
    length : float
        Element length L (m), > 0.
    gauss_xi, gauss_w : ndarray, shape (n_gauss,)
        Quadrature points in [0, 1] and weights summing to 1 (`gauss_legendre`).
    props : ndarray, shape (n_gauss, 5)
        Section properties at the Gauss points, columns `PROPS_COLUMNS` (N, N m^2).
    theta_t : ndarray, shape (n_gauss,)
        Pretwist at the Gauss points (rad).
    f_out : ndarray, shape (15,)
        Overwritten with f_E = dU/dq_e (N, N m).
    K_out : ndarray, shape (15, 15)
        Overwritten with K_E = d f_E / d q_e (symmetric).
    work : ndarray, shape `WORK_SHAPE` = (10, 27)
        Scratch (`element_work`): columns 0-14 shape matrix, 15-24 Hessian, 25 gradient,
        26 local variables.

    Returns
    -------
    float
        Element elastic energy U (J).
    """
    S = work[:, :N_DOF]
    H = work[:, N_DOF : N_DOF + N_VAR]
    g = work[:, N_DOF + N_VAR]
    z = work[:, N_DOF + N_VAR + 1]
    f_out[:] = 0.0
    K_out[:, :] = 0.0
    energy = 0.0
    n_act = _ACTIVE.shape[0]
    for k in range(gauss_xi.shape[0]):
        _shape_matrix(gauss_xi[k], length, S)
        _local_vars(S, q_e, z)
        wl = gauss_w[k] * length
        energy += wl * _section_density(z, props[k], theta_t[k], g, H)
        # f += wl S^T g and K += wl S^T H S over the nonzero blocks of S. Each product is
        # added to K[a, b] and K[b, a] together, so K is exactly symmetric.
        for ii in range(n_act):
            i = _ACTIVE[ii]
            i0 = _ROW_START[i]
            i1 = i0 + _ROW_COUNT[i]
            gi = wl * g[i]
            for a in range(i0, i1):
                f_out[a] += gi * S[i, a]
            for jj in range(ii, n_act):
                j = _ACTIVE[jj]
                hij = wl * H[i, j]
                if hij == 0.0:
                    continue
                j0 = _ROW_START[j]
                j1 = j0 + _ROW_COUNT[j]
                if i == j:
                    for a in range(i0, i1):
                        for b in range(j0, j1):
                            K_out[a, b] += hij * (S[i, a] * S[j, b])
                else:
                    for a in range(i0, i1):
                        for b in range(j0, j1):
                            kab = hij * (S[i, a] * S[j, b])
                            K_out[a, b] += kab
                            K_out[b, a] += kab
    return energy


@numba.njit(**JIT)
def _section_terms(z, props, theta_t):
    """Strains, stress resultants and curvature derivatives of `_section_density` at z.

    Returns ``(e0, vb, wb, tau, n_ax, m_lag, m_flap, kl_v, kl_w, kl_p, kf_v, kf_w, kf_p)``:
    axial strain, curvatures in the principal axes, twist rate plus v'' w', axial force (N),
    bending moments (N m), and the first derivatives of the lag and flap curvatures with
    respect to v'', w'' and phi.
    """
    return _section_terms_trig(z, props, np.cos(theta_t), np.sin(theta_t))


@numba.njit(**JIT)
def _section_terms_trig(z, props, ct, st):
    """`_section_terms` with ``ct, st`` = cos, sin of the pretwist theta_t given."""
    ea, ei_flap, ei_lag, ea_ka2 = props[0], props[1], props[2], props[4]
    up, vp, vpp, wp, wpp, ph, php = z[1], z[3], z[4], z[6], z[7], z[8], z[9]
    e0 = up + 0.5 * (vp * vp + wp * wp)
    vb = ct * vpp + st * wpp
    wb = -st * vpp + ct * wpp
    c = 1.0 - 0.5 * ph * ph
    k_lag = vb * c + wb * ph
    k_flap = -vb * ph + wb * c
    tau = php + vpp * wp
    m_lag = ei_lag * k_lag  # bending moments (N m)
    m_flap = ei_flap * k_flap
    n_ax = ea * e0 + 0.5 * ea_ka2 * php * php  # dU'/de0 (N)
    kl_v = c * ct - ph * st
    kl_w = c * st + ph * ct
    kl_p = -ph * vb + wb
    kf_v = -ph * ct - c * st
    kf_w = -ph * st + c * ct
    kf_p = -vb - ph * wb
    return e0, vb, wb, tau, n_ax, m_lag, m_flap, kl_v, kl_w, kl_p, kf_v, kf_w, kf_p


@numba.njit(**JIT)
def _fill_gradient(
    z, props, e0, tau, n_ax, m_lag, m_flap, kl_v, kl_w, kl_p, kf_v, kf_w, kf_p, g_out
):
    """g_out (10,) = dU'/dz from the terms of `_section_terms`."""
    gj, ea_ka2 = props[3], props[4]
    vp, vpp, wp, php = z[3], z[4], z[6], z[9]
    IU, IV, IVV, IW, IWW, IP, IPP = 1, 3, 4, 6, 7, 8, 9
    t_q = gj * tau  # torque (N m)
    g_out[:] = 0.0
    g_out[IU] = n_ax
    g_out[IV] = n_ax * vp
    g_out[IVV] = m_lag * kl_v + m_flap * kf_v + t_q * wp
    g_out[IW] = n_ax * wp + t_q * vpp
    g_out[IWW] = m_lag * kl_w + m_flap * kf_w
    g_out[IP] = m_lag * kl_p + m_flap * kf_p
    g_out[IPP] = ea_ka2 * e0 * php + t_q


@numba.njit(**JIT)
def _element_elastic_force(q_e, S_g, wl_g, props, theta_t, f_out, z, g):
    """f_E of `_element_elastic` alone (no tangent; the same floating-point operations for f).

    Parameters
    ----------
    q_e : ndarray, shape (15,)
        Element DOFs (m, rad).
    S_g : ndarray, shape (n_gauss, 10, 15)
        Shape matrices at the Gauss points (`_shape_matrix` of each ``gauss_xi``).
    wl_g : ndarray, shape (n_gauss,)
        Gauss weights times the element length, ``gauss_w * length`` (m).
    props, theta_t : as in `_element_elastic`.
    f_out : ndarray, shape (15,)
        Overwritten with f_E (N, N m).
    z, g : ndarray, shape (10,)
        Scratch (local variables, section gradient).
    """
    f_out[:] = 0.0
    for k in range(S_g.shape[0]):
        t = theta_t[k]
        _add_point_force(q_e, S_g[k], wl_g[k], props[k], np.cos(t), np.sin(t), f_out, z, g)


@numba.njit(inline="always", **JIT)
def _element_elastic_force_trig(q_e, S_g, wl_g, props, trig, f_out, z, g):
    """`_element_elastic_force` with the pretwist given as ``trig`` (n_gauss, 2): cos, sin
    of theta_t at each Gauss point (the same floating-point operations, no trigonometry)."""
    f_out[:] = 0.0
    for k in range(S_g.shape[0]):
        _add_point_force(q_e, S_g[k], wl_g[k], props[k], trig[k, 0], trig[k, 1], f_out, z, g)


@numba.njit(inline="always", **JIT)
def _add_point_force(q_e, S, wl, props, ct, st, f_out, z, g):
    """f_out += wl S^T dU'/dz at one Gauss point with shape matrix S (10, 15).

    Only the active rows (`_ACTIVE`: the variables U' depends on) of z = S q_e are formed;
    ``z`` and ``g`` (10,) are scratch, their inactive entries are not used.
    """
    # the rows of _ACTIVE over their columns (_ROW_START, _ROW_COUNT), unrolled, summed in order
    z[1] = S[1, 0] * q_e[0] + S[1, 1] * q_e[1] + S[1, 2] * q_e[2] + S[1, 3] * q_e[3]
    for i in (3, 4):
        z[i] = S[i, 4] * q_e[4] + S[i, 5] * q_e[5] + S[i, 6] * q_e[6] + S[i, 7] * q_e[7]
    for i in (6, 7):
        z[i] = S[i, 8] * q_e[8] + S[i, 9] * q_e[9] + S[i, 10] * q_e[10] + S[i, 11] * q_e[11]
    for i in (8, 9):
        z[i] = S[i, 12] * q_e[12] + S[i, 13] * q_e[13] + S[i, 14] * q_e[14]
    e0, _, _, tau, n_ax, m_lag, m_flap, kl_v, kl_w, kl_p, kf_v, kf_w, kf_p = _section_terms_trig(
        z, props, ct, st
    )
    _fill_gradient(z, props, e0, tau, n_ax, m_lag, m_flap, kl_v, kl_w, kl_p, kf_v, kf_w, kf_p, g)
    g1 = wl * g[1]
    for a in range(4):
        f_out[a] += g1 * S[1, a]
    g3, g4 = wl * g[3], wl * g[4]
    for a in range(4, 8):
        f_out[a] += g3 * S[3, a]
        f_out[a] += g4 * S[4, a]
    g6, g7 = wl * g[6], wl * g[7]
    for a in range(8, 12):
        f_out[a] += g6 * S[6, a]
        f_out[a] += g7 * S[7, a]
    g8, g9 = wl * g[8], wl * g[9]
    for a in range(12, 15):
        f_out[a] += g8 * S[8, a]
        f_out[a] += g9 * S[9, a]


@numba.njit(**JIT)
def _element_energy(q_e, length, gauss_xi, gauss_w, props, theta_t, work):
    """Element elastic energy U (J); arguments as in `_element_elastic`. No allocation."""
    S = work[:, :N_DOF]
    z = work[:, N_DOF + N_VAR + 1]
    energy = 0.0
    for k in range(gauss_xi.shape[0]):
        _shape_matrix(gauss_xi[k], length, S)
        _local_vars(S, q_e, z)
        energy += gauss_w[k] * length * _section_energy(z, props[k], theta_t[k])
    return energy


# ---------------------------------------------------------------------------- Python wrappers
def element_work() -> np.ndarray:
    """Allocate the scratch array of the element kernels, shape `WORK_SHAPE` (10, 27)."""
    return np.zeros(WORK_SHAPE)


def shape_matrix(xi: float, length: float) -> np.ndarray:
    """Shape-function matrix mapping q_e to the local kinematic variables.

    Parameters
    ----------
    xi : float
        Element coordinate (x - x_start) / L, in [0, 1] (extrapolation outside is allowed).
    length : float
        Element length L (m), > 0.

    Returns
    -------
    S : ndarray, shape (10, 15)
        ``S @ q_e = [u, u', v, v', v'', w, w', w'', phi, phi']`` (m, -, m, -, 1/m, m, -, 1/m,
        rad, rad/m), derivatives d/dx.
    """
    _check_length(length)
    S = np.zeros((N_VAR, N_DOF))
    _shape_matrix(float(xi), float(length), S)
    return S


def element_gauss_points(
    x_start: float, length: float, n_gauss: int = DEFAULT_N_GAUSS
) -> tuple[np.ndarray, np.ndarray]:
    """Span stations (m) and weights (m) of the element quadrature.

    Evaluate the section properties and the pretwist at the returned stations to build the
    ``props`` and ``theta_t`` arguments of `element_elastic`.

    Returns
    -------
    x : ndarray, shape (n_gauss,)
        ``x_start + L * xi_k`` (m).
    w : ndarray, shape (n_gauss,)
        ``L * w_k`` (m), so that ``integral f dx ~= sum(w * f(x))`` over the element.
    """
    _check_length(length)
    xi, w = gauss_legendre(n_gauss)
    return x_start + length * xi, length * w


def element_elastic(
    q_e: np.ndarray, length: float, props: np.ndarray, theta_t: float | np.ndarray = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Elastic generalized force and tangent stiffness of one element (Eq. 4).

    Parameters
    ----------
    q_e : array_like, shape (15,)
        Element DOFs (m, rad).
    length : float
        Element length L (m), > 0.
    props : array_like, shape (n_gauss, 5) or (5,)
        Section properties at the Gauss points of `element_gauss_points` (``n_gauss`` points),
        columns `PROPS_COLUMNS` = EA (N), EI_flap, EI_lag, GJ, EA k_A^2 (N m^2); a single row
        means uniform properties with `DEFAULT_N_GAUSS` points. With 4 columns (no EA k_A^2)
        the trapeze stiffness is 0.
    theta_t : float or array_like, shape (n_gauss,)
        Pretwist at the Gauss points (rad).

    Returns
    -------
    f_E : ndarray, shape (15,)
        dU/dq_e (N for displacement DOFs, N m for slope and twist DOFs).
    K_E : ndarray, shape (15, 15)
        d f_E / d q_e, symmetric.
    """
    q, props_arr, theta_arr, xi, w = _validate(q_e, length, props, theta_t)
    f = np.zeros(N_DOF)
    K = np.zeros((N_DOF, N_DOF))
    _element_elastic(q, float(length), xi, w, props_arr, theta_arr, f, K, element_work())
    return f, K


def element_energy(
    q_e: np.ndarray, length: float, props: np.ndarray, theta_t: float | np.ndarray = 0.0
) -> float:
    """Elastic energy U (J) of one element; arguments as in `element_elastic`."""
    q, props_arr, theta_arr, xi, w = _validate(q_e, length, props, theta_t)
    return float(_element_energy(q, float(length), xi, w, props_arr, theta_arr, element_work()))


def section_energy_density(
    z: np.ndarray, props: np.ndarray, theta_t: float = 0.0
) -> tuple[float, np.ndarray, np.ndarray]:
    """Elastic energy per unit length and its derivatives with respect to the local variables.

    Parameters
    ----------
    z : array_like, shape (10,)
        [u, u', v, v', v'', w, w', w'', phi, phi'] (SI, derivatives d/dx).
    props : array_like, shape (5,)
        Section properties, columns `PROPS_COLUMNS`.
    theta_t : float
        Pretwist (rad).

    Returns
    -------
    energy : float
        U' (J/m).
    g : ndarray, shape (10,)
        dU'/dz.
    H : ndarray, shape (10, 10)
        d^2 U' / dz^2, symmetric.
    """
    z_arr = _as_finite(z, (N_VAR,), "z")
    p_arr = _as_finite(props, (N_PROPS,), "props")
    _check_props(p_arr)
    g = np.zeros(N_VAR)
    H = np.zeros((N_VAR, N_VAR))
    energy = _section_density(z_arr, p_arr, float(theta_t), g, H)
    return float(energy), g, H


# ------------------------------------------------------------------------------- validation
def _check_length(length: float) -> None:
    if not (np.isfinite(length) and length > 0.0):
        raise ValueError(f"element length must be finite and > 0 m, got {length!r}")


def _as_finite(a: object, shape: tuple[int, ...], name: str) -> np.ndarray:
    arr = np.ascontiguousarray(a, dtype=np.float64)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def _check_props(props: np.ndarray) -> None:
    if np.any(props < 0.0):
        raise ValueError(f"section properties {PROPS_COLUMNS} must be >= 0")


def _validate(q_e, length, props, theta_t):
    _check_length(length)
    q = _as_finite(q_e, (N_DOF,), "q_e")
    p = np.asarray(props, dtype=np.float64)
    if p.ndim == 1:
        p = np.tile(p, (DEFAULT_N_GAUSS, 1))
    if p.ndim == 2 and p.shape[1] == N_PROPS - 1:  # no trapeze column: EA k_A^2 = 0
        p = np.concatenate([p, np.zeros((p.shape[0], 1))], axis=1)
    if p.ndim != 2 or p.shape[1] != N_PROPS or p.shape[0] < 1:
        raise ValueError(f"props must have shape (n_gauss, {N_PROPS}) or ({N_PROPS},)")
    p = _as_finite(p, p.shape, "props")
    _check_props(p)
    n_gauss = p.shape[0]
    th = np.ascontiguousarray(np.broadcast_to(np.asarray(theta_t, dtype=np.float64), (n_gauss,)))
    th = _as_finite(th, (n_gauss,), "theta_t")
    xi, w = gauss_legendre(n_gauss)
    return q, p, th, xi, w
