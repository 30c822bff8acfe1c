"""Slow dense reference for the lowest eigenvalues of ``(lambda^2 M + lambda C + K) x = 0``.

numpy/scipy only; nothing here imports the project's solver.

Method
------
1. Every eigenpair of the first-order pencil ``A z = lambda B z``, ``A = [[0, I], [-K, -C]]``,
   ``B = [[I, 0], [0, M]]``, by QZ (`scipy.linalg.eig`), the whole 2n x 2n problem.
2. Each wanted eigenpair is refined by Newton's method on the bordered system

       [Q(lambda)  Q'(lambda) x] [dx     ]     [Q(lambda) x  ]
       [e_k^T      0           ] [dlambda] = - [x_k - 1      ]

   (``Q' = 2 lambda M + C``, k the largest entry of x), with the residual ``Q(lambda) x``
   evaluated in long double (80-bit on x86: unit round-off 5.4e-20) and the correction solved in
   double. Iterative refinement with an extended-precision residual converges to the eigenpair
   of the double-precision matrices as given, to about ``1e-3`` of double round-off times the
   condition of the eigenvalue; the QZ errors themselves (``eps ||K||`` on a pencil where K ~ 1e10
   N/m sits beside M ~ 1 kg: ~1e-8 relative on the low modes) are gone after 2-3 steps.

Selection: the eigenvalues with ``Im(lambda) > 0`` (every mode of the presets is underdamped)
by increasing ``|lambda|``.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg


def _newton_system(
    M: np.ndarray, C: np.ndarray, K: np.ndarray, lam: complex, x: np.ndarray, k: int
) -> tuple[np.ndarray, np.ndarray]:
    """The residual ``Q(lambda) x`` in long double, rounded to double (n,), and the bordered
    Jacobian (n + 1, n + 1) of the pair normalized by ``x_k = 1``."""
    n = M.shape[0]
    Ml, Cl, Kl = (A.astype(np.longdouble) for A in (M, C, K))
    xl, ll = x.astype(np.clongdouble), np.clongdouble(lam)
    residual = (Kl @ xl + ll * (Cl @ xl) + ll * ll * (Ml @ xl)).astype(complex)
    J = np.zeros((n + 1, n + 1), dtype=complex)
    J[:n, :n] = K + lam * C + lam * lam * M
    J[:n, n] = (C + 2.0 * lam * M) @ x
    J[n, k] = 1.0
    return residual, J


def refine_eigenvalue(
    M: np.ndarray, C: np.ndarray, K: np.ndarray, lam: complex, x: np.ndarray, steps: int = 4
) -> complex:
    """The eigenvalue of ``M, C, K`` nearest the approximate pair ``(lam, x)`` (1/s): ``steps``
    Newton steps of the bordered system (module docstring)."""
    n = M.shape[0]
    k = int(np.argmax(np.abs(x)))
    x = x / x[k]
    for _ in range(steps):
        residual, J = _newton_system(M, C, K, lam, x, k)
        step = np.linalg.solve(J, -np.concatenate([residual, [0.0]]))
        x = x + step[:n]
        lam = complex(lam + step[n])
    return lam


def lowest_eigenvalues(M: np.ndarray, C: np.ndarray, K: np.ndarray, count: int) -> np.ndarray:
    """The ``count`` eigenvalues with ``Im > 0`` of smallest ``|lambda|``, refined (1/s)."""
    n = M.shape[0]
    eye = np.eye(n)
    A = np.block([[np.zeros((n, n)), eye], [-K, -C]])
    B = np.block([[eye, np.zeros((n, n))], [np.zeros((n, n)), M]])
    lam, vec = scipy.linalg.eig(A, B)
    upper = np.flatnonzero(np.isfinite(lam) & (lam.imag > 0.0))
    upper = upper[np.argsort(np.abs(lam[upper]))][:count]
    return np.array([refine_eigenvalue(M, C, K, lam[i], vec[:n, i]) for i in upper])


def eigenvector_error(
    M: np.ndarray, C: np.ndarray, K: np.ndarray, lam: complex, x: np.ndarray
) -> float:
    """First-order error of the eigenvector ``x / x_k`` (k its largest entry) of an approximate
    eigenpair, largest entry: the Newton correction ``J^-1 r`` of `refine_eigenvalue` (residual
    ``r = Q(lam) x / x_k`` in long double, J the bordered Jacobian), the a-posteriori estimate of
    iterative refinement; it holds whatever solver produced the pair, to second order in the
    error."""
    k = int(np.argmax(np.abs(x)))
    x = x / x[k]
    residual, J = _newton_system(M, C, K, lam, x, k)
    step = np.linalg.solve(J, np.concatenate([residual, [0.0]]))
    return float(np.max(np.abs(step[:-1])))
