"""Generalized-alpha (``NewmarkParams.rho_inf < 1``; Chung & Hulbert 1993, Arnold & Bruels 2007).

References (closed forms):

- the scheme's parameters from rho_inf (Chung & Hulbert Eqs. 25 and 17): ``alpha_m = (2 rho -
  1) / (rho + 1)``, ``alpha_f = rho / (rho + 1)``, ``gamma = 1/2 - alpha_m + alpha_f``,
  ``beta = (gamma + 1/2)^2 / 4``;
- the amplification matrix of an undamped oscillator, built from single steps of the
  integrator (state ``q, v, a``): its spectral radius tends to ``rho_inf`` as ``omega dt ->
  inf`` (within 1e-5 at omega dt = 1e8: the three roots meet at ``-rho_inf``, so the limit is
  approached as ``(omega dt)^(-2/3)``, 1e-4 at 1e6) and to 1 as ``omega dt -> 0`` (the low
  modes are not damped: 1 - rho < 1e-6 at omega dt = 0.01);
- second-order convergence to the exact damped, forced oscillator response (error ratio 3.5
  to 4.5 per halving of dt, rho_inf = 0.6).

(rho_inf = 1 takes the Newmark code path unchanged: the tests of `solver.newmark` cover it.)

And on the blade: the compiled step equals the Python step with generalized-alpha (as
`tests/solver/test_compiled_step.py` for Newmark), and the Sec. III blade with an undamped
4 Hz absorber, whose trapezoidal run blows up after ~40 s (|q_ddot| from 30 to 1e5 m/s^2,
then Newton fails), stays bounded for 80 s with rho_inf = 0.9 (`solver.shake` uses it).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from solver.bench import bench_model, pluck_state
from solver.newmark import LinearSystem, NewmarkIntegrator, NewmarkParams, State
from solver.params import Absorber, load_preset
from solver.shake import SHAKE_RHO_INF, steady_response
from solver.system import BladeSystem
from tests.solver.test_compiled_step import _assert_same, _pair


def test_scheme_parameters() -> None:
    assert NewmarkParams().scheme() == (0.0, 0.0, 0.25, 0.5)
    for rho in (0.0, 0.5, 0.9):
        am, af, beta, gamma = NewmarkParams(rho_inf=rho).scheme()
        assert am == pytest.approx((2 * rho - 1) / (rho + 1), abs=1e-15)
        assert af == pytest.approx(rho / (rho + 1), abs=1e-15)
        assert gamma == pytest.approx(0.5 - am + af, abs=1e-15)
        assert beta == pytest.approx((gamma + 0.5) ** 2 / 4, abs=1e-15)
    with pytest.raises(ValueError, match="rho_inf"):
        NewmarkParams(rho_inf=1.5)
    with pytest.raises(ValueError, match="rho_inf"):
        NewmarkParams(rho_inf=-0.1)
    with pytest.raises(ValueError, match="leave them at their defaults"):
        NewmarkParams(rho_inf=0.8, gamma=0.6)


def _oscillator(omega: float, zeta: float = 0.0, force=None) -> LinearSystem:
    return LinearSystem([[1.0]], [[2.0 * zeta * omega]], [[omega**2]], force)


def _spectral_radius(rho_inf: float, omega_dt: float) -> float:
    """Largest |eigenvalue| of the one-step map (q, v, a) -> (q, v, a) of the integrator."""
    omega, dt = omega_dt, 1.0  # dt = 1 s, omega in rad/s
    columns = []
    for basis in np.eye(3):
        q, v, a = basis
        state = State.from_arrays(0.0, [q], [v], [-(omega**2) * q])  # EOM holds at t_n
        ig = NewmarkIntegrator(_oscillator(omega), state, dt, NewmarkParams(rho_inf=rho_inf))
        ig.scratch.vectors[10, 0] = a  # the auxiliary acceleration a_n
        ig.step()
        columns.append([ig.state.q[0], ig.state.q_dot[0], ig.scratch.vectors[10, 0]])
    return float(np.max(np.abs(np.linalg.eigvals(np.array(columns).T))))


@pytest.mark.parametrize("rho_inf", [0.0, 0.5, 0.9])
def test_spectral_radius_limits(rho_inf: float) -> None:
    assert _spectral_radius(rho_inf, 1e8) == pytest.approx(rho_inf, abs=1e-5)
    assert 1.0 - _spectral_radius(rho_inf, 0.01) < 1e-6


def _forced_error(dt: float, rho_inf: float) -> float:
    """Max error of q over 2 s against the exact response of q'' + 2 zeta w q' + w^2 q =
    sin(W t) from rest (w = 2 pi, zeta = 0.05, W = 3 rad/s)."""
    w, zeta, big_w = 2.0 * math.pi, 0.05, 3.0
    wd = w * math.sqrt(1.0 - zeta**2)
    den = (w**2 - big_w**2) ** 2 + (2.0 * zeta * w * big_w) ** 2
    a_s, a_c = (w**2 - big_w**2) / den, -2.0 * zeta * w * big_w / den  # steady part
    c1 = -a_c  # homogeneous part making q(0) = 0, q'(0) = 0
    c2 = -(a_s * big_w - zeta * w * c1) / wd

    def exact(t: float) -> float:
        steady = a_s * math.sin(big_w * t) + a_c * math.cos(big_w * t)
        return steady + math.exp(-zeta * w * t) * (c1 * math.cos(wd * t) + c2 * math.sin(wd * t))

    def force(t: float, out: np.ndarray) -> None:
        out[0] = math.sin(big_w * t)

    system = _oscillator(w, zeta, force)
    ig = NewmarkIntegrator(
        system, State.from_arrays(0.0, [0.0], [0.0], [0.0]), dt, NewmarkParams(rho_inf=rho_inf)
    )
    err = 0.0
    for _ in range(round(2.0 / dt)):
        ig.step()
        err = max(err, abs(ig.state.q[0] - exact(ig.state.t)))
    return err


def test_second_order_convergence() -> None:
    errors = [_forced_error(dt, 0.6) for dt in (0.02, 0.01, 0.005)]
    for coarse, fine in itertools.pairwise(errors):
        assert 3.5 < coarse / fine < 4.5, errors


@pytest.mark.parametrize("rpm", [0.0, 300.0])
def test_compiled_step_equals_python_step(rpm: float) -> None:
    system = BladeSystem(bench_model(rpm))
    fast, slow = _pair(system, pluck_state(system), rho_inf=0.9)
    for _ in range(30):
        fast.step()
        slow.step()
        _assert_same(fast, slow)
    np.testing.assert_allclose(fast.scratch.vectors[10], slow.scratch.vectors[10], rtol=1e-9)
    assert fast.n_factorizations < 10  # the compiled iterations really ran


@pytest.mark.slow
def test_undamped_absorber_stays_bounded() -> None:
    base = load_preset("uniform-blade")
    model = base.with_changes(
        absorber=Absorber(
            mass_kg=6.0, natural_frequency_hz=4.0, damping_ratio=0.0, station_m=base.length_m
        )
    )
    assert SHAKE_RHO_INF < 1.0
    # 80 s of march alone (never steady; shooting would find its periodic state instead)
    run = steady_response(model, 1000.0, 5.0, max_periods=400, shooting=False)
    assert run.periods == 400 and not run.steady and run.method == "march"
    assert run.stroke is not None
    assert np.all(np.isfinite(run.moment)) and np.max(np.abs(run.stroke)) < 0.5  # m
