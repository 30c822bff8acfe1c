"""Structural damping ``C_s q_dot`` (paper Sec. III, IV-B): modal, on named modes.

``C_s = M Phi_S diag(2 zeta omega) Phi_S^T M`` on the named modes of the nonrotating blade
without absorber (`solver.damping.structural_damping_matrix`), or any matrix given to the
system. The residual uses its factors ``C_s = A^T B``, A and B (m, n), when it is of low rank
m (the modal C_s has rank = number of damped modes, so ``C_s q_dot`` costs 2 m n flops
instead of n^2), else its dense transpose ``C_s^T`` (unit-stride columns). Tangent: ``C +=
C_s``, the matrix as given (not its factors: the linearized C equals the one `solver.modes`
builds with C_s added). Units: N, N m. Inactive when C_s is zero.
"""

from __future__ import annotations

import numba
import numpy as np

from solver._jit import JIT, JIT_NO_REFCOUNT
from solver.newmark import _neg_matvec
from solver.terms._packing import TermSetup, floats_1d, floats_2d, floats_3d, ints_1d

# The packed data of this term (its slots): pack() fills them, the kernels read them.
RANK = 0  # int (1,): m of the factors (0: the dense C_s^T is used)
FACTORS = 1  # (2, m, n): A and B with C_s = A^T B
DENSE_T = 2  # (n, n) C_s^T
ACCUMULATOR = 3  # work (n,): -C_s q_dot of the dense product


def low_rank_factors(C: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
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


def pack(setup: TermSetup) -> dict[int, np.ndarray] | None:
    """``setup.structural_damping`` factored or dense (None: it is zero)."""
    C = setup.structural_damping
    n = setup.n_dof
    if not np.any(C):
        return None
    factors = low_rank_factors(C)
    if factors is None:
        rank, packed = 0, np.zeros((2, 0, n))
    else:
        rank, packed = factors[0].shape[0], np.stack(factors)
    return {
        RANK: np.array([rank], dtype=np.int64),
        FACTORS: packed,
        DENSE_T: np.ascontiguousarray(C.T),
        ACCUMULATOR: np.zeros(n),
    }


@numba.njit(**JIT_NO_REFCOUNT)
def residual(f, i, step, q, qd, qdd, r):  # pragma: no cover - numba
    """r += C_s q_dot."""
    rank, n = ints_1d(i, RANK)[0], r.shape[0]
    if rank > 0:  # r += A^T (B q_dot)
        factors = floats_3d(f, i, FACTORS)
        A, B = factors[0], factors[1]
        for j in range(rank):
            y = 0.0
            for a in range(n):
                y += B[j, a] * qd[a]
            for a in range(n):
                r[a] += A[j, a] * y
    else:  # DENSE_T holds C_s^T (C order), i.e. C_s in Fortran order
        acc = floats_1d(f, i, ACCUMULATOR)
        _neg_matvec(floats_2d(f, i, DENSE_T).T, qd, acc)  # acc = -C_s q_dot
        for a in range(n):
            r[a] -= acc[a]


@numba.njit(**JIT)
def residual_tangent(f, i, step, q, qd, qdd, r, M, C, K):  # pragma: no cover - numba
    """r += C_s q_dot; C += C_s."""
    residual(f, i, step, q, qd, qdd, r)
    dense_t, n = floats_2d(f, i, DENSE_T), r.shape[0]
    for a in range(n):
        for b in range(n):
            C[a, b] += dense_t[b, a]
