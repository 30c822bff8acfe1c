"""The end stops of the absorber's cavity: a Hunt-Crossley contact force on the stroke y_a.

The mass moves in a cavity ``|y_a| <= L`` about its initial position y_a0 (L the stroke limit,
`solver.params.BladeModel.absorber_stroke_limit_m`). Beyond a stop, at penetration
``d = |y_a| - L > 0`` (m) and penetration rate ``d_dot = sign(y_a) y_a_dot`` (m/s), the stop
pushes the mass back with

    F = max(0, k_c d^(3/2) (1 + 3/2 alpha d_dot))    (N)

(Hertz's contact stiffness k_c, N/m^1.5, with Hunt and Crossley's damping alpha, s/m: zero
and of zero slope at first contact, never pulling), so that ``r[y_a] += sign(y_a) F``, like
the spring ``k_a y_a`` of `solver.terms.absorber`. Its potential, with alpha = 0, is
``2/5 k_c d^(5/2)``. Tangents (a global term, on y_a alone): ``K[y_a, y_a] += dF/dd =
3/2 k_c d^(1/2) (1 + 3/2 alpha d_dot)`` and ``C[y_a, y_a] += dF/dd_dot = 3/2 alpha k_c
d^(3/2)`` where F > 0, zero where it is clamped. Inactive without absorber.
"""

from __future__ import annotations

import numba
import numpy as np

from solver._jit import JIT, JIT_NO_REFCOUNT
from solver.terms._packing import TermSetup, floats_1d, ints_1d

# The packed data of this term (its slots): pack() fills them, the kernels read them.
PARAMETERS = 0  # (3,) stroke limit L (m), contact stiffness k_c (N/m^1.5), damping alpha (s/m)
STROKE_DOF = 1  # int (1,): the global index of y_a


def pack(setup: TermSetup) -> dict[int, np.ndarray] | None:
    """The end stops of ``setup.model``'s absorber (None: it has none)."""
    model, a = setup.model, setup.model.absorber
    if a is None:
        return None
    return {
        PARAMETERS: np.array(
            [model.absorber_stroke_limit_m, a.stop_stiffness_n_m1_5, a.stop_damping_s_m]
        ),
        STROKE_DOF: np.array([setup.dofs.absorber_index], dtype=np.int64),
    }


@numba.njit(**JIT)
def contact(y, y_dot, limit, stiffness, damping):  # pragma: no cover - numba
    """``(f, df/dy, df/dy_dot)``: the stops' force on the stroke (N, in the sense of y_a: the
    residual's ``sign(y_a) F``) at stroke y (m) and rate y_dot (m/s), and its derivatives
    (N/m, N s/m); zeros inside the cavity and where F is clamped."""
    d = abs(y) - limit
    if d <= 0.0:
        return 0.0, 0.0, 0.0
    sign = 1.0 if y > 0.0 else -1.0
    factor = 1.0 + 1.5 * damping * sign * y_dot
    if factor <= 0.0:
        return 0.0, 0.0, 0.0
    root = np.sqrt(d)
    spring = stiffness * d * root  # k_c d^(3/2)
    return sign * spring * factor, 1.5 * stiffness * root * factor, 1.5 * damping * spring


@numba.njit(**JIT_NO_REFCOUNT)
def residual(f, i, step, q, qd, qdd, r):  # pragma: no cover - numba
    """r[y_a] += the stops' force (N)."""
    p, j = floats_1d(f, i, PARAMETERS), ints_1d(i, STROKE_DOF)[0]
    force, _, _ = contact(q[j], qd[j], p[0], p[1], p[2])
    r[j] += force


@numba.njit(**JIT)
def residual_tangent(f, i, step, q, qd, qdd, r, M, C, K):  # pragma: no cover - numba
    """r[y_a] += the stops' force; K[y_a, y_a], C[y_a, y_a] += its derivatives."""
    p, j = floats_1d(f, i, PARAMETERS), ints_1d(i, STROKE_DOF)[0]
    force, stiffness, damping = contact(q[j], qd[j], p[0], p[1], p[2])
    r[j] += force
    K[j, j] += stiffness
    C[j, j] += damping
