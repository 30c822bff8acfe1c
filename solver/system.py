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
    section_inertia_residual_kernel,
)
from solver._jit import JIT
from solver.dofs import DofMap, build_dof_map
from solver.inertia import point_mass_inertia_kernel
from solver.params import BladeModel
from solver.structure.element import (
    N_DOF,
    N_VAR,
    _element_elastic,
    _element_elastic_force,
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
def _accumulate(J, n_z, wl, fz, Mz, Cz, Kz, tangents, f_loc, M_loc, C_loc, K_loc, T):
    """f_loc += wl J^T fz; X_loc += J^T (wl Xz J) over the nonzero blocks of J only.

    Row i of J (n_z, n_loc) is nonzero in columns _J_COL0[i] .. _J_COL0[i] + _J_NCOL[i] - 1.
    The tangents go in two stages through the scratch T (3, >= n_z, >= n_loc): T_x = wl Xz J,
    then X_loc += J^T T_x (about 3 n_z n_loc flops per matrix instead of (nnz J)^2).
    """
    for i in range(n_z):
        fi = wl * fz[i]
        if fi != 0.0:
            for a in range(_J_COL0[i], _J_COL0[i] + _J_NCOL[i]):
                f_loc[a] += fi * J[i, a]
    if not tangents:
        return
    n_loc = J.shape[1]
    for i in range(n_z):
        for b in range(n_loc):
            T[0, i, b] = 0.0
            T[1, i, b] = 0.0
            T[2, i, b] = 0.0
        for j in range(n_z):
            m = wl * Mz[i, j]
            c = wl * Cz[i, j]
            k = wl * Kz[i, j]
            for b in range(_J_COL0[j], _J_COL0[j] + _J_NCOL[j]):
                jb = J[j, b]
                T[0, i, b] += m * jb
                T[1, i, b] += c * jb
                T[2, i, b] += k * jb
    for i in range(n_z):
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
    """Add elastic and inertial contributions of all elements (and the absorber mass)."""
    n_el = emap.shape[0]
    for h in range(3):
        loc_idx[h] = hinge_idx[h]
    for e in range(n_el):
        for a in range(N_DOF):
            loc_idx[3 + a] = emap[e, a]
        _gather(q, loc_idx[:18], loc)
        _gather(qd, loc_idx[:18], loc_d)
        _gather(qdd, loc_idx[:18], loc_dd)
        # hinge variables of the section: precone and the swashplate pitch are added
        loc[0] += precone
        loc[2] += th_p
        loc_d[2] += th_p_d
        loc_dd[2] += th_p_dd
        f_loc[:18] = 0.0
        if tangents:
            M_loc[:18, :18] = 0.0
            C_loc[:18, :18] = 0.0
            K_loc[:18, :18] = 0.0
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
            Jg = in_J[e, g]  # _z_jacobian of the Gauss point, precomputed
            _z_from_local(Jg, loc, 9, z)
            _z_from_local(Jg, loc_d, 9, zd)
            _z_from_local(Jg, loc_dd, 9, zdd)
            p = in_props[e, g]
            if tangents:
                section_inertia_kernel(
                    z[:9], zd[:9], zdd[:9], in_x[e, g], d_of, d_fl, d_lp, in_twist[e, g],
                    p[0], p[1], p[2], p[3], p[4], p[5], Omega, Omega_dot,
                    fz[:9], Mz[:9, :9], Cz[:9, :9], Kz[:9, :9],
                )  # fmt: skip
            else:
                section_inertia_residual_kernel(
                    z[:9], zd[:9], zdd[:9], in_x[e, g], d_of, d_fl, d_lp, in_twist[e, g],
                    p[0], p[1], p[2], p[3], p[4], p[5], Omega, Omega_dot, fz[:9],
                )  # fmt: skip
            _accumulate(
                Jg, 9, in_w[g] * length, fz, Mz, Cz, Kz, tangents,
                f_loc, M_loc, C_loc, K_loc, T,
            )  # fmt: skip
        # the absorber mass, Eq. 14 (its element's DOFs plus y_a)
        if e == ab_elem:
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
        e = pm_elem[p]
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
        absorber (see :func:`solver.modes.structural_damping_matrix`); an empty array means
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
            from solver.modes import structural_damping_matrix

            structural_damping = structural_damping_matrix(model, self.dofs)
        elif structural_damping.size == 0:  # explicitly none
            structural_damping = np.zeros((self.n_dof, self.n_dof))
        if structural_damping.shape != (self.n_dof, self.n_dof):
            raise ValueError(
                f"structural_damping must have shape {(self.n_dof, self.n_dof)}, "
                f"got {structural_damping.shape}"
            )
        self.structural_damping = np.ascontiguousarray(structural_damping, dtype=np.float64)
        self._has_structural_damping = bool(np.any(self.structural_damping))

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
        self._in_props = in_props.reshape(n_el, n_inertia, 6).copy()
        self._in_twist = in_twist.reshape(n_el, n_inertia).copy()
        self._in_x = x_in.copy()
        self._in_S = np.zeros((n_el, n_inertia, N_VAR, N_DOF))
        for e in range(n_el):
            for g in range(n_inertia):
                _shape_matrix(float(in_xi[g]), length, self._in_S[e, g])
        self._in_J = np.zeros((n_el, n_inertia, 9, 18))  # dz/d[hinges, q_e] per Gauss point
        for e in range(n_el):
            for g in range(n_inertia):
                _z_jacobian(self._in_S[e, g], self._in_J[e, g])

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
        self._applied = np.zeros(n)
        self._damping_force = np.zeros(n)
        self._dummy = np.zeros((1, 1))
        self._tangent_scratch: np.ndarray | None = None

    # --- inputs ------------------------------------------------------------------------------
    def azimuth(self, t: float) -> float:
        """Blade azimuth psi (rad) at time t (s): psi_0 + Omega (t - t_0), unwrapped."""
        return self._psi0 + self.rotor_speed_rad_s * (t - self._t0)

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
        psi = self.azimuth(t)
        cs, sn = math.cos(psi), math.sin(psi)
        a, b = c.lateral_cyclic_rad, c.longitudinal_cyclic_rad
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
            M[:, :] = 0.0  # type: ignore[index]
            C[:, :] = 0.0  # type: ignore[index]
            K[:, :] = 0.0  # type: ignore[index]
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
                    K[i, i] += self._hinge_k[h]  # type: ignore[index]
                    C[i, i] += self._hinge_c[h]  # type: ignore[index]
        ia = self.dofs.absorber_index
        if ia >= 0:
            r_out[ia] += (
                self.absorber_stiffness_n_m * q[ia] + self.absorber_damping_ns_m * q_dot[ia]
            )
            if tangents:
                K[ia, ia] += self.absorber_stiffness_n_m  # type: ignore[index]
                C[ia, ia] += self.absorber_damping_ns_m  # type: ignore[index]
        if self._has_structural_damping:
            np.dot(self.structural_damping, q_dot, out=self._damping_force)
            r_out += self._damping_force
            if tangents:
                C += self.structural_damping  # type: ignore[operator]
        if self.applied_force is not None:
            self._applied[:] = 0.0
            self.applied_force(t, self._applied)
            r_out -= self._applied

    # --- outputs -----------------------------------------------------------------------------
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
