"""Elastic force term f_E = dU/dq of the beam elements (paper Eq. 1-4), an element term.

Each 15-DOF element's strain energy, integrated with Gauss points
(`solver.structure.element`): the residual kernel takes the force-only element
(`_element_elastic_force_trig`, the pretwist trigonometry packed), the tangent kernel the
element with its tangent stiffness ``K_E = d f_E / d q_e`` (`_element_elastic`). No mass, no
damping: M and C get nothing. Units: N, N m; K in N/m, N m/rad, N/rad. An element term
(`solver.terms._elements`): its residual kernel loops over the elements itself, its tangent
kernel adds into the element loop's local vectors of one element, entries 3-17.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from solver._jit import JIT, JIT_NO_REFCOUNT
from solver.structure.element import (
    N_DOF,
    N_VAR,
    _element_elastic,
    _element_elastic_force_trig,
    _shape_matrix,
    element_work,
)
from solver.structure.quadrature import gauss_legendre
from solver.terms._packing import TermSetup, floats_1d, floats_2d, floats_3d, ints_2d

# The packed data of this term (its slots): pack() fills them, the kernels read them.
LENGTH = 0  # (1,) element length (m)
GAUSS_XI = 1  # (g,) Gauss points in [0, 1]
GAUSS_W = 2  # (g,) their weights (sum 1)
SHAPE = 3  # (g, 10, 15) shape matrices at the Gauss points (the same for every element)
WEIGHT_LENGTH = 4  # (g,) weights times the element length (m)
PROPS = 5  # (n_el, g, 5) section properties at the Gauss points (`PROPS_COLUMNS`)
TWIST = 6  # (n_el, g) pretwist at the Gauss points (rad)
TWIST_TRIG = 7  # (n_el, g, 2) its cosine and sine
ELEMENT_DOFS = 8  # int (n_el, 15): global index of each element DOF (-1: clamped root)
Q_E = 9  # work (15,): the element's DOFs
F_E = 10  # work (15,): its force
K_E = 11  # work (15, 15): its tangent stiffness
WORK = 12  # work (10, 27): `element_work` of the tangent kernel
SCRATCH = 13  # work (2, 10): local variables and section gradient of the force kernel

ELEMENT_TERM = True


def pack(setup: TermSetup) -> dict[int, np.ndarray]:
    """The element quadrature and section properties of ``setup.model``."""
    model, length = setup.model, setup.element_length_m
    n_el, g = model.n_elements, setup.n_gauss_elastic
    xi, w = gauss_legendre(g)
    shape = np.zeros((g, N_VAR, N_DOF))
    for k in range(g):
        _shape_matrix(float(xi[k]), length, shape[k])
    x = setup.x_start[:, None] + length * xi[None, :]
    props, _, twist = setup.section_rows(x.ravel())
    twist = twist.reshape(n_el, g)
    trig = np.array([[math.cos(t), math.sin(t)] for t in twist.ravel()]).reshape(n_el, g, 2)
    return {
        LENGTH: np.array([length]),
        GAUSS_XI: xi,
        GAUSS_W: w,
        SHAPE: shape,
        WEIGHT_LENGTH: w * length,  # as in _element_elastic: gauss_w[k] * length
        PROPS: props.reshape(n_el, g, 5),
        TWIST: twist,
        TWIST_TRIG: trig,
        ELEMENT_DOFS: np.asarray(setup.dofs.element_dofs, dtype=np.int64),
        Q_E: np.zeros(N_DOF),
        F_E: np.zeros(N_DOF),
        K_E: np.zeros((N_DOF, N_DOF)),
        WORK: element_work(),
        SCRATCH: np.zeros((2, N_VAR)),
    }


@numba.njit(**JIT_NO_REFCOUNT)
def residual(f, i, step, q, qd, qdd, r):  # pragma: no cover - numba
    """r += f_E of every element (N, N m)."""
    shape, wl = floats_3d(f, i, SHAPE), floats_1d(f, i, WEIGHT_LENGTH)
    props, trig = floats_3d(f, i, PROPS), floats_3d(f, i, TWIST_TRIG)
    emap = ints_2d(i, ELEMENT_DOFS)
    q_e, f_e, scratch = floats_1d(f, i, Q_E), floats_1d(f, i, F_E), floats_2d(f, i, SCRATCH)
    for e in range(emap.shape[0]):
        for a in range(N_DOF):
            ga = emap[e, a]
            q_e[a] = q[ga] if ga >= 0 else 0.0
        _element_elastic_force_trig(q_e, shape, wl, props[e], trig[e], f_e, scratch[0], scratch[1])
        for a in range(N_DOF):
            ga = emap[e, a]
            if ga >= 0:
                r[ga] += f_e[a]


@numba.njit(**JIT)
def element_residual_tangent(
    f, i, step, e, q, qd, qdd, local, local_dofs, f_loc, X_loc
):  # pragma: no cover - numba
    """f_loc[3:18] += f_E and the K block of X_loc += K_E of element e."""
    length = floats_1d(f, i, LENGTH)[0]
    xi, w = floats_1d(f, i, GAUSS_XI), floats_1d(f, i, GAUSS_W)
    props, twist = floats_3d(f, i, PROPS), floats_2d(f, i, TWIST)
    f_e, K_e, work = floats_1d(f, i, F_E), floats_2d(f, i, K_E), floats_2d(f, i, WORK)
    q_e = local[0, 3 : 3 + N_DOF]
    _element_elastic(q_e, length, xi, w, props[e], twist[e], f_e, K_e, work)
    for a in range(N_DOF):
        f_loc[3 + a] += f_e[a]
        for b in range(N_DOF):
            X_loc[2, 3 + a, 3 + b] += K_e[a, b]
