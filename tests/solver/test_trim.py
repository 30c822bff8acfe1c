"""Wind-tunnel trim (`solver.trim`, Eq. 16-19) on plants whose answer is known.

1. The approximate Jacobian: the thrust row is Eq. 19 written out; the flapping block is the
   articulated rotor's (beta_1c = -theta_1s, beta_1s = theta_1c) at nu_beta = 1 and, for a
   stiffer blade, the 1/rev response of
   ``beta'' + (gamma / 8) beta' + nu^2 beta = (gamma / 8) theta`` computed here as a complex
   gain (1e-15); the collective's column is that of ``theta_1s = (8 / 3) mu theta_0``.
2. Eq. 16 with the exact Jacobian on a linear plant meets the targets after one update (two
   revolutions) from a start within one step limit of the solution.
3. With the approximate Jacobian on a plant that differs from it (gains 30 % off, the flap
   response turned 20 deg further, a quadratic term in the collective), the trim converges to
   the tolerances (C_T within 1e-5, tilts within 0.01 deg) and the controls it reports give
   those measurements.
4. A thrust out of reach (a plant that saturates at C_T = 0.01, asked for 0.02) ends with
   converged false, every revolution in the history and a plain message; a measurement that
   turns non-finite stops the trim with a message; neither raises.
"""

from __future__ import annotations

import inspect
import math

import numpy as np
import pytest

from solver.flight import (
    ANDERSON_MEMORY,
    MIXING_CONTROL_CHANGE_RAD,
    PERIODIC_CHANNELS,
    PERIODIC_FLOOR,
    PERIODIC_RTOL,
    RATE_WEIGHT,
    AndersonMixing,
    flap_frequency_per_rev,
    lock_number,
)
from solver.modes import compute_modes
from solver.params import load_preset
from solver.revolution import RevolutionRecorder
from solver.trim import (
    OUT_OF_REACH_REVOLUTIONS,
    THRUST_TOLERANCE,
    TILT_TOLERANCE_RAD,
    TrimStep,
    TrimTargets,
    approximate_jacobian,
    trim,
)
from tests.stated import DOCS, stated

SIGMA, A, MU = 0.0849, 5.73, 0.15
TARGETS = TrimTargets(0.006, math.radians(0.5), math.radians(-0.3))


def test_jacobian_closed_forms() -> None:
    J = approximate_jacobian(MU, SIGMA, A)
    np.testing.assert_allclose(
        J[0], [SIGMA * A / 6 * (1 + 1.5 * MU**2), 0.0, SIGMA * A * MU / 4], rtol=1e-15
    )
    np.testing.assert_allclose(J[1:, 1:], [[0.0, -1.0], [1.0, 0.0]], atol=1e-15)
    np.testing.assert_allclose(J[1:, 0], [-8 / 3 * MU, 0.0], atol=1e-15)
    stiff = approximate_jacobian(MU, SIGMA, A, flap_frequency_per_rev=1.13, lock_number=6.0)
    # beta = G theta at 1/rev, G = (gamma / 8) / (nu^2 - 1 + i gamma / 8), theta = Re(t e^{i psi})
    gain = (6.0 / 8) / (1.13**2 - 1 + 1j * 6.0 / 8)
    for column, theta in ((0, 1.0), (1, -1j)):  # theta_1c cos psi, theta_1s sin psi
        beta = gain * theta  # beta(psi) = Re(beta e^{i psi}) = b1c cos psi + b1s sin psi
        np.testing.assert_allclose(stiff[1:, 1 + column], [beta.real, -beta.imag], atol=1e-15)


def _linear_plant(J: np.ndarray, offset: np.ndarray):
    return lambda x: J @ x + offset


def test_exact_jacobian_meets_the_targets_in_one_update() -> None:
    J = approximate_jacobian(MU, SIGMA, A)
    offset = np.array([-0.001, 0.002, 0.001])
    solution = np.linalg.solve(J, TARGETS.vector() - offset)
    start = solution + np.radians([1.5, -1.0, 1.0])  # within one limited step (2 deg)
    result = trim(_linear_plant(J, offset), TARGETS, J, start)
    assert result.converged and result.revolutions == 2
    np.testing.assert_allclose(result.measured, TARGETS.vector(), atol=1e-12)


def test_approximate_jacobian_converges_on_a_different_plant() -> None:
    J = approximate_jacobian(MU, SIGMA, A)
    turn = math.radians(20.0)
    true = J.copy()
    true[0] *= 1.3
    true[1:, 1:] = (
        0.7
        * np.array([[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]])
        @ J[1:, 1:]
    )
    offset = np.array([-0.002, 0.003, -0.001])

    def plant(x: np.ndarray) -> np.ndarray:
        return true @ x + offset + np.array([0.05 * x[0] ** 2, 0.0, 0.0])

    steps: list[TrimStep] = []
    result = trim(plant, TARGETS, J, np.radians([6.0, 0.0, 0.0]), progress=steps.append)
    assert result.converged, result.message
    y = plant(np.array(result.controls_rad))
    assert abs(y[0] - TARGETS.thrust_coefficient) <= THRUST_TOLERANCE
    assert np.max(np.abs(y[1:] - TARGETS.vector()[1:])) <= TILT_TOLERANCE_RAD
    assert len(steps) == result.revolutions == len(result.history)


def test_out_of_reach_and_non_finite_end_with_a_message() -> None:
    J = approximate_jacobian(MU, SIGMA, A)

    def saturating(x: np.ndarray) -> np.ndarray:
        return np.array([0.01 * math.tanh(x[0] / 0.1), -x[2], x[1]])

    result = trim(saturating, TrimTargets(0.02), J, np.zeros(3), max_revolutions=25)
    assert not result.converged and result.revolutions == 25 == len(result.history)
    assert "out of reach" in result.message and "C_T off by" in result.message

    def blows_up(x: np.ndarray) -> np.ndarray:
        return np.array([math.nan, 0.0, 0.0])

    result = trim(blows_up, TARGETS, J, np.zeros(3))
    assert not result.converged and "not finite" in result.message


def test_bad_targets_are_refused() -> None:
    with pytest.raises(ValueError, match="thrust_coefficient"):
        TrimTargets(math.nan)
    with pytest.raises(ValueError, match="beta_1c_rad"):
        TrimTargets(0.006, beta_1c_rad=1.0)


def test_anderson_mixing_finds_the_fixed_point_of_a_slow_linear_map() -> None:
    """`solver.flight.AndersonMixing` on ``u <- A u + b`` with two lightly damped rotations
    (|eigenvalue| 0.95: the plain iteration needs 360 steps for 1e-8) and a fast rest: it
    reaches the fixed point ``(I - A)^-1 b`` to 1e-8 in at most 30 steps."""
    rng = np.random.default_rng(5)
    n = 40
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    D = np.diag(rng.uniform(-0.3, 0.3, n))
    for k, angle in ((0, 2.0), (2, 0.4)):  # two slow rotating modes, radius 0.95
        c, s = 0.95 * math.cos(angle), 0.95 * math.sin(angle)
        D[k : k + 2, k : k + 2] = [[c, -s], [s, c]]
    A = Q @ D @ Q.T
    b = rng.normal(size=n)
    exact = np.linalg.solve(np.eye(n) - A, b)
    mixing, u = AndersonMixing(memory=6), np.zeros(n)
    for _ in range(30):
        g = A @ u + b
        proposal = mixing.propose(u, g)
        u = g if proposal is None else proposal
        if np.max(np.abs(u - exact)) <= 1e-8 * np.max(np.abs(exact)):
            break
    assert np.max(np.abs(u - exact)) <= 1e-8 * np.max(np.abs(exact))


DOC = DOCS / "aeroelastic-rotor.md"


def test_the_trim_constants_the_docs_state() -> None:
    """docs/aeroelastic-rotor.md's tolerances, periodicity test and mixing are the code's."""
    ct_tol, tilt_deg = stated(DOC, "Converged: C_T within (N), both tilts within (N) deg")
    n_low, n_high = stated(DOC, "each n/rev harmonic (n = (N)..(N))")
    rtol, floor_nm, floor_cm = stated(
        DOC, "by at most (N) of themselves (of (N) N m or (N) cm for smaller ones"
    )
    assert (ct_tol, math.radians(tilt_deg)) == (THRUST_TOLERANCE, TILT_TOLERANCE_RAD)
    recorder = inspect.signature(RevolutionRecorder).parameters["n_harmonics"].default
    assert (n_low, n_high, rtol) == (0, recorder, PERIODIC_RTOL)
    floors = [PERIODIC_FLOOR[c] / PERIODIC_RTOL for c in PERIODIC_CHANNELS]
    assert floors == [floor_nm] * 3 + [floor_cm / 100.0]
    (memory,) = stated(DOC, "(`flight.AndersonMixing`, memory (N))")
    (weight,) = stated(DOC, "the rates weighted down (N) times")
    assert (memory, weight) == (ANDERSON_MEMORY, RATE_WEIGHT)
    assert AndersonMixing().memory == ANDERSON_MEMORY
    (restart_deg,) = stated(DOC, "whenever the controls move by more than (N) deg")
    assert math.radians(restart_deg) == MIXING_CONTROL_CHANGE_RAD
    (pushed,) = stated(DOC, "--thrust-coefficient 0.05` ends after (N) revolutions")
    assert pushed == OUT_OF_REACH_REVOLUTIONS  # "three revolutions in a row"


def test_the_rotor_numbers_the_docs_state() -> None:
    """docs/aeroelastic-rotor.md's flap response of the Jacobian (the 1/rev absorber rotor:
    first flap frequency in vacuum, Lock number, the phase ``delta``) and the baseline blade's
    slow lag mode (its damping, frequency and decay per revolution, ``exp(2 pi zeta nu)``), from
    the model, to the digit stated."""
    (nu_stated,) = stated(DOC, "its first flap frequency (from the modes in vacuum, (N)/rev)")
    gamma_stated, delta_stated = stated(
        DOC, "Lock number ((N) with the absorber), which lags the pitch by 90 deg less `delta`,"
        " `tan(delta) = 8 (nu^2 - 1) / gamma` (delta (N) deg",
    )  # fmt: skip
    model = load_preset("stiff-inplane-1rev-absorber")
    omega = model.rotor.rotor_speed_rad_s
    nu = flap_frequency_per_rev(model, omega)
    gamma = lock_number(model, model.flight, omega)
    assert nu_stated.holds(nu) and gamma_stated.holds(gamma)
    assert delta_stated.holds(math.degrees(math.atan(8.0 * (nu * nu - 1.0) / gamma)))
    ratio, lag_per_rev, decay = stated(
        DOC, "((N) % structural damping, the baseline blade's 1L at (N)/rev: a revolution divides"
        " a transient by only (N))",
    )  # fmt: skip
    baseline = load_preset("stiff-inplane-baseline")
    assert "1L" in baseline.damping.modes and ratio == 100.0 * baseline.damping.ratio
    modes = compute_modes(baseline, baseline.rotor.rotor_speed_rad_s, n_modes=4)
    [lag] = [m for m in modes if m.label == "1L"]
    assert lag.per_rev is not None and lag_per_rev.holds(lag.per_rev)
    assert decay.holds(math.exp(2.0 * math.pi * lag.damping_ratio * lag.per_rev))
