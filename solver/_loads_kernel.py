"""Compiled root and tip loads and nodal deflections (the kernels of `solver.loads`).

Separate from `solver.loads` so that `solver.system`'s compiled Newton iterations can evaluate
the loads of a converged iterate (`BladeSystem.attach_loads`) without an import cycle.
"""

import math

import numba

from solver._jit import JIT
from solver.structure.element import (
    _element_elastic_force_trig,
    _fill_gradient,
    _local_vars,
    _section_terms_trig,
)

# element-local DOF indices (docs/solver-conventions.md)
_U1, _V1, _VP1, _W1, _WP1, _PHI1 = 0, 4, 5, 8, 9, 12
_VP2 = 7
N_VALUES = 13
"""The loads a call writes: `solver.loads.LOAD_NAMES` then `solver.loads.HUB_FORCE_NAMES`."""


@numba.njit(**JIT)
def _packed_loads(q, mf, mi, theta_p, deflections):  # pragma: no cover - numba
    """`_loads_kernel` on the packed arrays of `CompiledLoads` (layout of its constructor):
    the loads go into ``mf[-N_VALUES - 50 : -50]``, ``mf[-50:]`` is work space."""
    values, work = mf[mf.shape[0] - N_VALUES - 50 : mf.shape[0] - 50], mf[mf.shape[0] - 50 :]
    g, n_nodes, tip_on_node = mi[0], mi[1], mi[2] != 0
    root_idx, tip_idx, hinge_idx = mi[3:18], mi[18:33], mi[33:36]
    nodal_idx = mi[36 : 36 + 4 * n_nodes].reshape((4, n_nodes))
    o = 0
    S_g = mf[o : o + 150 * g].reshape((g, 10, 15))
    o += 150 * g
    wl_g = mf[o : o + g]
    o += g
    props0 = mf[o : o + 5 * g].reshape((g, 5))
    o += 5 * g
    trig0 = mf[o : o + 2 * g].reshape((g, 2))
    o += 2 * g
    tip_props_g = mf[o : o + 5 * g].reshape((g, 5))
    o += 5 * g
    tip_trig_g = mf[o : o + 2 * g].reshape((g, 2))
    o += 2 * g
    tip_S = mf[o : o + 150].reshape((10, 15))
    tip_props = mf[o + 150 : o + 155]
    tip_ct, tip_st, precone = mf[o + 155], mf[o + 156], mf[o + 157]
    return _loads_kernel(
        q, root_idx, S_g, wl_g, props0, trig0, tip_on_node, tip_idx, tip_props_g, tip_trig_g,
        tip_S, tip_props, tip_ct, tip_st, hinge_idx, precone, theta_p, nodal_idx,
        values, deflections, work,
    )  # fmt: skip


@numba.njit(**JIT)
def _gather_element_dofs(q, idx, out):  # pragma: no cover - numba
    for a in range(idx.shape[0]):
        out[a] = q[idx[a]] if idx[a] >= 0 else 0.0


@numba.njit(**JIT)
def _blade_to_hub(x0, x1, x2, ct, st, cz, sz, cb, sb):  # pragma: no cover - numba
    """``T_fr^T T_lf^T T_pl^T x`` (Eq. 5) from the cos and sin of theta, zeta and beta."""
    x1, x2 = ct * x1 - st * x2, st * x1 + ct * x2
    x0, x1 = cz * x0 + sz * x1, -sz * x0 + cz * x1
    x0, x2 = cb * x0 - sb * x2, sb * x0 + cb * x2
    return x0, x1, x2


@numba.njit(**JIT)
def _loads_kernel(
    q, root_idx, S_g, wl_g, props0, trig0, tip_on_node, tip_idx, tip_props_g, tip_trig_g,
    tip_S, tip_props, tip_ct, tip_st, hinge_idx, precone, theta_p, nodal_idx,
    values, deflections, work,
):  # fmt: skip  # pragma: no cover - numba
    """`CompiledLoads.evaluate`: the module docstring's loads, Eq. 5's frames for the hub."""
    q_e, fe, z, g = work[:15], work[15:30], work[30:40], work[40:50]
    _gather_element_dofs(q, root_idx, q_e)
    _element_elastic_force_trig(q_e, S_g, wl_g, props0, trig0, fe, z, g)
    m_tor, m_flap, m_lag = -fe[_PHI1], -fe[_WP1], -fe[_VP1]
    beta = precone + (q[hinge_idx[0]] if hinge_idx[0] >= 0 else 0.0)
    zeta = q[hinge_idx[1]] if hinge_idx[1] >= 0 else 0.0
    theta = theta_p + (q[hinge_idx[2]] if hinge_idx[2] >= 0 else 0.0)
    # M_hub = T_fr^T T_lf^T T_pl^T M_blade, M_blade = (m_tor, -m_flap, m_lag); F alike
    ct, st = math.cos(theta), math.sin(theta)
    cz, sz = math.cos(zeta), math.sin(zeta)
    cb, sb = math.cos(beta), math.sin(beta)
    x0, x1, x2 = _blade_to_hub(m_tor, -m_flap, m_lag, ct, st, cz, sz, cb, sb)
    values[0], values[1], values[2] = m_lag, m_flap, m_tor
    values[3], values[4], values[5] = x2, -x1, x0
    values[7], values[8], values[9] = -fe[_U1], -fe[_V1], -fe[_W1]
    values[10], values[11], values[12] = _blade_to_hub(
        -fe[_U1], -fe[_V1], -fe[_W1], ct, st, cz, sz, cb, sb
    )
    _gather_element_dofs(q, tip_idx, q_e)
    if tip_on_node:
        _element_elastic_force_trig(q_e, S_g, wl_g, tip_props_g, tip_trig_g, fe, z, g)
        values[6] = fe[_VP2]
    else:
        _local_vars(tip_S, q_e, z)
        e0, _, _, tau, n_ax, m_l, m_f, kl_v, kl_w, kl_p, kf_v, kf_w, kf_p = _section_terms_trig(
            z, tip_props, tip_ct, tip_st
        )
        _fill_gradient(z, tip_props, e0, tau, n_ax, m_l, m_f, kl_v, kl_w, kl_p, kf_v, kf_w, kf_p, g)
        values[6] = g[4]  # dU'/dv''
    finite = True
    for i in range(q.shape[0]):
        finite = finite and math.isfinite(q[i])
    for i in range(values.shape[0]):
        finite = finite and math.isfinite(values[i])
    for row in range(4):
        for node in range(nodal_idx.shape[1]):
            i = nodal_idx[row, node]
            deflections[row, node] = q[i] if i >= 0 else 0.0
    return finite
