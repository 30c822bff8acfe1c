"""Root and tip loads from the generalized structural forces (Sec. II-G), statically checked.

Reference: statics of a cantilever (closed form): a tip force P gives a root moment P L, a
root shear P and a moment P (L - x) at station x; a tip torque T gives a root torsion T. The
loads are computed at the static equilibrium of the (nonlinear) FE model under small loads,
where geometric nonlinearity is below 1e-5 relative; tolerance 1e-4.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.loads import root_loads, tip_lag_moment
from solver.modes import static_equilibrium
from solver.params import load_preset
from solver.system import BladeSystem

L = 6.0


def _static(kind: str, load: float, collective_rad: float = 0.0) -> tuple[BladeSystem, np.ndarray]:
    model = load_preset("uniform-blade")
    holder: dict[str, BladeSystem] = {}

    def force(t: float, out: np.ndarray) -> None:
        out[holder["s"].dofs.node_dof(model.n_elements, kind)] += load

    system = BladeSystem(model, applied_force=force)
    holder["s"] = system
    system.controls.collective_rad = collective_rad
    q = static_equilibrium(system, tol=1e-12)
    return system, q


def test_tip_lag_force_gives_root_moment_p_l_and_shear_p() -> None:
    system, q = _static("v", 100.0)
    loads = root_loads(system, q)
    assert loads.lag_moment_blade == pytest.approx(100.0 * L, rel=1e-4)
    assert loads.lag_shear == pytest.approx(100.0, rel=1e-4)
    assert abs(loads.flap_moment_blade) < 1e-6 * 100.0 * L
    # internal moment along the span: P (L - x), at nodes and between them
    for x in (1.8, 3.0, 4.5):
        assert tip_lag_moment(system, q, x) == pytest.approx(100.0 * (L - x), rel=1e-3)
    assert abs(tip_lag_moment(system, q)) < 1e-6 * 100.0 * L  # free tip


def test_tip_flap_force_gives_root_flap_moment() -> None:
    system, q = _static("w", 50.0)
    loads = root_loads(system, q)
    assert loads.flap_moment_blade == pytest.approx(50.0 * L, rel=1e-4)
    assert loads.flap_shear == pytest.approx(50.0, rel=1e-4)


def test_tip_torque_gives_root_torsion() -> None:
    system, q = _static("phi", 20.0)
    assert root_loads(system, q).torsion_moment_blade == pytest.approx(20.0, rel=1e-4)


def test_hub_frame_rotates_the_moments_by_the_pitch() -> None:
    theta = math.radians(10.0)
    system, q = _static("v", 100.0, collective_rad=theta)
    loads = root_loads(system, q)
    # lag moment about the blade z axis, which is pitched by theta about x: in the hub frame
    # it has components cos(theta) about z and sin(theta) about -y (flap)
    assert loads.lag_moment_hub == pytest.approx(loads.lag_moment_blade * math.cos(theta), rel=1e-9)
    assert loads.flap_moment_hub == pytest.approx(
        loads.lag_moment_blade * math.sin(theta) + loads.flap_moment_blade * math.cos(theta),
        rel=1e-9,
    )


def test_hub_frame_rotates_the_root_force_by_the_pitch() -> None:
    """A tip flap force P on the blade pitched by theta: the root flap shear P along the blade
    z axis, in the hub frame P sin(theta) against the rotation (-y) and P cos(theta) up; the
    radial force is the axial force (no flap or lag hinge angle)."""
    theta = math.radians(10.0)
    system, q = _static("w", 100.0, collective_rad=theta)
    loads = root_loads(system, q)
    assert loads.flap_shear == pytest.approx(100.0, rel=1e-4)
    assert loads.radial_force_hub == pytest.approx(loads.axial_force, abs=1e-9)
    c, s = math.cos(theta), math.sin(theta)
    assert loads.inplane_force_hub == pytest.approx(
        c * loads.lag_shear - s * loads.flap_shear, rel=1e-12
    )
    assert loads.vertical_force_hub == pytest.approx(
        s * loads.lag_shear + c * loads.flap_shear, rel=1e-12
    )


def test_rotating_blade_root_axial_force_is_the_centrifugal_force() -> None:
    """Exact reference: EA u'' = -m Omega^2 (x + u), u(0) = 0, u'(L) = 0 gives the root
    tension EA (1 / cos(k L) - 1), k^2 = m Omega^2 / EA. The paper's root load is the elastic
    generalized force of the root element; it differs from the reaction by the element's
    consistent share of the distributed centrifugal load at the root node,
    m Omega^2 L_e^2 / 60 for the cubic Lagrange u (integral of x N_1 over the element), which
    is added back here (with x for x + u: the u part, about 6e-7 relative, is left out, hence
    the tolerance 2e-6)."""
    omega = 10.0 * math.pi
    model = load_preset("uniform-blade")
    rotor = model.rotor.__class__(radius_m=6.0, rotor_speed_rad_s=omega)
    system = BladeSystem(model.with_changes(rotor=rotor))
    q = static_equilibrium(system, tol=1e-12)
    m, ea = 10.0, 1.0e8
    k = math.sqrt(m * omega**2 / ea)
    exact = ea * (1.0 / math.cos(k * L) - 1.0)
    root_share = m * omega**2 * system.element_length_m**2 / 60.0
    assert root_loads(system, q).axial_force + root_share == pytest.approx(exact, rel=2e-6)
