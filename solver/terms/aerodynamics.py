"""Aerodynamic force term -Q_A: quasi-steady strip theory from the table (paper Eq. 11-13).

At each Gauss point of each element (the inertial term's points) the pitch-axis point of the
section (``eta = zeta_s = 0``) moves with the absolute velocity ``V`` of
`solver.kinematics.pitch_axis_kinematics` (rotating-frame components). The air moves with

    V_air = Omega R [(-mu, 0, -mu tan(alpha_s)) + lambda_i n_tpp]
            (shaft frame: x forward, y starboard, z down),
    lambda_i = lambda_0 + r (lambda_1s sin psi + lambda_1c cos psi),

the free stream (advance ratio mu, shaft angle alpha_s positive aft) and the induced inflow
in the sign convention of `solver.aero.inflow` (positive down through the disk, tip-speed
units, r the undeformed radius of the point over R) along the downward normal of the
tip-path plane, ``n_tpp = T_tps^T e_3`` (the third row of `solver.kinematics.T_tps`, an input:
(0, 0, 1) when the tip-path plane is the shaft plane). This is Eq. 11: the air velocity
``(-mu_1, -mu_2, lambda - mu_3)`` in tip-path-plane axes, ``T_tps^T`` of it in the shaft
frame, with the free stream's part written directly in the shaft frame. The velocity relative
to the air, ``W = V - T_rs(psi) V_air``, has the components ``u_t = E_1 . W`` (along the
deformed chord, toward the leading edge) and ``u_p = E_2 . W`` (along the section normal) in
the deformed section axes E (`solver.kinematics.section_frame`); the spanwise one does not
enter (2-D strip theory). `solver.aero.section.section_loads` gives the lift and drag per unit
span ``F = F_t E_1 + F_p E_2`` and the quarter-chord moment ``M_qc`` about the beam axis E_0.
The aerodynamic centre (the quarter chord) sits ``e`` ahead of the pitch axis (model
parameter ``aerodynamic_center_offset_m``, default 0: the pitch axis at the quarter chord),
so the moment about the pitch axis is ``M = M_qc + e F_p``. Eq. 13 with ``R_s`` the
pitch-axis point and the virtual rotation about E_0, ``delta a . E_0 = delta E_1 . E_2``:

    Q_A,i = int (F . dR_s/dq_i + M dE_1/dq_i . E_2) dl,      r -= Q_A

(``docs/solver-conventions.md``). Tangents: ``M = 0``, ``C = -dQ_A/dq_dot`` (through the
section velocities: the aerodynamic damping), ``K = -dQ_A/dq`` (the velocities, the axes the
loads act along, and the second derivatives of R_s and E_1 of
`solver._inertia_generated.aero_geometry_hessian_kernel`). The table's derivatives are those
of its bilinear interpolant (`solver.aero.airfoil`). Points inside the root cut-out
(``aerodynamic_root_cutout_m``, a radius from the hub centre) carry no load.

The term acts only on a model with ``aerodynamics_enabled`` (off by default). Its inputs,
written between steps (`solver.system.BladeSystem.term_array`, slot `INPUTS`): air density,
speed of sound, advance ratio, shaft angle, the three inflow states and the tip-path-plane
normal (`solver.aero.coupling` writes the last two). Reads the step block: azimuth, pitch,
rotor speed. Units: N, N m.

Every evaluation (residual, or residual and tangents) also leaves the blade's share of the
rotor forcing of the inflow in the slot `DISK`: the thrust ``T_b = int F_up dl`` (N, along
the shaft, up) and its first moment ``M_b = int (r_x / R) F_up dl`` (N, r_x the undeformed
radius of the point) of the loads it evaluated (the last evaluation of a step is at the
accepted iterate or at the one before its last correction, within the step's Newton
tolerance).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from solver._inertia_generated import (
    aero_geometry_hessian_kernel,
    aero_residual_kinematics_kernel,
    pitch_axis_kernel,
    section_frame_kernel,
)
from solver._jit import JIT, JIT_NO_REFCOUNT
from solver.aero.airfoil import load_airfoil
from solver.aero.section import (
    SPEED_OF_SOUND_M_S,
    pack_airfoil,
    section_loads,
    section_loads_values,
)
from solver.structure.element import N_DOF, N_VAR, _shape_matrix
from solver.structure.quadrature import gauss_legendre
from solver.terms._packing import (
    STEP_AZIMUTH,
    STEP_OMEGA,
    STEP_PITCH,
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
    scatter_force,
    z_from_local,
    z_jacobian,
)

# The packed data of this term (its slots): pack() fills them, the kernels read them.
GEOMETRY = 0  # (8,) precone (rad), d_of, d_fl, d_lp, R, root offset, chord, ac offset (m)
WEIGHT = 1  # (n_el, g) Gauss weight times element length (m), 0 inside the root cut-out
STATION = 2  # (n_el, g) span station x of each Gauss point (m)
JACOBIAN = 3  # (g, 9, 18) dz/d[hinges, q_e] at each Gauss point
TWIST = 4  # (n_el, g) pretwist (rad)
AIRFOIL = 5  # (n,) the table, `solver.aero.section.pack_airfoil`
INPUTS = 6  # (10,) written between steps: the `INPUT_*` entries below
HINGE_DOFS = 7  # int (3,): global index of beta, zeta, theta_h (-1: locked)
ELEMENT_DOFS = 8  # int (n_el, 15)
LOCAL = 9  # work (2, 19): the element's local values and rates (residual kernel)
Z = 10  # work (2, 10): z, z_dot of a section
F_Z = 11  # work (10,): the section force
X_Z = 12  # work (3, 10, 10): the section M (zero), C, K
F_LOCAL = 13  # work (19,)
T = 14  # work (3, 10, 19): `accumulate`'s scratch
LOCAL_DOFS = 15  # int work (19,)
KIN = 16  # work (8, 9): pos, vel (rows 0, 1: first 3), dpos/dz (rows 2-4), dvel/dz (5-7)
FRAME = 17  # work (3, 3, 9): dE/dz of the section axes
LOADS = 18  # work (9,): `section_loads`
HESSIAN = 19  # work (9, 9): `aero_geometry_hessian_kernel`
VEC = 20  # work (4, 9): du_t/dz, du_p/dz, du_t/dz_dot, du_p/dz_dot
FORCE = 21  # work (3,): F in rotating components
AXES = 22  # work (3, 3): the section axes E (rows)
DISK = 23  # (2,) written by the residual: T_b (N), M_b (N) (module docstring)

# entries of INPUTS
INPUT_DENSITY, INPUT_SPEED_OF_SOUND, INPUT_ADVANCE_RATIO, INPUT_SHAFT_ANGLE = 0, 1, 2, 3
INPUT_LAMBDA_0, INPUT_LAMBDA_1S, INPUT_LAMBDA_1C = 4, 5, 6
INPUT_TPP_NORMAL = 7  # 7, 8, 9: n_tpp (shaft frame, -)
N_INPUTS = 10
DEFAULT_DENSITY_KG_M3 = 1.225
"""Air density of the term until an input is written (sea level, ISA)."""

ELEMENT_TERM = True

N_GAUSS = 4
"""Gauss points per element of the air loads (the term's own count, not the inertia's)."""


def pack(setup: TermSetup) -> dict[int, np.ndarray] | None:
    """The Gauss points, pretwist, geometry and table of ``setup.model``; None unless the
    model has ``aerodynamics_enabled``."""
    model, length = setup.model, setup.element_length_m
    if not model.aerodynamics_enabled:
        return None
    n_el, g = model.n_elements, N_GAUSS
    xi, w = gauss_legendre(g)
    x = setup.x_start[:, None] + length * xi[None, :]
    _, _, twist = setup.section_rows(x.ravel())
    jacobian = np.zeros((g, 9, 18))
    shape = np.zeros((N_VAR, N_DOF))
    for k in range(g):
        _shape_matrix(float(xi[k]), length, shape)
        z_jacobian(shape, jacobian[k])
    h = model.hinges
    root = h.root_offset_m
    weight = np.where(root + x >= model.aerodynamic_root_cutout_m, length * w[None, :], 0.0)
    inputs = np.zeros(N_INPUTS)
    inputs[INPUT_DENSITY] = DEFAULT_DENSITY_KG_M3
    inputs[INPUT_SPEED_OF_SOUND] = SPEED_OF_SOUND_M_S
    inputs[INPUT_TPP_NORMAL + 2] = 1.0
    geometry = [
        h.precone_rad, h.d_of_m, h.d_fl_m, h.d_lp_m, model.rotor.radius_m, root,
        model.rotor.chord_m, model.aerodynamic_center_offset_m,
    ]  # fmt: skip
    return {
        GEOMETRY: np.array(geometry),
        WEIGHT: weight,
        STATION: x,
        JACOBIAN: jacobian,
        TWIST: twist.reshape(n_el, g),
        AIRFOIL: pack_airfoil(load_airfoil(model.airfoil)),
        INPUTS: inputs,
        HINGE_DOFS: np.asarray(setup.dofs.hinge_index, dtype=np.int64),
        ELEMENT_DOFS: np.asarray(setup.dofs.element_dofs, dtype=np.int64),
        LOCAL: np.zeros((2, 19)),
        Z: np.zeros((2, 10)),
        F_Z: np.zeros(10),
        X_Z: np.zeros((3, 10, 10)),
        F_LOCAL: np.zeros(19),
        T: np.zeros((3, 10, 19)),
        LOCAL_DOFS: np.zeros(19, dtype=np.int64),
        KIN: np.zeros((8, 9)),
        FRAME: np.zeros((3, 3, 9)),
        LOADS: np.zeros(9),
        HESSIAN: np.zeros((9, 9)),
        VEC: np.zeros((4, 9)),
        FORCE: np.zeros(3),
        AXES: np.zeros((3, 3)),
        DISK: np.zeros(2),
    }


@numba.njit(**JIT)
def air_velocity(geometry, inputs, psi, Omega):  # pragma: no cover - numba
    """The air's velocity in rotating components (m/s), ``T_rs(psi) V_air`` (module
    docstring), as ``A + (r / R) B``, r the undeformed radius of the point: the tuple
    ``(A_x, A_y, A_z, B_x, B_y, B_z)`` for one azimuth (psi and the inputs are the same at
    every point of a residual, so the trigonometry is done once)."""
    vr = Omega * geometry[4]
    mu = inputs[INPUT_ADVANCE_RATIO]
    c, s = math.cos(psi), math.sin(psi)
    lam_0 = inputs[INPUT_LAMBDA_0]
    lam_1 = inputs[INPUT_LAMBDA_1S] * s + inputs[INPUT_LAMBDA_1C] * c  # lambda_i = lam_0 + r lam_1
    n = INPUT_TPP_NORMAL
    ax = vr * (lam_0 * inputs[n] - mu)
    ay = vr * lam_0 * inputs[n + 1]
    az = vr * (lam_0 * inputs[n + 2] - mu * math.tan(inputs[INPUT_SHAFT_ANGLE]))
    bx, by, bz = vr * lam_1 * inputs[n], vr * lam_1 * inputs[n + 1], vr * lam_1 * inputs[n + 2]
    # T_rs rows: rotating x = (-c, s, 0), y = (s, c, 0), z = (0, 0, -1) in the shaft frame
    return s * ay - c * ax, s * ax + c * ay, -az, s * by - c * bx, s * bx + c * by, -bz


@numba.njit(inline="always", **JIT)
def _section_residual(
    z, zd, x, theta_t, geometry, inputs, airfoil, air, Omega, vel, E, dpos, G, fz
):  # fmt: skip  # pragma: no cover - numba
    """`section_force` without tangents: fz[:9] = -Q_A per unit span, and the force F per
    unit span (rotating components, N/m) returned. ``vel`` (3,), ``E`` (3, 3), ``dpos`` (3,
    9), ``G`` (9,) are work arrays the caller made once (no array views per point: their
    reference counts were a third of the residual's time)."""
    chord, e_ac = geometry[6], geometry[7]
    aero_residual_kinematics_kernel(
        z, zd, x, geometry[1], geometry[2], geometry[3], theta_t, Omega, vel, E, dpos, G
    )
    r = (geometry[5] + x) / geometry[4]
    w0 = vel[0] - (air[0] + r * air[3])
    w1 = vel[1] - (air[1] + r * air[4])
    w2 = vel[2] - (air[2] + r * air[5])
    u_t = E[1, 0] * w0 + E[1, 1] * w1 + E[1, 2] * w2
    u_p = E[2, 0] * w0 + E[2, 1] * w1 + E[2, 2] * w2
    ft, fp, m_qc = section_loads_values(
        u_t, u_p, inputs[INPUT_DENSITY], chord, inputs[INPUT_SPEED_OF_SOUND], airfoil
    )
    m_pa = m_qc + e_ac * fp
    f0 = ft * E[1, 0] + fp * E[2, 0]
    f1 = ft * E[1, 1] + fp * E[2, 1]
    f2 = ft * E[1, 2] + fp * E[2, 2]
    for j in range(9):
        fz[j] = -(f0 * dpos[0, j] + f1 * dpos[1, j] + f2 * dpos[2, j] + m_pa * G[j])
    return f0, f1, f2


@numba.njit(inline="always", **JIT)
def section_force(
    z, zd, x, theta_t, geometry, inputs, airfoil, air, Omega, tangents,
    kin, E, dE, loads, hessian, vec, force, fz, Xz,
):  # fmt: skip  # pragma: no cover - numba
    """fz[:9] = -Q_A per unit span of the section (N, N m per m) and, with ``tangents``,
    Xz[1] = its C and Xz[2] its K (9 x 9, per unit span); Xz[0] (M) is left alone (zero).
    ``air``: `air_velocity` at the azimuth. The work arrays: kin (8, 9), E (3, 3), dE (3, 3,
    9), loads (9,: with ``tangents`` only), hessian (9, 9), vec (4, 9), force (3,). Inlined
    into its callers at the numba-IR level (the call of its 18 arguments was a sixth of the
    residual's time per point)."""
    d_of, d_fl, d_lp = geometry[1], geometry[2], geometry[3]
    chord, e_ac = geometry[6], geometry[7]
    pos, vel = kin[0, :3], kin[1, :3]
    dpos, dvel = kin[2:5], kin[5:8]
    G = vec[0]  # dE_1/dz . E_2 (rows 1-3 of vec: the tangents' velocity derivatives)
    if not tangents:
        force[0], force[1], force[2] = _section_residual(
            z, zd, x, theta_t, geometry, inputs, airfoil, air, Omega, vel, E, dpos, G, fz
        )
        return
    pitch_axis_kernel(z, zd, x, d_of, d_fl, d_lp, Omega, pos, vel, dpos, dvel)
    section_frame_kernel(z, theta_t, E, dE)
    for j in range(9):
        G[j] = dE[1, 0, j] * E[2, 0] + dE[1, 1, j] * E[2, 1] + dE[1, 2, j] * E[2, 2]
    r = (geometry[5] + x) / geometry[4]
    w0 = vel[0] - (air[0] + r * air[3])
    w1 = vel[1] - (air[1] + r * air[4])
    w2 = vel[2] - (air[2] + r * air[5])
    u_t = E[1, 0] * w0 + E[1, 1] * w1 + E[1, 2] * w2
    u_p = E[2, 0] * w0 + E[2, 1] * w1 + E[2, 2] * w2
    section_loads(
        u_t, u_p, inputs[INPUT_DENSITY], chord, inputs[INPUT_SPEED_OF_SOUND], airfoil, loads
    )
    ft, fp = loads[0], loads[1]
    m_pa = loads[2] + e_ac * fp
    for c in range(3):
        force[c] = ft * E[1, c] + fp * E[2, c]
    for j in range(9):
        s = force[0] * dpos[0, j] + force[1] * dpos[1, j] + force[2] * dpos[2, j]
        fz[j] = -(s + m_pa * G[j])
    # section velocities: d/dz and d/dz_dot (into vec, over G: fz is done)
    for j in range(9):
        a_t = 0.0
        a_p = 0.0
        b_t = 0.0
        b_p = 0.0
        for c in range(3):
            wc = w0 if c == 0 else (w1 if c == 1 else w2)
            a_t += dE[1, c, j] * wc + E[1, c] * dvel[c, j]
            a_p += dE[2, c, j] * wc + E[2, c] * dvel[c, j]
            b_t += E[1, c] * dpos[c, j]
            b_p += E[2, c] * dpos[c, j]
        vec[0, j], vec[1, j], vec[2, j], vec[3, j] = a_t, a_p, b_t, b_p
    aero_geometry_hessian_kernel(z, x, d_of, d_fl, d_lp, theta_t, force, m_pa, hessian)
    C, K = Xz[1], Xz[2]
    for k in range(9):
        # z_dot_k: only the loads' magnitudes change
        dft = loads[3] * vec[2, k] + loads[4] * vec[3, k]
        dfp = loads[5] * vec[2, k] + loads[6] * vec[3, k]
        dm = loads[7] * vec[2, k] + loads[8] * vec[3, k] + e_ac * dfp
        # z_k: the magnitudes, and the axes they act along
        kft = loads[3] * vec[0, k] + loads[4] * vec[1, k]
        kfp = loads[5] * vec[0, k] + loads[6] * vec[1, k]
        km = loads[7] * vec[0, k] + loads[8] * vec[1, k] + e_ac * kfp
        for j in range(9):
            sc = 0.0
            sk = 0.0
            g = 0.0
            for c in range(3):
                sc += (dft * E[1, c] + dfp * E[2, c]) * dpos[c, j]
                sk += (kft * E[1, c] + kfp * E[2, c] + ft * dE[1, c, k] + fp * dE[2, c, k]) * dpos[
                    c, j
                ]
                g += dE[1, c, j] * E[2, c]
            C[j, k] = -(sc + dm * g)
            K[j, k] = -(sk + km * g + hessian[j, k])


@numba.njit(**JIT_NO_REFCOUNT)
def residual(f, i, step, q, qd, qdd, r):  # pragma: no cover - numba
    """r -= Q_A of the air loads on the blade (N, N m).

    Compiled without numba's reference counting (``_nrt=False``): it allocates nothing, and
    every array it touches is a view of its arguments, which the caller holds; with the
    counting, the views passed to the kernels of each Gauss point cost 12 atomic
    increments and as many decrements a point, 40 % of this kernel's time. (An allocation
    added here fails to compile, it does not leak.)"""
    geometry, inputs = floats_1d(f, i, GEOMETRY), floats_1d(f, i, INPUTS)
    precone = geometry[0]
    in_wl, in_x = floats_2d(f, i, WEIGHT), floats_2d(f, i, STATION)
    in_J, in_twist = floats_3d(f, i, JACOBIAN), floats_2d(f, i, TWIST)
    airfoil = floats_1d(f, i, AIRFOIL)
    hinge_idx, emap = ints_1d(i, HINGE_DOFS), ints_2d(i, ELEMENT_DOFS)
    local, zs = floats_2d(f, i, LOCAL), floats_2d(f, i, Z)
    loc, loc_d = local[0], local[1]
    z, zd = zs[0], zs[1]
    fz, f_loc, loc_idx = floats_1d(f, i, F_Z), floats_1d(f, i, F_LOCAL), ints_1d(i, LOCAL_DOFS)
    kin, E, vec = floats_2d(f, i, KIN), floats_2d(f, i, AXES), floats_2d(f, i, VEC)
    vel, dpos, G = kin[1, :3], kin[2:5], vec[0]  # made once: no views in the loop
    psi, Omega = step[STEP_AZIMUTH], step[STEP_OMEGA]
    air = air_velocity(geometry, inputs, psi, Omega)
    i0 = 3 if hinge_idx[0] < 0 and hinge_idx[1] < 0 and hinge_idx[2] < 0 else 0
    disk = floats_1d(f, i, DISK)
    thrust, moment = 0.0, 0.0
    root, radius = geometry[5], geometry[4]
    for e in range(emap.shape[0]):
        for a in range(18):
            ga = hinge_idx[a] if a < 3 else emap[e, a - 3]
            loc_idx[a] = ga
            if ga >= 0:
                loc[a] = q[ga]
                loc_d[a] = qd[ga]
            else:
                loc[a] = 0.0
                loc_d[a] = 0.0
            f_loc[a] = 0.0
        loc[0] += precone
        loc[2] += step[STEP_PITCH]
        loc_d[2] += step[STEP_PITCH_RATE]
        for g in range(in_wl.shape[1]):
            wl = in_wl[e, g]
            if wl == 0.0:
                continue
            for k in range(9):  # z = J loc, z_dot = J loc_dot (`z_from_local`, no view of J)
                acc, acc_d = 0.0, 0.0
                for a in range(J_COL0[k], J_COL0[k] + J_NCOL[k]):
                    acc += in_J[g, k, a] * loc[a]
                    acc_d += in_J[g, k, a] * loc_d[a]
                z[k], zd[k] = acc, acc_d
            x = in_x[e, g]
            _, _, f_up = _section_residual(
                z, zd, x, in_twist[e, g], geometry, inputs, airfoil, air, Omega, vel, E, dpos,
                G, fz,
            )  # fmt: skip
            for k in range(i0, 9):  # f_loc += wl J^T fz (`add_force`)
                fk = wl * fz[k]
                for a in range(J_COL0[k], J_COL0[k] + J_NCOL[k]):
                    f_loc[a] += fk * in_J[g, k, a]
            dT = wl * f_up  # rotating z is up along the shaft
            thrust += dT
            moment += dT * (root + x) / radius
        scatter_force(loc_idx, 18, f_loc, r)
    disk[0], disk[1] = thrust, moment


@numba.njit(**JIT_NO_REFCOUNT)
def element_residual_tangent(
    f, i, step, e, q, qd, qdd, local, local_dofs, f_loc, X_loc
):  # pragma: no cover - numba
    """f_loc -= Q_A and X_loc += its tangents (C, K; M = 0) of element e's air loads, and
    its points' thrust and first moment added to `DISK` (zeroed at element 0: the elements
    come in order); without reference counting, as `residual`."""
    geometry, inputs = floats_1d(f, i, GEOMETRY), floats_1d(f, i, INPUTS)
    in_wl, in_x = floats_2d(f, i, WEIGHT), floats_2d(f, i, STATION)
    in_J, in_twist = floats_3d(f, i, JACOBIAN), floats_2d(f, i, TWIST)
    airfoil = floats_1d(f, i, AIRFOIL)
    zs, X_z, Tw = floats_2d(f, i, Z), floats_3d(f, i, X_Z), floats_3d(f, i, T)
    fz = floats_1d(f, i, F_Z)
    kin, E, dE = floats_2d(f, i, KIN), floats_2d(f, i, AXES), floats_3d(f, i, FRAME)
    loads, hessian = floats_1d(f, i, LOADS), floats_2d(f, i, HESSIAN)
    vec, force = floats_2d(f, i, VEC), floats_1d(f, i, FORCE)
    disk = floats_1d(f, i, DISK)
    if e == 0:
        disk[0], disk[1] = 0.0, 0.0
    root, radius = geometry[5], geometry[4]
    z, zd = zs[0], zs[1]
    psi, Omega = step[STEP_AZIMUTH], step[STEP_OMEGA]
    air = air_velocity(geometry, inputs, psi, Omega)
    hinge_idx = ints_1d(i, HINGE_DOFS)
    hingeless = hinge_idx[0] < 0 and hinge_idx[1] < 0 and hinge_idx[2] < 0
    i0 = 3 if hingeless else 0
    X_z[0, :, :] = 0.0
    for g in range(in_wl.shape[1]):
        wl = in_wl[e, g]
        if wl == 0.0:
            continue
        Jg = in_J[g]
        z_from_local(Jg, local[0], 9, z)
        z_from_local(Jg, local[1], 9, zd)
        section_force(
            z[:9], zd[:9], in_x[e, g], in_twist[e, g], geometry, inputs, airfoil, air, Omega,
            True, kin, E, dE, loads, hessian, vec, force, fz, X_z,
        )  # fmt: skip
        dT = wl * force[2]  # rotating z is up along the shaft (as `residual`)
        disk[0] += dT
        disk[1] += dT * (root + in_x[e, g]) / radius
        accumulate(
            Jg, 9, wl, fz, X_z[0], X_z[1], X_z[2], True, f_loc, X_loc[0], X_loc[1], X_loc[2],
            Tw, i0,
        )  # fmt: skip
