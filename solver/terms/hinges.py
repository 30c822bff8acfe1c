"""Hinge springs and dampers f_h: ``k_h angle + c_h rate`` on each hinge that is a DOF.

A sprung hinge has a spring ``k_h`` (N m/rad) and a damper ``c_h`` (N m s/rad), a free one the
damper only (``model.hinges``); a locked hinge is no DOF. Tangents: ``K[h, h] += k_h``,
``C[h, h] += c_h``. Inactive when no hinge is a DOF.
"""

from __future__ import annotations

import numba
import numpy as np

from solver._jit import JIT, JIT_NO_REFCOUNT
from solver.terms._packing import TermSetup, floats_1d, ints_1d

# The packed data of this term (its slots): pack() fills them, the kernels read them.
STIFFNESS = 0  # (3,) k_h of flap, lag, pitch (N m/rad; 0 unless sprung)
DAMPING = 1  # (3,) c_h (N m s/rad)
HINGE_DOFS = 2  # int (3,): global index of beta, zeta, theta_h (-1: locked)


def pack(setup: TermSetup) -> dict[int, np.ndarray] | None:
    """The hinge springs and dampers of ``setup.model`` (None: every hinge locked)."""
    h = setup.model.hinges
    stiffness, damping = np.zeros(3), np.zeros(3)
    for k, hinge in enumerate((h.flap, h.lag, h.pitch)):
        if hinge.mode == "sprung":
            stiffness[k] = hinge.stiffness_nm_rad
        if hinge.is_dof:
            damping[k] = hinge.damping_nms_rad
    index = np.asarray(setup.dofs.hinge_index, dtype=np.int64)
    if not np.any(index >= 0):
        return None
    return {STIFFNESS: stiffness, DAMPING: damping, HINGE_DOFS: index}


@numba.njit(**JIT_NO_REFCOUNT)
def residual(f, i, step, q, qd, qdd, r):  # pragma: no cover - numba
    """r += k_h angle + c_h rate on the hinge DOFs (N m)."""
    k, c, index = floats_1d(f, i, STIFFNESS), floats_1d(f, i, DAMPING), ints_1d(i, HINGE_DOFS)
    for h in range(3):
        j = index[h]
        if j >= 0:
            r[j] += k[h] * q[j] + c[h] * qd[j]


@numba.njit(**JIT)
def residual_tangent(f, i, step, q, qd, qdd, r, M, C, K):  # pragma: no cover - numba
    """r += the hinge moments; K, C += k_h, c_h on the hinge diagonal."""
    k, c, index = floats_1d(f, i, STIFFNESS), floats_1d(f, i, DAMPING), ints_1d(i, HINGE_DOFS)
    for h in range(3):
        j = index[h]
        if j >= 0:
            r[j] += k[h] * q[j] + c[h] * qd[j]
            K[j, j] += k[h]
            C[j, j] += c[h]
