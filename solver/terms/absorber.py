"""The chordwise absorber: its mass's inertial force (paper Eq. 14) and its spring and damper
(Sec. II-D).

A point mass m_a at span station x_a with chordwise position ``eta = y_a0 + y_a``, the stroke
``y_a`` a degree of freedom: its inertial force on the DOFs of its element, the hinges and y_a
(`_inertia_generated.absorber_inertia_kernel`, with ``M, C, K``, and
`absorber_inertia_residual_kernel`, force only), plus ``k_a y_a + c_a y_a_dot`` on y_a (the
absorber force ``f_a`` of ``docs/solver-conventions.md``). Units: N, N m. ``k_a`` (N/m) and
``c_a`` (N s/m) are inputs (the slot INPUTS, written by `solver.system.BladeSystem` when they
are retuned between steps). Reads the step block: pitch and its rates, rotor speed. Inactive
without absorber. An element term (`solver.terms._elements`): its residual kernel gathers
its element's DOFs and y_a itself; its tangent kernel, on the element that holds x_a, puts
y_a into entry 18 of the element loop's local vectors and adds its force and tangents on
all 19.
"""

from __future__ import annotations

import numba
import numpy as np

from solver._inertia_generated import absorber_inertia_kernel, absorber_inertia_residual_kernel
from solver._jit import JIT, JIT_NO_REFCOUNT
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
from solver.terms._section import (
    accumulate,
    add_force,
    gather,
    scatter_force,
    z_from_local,
    z_jacobian,
)

# The packed data of this term (its slots): pack() fills them, the kernels read them.
INPUTS = 0  # (2,) k_a (N/m), c_a (N s/m): changeable between steps
GEOMETRY = 1  # (8,) x_a (m), y_a0 (m), m_a (kg), pretwist at x_a (rad), precone (rad),
#               hinge offsets d_of, d_fl, d_lp (m)
SHAPE = 2  # (10, 15) shape matrix of its element at x_a
ELEMENT = 3  # int (2,): its element, the global index of y_a
HINGE_DOFS = 4  # int (3,)
ELEMENT_DOFS = 5  # int (n_el, 15)
LOCAL = 6  # work (3, 19): the element's local values and y_a, rates, accelerations
Z = 7  # work (3, 10)
F_Z = 8  # work (10,)
X_Z = 9  # work (3, 10, 10)
J = 10  # work (10, 19): dz_a/d[hinges, q_e, y_a]
F_LOCAL = 11  # work (19,)
T = 12  # work (3, 10, 19)
LOCAL_DOFS = 13  # int work (19,)

ELEMENT_TERM = True


def pack(setup: TermSetup) -> dict[int, np.ndarray] | None:
    """The absorber of ``setup.model`` (None: it has none)."""
    model, a = setup.model, setup.model.absorber
    if a is None:
        return None
    element, xi = setup.element_at(a.station_m)
    shape = np.zeros((N_VAR, N_DOF))
    _shape_matrix(xi, setup.element_length_m, shape)
    h = model.hinges
    twist = model.segment_at(a.station_m).pretwist_rad
    geometry = [a.station_m, a.initial_offset_m, a.mass_kg, twist, h.precone_rad]
    return {
        INPUTS: np.array([a.stiffness_n_m, a.damping_ns_m]),
        GEOMETRY: np.array([*geometry, h.d_of_m, h.d_fl_m, h.d_lp_m]),
        SHAPE: shape,
        ELEMENT: np.array([element, setup.dofs.absorber_index], dtype=np.int64),
        HINGE_DOFS: np.asarray(setup.dofs.hinge_index, dtype=np.int64),
        ELEMENT_DOFS: np.asarray(setup.dofs.element_dofs, dtype=np.int64),
        LOCAL: np.zeros((3, 19)),
        Z: np.zeros((3, 10)),
        F_Z: np.zeros(10),
        X_Z: np.zeros((3, 10, 10)),
        J: np.zeros((10, 19)),
        F_LOCAL: np.zeros(19),
        T: np.zeros((3, 10, 19)),
        LOCAL_DOFS: np.zeros(19, dtype=np.int64),
    }


@numba.njit(**JIT)
def _local(f, i, step, q, qd, qdd):  # pragma: no cover - numba
    """The absorber element's local vectors [hinges, q_e, y_a] (19) into LOCAL (the hinge
    angles with the precone and the pitch added), its force F_LOCAL zeroed, and z_a (Z)."""
    local, loc_idx = floats_2d(f, i, LOCAL), ints_1d(i, LOCAL_DOFS)
    hinge_idx, emap = ints_1d(i, HINGE_DOFS), ints_2d(i, ELEMENT_DOFS)
    e = ints_1d(i, ELEMENT)[0]
    for a in range(3):
        loc_idx[a] = hinge_idx[a]
    for a in range(N_DOF):
        loc_idx[3 + a] = emap[e, a]
    gather(q, loc_idx[:18], local[0])
    gather(qd, loc_idx[:18], local[1])
    gather(qdd, loc_idx[:18], local[2])
    local[0, 0] += floats_1d(f, i, GEOMETRY)[4]
    local[0, 2] += step[STEP_PITCH]
    local[1, 2] += step[STEP_PITCH_RATE]
    local[2, 2] += step[STEP_PITCH_ACCEL]
    f_loc = floats_1d(f, i, F_LOCAL)
    for a in range(19):
        f_loc[a] = 0.0
    _absorber_variables(f, i, q, qd, qdd, local, loc_idx)


@numba.njit(**JIT_NO_REFCOUNT)
def residual(f, i, step, q, qd, qdd, r):  # pragma: no cover - numba
    """r += the absorber mass's inertial force and ``k_a y_a + c_a y_a_dot`` (N, N m)."""
    _local(f, i, step, q, qd, qdd)
    geometry, zs, fz = floats_1d(f, i, GEOMETRY), floats_2d(f, i, Z), floats_1d(f, i, F_Z)
    absorber_inertia_residual_kernel(
        zs[0], zs[1], zs[2], geometry[0], geometry[5], geometry[6], geometry[7], geometry[3],
        geometry[1], geometry[2], step[STEP_OMEGA], step[STEP_OMEGA_RATE], fz,
    )  # fmt: skip
    Ja, f_loc, loc_idx = floats_2d(f, i, J), floats_1d(f, i, F_LOCAL), ints_1d(i, LOCAL_DOFS)
    add_force(Ja, 10, 1.0, fz, f_loc)
    scatter_force(loc_idx, 19, f_loc, r)
    inputs, ia = floats_1d(f, i, INPUTS), loc_idx[18]
    r[ia] += inputs[0] * q[ia] + inputs[1] * qd[ia]


@numba.njit(**JIT)
def _absorber_variables(f, i, q, qd, qdd, local, local_dofs):  # pragma: no cover - numba
    """y_a into entry 18 of the local vectors, and z_a = [hinges, beam at x_a, y_a] (10),
    its rate and acceleration into Z (Eq. 14)."""
    ia = ints_1d(i, ELEMENT)[1]
    zs, Ja = floats_2d(f, i, Z), floats_2d(f, i, J)
    local_dofs[18] = ia
    local[0, 18] = q[ia]
    local[1, 18] = qd[ia]
    local[2, 18] = qdd[ia]
    z_jacobian(floats_2d(f, i, SHAPE), Ja[:9, :18])
    Ja[:, 18] = 0.0
    Ja[9, :] = 0.0
    Ja[9, 18] = 1.0
    z_from_local(Ja, local[0], 10, zs[0])
    z_from_local(Ja, local[1], 10, zs[1])
    z_from_local(Ja, local[2], 10, zs[2])


@numba.njit(**JIT)
def element_residual_tangent(
    f, i, step, e, q, qd, qdd, local, local_dofs, f_loc, X_loc
):  # pragma: no cover - numba
    """On the absorber's element: f_loc += its force; X_loc += its tangents (``K[y_a, y_a] +=
    k_a``, ``C[y_a, y_a] += c_a`` for the spring and damper)."""
    if e != ints_1d(i, ELEMENT)[0]:
        return
    _absorber_variables(f, i, q, qd, qdd, local, local_dofs)
    geometry, zs = floats_1d(f, i, GEOMETRY), floats_2d(f, i, Z)
    fz, X_z = floats_1d(f, i, F_Z), floats_3d(f, i, X_Z)
    absorber_inertia_kernel(
        zs[0], zs[1], zs[2], geometry[0], geometry[5], geometry[6], geometry[7], geometry[3],
        geometry[1], geometry[2], step[STEP_OMEGA], step[STEP_OMEGA_RATE],
        fz, X_z[0], X_z[1], X_z[2],
    )  # fmt: skip
    accumulate(
        floats_2d(f, i, J), 10, 1.0, fz, X_z[0], X_z[1], X_z[2], True,
        f_loc, X_loc[0], X_loc[1], X_loc[2], floats_3d(f, i, T),
    )  # fmt: skip
    inputs = floats_1d(f, i, INPUTS)
    f_loc[18] += inputs[0] * local[0, 18] + inputs[1] * local[1, 18]
    X_loc[2, 18, 18] += inputs[0]
    X_loc[1, 18, 18] += inputs[1]
