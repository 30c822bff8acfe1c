"""Verification ladder, rung 2: modes of the rotating uniform cantilever and articulated blade.

References (all independent of the FE model, in ``tests/reference``):

- `rotating_beam`: uniform rotating cantilever, Frobenius series of Wright et al. (1982) with
  a tip point mass per Bir (2010) (the tip mass enters the tension and the shear condition);
  lag ``omega_L^2 = omega_F(EI_lag)^2 - Omega^2``.
- `beam_closed_form`: the clamped-free bar ``(pi / 2L) sqrt(EA / m)`` (axial frequency).
- `rigid_blade`: rigid articulated blade, ``nu_beta``, ``nu_zeta`` with hinge offset and springs.

The rotation parameter is ``lambda^2 = m Omega^2 L^4 / EI_flap``; lambda = 12 is Omega = 45.6
rad/s (436 rpm) for the Table 1 blade. Rotary inertia is switched off (``I = 1e-9 kg m``) so
that the Euler-Bernoulli references apply.

What the references lack, and the tolerances
--------------------------------------------
The FE beam is extensible (axial DOF, EA finite). Two effects follow, both O(1 / EA):

1. Centrifugal stretching moves the mass outward and raises the tension: with the Table 1
   EA = 1e8 N the FE flap frequencies lie above Wright's by up to 0.14 % (lambda = 12); with a
   tip mass equal to the blade mass the root tension reaches 1.1e6 N (strain 1.1 %) and the
   excess 0.50 %. With EA = 1e10 N the excess is < 0.03 % (mesh error of 3F with 10 elements).
2. The Coriolis coupling of lag and axial motion (``2 m Omega u_dot`` / ``-2 m Omega v_dot``)
   softens lag. Treating the axial modes (unit modal mass, frequencies omega_k, overlaps c_k
   with the lag mode, sum c_k^2 = 1) as a perturbation,
   ``d omega / omega = -2 Omega^2 sum_k c_k^2 / (omega_k^2 - Omega^2 - omega^2)``, bounded by
   ``-2 Omega^2 / (omega_u1^2 - Omega^2 - omega^2)`` with omega_u1 the first bar frequency
   (0.61 % at lambda = 12 for EA = 1e8; measured 1L: -0.40 %).

Tolerances: flap 0.5 % at EA = 1e8 (the ladder's requirement) and 0.05 % at EA = 1e10;
lag within that Coriolis bound plus 3e-4 (mesh and stretching), tip-mass cases (EA = 1e10) 0.5 %,
articulated rigid blade 2e-4 (residual flexibility (Omega / omega_elastic)^2 ~ 1e-5 with
the blade 1e4 times stiffer, and the Coriolis bound above, 2e-5).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from solver.modes import Mode, compute_modes, linearized_matrices
from solver.params import (
    BladeModel,
    Hinge,
    Hinges,
    ParameterError,
    PointMass,
    StructuralDamping,
    load_preset,
    model_from_dict,
)
from solver.system import BladeSystem
from tests.reference.beam_closed_form import axial_frequencies
from tests.reference.rigid_blade import rigid_blade_inertia, rigid_blade_nu
from tests.reference.rotating_beam import rotating_beam_frequencies, rotating_flap_mu

pytestmark = pytest.mark.numerics  # eigen solves: again under forced kernels (make test-portable)

TABLE1_EA = 1.0e8  # N
STIFF_EA = 1.0e10  # N
TINY_INERTIA = 1e-9  # kg m
BASE = load_preset("uniform-blade")
SEG = BASE.segments[0]
L, MASS = SEG.x_end_m, SEG.mass_kg_m
EI_F, EI_L = SEG.ei_flap_nm2, SEG.ei_lag_nm2
FLAP_SCALE = math.sqrt(EI_F / (MASS * L**4))  # rad/s per unit mu; Omega = lambda * FLAP_SCALE
FAST_LAMBDAS = (0, 6, 12)
ALL_LAMBDAS = tuple(range(13))


def _beam_model(ea: float, tip_ratio: float = 0.0, n_elements: int = 10) -> BladeModel:
    segment = dataclasses.replace(SEG, ea_n=ea, i_flap_kg_m=TINY_INERTIA, i_lag_kg_m=TINY_INERTIA)
    points = (PointMass(mass_kg=tip_ratio * MASS * L, station_m=L),) if tip_ratio > 0 else ()
    return BASE.with_changes(
        segments=(segment,),
        point_masses=points,
        damping=StructuralDamping(),
        n_elements=n_elements,
    )


@functools.lru_cache(maxsize=128)
def _modes(ea: float, tip_ratio: float, lam: float) -> tuple[Mode, ...]:
    omega = lam * FLAP_SCALE
    return tuple(
        compute_modes(_beam_model(ea, tip_ratio), omega, n_modes=12, include_damping=False)
    )


def _group(modes: tuple[Mode, ...], group: str, n: int) -> np.ndarray:
    """Circular frequencies (rad/s) of the first n modes labelled 1<group>, 2<group>, ..."""
    by_label = {m.label: m.frequency_hz for m in modes}
    return 2.0 * math.pi * np.array([by_label[f"{k}{group}"] for k in range(1, n + 1)])


def _check_flap(ea: float, tip_ratio: float, lam: float, tol: float) -> None:
    fe = _group(_modes(ea, tip_ratio, lam), "F", 3) / FLAP_SCALE
    ref = rotating_flap_mu(lam, 3, tip_mass_ratio=tip_ratio)
    err = fe / ref - 1.0
    assert np.all(np.abs(err) < tol), (ea, tip_ratio, lam, err)


def _first_bar_frequency(ea: float, tip_ratio: float) -> float:
    """Clamped-free bar with a tip mass a m L: z tan z = 1 / a, omega = z / L sqrt(EA / m)."""
    if tip_ratio == 0.0:
        return float(axial_frequencies(ea, MASS, L, 1)[0])
    z = brentq(lambda s: s * math.tan(s) - 1.0 / tip_ratio, 1e-9, math.pi / 2 - 1e-12)
    return z / L * math.sqrt(ea / MASS)


def _check_lag(ea: float, tip_ratio: float, lam: float) -> np.ndarray:
    omega_rotor = lam * FLAP_SCALE
    fe = _group(_modes(ea, tip_ratio, lam), "L", 2)
    ref = rotating_beam_frequencies(
        EI_L, MASS, L, omega_rotor, 2, direction="lag", M_tip=tip_ratio * MASS * L
    )
    err = fe / ref - 1.0
    w_u1 = _first_bar_frequency(ea, tip_ratio)
    bound = 2.0 * omega_rotor**2 / (w_u1**2 - omega_rotor**2 - ref**2)
    assert np.all(err >= -bound - 3e-4) and np.all(err <= 3e-4), (ea, lam, err, bound)
    return err


# ------------------------------------------------------------------ flap: Wright et al. (1982)
@pytest.mark.parametrize("lam", FAST_LAMBDAS)
def test_flap_vs_wright_table1_ea(lam: float) -> None:
    """Flap 1-3 within 0.5 % of Wright et al. with EA = 1e8 N (measured <= 0.14 %)."""
    _check_flap(TABLE1_EA, 0.0, lam, 5e-3)


@pytest.mark.parametrize("lam", FAST_LAMBDAS)
def test_flap_vs_wright_stiff_ea(lam: float) -> None:
    """With EA = 1e10 N the stretching excess is gone: 0.05 % (measured <= 0.026 %)."""
    _check_flap(STIFF_EA, 0.0, lam, 5e-4)


@pytest.mark.slow
def test_flap_vs_wright_full_sweep() -> None:
    """lambda = 0, 1, ..., 12: 0.5 % at EA = 1e8 N, 0.05 % at EA = 1e10 N."""
    for lam in ALL_LAMBDAS:
        _check_flap(TABLE1_EA, 0.0, lam, 5e-3)
        _check_flap(STIFF_EA, 0.0, lam, 5e-4)


def test_extensibility_excess_scales_with_compliance() -> None:
    """The flap excess over Wright is the O(1/EA) stretching: at lambda = 12 it is positive at
    EA = 1e8 N and 100x smaller (within a factor 2, and the mesh error) at 1e10 N."""
    ref = rotating_flap_mu(12.0, 1)[0]
    e8 = _group(_modes(TABLE1_EA, 0.0, 12.0), "F", 1)[0] / FLAP_SCALE / ref - 1.0
    e10 = _group(_modes(STIFF_EA, 0.0, 12.0), "F", 1)[0] / FLAP_SCALE / ref - 1.0
    assert 5e-4 < e8 < 3e-3
    assert abs(e10) < 2.0 * e8 / 100.0 + 5e-5


# ------------------------------------------------------------------------------ lag
@pytest.mark.parametrize("lam", FAST_LAMBDAS)
def test_lag_vs_reference(lam: float) -> None:
    """Lag 1-2 vs omega_F(EI_lag)^2 - Omega^2: within the Coriolis lag-axial bound (+3e-4);
    at EA = 1e8 N and lambda > 0 the FE 1L lies below the reference (Coriolis softening)."""
    err8 = _check_lag(TABLE1_EA, 0.0, lam)
    _check_lag(STIFF_EA, 0.0, lam)
    if lam > 0:
        assert err8[0] < 0.0


@pytest.mark.slow
def test_lag_vs_reference_full_sweep() -> None:
    """All 13 lambdas, both EA."""
    for lam in ALL_LAMBDAS:
        _check_lag(TABLE1_EA, 0.0, lam)
        _check_lag(STIFF_EA, 0.0, lam)


# ------------------------------------------------------------------ tip mass: Bir (2010)
@pytest.mark.parametrize("tip_ratio", [0.5, 1.0])
@pytest.mark.parametrize("lam", [0, 4, 8, 12])
def test_tip_mass_flap_and_lag(tip_ratio: float, lam: float) -> None:
    """Tip mass M = a m L at lambda 0..12: flap 1-3 within 0.5 % of the Frobenius reference
    with the tip mass in tension and shear (EA = 1e10 N, measured <= 0.03 %; see the module
    docstring for EA = 1e8 N); lag within the Coriolis bound."""
    _check_flap(STIFF_EA, tip_ratio, lam, 5e-3)
    _check_lag(STIFF_EA, tip_ratio, lam)


def test_point_mass_adds_its_rigid_body_mass_matrix() -> None:
    """A point mass M at the tip with chordwise offset eta adds, on the tip node's (v, w, phi),
    the mass matrix of a particle at (eta, 0) moving with the section:
    dv -> M, dw -> M, dphi -> M eta^2, w-phi -> M eta (z = w + eta phi), and nothing else."""
    mass, eta = 7.0, 0.12
    bare = _beam_model(TABLE1_EA)
    loaded = bare.with_changes(point_masses=(PointMass(mass_kg=mass, station_m=L, eta_m=eta),))
    sys0, sys1 = BladeSystem(bare), BladeSystem(loaded)
    q0 = np.zeros(sys0.n_dof)
    dM = linearized_matrices(sys1, q0)[0] - linearized_matrices(sys0, q0)[0]
    kinds, stations = sys0.dofs.kinds, sys0.dofs.stations_m
    tip = {k: i for i, k in enumerate(kinds) if abs(stations[i] - L) < 1e-12 and k != "u"}
    tip["u"] = next(i for i, k in enumerate(kinds) if k == "u" and abs(stations[i] - L) < 1e-12)
    expected = np.zeros_like(dM)
    for kind in ("u", "v", "w"):
        expected[tip[kind], tip[kind]] = mass
    expected[tip["phi"], tip["phi"]] = mass * eta**2
    expected[tip["w"], tip["phi"]] = expected[tip["phi"], tip["w"]] = mass * eta
    # a chordwise offset also couples the axial motion to the lag slope: x = u - eta v'
    expected[tip["u"], tip["v'"]] = expected[tip["v'"], tip["u"]] = -mass * eta
    expected[tip["v'"], tip["v'"]] = mass * eta**2
    np.testing.assert_allclose(dM, expected, atol=1e-12 * mass)


def test_point_masses_from_toml_layout() -> None:
    """``[[point_masses]]`` tables load into PointMass; bad ones raise ParameterError."""
    data = {
        "rotor": {"radius_m": 6.0},
        "blade": {"segments": [dataclasses.asdict(SEG)]},
        "point_masses": [
            {"mass_kg": 5.0, "station_m": 6.0, "eta_m": 0.1},
            {"mass_kg": 1.0, "station_m": 3.0},
        ],
    }
    model = model_from_dict(data)
    assert model.point_masses == (
        PointMass(mass_kg=5.0, station_m=6.0, eta_m=0.1),
        PointMass(mass_kg=1.0, station_m=3.0, eta_m=0.0),
    )
    with pytest.raises(ParameterError, match="point_masses"):
        model_from_dict(data | {"point_masses": [{"mass_kg": 5.0, "station_m": 7.0}]})
    with pytest.raises(ParameterError, match="mass_kg"):
        model_from_dict(data | {"point_masses": [{"mass_kg": -1.0, "station_m": 1.0}]})


# ------------------------------------------------------------- articulated rigid blade
def _articulated(e: float, flap: Hinge, lag: Hinge) -> BladeModel:
    """Blade of the Table 1 section 1e4 times stiffer on a hinge at e R, R = 6 m."""
    radius = BASE.rotor.radius_m
    segment = dataclasses.replace(
        SEG,
        x_end_m=(1.0 - e) * radius,
        ea_n=STIFF_EA,
        ei_flap_nm2=1e4 * SEG.ei_flap_nm2,
        ei_lag_nm2=1e4 * SEG.ei_lag_nm2,
        gj_nm2=1e4 * SEG.gj_nm2,
        i_flap_kg_m=TINY_INERTIA,
        i_lag_kg_m=TINY_INERTIA,
    )
    return BASE.with_changes(
        segments=(segment,),
        hinges=Hinges(d_of_m=e * radius, flap=flap, lag=lag),
        damping=StructuralDamping(),
    )


@pytest.mark.parametrize("e", [0.05, 0.1])
@pytest.mark.parametrize("case", ["flap free", "lag free", "flap sprung", "lag sprung"])
def test_articulated_rigid_blade(e: float, case: str) -> None:
    """First flap (lag) frequency per rev vs nu_beta (nu_zeta) of the rigid blade, 2e-4
    (measured <= 5.5e-5); springs K = 0.2 I Omega^2 (flap), 0.3 I Omega^2 (lag)."""
    omega, radius = 30.0, BASE.rotor.radius_m
    _, inertia = rigid_blade_inertia(MASS, radius, e)
    k_beta = 0.2 * inertia * omega**2 if case == "flap sprung" else 0.0
    k_zeta = 0.3 * inertia * omega**2 if case == "lag sprung" else 0.0
    hinge = {"locked": Hinge(), "free": Hinge(mode="free")}
    if k_beta > 0.0:
        hinge["sprung flap"] = Hinge("sprung", k_beta)
    if k_zeta > 0.0:
        hinge["sprung lag"] = Hinge("sprung", k_zeta)
    joint, state = case.split()
    flap = hinge[("sprung flap" if state == "sprung" else state) if joint == "flap" else "locked"]
    lag = hinge[("sprung lag" if state == "sprung" else state) if joint == "lag" else "locked"]
    model = _articulated(e, flap, lag)
    modes = compute_modes(model, omega, n_modes=4, include_damping=False)
    nu_beta, nu_zeta = rigid_blade_nu(e, omega, MASS, radius, k_beta, k_zeta)
    label, ref = ("1F", nu_beta) if case.startswith("flap") else ("1L", nu_zeta)
    mode = next(m for m in modes if m.label == label)
    assert mode.per_rev is not None
    assert abs(mode.per_rev / ref - 1.0) < 2e-4, (case, e, mode.per_rev, ref)
