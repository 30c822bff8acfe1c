"""The uniform inflow (``[aerodynamics] inflow = "uniform"``, `solver.aero.coupling`) against
momentum theory.

1. `momentum_inflow` is the root of Glauert's ``lambda_0 = C_T / (2 sqrt(mu^2 + (lambda_0 +
   lambda_free)^2))``: in hover ``sqrt(C_T / 2)``, in edgewise flow the closed form
   ``lambda_0^2 = (sqrt(mu^4 + C_T^2) - mu^2) / 2`` (the quartic solved), with a through-flow
   the root scipy's brentq finds, each to 1e-14 relative (Newton to round-off); a negative
   C_T gives the mirror image; from any start in the bracket the same root.
2. The field is validated: an unknown model is refused naming ``aerodynamics.inflow``, and
   the TOML key round-trips through `solver.overrides.model_to_dict`.
3. On a flown rotor (the rigid flapping blade of test_aero_flapping at mu 0.2, 2 deg shaft
   tilt forward) the inflow holds no harmonics, and its mean satisfies Glauert's equation
   with the rotor's C_T over the last revolution (N times the ring buffer's mean thrust, over
   rho pi R^2 (Omega R)^2) and the free stream in the axes of the tip-path plane in force,
   1e-12 relative (the equation solved by brentq, apart from the kernel).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from solver.aero import coupling
from solver.overrides import apply_changes, model_to_dict
from solver.params import ParameterError, load_preset, model_from_dict
from solver.simulation import RotorSimulation
from tests.solver.test_aero_flapping import flown_flapper


def _glauert(c_t: float, mu: float, lambda_free: float) -> float:
    """Glauert's root by bracketing (upper end as in the kernel's docstring)."""
    hi = math.sqrt(c_t / 2.0) + abs(lambda_free)
    return brentq(
        lambda x: x - c_t / (2.0 * math.hypot(mu, x + lambda_free)), 1e-12, hi, xtol=1e-18,
        rtol=1e-15,
    )  # fmt: skip


@pytest.mark.parametrize("c_t", [0.001, 0.006, 0.012])
def test_hover_is_momentum_theory(c_t: float) -> None:
    assert coupling.momentum_inflow(c_t, 0.0, 0.0, 0.0) == pytest.approx(
        math.sqrt(c_t / 2.0), rel=1e-14
    )


@pytest.mark.parametrize(("c_t", "mu"), [(0.006, 0.05), (0.006, 0.15), (0.008, 0.35)])
def test_edgewise_flight_closed_form(c_t: float, mu: float) -> None:
    lam0 = math.sqrt((math.sqrt(mu**4 + c_t**2) - mu**2) / 2.0)
    for start in (0.0, lam0, 0.1):
        assert coupling.momentum_inflow(c_t, mu, 0.0, start) == pytest.approx(lam0, rel=1e-14)


@pytest.mark.parametrize(
    ("c_t", "mu", "lambda_free"),
    [(0.006, 0.15, 0.0026), (0.006, 0.3, -0.02), (0.002, 0.1, 0.01), (0.001, 0.0, -0.01)],
)
def test_through_flow_is_glauert(c_t: float, mu: float, lambda_free: float) -> None:
    expected = _glauert(c_t, mu, lambda_free)
    assert coupling.momentum_inflow(c_t, mu, lambda_free, 0.0) == pytest.approx(expected, rel=1e-14)
    mirror = coupling.momentum_inflow(-c_t, mu, -lambda_free, 0.0)
    assert mirror == pytest.approx(-expected, rel=1e-14)
    assert coupling.momentum_inflow(0.0, mu, lambda_free, 0.03) == 0.0


def test_the_field_is_validated_and_round_trips() -> None:
    model = load_preset("stiff-inplane-baseline")
    assert model.inflow_model == "pitt-peters"
    with pytest.raises(ParameterError, match=r"aerodynamics\.inflow: must be one of"):
        apply_changes(model, {"aerodynamics.inflow": "vortex"})
    uniform = apply_changes(model, {"aerodynamics.inflow": "uniform"})
    assert uniform.inflow_model == "uniform"
    data = model_to_dict(uniform)
    assert data["aerodynamics"]["inflow"] == "uniform"
    assert model_from_dict(data, default_name=model.name) == uniform


def test_flown_inflow_is_glauert_of_the_rotor_thrust() -> None:
    sim, _ = flown_flapper(0.2)
    sim = copy_of(sim)
    sim.step()  # into a revolution: the plane in force is the one the step used
    inflow = sim.inflow
    assert inflow is not None
    lam0, lam1s, lam1c = inflow.inflow_states
    assert lam1s == 0.0 and lam1c == 0.0
    model, n = sim.model, round(sim.steps_per_revolution)
    thrusts = inflow.state[coupling.HEADER : coupling.HEADER + n]  # N, the last revolution
    radius, omega = model.rotor.radius_m, model.rotor.rotor_speed_rad_s
    norm = sim.inputs.air_density_kg_m3 * math.pi * radius**2 * (omega * radius) ** 2
    c_t = model.rotor.n_blades * float(np.mean(thrusts)) / norm
    assert c_t == pytest.approx(inflow.last_revolution()[0], rel=1e-3)
    beta_1c, beta_1s = inflow.state[coupling.TPP], inflow.state[coupling.TPP + 1]
    mu_tpp, lambda_free = coupling.free_stream_in_plane(
        sim.inputs.advance_ratio, sim.inputs.shaft_angle_rad, beta_1c, beta_1s
    )
    assert lam0 == pytest.approx(_glauert(c_t, mu_tpp, lambda_free), rel=1e-12)


def copy_of(sim: RotorSimulation) -> RotorSimulation:
    """A simulation of the same model in ``sim``'s state (the cached one stays as it is)."""
    other = RotorSimulation(sim.model, 360.0 / sim.steps_per_revolution)
    other.restore(sim.snapshot())
    return other
