"""Applied generalized forces ``Q_applied`` (e.g. the Sec. III tip shaker): ``r -= Q``.

The force vector (N, N m, (n_dof,)) is an input: the slot FORCE, which
`solver.system.BladeSystem` fills from its ``applied_force(t, out)`` callback before each
step (and each evaluation on the Python path). The callback sees the time only, so the
force is the same at every Newton iterate of a step and the compiled iterations keep it; no
tangent. A force that depends on the iterate is a term of its own (its kernels get q, q_dot,
q_ddot like every term), or for a prototype a Python ``iterate_force`` of the system (the
Python iterations only; see `solver.system.BladeSystem`). Inactive without a callback.
"""

from __future__ import annotations

import numba
import numpy as np

from solver._jit import JIT, JIT_NO_REFCOUNT
from solver.terms._packing import TermSetup, floats_1d

# The packed data of this term (its slots): pack() fills them, the kernels read them.
FORCE = 0  # (n_dof,) Q_applied at the step's time (N, N m): written between steps


def pack(setup: TermSetup) -> dict[int, np.ndarray]:
    """A zero force vector (the system switches the term on with a callback)."""
    return {FORCE: np.zeros(setup.n_dof)}


@numba.njit(**JIT_NO_REFCOUNT)
def residual(f, i, step, q, qd, qdd, r):  # pragma: no cover - numba
    """r -= Q_applied."""
    force = floats_1d(f, i, FORCE)
    for a in range(r.shape[0]):
        r[a] -= force[a]


@numba.njit(**JIT)
def residual_tangent(f, i, step, q, qd, qdd, r, M, C, K):  # pragma: no cover - numba
    """r -= Q_applied (no tangent: the force does not depend on the iterate)."""
    residual(f, i, step, q, qd, qdd, r)
