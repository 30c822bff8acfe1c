"""Root and tip loads from the generalized structural forces (paper Sec. II-G).

"The root bending moments are calculated using the generalized structural forces
corresponding to the degrees of freedom": the elastic generalized force ``f_E = dU/dq`` of the
root element at its clamped root DOFs is what the root fitting must supply to the blade. The
loads reported here are their opposites, the loads the blade applies to the root fitting,
which equal the internal resultants at the root (linear limit in brackets):

- lag moment ``-f_E[v'_1]`` about +z of the blade frame  (``EI_lag v''(0)``),
- flap moment ``-f_E[w'_1]`` about -y, i.e. positive when the blade bends up (``EI_flap w''(0)``),
- torsion ``-f_E[phi_1]`` about +x, nose up positive  (``GJ phi'(0)``),
- axial force ``-f_E[u_1]``, tension positive  (``EA u'(0)``),
- lag and flap shear ``-f_E[v_1]``, ``-f_E[w_1]`` along +y and +z.

Blade frame: the pitch frame at the root (x along the pitch axis, y toward the leading edge,
z up when the pitch is zero). Hub frame: the rotating hub frame; the moment vector is rotated
by the pitch (and any hinge angles) as in Eq. 5: ``M_hub = T_fr^T T_lf^T T_pl^T M_blade``.

The tip lag moment (Sec. IV-D, Fig. 33-34) is the internal lag bending moment just inboard of
the absorber: the element's nodal force ``f_E[v'_2]`` when the absorber sits on a node, the
section moment ``dU'/dv''`` otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from solver.kinematics import T_fr, T_lf, T_pl
from solver.structure.element import section_energy_density, shape_matrix
from solver.system import BladeSystem

# element-local DOF indices (docs/solver-conventions.md)
_U1, _V1, _VP1, _W1, _WP1, _PHI1 = 0, 4, 5, 8, 9, 12
_VP2 = 7


@dataclass(frozen=True)
class RootLoads:
    """Loads the blade applies to its root fitting (N, N m), see the module docstring."""

    lag_moment_blade: float
    flap_moment_blade: float
    torsion_moment_blade: float
    lag_moment_hub: float
    flap_moment_hub: float
    torsion_moment_hub: float
    axial_force: float
    lag_shear: float
    flap_shear: float
    tip_lag_moment: float


def root_loads(system: BladeSystem, q: np.ndarray, t: float = 0.0) -> RootLoads:
    """Root loads at state ``q`` (n_dof,) and time ``t`` (s, for the pitch angle)."""
    f = system.element_elastic_force(q, 0)
    m_tor, m_flap, m_lag = -f[_PHI1], -f[_WP1], -f[_VP1]
    # moment vector in blade-frame components: about x, y (flap is about -y), z
    moment_blade = np.array([m_tor, -m_flap, m_lag])
    beta, zeta, theta = hinge_angles(system, q, t)
    rotation = T_fr(beta).T @ T_lf(zeta).T @ T_pl(theta).T
    moment_hub = rotation @ moment_blade
    return RootLoads(
        lag_moment_blade=float(m_lag),
        flap_moment_blade=float(m_flap),
        torsion_moment_blade=float(m_tor),
        lag_moment_hub=float(moment_hub[2]),
        flap_moment_hub=float(-moment_hub[1]),
        torsion_moment_hub=float(moment_hub[0]),
        axial_force=float(-f[_U1]),
        lag_shear=float(-f[_V1]),
        flap_shear=float(-f[_W1]),
        tip_lag_moment=tip_lag_moment(system, q),
    )


def root_lag_moment(system: BladeSystem, q: np.ndarray) -> float:
    """Lagwise root bending moment in the blade frame (N m): ``-f_E[v'_1]`` of element 0."""
    return float(-system.element_elastic_force(q, 0)[_VP1])


def hinge_angles(system: BladeSystem, q: np.ndarray, t: float) -> tuple[float, float, float]:
    """beta (with precone), zeta and theta (swashplate plus pitch hinge) at ``q``, ``t`` (rad)."""
    idx = system.dofs.hinge_index
    values = [float(q[i]) if i >= 0 else 0.0 for i in idx]
    beta = values[0] + system.model.hinges.precone_rad
    theta = values[2] + system.pitch(t)[0]
    return beta, values[1], theta


def tip_lag_moment(system: BladeSystem, q: np.ndarray, station_m: float | None = None) -> float:
    """Internal lag bending moment just inboard of ``station_m`` (default: the absorber, else
    the tip), N m, same sign convention as the root lag moment."""
    model = system.model
    if station_m is None:
        station_m = model.absorber.station_m if model.absorber is not None else model.length_m
    length = system.element_length_m
    element = min(max(int(np.ceil(station_m / length - 1e-9)) - 1, 0), model.n_elements - 1)
    xi = (station_m - element * length) / length
    if abs(xi - 1.0) < 1e-9:
        return float(system.element_elastic_force(q, element)[_VP2])
    idx = system.dofs.element_dofs[element]
    q_e = np.zeros(15)
    q_e[idx >= 0] = q[idx[idx >= 0]]
    z = shape_matrix(xi, length) @ q_e
    segment = model.segment_at(station_m)
    props = np.array(
        [segment.ea_n, segment.ei_flap_nm2, segment.ei_lag_nm2, segment.gj_nm2, segment.ea_ka2_nm2]
    )
    _, gradient, _ = section_energy_density(z, props, segment.pretwist_rad)
    return float(gradient[4])  # dU'/dv'' = EI_lag v'' in the linear limit
