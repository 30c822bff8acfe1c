"""The root loads against the air loads that cause them (issue 16): the rotor's thrust from
the root forces, the hover torsion from the section moments.

The root loads are the root element's elastic generalized forces at its clamped DOFs
(`solver.loads`, paper Sec. II-G). By the element's equilibrium these are the loads on the
whole blade less the root node's consistent share of the loads on the root element itself
(``int N_1 f dx`` over it, ``N_1`` the root node's shape function): the loads leave out that
share, of the order of the element length times the load per length at the root.

1. Thrust: on the trimmed Sec. IV baseline rotor (4 deg steps, 10 elements), N times the
   mean root vertical force (hub frame) over a revolution, over ``rho pi R^2 (Omega R)^2``,
   is the disk's C_T the trim reports (the sum of the air loads' vertical components), within
   0.4 %: once periodic, the blade's vertical inertia averages out over the revolution (the
   shaft axis is fixed in the rotating frame, so neither the centrifugal nor the Coriolis
   force has a part along it), and what differs is the root element's share (measured
   0.27 % high at 10 elements, 0.48 % at 5, 0.14 % at 20, at da10676:
   first order in the element length; the 5-element rotor is checked to be further off).
2. Hover torsion: a stiff hingeless blade (EI 1e8, GJ 1e7 N m^2: tip twist 3e-5 rad) at 6
   deg collective, a table of linear lift, ``c_d`` 0.01 and ``c_m`` -0.02, the aerodynamic
   centre 3 cm ahead of the pitch axis, ``I_lag`` 0.18 and ``I_flap`` 0.045 kg m. The root
   torsion (nose up) is the integral over the span of the quarter-chord moment ``q c^2
   c_m``, the lift's offset ``e F_p`` (F_p the force along the section normal), the
   propeller moment ``-Omega^2 (I_lag - I_flap) sin theta cos theta`` and the moments of the
   section forces about the root axis at the deflected position (``v F_z - w F_y``), with
   the strip loads at the model's inflow lambda_0 and pitch ``theta = theta_0 + phi`` (hover:
   ``u_t = Omega r cos theta + lambda Omega R sin theta``, ``u_p = -Omega r sin theta +
   lambda Omega R cos theta``; the model's deflections v, w, phi interpolated linearly
   between the nodes; 64 Gauss points), less the root node's share of them (``N_1 = (1 -
   xi)(1 - 2 xi)``, the quadratic twist element): within 0.03 N m of 94.2 N m (the parts:
   -140, +128 and -83 N m; the deflections, interpolated, change the sum by 0.06 N m, most
   of it the elastic twist's effect on the lift: half of that; measured 0.015 N m, against
   0.041 N m without the deflections). The share left out is 1.36 N m,
   1.6 % of the propeller moment (uniform along the span: ``L / 6`` of it on the root node).
"""

from __future__ import annotations

import functools
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest

from solver.aero.c81 import C81Table, CoefficientTable, write_c81
from solver.params import BladeModel, model_from_dict
from solver.simulation import Inputs, RotorSimulation
from tests.solver.test_aero_flapping import ALPHA_DEG, CL
from tests.stated import DOCS, stated

CD, CM, AC_OFFSET_M = 0.01, -0.02, 0.03
I_LAG, I_FLAP = 0.18, 0.045
RADIUS_M, CHORD_M, RHO = 6.0, 0.4, 1.225
N_ELEMENTS, COLLECTIVE = 10, math.radians(6.0)
_TABLES = tempfile.TemporaryDirectory(prefix="rotor-sim-torsion-")


def _norm(sim: RotorSimulation) -> float:
    rotor = sim.model.rotor
    return RHO * math.pi * rotor.radius_m**2 * (rotor.rotor_speed_rad_s * rotor.radius_m) ** 2


def _trimmed_root_thrust(n_elements: int) -> tuple[float, float]:
    """(C_T of the root forces, C_T of the disk) of the trimmed baseline, one revolution."""
    sim = RotorSimulation.from_preset(
        "stiff-inplane-baseline",
        4.0,
        changes={"aerodynamics.enabled": True, "mesh.n_elements": n_elements},
    )
    result = sim.trim()
    assert result.converged, result.message
    n = round(sim.steps_per_revolution)
    force = np.empty(n)
    for k in range(n):
        force[k] = sim.step().root_vertical_force_hub_n
    assert sim.inflow is not None
    root = sim.model.rotor.n_blades * float(np.mean(force)) / _norm(sim)
    return root, sim.inflow.last_revolution()[0]


def test_the_root_forces_carry_the_disk_thrust() -> None:
    root, disk = _trimmed_root_thrust(N_ELEMENTS)
    assert disk == pytest.approx(0.006, abs=1e-5)  # the trim's target and tolerance
    assert abs(root / disk - 1.0) <= 0.004
    elements, percent = stated(
        DOCS / "aeroelastic-rotor.md",
        "On the trimmed baseline rotor ((N) elements) the thrust of the root forces, N times the"
        " mean root vertical force, is (N) % above the disk's C_T",
    )
    assert elements == N_ELEMENTS
    assert percent.holds(100.0 * (root / disk - 1.0), rel=0.01)  # the trim's spread
    coarse, coarse_disk = _trimmed_root_thrust(5)
    assert abs(coarse / coarse_disk - 1.0) > 1.5 * abs(root / disk - 1.0)  # the share, O(L)


@functools.cache
def _table() -> Path:
    mach = np.array([0.0, 1.0])
    ones = np.ones((ALPHA_DEG.size, 2))
    table = C81Table(
        "linear lift, constant drag and moment",
        CoefficientTable(ALPHA_DEG, mach, np.repeat(CL[:, None], 2, axis=1)),
        CoefficientTable(ALPHA_DEG, mach, CD * ones),
        CoefficientTable(ALPHA_DEG, mach, CM * ones),
    )
    path = Path(_TABLES.name) / "torsion.c81"
    write_c81(table, path)
    return path


def stiff_blade() -> BladeModel:
    """The stiff hingeless blade of the module docstring (item 2)."""
    segment = dict(
        x_start_m=0.0, x_end_m=RADIUS_M, mass_kg_m=9.0, ea_n=1e10, ei_flap_nm2=1e8,
        ei_lag_nm2=1e8, gj_nm2=1e7, i_flap_kg_m=I_FLAP, i_lag_kg_m=I_LAG,
    )  # fmt: skip
    return model_from_dict(
        {
            "name": "stiff-torsion",
            "rotor": {"radius_m": RADIUS_M, "rotor_speed_rpm": 300.0, "chord_m": CHORD_M},
            "blade": {"segments": [segment]},
            "mesh": {"n_elements": N_ELEMENTS},
            "damping": {"modes": ["1F", "1L", "1T"], "ratio": 0.05},
            "aerodynamics": {"enabled": True, "airfoil": str(_table()), "ac_offset_m": AC_OFFSET_M},
        }
    )


def _torsion_per_length(x, lambda_0, omega, v, w, phi) -> np.ndarray:
    """The nose-up moment per length (N m / m) about the root axis at stations ``x`` (m) of
    the blade in hover (module docstring, item 2), deflections ``v, w`` (m, pitch frame) and
    elastic twist ``phi`` (rad) there."""
    th = COLLECTIVE + phi
    s, c = np.sin(th), np.cos(th)
    u_t = omega * x * c + lambda_0 * omega * RADIUS_M * s
    u_p = -omega * x * s + lambda_0 * omega * RADIUS_M * c
    speed = np.hypot(u_t, u_p)
    cl = np.interp(np.degrees(np.arctan2(-u_p, u_t)), ALPHA_DEG, CL)
    q = 0.5 * RHO * speed**2
    f_t = q * CHORD_M * (-cl * u_p - CD * u_t) / speed  # along the chord, to the leading edge
    f_p = q * CHORD_M * (cl * u_t - CD * u_p) / speed  # along the section normal
    f_y, f_z = f_t * c - f_p * s, f_t * s + f_p * c  # rotating frame: along the rotation, up
    y, z = v * c - w * s, v * s + w * c
    propeller = -(omega**2) * (I_LAG - I_FLAP) * s * c
    return q * CHORD_M**2 * CM + AC_OFFSET_M * f_p + propeller + y * f_z - z * f_y


def test_hover_root_torsion_is_the_section_moments() -> None:
    model = stiff_blade()
    sim = RotorSimulation(model, 4.0)
    sim.step(Inputs(collective_rad=COLLECTIVE, advance_ratio=0.0, air_density_kg_m3=RHO))
    n = round(sim.steps_per_revolution)
    sim.run(10 * n)
    torsion = np.empty(n)
    for k in range(n):
        out = sim.step()
        torsion[k] = out.root_torsion_moment_blade_nm
    assert sim.inflow is not None
    lambda_0 = sim.inflow.inflow_states[0]
    omega = model.rotor.rotor_speed_rad_s
    nodes = out.span_station_m

    def moment(x: np.ndarray) -> np.ndarray:
        v, w = np.interp(x, nodes, out.lag_m), np.interp(x, nodes, out.flap_m)
        phi = np.interp(x, nodes, out.torsion_rad)
        return _torsion_per_length(x, lambda_0, omega, v, w, phi)

    xi, weight = np.polynomial.legendre.leggauss(64)
    xi, weight = 0.5 * (xi + 1.0), 0.5 * weight
    total = RADIUS_M * float(np.sum(weight * moment(RADIUS_M * xi)))
    length = RADIUS_M / N_ELEMENTS
    share = length * float(np.sum(weight * (1.0 - xi) * (1.0 - 2.0 * xi) * moment(length * xi)))
    ours = float(np.mean(torsion))
    assert ours == pytest.approx(total - share, abs=0.03)
    propeller = -(omega**2) * (I_LAG - I_FLAP) * math.sin(COLLECTIVE) * math.cos(COLLECTIVE)
    assert share == pytest.approx(propeller * length / 6.0, rel=0.02)  # what the loads omit
    (percent,) = stated(DOCS / "aeroelastic-rotor.md", "which is (N) % of the propeller moment")
    assert percent.holds(100.0 * share / (propeller * RADIUS_M))
