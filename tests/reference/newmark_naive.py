"""Textbook linear Newmark in acceleration form (independent twin of solver.newmark).

For ``M a + C v + K q = f(t)`` with constant matrices (Newmark 1959; Chopra, *Dynamics of
Structures*, Sec. 5.4; Hughes, *The Finite Element Method*, Eq. 9.1.5-9.1.8): predictors

    q~ = q_n + dt v_n + dt^2 (1/2 - beta) a_n,      v~ = v_n + dt (1 - gamma) a_n,

then ``(M + gamma dt C + beta dt^2 K) a_{n+1} = f_{n+1} - C v~ - K q~`` and the correctors
``q_{n+1} = q~ + beta dt^2 a_{n+1}``, ``v_{n+1} = v~ + gamma dt a_{n+1}``. Plain numpy, one
``np.linalg.solve`` per step, no shared code with the solver.
"""

from __future__ import annotations

import numpy as np


def newmark_linear(M, C, K, force, q0, v0, dt, n_steps, beta=0.25, gamma=0.5):
    """Return (t, q, v, a), shapes (n_steps + 1,) and (n_steps + 1, n).

    ``force(t) -> ndarray (n,)``; the initial acceleration solves ``M a0 = f(0) - C v0 - K q0``.
    """
    M, C, K = (np.asarray(A, dtype=float) for A in (M, C, K))
    n = M.shape[0]
    t = dt * np.arange(n_steps + 1)
    q = np.zeros((n_steps + 1, n))
    v = np.zeros((n_steps + 1, n))
    a = np.zeros((n_steps + 1, n))
    q[0], v[0] = q0, v0
    a[0] = np.linalg.solve(M, force(0.0) - C @ v[0] - K @ q[0])
    lhs = M + gamma * dt * C + beta * dt * dt * K
    for i in range(n_steps):
        qt = q[i] + dt * v[i] + dt * dt * (0.5 - beta) * a[i]
        vt = v[i] + dt * (1.0 - gamma) * a[i]
        a[i + 1] = np.linalg.solve(lhs, force(t[i + 1]) - C @ vt - K @ qt)
        q[i + 1] = qt + beta * dt * dt * a[i + 1]
        v[i + 1] = vt + gamma * dt * a[i + 1]
    return t, q, v, a
