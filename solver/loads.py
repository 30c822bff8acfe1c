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
by the pitch (and any hinge angles) as in Eq. 5: ``M_hub = T_fr^T T_lf^T T_pl^T M_blade``,
and the root force (axial, lag shear, flap shear) alike into its hub components: radial (x,
out), in-plane (y, along the rotation) and vertical (z, up along the shaft).

The tip lag moment (Sec. IV-D, Fig. 33-34) is the internal lag bending moment just inboard of
the absorber: the element's nodal force ``f_E[v'_2]`` when the absorber sits on a node, the
section moment ``dU'/dv''`` otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from solver._loads_kernel import N_VALUES, _packed_loads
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
    radial_force_hub: float
    inplane_force_hub: float
    vertical_force_hub: float


def root_loads(system: BladeSystem, q: np.ndarray, t: float = 0.0) -> RootLoads:
    """Root loads at state ``q`` (n_dof,) and time ``t`` (s, for the pitch angle)."""
    f = system.element_elastic_force(q, 0)
    m_tor, m_flap, m_lag = -f[_PHI1], -f[_WP1], -f[_VP1]
    # moment vector in blade-frame components: about x, y (flap is about -y), z
    moment_blade = np.array([m_tor, -m_flap, m_lag])
    beta, zeta, theta = hinge_angles(system, q, t)
    rotation = T_fr(beta).T @ T_lf(zeta).T @ T_pl(theta).T
    moment_hub = rotation @ moment_blade
    force_hub = rotation @ np.array([-f[_U1], -f[_V1], -f[_W1]])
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
        radial_force_hub=float(force_hub[0]),
        inplane_force_hub=float(force_hub[1]),
        vertical_force_hub=float(force_hub[2]),
    )


LOAD_NAMES = (
    "root_lag_moment_blade_nm",
    "root_flap_moment_blade_nm",
    "root_torsion_moment_blade_nm",
    "root_lag_moment_hub_nm",
    "root_flap_moment_hub_nm",
    "root_torsion_moment_hub_nm",
    "tip_lag_moment_nm",
    "root_axial_force_n",
    "root_lag_shear_n",
    "root_flap_shear_n",
)
"""The first entries of `CompiledLoads.evaluate`'s ``values``, named as in RotorLoads.msg."""
HUB_FORCE_NAMES = (
    "root_radial_force_hub_n",
    "root_inplane_force_hub_n",
    "root_vertical_force_hub_n",
)
"""The last entries of ``values``: the root force in the hub frame (the root wrench's force)."""
if N_VALUES != len(LOAD_NAMES) + len(HUB_FORCE_NAMES):  # pragma: no cover - a wrong edit
    raise AssertionError("solver._loads_kernel.N_VALUES does not match the load names")
DEFLECTION_NAMES = ("axial_m", "lag_m", "flap_m", "torsion_rad")
"""The rows of `CompiledLoads.evaluate`'s ``deflections``: u, v, w, phi at the nodes."""


class CompiledLoads:
    """`root_loads` and the nodal deflections of one `BladeSystem`, compiled, no allocation.

    The same loads as `root_loads` (to round-off: the residual-only elastic kernel), for the
    per-step outputs of `solver.simulation.RotorSimulation`: about 1 us against 30 us.

    Attributes
    ----------
    span_station_m : ndarray (n_elements + 1,)
        The beam nodes, root (clamped, zero deflection) to tip (m), read-only.
    """

    def __init__(self, system: BladeSystem) -> None:
        model, dofs = system.model, system.dofs
        n_el, length = model.n_elements, system.element_length_m
        self._root_idx = np.ascontiguousarray(dofs.element_dofs[0])
        S_g, wl_g, props0, trig0 = system.elastic_quadrature(0)
        self._S_g, self._wl_g, self._props0, self._trig0 = S_g, wl_g, props0, trig0
        station = model.absorber.station_m if model.absorber is not None else model.length_m
        element = min(max(int(np.ceil(station / length - 1e-9)) - 1, 0), n_el - 1)
        xi = (station - element * length) / length
        self._tip_on_node = abs(xi - 1.0) < 1e-9
        self._tip_idx = np.ascontiguousarray(dofs.element_dofs[element])
        _, _, self._tip_props_g, self._tip_trig_g = system.elastic_quadrature(element)
        self._tip_S = shape_matrix(xi, length)
        seg = model.segment_at(station)
        self._tip_props = np.array(
            [seg.ea_n, seg.ei_flap_nm2, seg.ei_lag_nm2, seg.gj_nm2, seg.ea_ka2_nm2]
        )
        self._tip_trig = np.array([math.cos(seg.pretwist_rad), math.sin(seg.pretwist_rad)])
        self._hinge_idx = np.ascontiguousarray(dofs.hinge_index)
        self._precone = model.hinges.precone_rad
        nodal = np.full((4, n_el + 1), -1, dtype=np.int64)
        for row, kind in enumerate(("u", "v", "w", "phi")):
            for node in range(1, n_el + 1):
                nodal[row, node] = dofs.node_dof(node, kind)
        self._nodal_idx = nodal
        self.span_station_m: NDArray[np.float64] = np.arange(n_el + 1, dtype=np.float64) * length
        self.span_station_m.flags.writeable = False
        # one float and one int array for the compiled call (dispatch costs per argument):
        # the section data, then the loads (`values`) and work space (50)
        floats = (
            self._S_g, self._wl_g, self._props0, self._trig0, self._tip_props_g,
            self._tip_trig_g, self._tip_S, self._tip_props, self._tip_trig,
            np.array([self._precone]), np.zeros(N_VALUES + 50),
        )  # fmt: skip
        self._mf = np.concatenate([np.asarray(a, dtype=np.float64).ravel() for a in floats])
        head = [S_g.shape[0], n_el + 1, int(self._tip_on_node)]
        ints = (head, self._root_idx, self._tip_idx, self._hinge_idx, nodal.ravel())
        self._mi = np.concatenate([np.asarray(a, dtype=np.int64).ravel() for a in ints])
        self.values: NDArray[np.float64] = self._mf[-N_VALUES - 50 : -50]
        """The loads of the last evaluation (13,), `LOAD_NAMES` + `HUB_FORCE_NAMES` (N m, N)."""

    @property
    def n_nodes(self) -> int:
        """Beam nodes, root included."""
        return self.span_station_m.shape[0]

    def packed(self) -> tuple[np.ndarray, np.ndarray]:
        """``(floats, ints)``: the arrays of the compiled kernel (`BladeSystem.attach_loads`
        takes them); the loads land in :attr:`values`."""
        return self._mf, self._mi

    def evaluate(self, q: np.ndarray, swashplate_pitch_rad: float, deflections: np.ndarray) -> bool:
        """The loads at state ``q`` (n_dof,) into :attr:`values` (13,) (N m, N)
        and u, v, w, phi at the nodes into ``deflections`` (4, n_nodes) (m, rad); the pitch
        frame at the root is turned by the swashplate pitch ``theta_p`` (rad) in force at
        q's time. Returns False if q or any output is not finite."""
        return _packed_loads(q, self._mf, self._mi, swashplate_pitch_rad, deflections)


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
