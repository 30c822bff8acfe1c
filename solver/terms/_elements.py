"""The element loop of the tangent assembly: one gather and one scatter per element for the
element terms (`solver.terms` with ``ELEMENT_TERM = True``: elastic, inertia, absorber).

For element e the loop gathers the local vectors of ``[beta, zeta, theta, q_e (15), y_a]``
(values, rates, accelerations; ``LOCAL`` (3, 19)) with their global indices (``LOCAL_DOFS``,
-1 where there is no DOF: a locked hinge, the clamped root, y_a unless the absorber term puts
it there), the hinge angles with the precone and the swashplate pitch (and its rates)
added: the section variables of ``docs/solver-conventions.md``. Each element term's
``element_residual_tangent`` adds its forces and tangents on those 19 entries into
``F_LOCAL`` and ``X_LOCAL`` (M, C, K), in the order of `TERMS`; the loop adds them into r, M,
C, K. The element matrices are summed before they are assembled (finite-element practice):
the order of the hand-written assembly this replaced, so M, C and K are the same to the last
bit (the linearized matrices of `solver.modes` with them; a dense-QZ eigenvalue there moved
by 1e-9 relative when the terms were assembled one after the other). The residual kernels
loop over the elements themselves (`residual` of each term): cheaper on the hot path.
"""

from __future__ import annotations

import numba
import numpy as np

from solver._jit import JIT
from solver.structure.element import N_DOF
from solver.terms._packing import (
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

N_LOCAL = 19
"""Entries of an element's local vectors: the 3 hinges, the 15 element DOFs, y_a."""

# The packed data of the element loop (its slots): pack() fills them, the kernels read them.
HINGE_DOFS = 0  # int (3,): global index of beta, zeta, theta_h (-1: locked)
ELEMENT_DOFS = 1  # int (n_el, 15)
PRECONE = 2  # (1,) precone (rad)
LOCAL = 3  # work (3, 19): the element's local values, rates, accelerations
LOCAL_DOFS = 4  # int work (19,): their global indices (-1: none)
F_LOCAL = 5  # work (19,): the element terms' forces
X_LOCAL = 6  # work (3, 19, 19): their M, C, K


def pack(setup: TermSetup) -> dict[int, np.ndarray]:
    """The DOF map and work buffers of the element loop."""
    return {
        HINGE_DOFS: np.asarray(setup.dofs.hinge_index, dtype=np.int64),
        ELEMENT_DOFS: np.asarray(setup.dofs.element_dofs, dtype=np.int64),
        PRECONE: np.array([setup.model.hinges.precone_rad]),
        LOCAL: np.zeros((3, N_LOCAL)),
        LOCAL_DOFS: np.full(N_LOCAL, -1, dtype=np.int64),
        F_LOCAL: np.zeros(N_LOCAL),
        X_LOCAL: np.zeros((3, N_LOCAL, N_LOCAL)),
    }


@numba.njit(**JIT)
def n_elements(i):  # pragma: no cover - numba
    """The number of elements."""
    return ints_2d(i, ELEMENT_DOFS).shape[0]


@numba.njit(**JIT)
def gather(f, i, step, e, q, qd, qdd, local, local_dofs, f_loc, X_loc):  # pragma: no cover
    """The local vectors of element e into ``local``, ``local_dofs`` (y_a: none); the local
    force and the local M, C, K zeroed."""
    hinge_idx, emap = ints_1d(i, HINGE_DOFS), ints_2d(i, ELEMENT_DOFS)
    for a in range(N_LOCAL):
        ga = -1
        if a < 3:
            ga = hinge_idx[a]
        elif a < 3 + N_DOF:
            ga = emap[e, a - 3]
        local_dofs[a] = ga
        if ga >= 0:
            local[0, a] = q[ga]
            local[1, a] = qd[ga]
            local[2, a] = qdd[ga]
        else:
            local[0, a] = 0.0
            local[1, a] = 0.0
            local[2, a] = 0.0
        f_loc[a] = 0.0
    local[0, 0] += floats_1d(f, i, PRECONE)[0]
    local[0, 2] += step[STEP_PITCH]
    local[1, 2] += step[STEP_PITCH_RATE]
    local[2, 2] += step[STEP_PITCH_ACCEL]
    for k in range(3):
        for a in range(N_LOCAL):
            for b in range(N_LOCAL):
                X_loc[k, a, b] = 0.0


@numba.njit(**JIT)
def scatter_tangent(local_dofs, f_loc, X_loc, r, M, C, K):  # pragma: no cover - numba
    """r += the local force; M, C, K += the local tangents."""
    for a in range(N_LOCAL):
        ga = local_dofs[a]
        if ga < 0:
            continue
        r[ga] += f_loc[a]
        for b in range(N_LOCAL):
            gb = local_dofs[b]
            if gb < 0:
                continue
            M[ga, gb] += X_loc[0, a, b]
            C[ga, gb] += X_loc[1, a, b]
            K[ga, gb] += X_loc[2, a, b]


@numba.njit(**JIT)
def work(f, i):  # pragma: no cover - numba
    """The loop's buffers: ``(local, local_dofs, f_loc, X_loc)``."""
    return (
        floats_2d(f, i, LOCAL),
        ints_1d(i, LOCAL_DOFS),
        floats_1d(f, i, F_LOCAL),
        floats_3d(f, i, X_LOCAL),
    )
