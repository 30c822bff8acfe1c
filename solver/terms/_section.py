"""Element-local variables of the section-inertia terms (inertia, point masses, absorber).

The inertial kernels of `solver._inertia_generated` work on the section variables
``z = [beta, zeta, theta, u, v, w, v', w', phi]`` (+ ``y_a`` for the absorber, Eq. 14;
``docs/solver-conventions.md``). A section of element e gets them from the element's local
vector ``[hinges(3), q_e(15), y_a]`` as ``z = J loc`` with ``J = dz/d loc``: unit rows for the
hinges (and y_a), rows of the shape matrix for the beam variables. Forces and tangents go back
as ``f_loc += w J^T f_z`` and ``X_loc += J^T (w X_z) J``, then into the global arrays. These
are the kernels for that, shared by the terms; they allocate nothing.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from solver._jit import JIT
from solver.structure.element import N_DOF

# Rows of the element shape matrix that give the beam part of the inertial variables
# z[3:9] = [u, v, w, v', w', phi], and the element-DOF block each of those rows uses.
_Z_ROWS = np.array([0, 2, 5, 3, 6, 8], dtype=np.int64)
_Z_COL0 = np.array([0, 4, 8, 4, 8, 12], dtype=np.int64)
_Z_NCOL = np.array([4, 4, 4, 4, 4, 3], dtype=np.int64)
# The nonzero columns of each row of J = dz/d[hinges(3), q_e(15), y_a]: rows 0-2 (hinges) and
# row 9 (y_a) are unit rows, rows 3-8 the blocks above shifted by the 3 hinge columns.
J_COL0 = np.array([0, 1, 2, 3, 7, 11, 7, 11, 15, 18], dtype=np.int64)
J_NCOL = np.array([1, 1, 1, 4, 4, 4, 4, 4, 3, 1], dtype=np.int64)


@numba.njit(**JIT)
def gather(q, idx, out):  # pragma: no cover - numba
    """out[a] = q[idx[a]], 0 where idx[a] < 0 (a locked hinge, the clamped root)."""
    for a in range(idx.shape[0]):
        out[a] = q[idx[a]] if idx[a] >= 0 else 0.0


@numba.njit(**JIT)
def hinge_trig(loc):  # pragma: no cover - numba
    """(cos, sin) of the hinge angles loc[0], loc[1], loc[2] (rad): the ``hinge_trig`` tuple
    of `section_inertia_residual_kernel`."""
    return (
        math.cos(loc[0]), math.sin(loc[0]), math.cos(loc[1]), math.sin(loc[1]),
        math.cos(loc[2]), math.sin(loc[2]),
    )  # fmt: skip


@numba.njit(**JIT)
def gather_element(
    e, q, qd, qdd, emap, precone, th_p, th_p_d, th_p_dd, tangents,
    loc, loc_d, loc_dd, loc_idx, f_loc, M_loc, C_loc, K_loc,
):  # fmt: skip  # pragma: no cover - numba
    """Local [hinges(3), q_e(15)] values, rates and accelerations of element ``e``.

    ``loc_idx[:3]`` must hold the hinge indices. The hinge variables of a section get the
    precone and the swashplate pitch added; the local force and tangents are zeroed.
    """
    for a in range(N_DOF):
        loc_idx[3 + a] = emap[e, a]
    gather(q, loc_idx[:18], loc)
    gather(qd, loc_idx[:18], loc_d)
    gather(qdd, loc_idx[:18], loc_dd)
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
def z_jacobian(S, J):  # pragma: no cover - numba
    """J (9, 18): dz/d[hinges(3), q_e(15)] at a section with shape matrix S (10, 15)."""
    J[:, :] = 0.0
    for h in range(3):
        J[h, h] = 1.0
    for k in range(6):
        row = _Z_ROWS[k]
        for c in range(_Z_COL0[k], _Z_COL0[k] + _Z_NCOL[k]):
            J[3 + k, 3 + c] = S[row, c]


@numba.njit(**JIT)
def z_from_local(J, loc, n_z, out):  # pragma: no cover - numba
    """out[:n_z] = J[:n_z] loc over the nonzero columns of each row of J (J_COL0, J_NCOL)."""
    for i in range(n_z):
        acc = 0.0
        for a in range(J_COL0[i], J_COL0[i] + J_NCOL[i]):
            acc += J[i, a] * loc[a]
        out[i] = acc


@numba.njit(**JIT)
def add_force(J, n_z, wl, fz, f_loc, i0=0):  # pragma: no cover - numba
    """f_loc += wl J^T fz over the nonzero blocks of J (rows i0 .. n_z - 1; see `accumulate`)."""
    for i in range(i0, n_z):
        fi = wl * fz[i]
        if fi != 0.0:
            for a in range(J_COL0[i], J_COL0[i] + J_NCOL[i]):
                f_loc[a] += fi * J[i, a]


@numba.njit(**JIT)
def scatter_force(idx, n, f_loc, r):  # pragma: no cover - numba
    """r[idx[a]] += f_loc[a] for a < n (entries idx < 0 skipped): `scatter` without tangents."""
    for a in range(n):
        ga = idx[a]
        if ga >= 0:
            r[ga] += f_loc[a]


@numba.njit(**JIT)
def accumulate(J, n_z, wl, fz, Mz, Cz, Kz, tangents, f_loc, M_loc, C_loc, K_loc, T, i0=0):
    """f_loc += wl J^T fz; X_loc += J^T (wl Xz J) over the nonzero blocks of J only.

    Row i of J (n_z, n_loc) is nonzero in columns J_COL0[i] .. J_COL0[i] + J_NCOL[i] - 1.
    The tangents go in two stages through the scratch T (3, >= n_z, >= n_loc): T_x = wl Xz J,
    then X_loc += J^T T_x (about 3 n_z n_loc flops per matrix instead of (nnz J)^2). Rows and
    columns below ``i0`` of fz and Xz are zero and skipped (``i0 = 3``: the hingeless kernels).
    """
    add_force(J, n_z, wl, fz, f_loc, i0)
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
            for b in range(J_COL0[j], J_COL0[j] + J_NCOL[j]):
                jb = J[j, b]
                T[0, i, b] += m * jb
                T[1, i, b] += c * jb
                T[2, i, b] += k * jb
    for i in range(i0, n_z):
        for a in range(J_COL0[i], J_COL0[i] + J_NCOL[i]):
            ja = J[i, a]
            for b in range(n_loc):
                M_loc[a, b] += ja * T[0, i, b]
                C_loc[a, b] += ja * T[1, i, b]
                K_loc[a, b] += ja * T[2, i, b]


@numba.njit(**JIT)
def scatter(idx, f_loc, M_loc, C_loc, K_loc, tangents, r, M, C, K):  # pragma: no cover
    """r[idx] += f_loc and, with ``tangents``, X[idx, idx] += X_loc (entries idx < 0 skipped)."""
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
