"""The Section III shake experiment (solver.shake) against the exact frequency-domain solution.

Reference: ``tests/reference/absorber_beam.py`` (independent of the solver): the steady response
of a uniform Euler-Bernoulli cantilever (Table 1 lag data, EI = 1.848e6 N m^2, m = 10 kg/m,
L = 6 m) with a point absorber, driven by ``1000 sin(10 pi t)`` N at the tip, with 1 % modal
damping on the first two lag modes of the bare beam (the same definition as the solver's
`structural_damping_matrix`). Its numbers for the paper's cases:

=====================================  ==========================  =========================
case                                   reference (exact, linear)   paper
=====================================  ==========================  =========================
baseline root moment amplitude         14 660 N m                  (Fig. 8)
6 kg, 5 Hz, zeta_a 0.1, tip: stroke    32.78 cm peak to peak       33.6 cm (+2.5 %)
6 kg ... : moment ratio                0.377                       (Fig. 12)
10 kg, 5 Hz, zeta_a 0.1, tip: ratio    0.231                       "< 50 %" (Fig. 10)
Fig. 9 sweep (10 kg): f_a 4.0 / 6.5    0.431 / 0.954               (Fig. 9)
6 kg at x_a = 5 m (Fig. 16)            0.596, stroke 39.1 cm       (Fig. 16)
=====================================  ==========================  =========================

The paper's 33.6 cm is 2.5 % above the exact linear 32.78 cm (which is 2.4 % below the paper's
number); these tests match the exact value, not the paper's.

Without structural damping (``damping.ratio = 0``; the reference's ``table1_lag_beam(zeta=0)``)
the bare blade's free vibration never decays and the march never settles; shooting
(`solver.periodic`) gives the steady state: baseline 14 668 N m and ratio 0.381 (6 kg, 5 Hz,
zeta_a 0.1) in the reference, matched within 1 % (measured +0.23 % and -0.65 %). Shooting
where the march settles gives the march's numbers (within 1e-5, measured 7e-7); a case with
no steady state within rtol raises `solver.shake.NotSteadyError`.

The finite-element model differs from the reference by (a) rotary inertia, I_lag = 0.2 kg m in
Table 1: the test model sets it to 0 (with it the FE baseline rises by 0.3 %, 14 741 against
14 694 N m, measured); (b) the geometric and inertial nonlinear terms (second order in the
tip amplitude of a few cm; not measured separately); (c) the 10-element mesh; (d) the
generalized-alpha time step, `solver.shake.STEPS_PER_PERIOD` (128) per period: a second-order
error, within 0.5 % of the converged answer over Fig. 9's range (benchmarks/README.md, and
`test_the_default_step_is_within_half_a_percent_of_the_converged_answer` below). Tolerance
3 % on amplitudes, ratios and strokes (the brief's), which covers all four with a wide
margin. Measured (rtol 1e-3, 128 steps a period): baseline +0.10 %; 6 kg tip: moment -0.16 %,
ratio -0.27 %, stroke -0.07 %; 10 kg: ratio -0.11 %; f_a = 4 Hz: ratio -0.06 %; f_a = 6.5 Hz:
ratio -0.42 %, stroke -0.23 %; x_a = 5 m: ratio -0.33 %, stroke -0.15 % (at 64 steps a period
they were +0.19 %; -0.4, -0.6, -0.3 %; -0.4 %; +0.01 %; -1.0, -0.6 %; -0.7, -0.4 %).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from typing import Any

import numpy as np
import pytest

from solver.commands import shake_command
from solver.params import Absorber, BladeModel, ParameterError, load_preset
from solver.shake import (
    ERROR_ESTIMATE_KEYS,
    STEPS_PER_PERIOD,
    NotSteadyError,
    ShakeResult,
    forget_baselines,
    periods_to_settle,
    root_lag_moment,
    run_shake,
    shake_settings,
    steady_response,
    tip_force,
)
from solver.simulation import RotorSimulation
from solver.system import BladeSystem
from tests.reference.absorber_beam import (
    Absorber as RefAbsorber,
)
from tests.reference.absorber_beam import (
    absorber_response,
    table1_lag_beam,
)

F0 = 1000.0  # N, the paper's force amplitude
F_HZ = 5.0  # Hz, the paper's forcing frequency
RTOL_MATCH = 0.03  # the brief's tolerance on amplitudes, ratios, strokes
RTOL_STEADY = 1e-3  # steady-state test of the runs (period-to-period change of the harmonics)


def _lag_beam_model() -> BladeModel:
    """The uniform-blade preset with negligible (zero) lagwise rotary inertia."""
    model = load_preset("uniform-blade")
    segment = dataclasses.replace(model.segments[0], i_lag_kg_m=0.0)
    return model.with_changes(segments=(segment,))


REF_BEAM = table1_lag_beam()  # EI_lag, m, L of Table 1; 1 % on lag modes 1 and 2


def _reference(m_a: float, f_a: float, zeta_a: float, x_a: float):
    return absorber_response(REF_BEAM, RefAbsorber(m_a, f_a, zeta_a, x_a), F0, F_HZ)


REF_BARE = absorber_response(REF_BEAM, None, F0, F_HZ)


@pytest.fixture(scope="module")
def model() -> BladeModel:
    return _lag_beam_model()


@pytest.fixture(scope="module")
def six_kg(model: BladeModel) -> ShakeResult:
    """The paper's Fig. 14/15 case through the public entry point (baseline included)."""
    return run_shake(
        model,
        force_amplitude_n=F0,
        force_frequency_hz=F_HZ,
        absorber=Absorber(6.0, 5.0, 0.1, 6.0),
        rtol=RTOL_STEADY,
    )


def _rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b)


# ---------------------------------------------------------------------------------- sign, API
def test_root_moment_sign_static_tip_force() -> None:
    """A static +v tip force F gives M_lag = +F L: the cubic Hermite cantilever is exact for a
    tip load (EI v'' linear), so the tolerance is round-off (1e-9 relative); F = 1 N keeps the
    nonlinear terms at 1e-12."""
    model = _lag_beam_model()
    system = BladeSystem(model, structural_damping=np.zeros((0, 0)))
    n = system.n_dof
    r = np.zeros(n)
    M, C, K = (np.zeros((n, n)) for _ in range(3))
    system.evaluate(0.0, np.zeros(n), np.zeros(n), np.zeros(n), r, M, C, K)
    force = np.zeros(n)
    force[system.dofs.node_dof(model.n_elements, "v")] = 1.0
    q = np.linalg.solve(K, force)
    assert root_lag_moment(system, q) == pytest.approx(1.0 * model.length_m, rel=1e-9)


@pytest.mark.slow
def test_baseline_matches_reference(six_kg: ShakeResult) -> None:
    """Bare blade: 14 660 N m (reference) within 3 %; phase of the sine response within
    0.03 rad; the last period is a pure 5 Hz harmonic (residual < 1 % of the amplitude)."""
    assert six_kg.baseline_steady
    amp = six_kg.baseline_root_lag_moment_amplitude
    assert _rel(amp, REF_BARE.root_moment_amp) < RTOL_MATCH
    assert abs(REF_BARE.root_moment_amp - 14660.0) < 1.0  # the number quoted in the brief
    # reference phasor is for F0 cos(wt); the force is F0 sin(wt) = Re(-i F0 e^{iwt})
    t, m = six_kg.baseline_time_s, six_kg.baseline_root_lag_moment_nm
    w = 2.0 * math.pi * F_HZ
    ref_t = np.real(-1j * REF_BARE.root_moment * np.exp(1j * w * t))
    assert np.max(np.abs(m - ref_t)) < RTOL_MATCH * REF_BARE.root_moment_amp


@pytest.mark.slow
def test_six_kg_tip_absorber(six_kg: ShakeResult) -> None:
    """6 kg, 5 Hz, zeta_a 0.1 at the tip: stroke 32.78 cm p-p and ratio 0.377 (reference)
    within 3 %; the paper's '< 0.5' holds; the run reached the steady state."""
    ref = _reference(6.0, 5.0, 0.1, 6.0)
    assert six_kg.steady
    assert six_kg.absorber_stroke_peak_to_peak is not None
    assert six_kg.absorber_stroke_amplitude is not None
    assert _rel(six_kg.absorber_stroke_peak_to_peak, ref.stroke_p2p) < RTOL_MATCH
    assert _rel(2.0 * six_kg.absorber_stroke_amplitude, ref.stroke_p2p) < RTOL_MATCH
    assert _rel(six_kg.root_lag_moment_amplitude, ref.root_moment_amp) < RTOL_MATCH
    ratio_ref = ref.root_moment_amp / REF_BARE.root_moment_amp
    assert _rel(six_kg.moment_ratio, ratio_ref) < RTOL_MATCH
    assert six_kg.moment_ratio < 0.5
    # the paper's 33.6 cm is 2.5 % above the exact linear value (which is 2.4 % below it)
    assert 0.336 / ref.stroke_p2p - 1.0 == pytest.approx(0.025, abs=0.002)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("m_a", "f_a", "x_a"),
    [
        (10.0, 5.0, 6.0),  # Fig. 10: ratio 0.231
        (10.0, 4.0, 6.0),  # Fig. 9 sweep: 0.431
        (10.0, 6.5, 6.0),  # Fig. 9 sweep: 0.954
        (6.0, 5.0, 5.0),  # Fig. 16, inboard station: 0.596
    ],
)
def test_absorber_cases(
    model: BladeModel, six_kg: ShakeResult, m_a: float, f_a: float, x_a: float
) -> None:
    """Root moment amplitude, moment ratio (against the shared baseline run) and stroke
    within 3 % of the reference, zeta_a = 0.1."""
    ref = _reference(m_a, f_a, 0.1, x_a)
    run = steady_response(
        model.with_changes(absorber=Absorber(m_a, f_a, 0.1, x_a)), F0, F_HZ, rtol=RTOL_STEADY
    )
    assert run.steady
    assert run.stroke_p2p is not None
    assert _rel(run.amplitude, ref.root_moment_amp) < RTOL_MATCH
    ratio = run.amplitude / six_kg.baseline_root_lag_moment_amplitude
    assert _rel(ratio, ref.root_moment_amp / REF_BARE.root_moment_amp) < RTOL_MATCH
    assert _rel(run.stroke_p2p, ref.stroke_p2p) < RTOL_MATCH


# ------------------------------------------------------------------- the time step's error
FIG9_ABSORBER_KG, FIG9_DAMPING = 10.0, 0.1  # Fig. 9: 10 kg, zeta_a 0.1, at the tip


def _fig9(frequency_hz: float, **kwargs) -> ShakeResult:
    """Fig. 9's shake on the uniform-blade preset as shipped (rotary inertia, 1 % damping)."""
    return run_shake(
        load_preset("uniform-blade"),
        force_amplitude_n=F0,
        force_frequency_hz=F_HZ,
        absorber=Absorber(FIG9_ABSORBER_KG, frequency_hz, FIG9_DAMPING, 6.0),
        **kwargs,
    )


def test_the_error_estimate_is_richardson_of_the_run_at_half_the_steps() -> None:
    """``discretization_error`` at N = 16 is ``(A_8 - A_16) / (3 A_16)`` of the runs made
    separately at 8 and 16 steps a period, for every quantity of ERROR_ESTIMATE_KEYS; the
    quantities themselves are the N = 16 run's; the estimate's steps are counted and its
    progress joins on; without an absorber the ratio's estimate is 0 and the strokes have
    none."""
    coarse_settings: dict[str, Any] = dict(max_periods=200, rtol=1e-3)
    seen: list[float] = []
    est = _fig9(
        5.5, steps_per_period=16, error_estimate=True, progress=seen.append, **coarse_settings
    )
    assert seen[-1] == 1.0 and all(0.0 <= a <= b <= 1.0 for a, b in itertools.pairwise(seen))
    fine = _fig9(5.5, steps_per_period=16, **coarse_settings)
    coarse = _fig9(5.5, steps_per_period=8, **coarse_settings)
    assert fine.discretization_error is None
    error = est.discretization_error
    assert error is not None and sorted(error) == sorted(ERROR_ESTIMATE_KEYS)
    for key in ERROR_ESTIMATE_KEYS:
        a16, a8 = getattr(fine, key), getattr(coarse, key)
        assert getattr(est, key) == a16
        assert error[key] == pytest.approx((a8 - a16) / (3.0 * a16), rel=1e-12, abs=1e-15)
    assert est.steps == fine.steps + coarse.steps
    assert est.to_dict()["discretization_error"] == error
    bare = run_shake(
        load_preset("uniform-blade"), force_amplitude_n=F0, force_frequency_hz=F_HZ,
        absorber=None, steps_per_period=16, error_estimate=True, **coarse_settings,
    )  # fmt: skip
    assert bare.discretization_error is not None
    assert bare.discretization_error["moment_ratio"] == 0.0
    assert sorted(bare.discretization_error) == sorted(ERROR_ESTIMATE_KEYS[:3])
    assert bare.discretization_error["baseline_root_lag_moment_amplitude"] == pytest.approx(
        error["baseline_root_lag_moment_amplitude"], rel=1e-12
    )


@pytest.mark.slow
@pytest.mark.parametrize("f_a", [5.5, 6.75])
def test_the_default_step_is_within_half_a_percent_of_the_converged_answer(f_a: float) -> None:
    """Over Fig. 9's range the default run (`STEPS_PER_PERIOD`) is within 0.5 % of the
    converged value, the Richardson extrapolation of runs at 192 and 384 steps a period,
    ``A_384 + (A_384 - A_192) / 3``, for every quantity of ERROR_ESTIMATE_KEYS; and its error
    estimate has the sign of the true error and 0.3 to 3 times its size wherever that error
    is above 0.05 % (below, both are small and the steady-state test's 1e-4 blurs them)."""
    default = _fig9(f_a, error_estimate=True)
    assert default.steps_per_period == STEPS_PER_PERIOD
    medium, fine = _fig9(f_a, steps_per_period=192), _fig9(f_a, steps_per_period=384)
    error = default.discretization_error
    assert error is not None
    for key in ERROR_ESTIMATE_KEYS:
        converged = getattr(fine, key) + (getattr(fine, key) - getattr(medium, key)) / 3.0
        true = getattr(default, key) / converged - 1.0
        assert abs(true) < 0.005, (key, true)
        assert abs(error[key]) < 0.005, (key, error[key])
        if abs(true) > 5e-4:
            assert 0.3 < error[key] / true < 3.0, (key, error[key], true)


# ----------------------------------------------------------------------------- bookkeeping
def test_not_steady_is_reported() -> None:
    """Two periods cannot reach rtol 1e-6 from rest: with shooting off and a steady state not
    required, steady False, method "march", periods == max_periods, and a note says so."""
    res = run_shake(
        _lag_beam_model(),
        force_amplitude_n=F0,
        force_frequency_hz=F_HZ,
        absorber=None,
        steps_per_period=16,
        max_periods=2,
        rtol=1e-6,
        shooting=False,
        require_steady=False,
    )
    assert not res.steady and not res.baseline_steady
    assert res.method == res.baseline_method == "march"
    assert res.harmonic_change > 1e-6 and res.period_defect is None
    assert res.periods == 2 and res.steps == 32
    assert res.absorber_stroke_peak_to_peak is None
    assert res.moment_ratio == 1.0
    assert len(res.notes) == 1 and "had not settled after 2 periods" in res.notes[0]
    d = res.to_dict()
    assert d["absorber"] is None and len(d["time_s"]) == 16
    assert d["steps_per_period"] == 16 and d["notes"] == list(res.notes)


def test_the_bare_blade_run_is_kept_for_the_next_absorber() -> None:
    """A second absorber on the same bare blade and forcing reuses the bare run (the same
    arrays, read-only, and the status says so); after `forget_baselines` the bare run made
    again is the kept one to the bit (the run is deterministic); another forcing frequency
    is run anew."""
    forget_baselines()
    model = _lag_beam_model()
    said: list[str] = []

    def shake(absorber: Absorber, frequency_hz: float = F_HZ) -> ShakeResult:
        return run_shake(
            model, force_amplitude_n=F0, force_frequency_hz=frequency_hz, absorber=absorber,
            steps_per_period=16, max_periods=40, rtol=1e-3, status=said.append,
        )  # fmt: skip

    first = shake(Absorber(6.0, 5.0, 0.1, 6.0))
    second = shake(Absorber(6.0, 5.5, 0.05, 6.0))
    assert second.baseline_root_lag_moment_nm is first.baseline_root_lag_moment_nm
    assert not first.baseline_root_lag_moment_nm.flags.writeable
    assert any("as an earlier run: kept" in t for t in said)
    assert second.root_lag_moment_amplitude != first.root_lag_moment_amplitude
    forget_baselines()
    again = shake(Absorber(6.0, 5.5, 0.05, 6.0))
    assert again.baseline_root_lag_moment_nm is not first.baseline_root_lag_moment_nm
    assert np.array_equal(again.baseline_root_lag_moment_nm, first.baseline_root_lag_moment_nm)
    assert again.baseline_root_lag_moment_amplitude == first.baseline_root_lag_moment_amplitude
    other = shake(Absorber(6.0, 5.5, 0.05, 6.0), frequency_hz=4.0)
    assert other.baseline_root_lag_moment_amplitude != first.baseline_root_lag_moment_amplitude


def test_progress_and_shapes() -> None:
    """progress is monotone in [0, 1] and ends at 1; histories have N samples per period.
    Three periods cannot settle, so both runs go through shooting: status names the run and
    reports each shooting iteration."""
    seen: list[float] = []
    said: list[str] = []
    model = _lag_beam_model()
    forget_baselines()  # the bare run is made here, not kept from another test
    res = run_shake(
        model,
        force_amplitude_n=F0,
        force_frequency_hz=F_HZ,
        absorber=Absorber(6.0, 5.0, 0.1, 6.0),
        steps_per_period=16,
        max_periods=3,
        progress=seen.append,
        status=said.append,
    )
    assert seen[-1] == 1.0 and all(0.0 <= a <= b <= 1.0 for a, b in itertools.pairwise(seen))
    assert res.method == res.baseline_method == "shooting" and res.steady and res.baseline_steady
    assert any(t.startswith("baseline (blade without absorber): shooting, Newton") for t in said)
    assert any(t.startswith("absorber: shooting, Newton iteration 1") for t in said)
    assert any(t.startswith("absorber: march, period 3 of at most 3") for t in said)
    assert res.time_s.shape == (16,) and res.absorber_stroke_m is not None
    assert res.absorber_stroke_m.shape == (16,)
    assert np.allclose(np.diff(res.time_s), 1.0 / (16 * F_HZ))
    assert res.to_dict()["absorber"]["mass_kg"] == 6.0


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        (dict(force_amplitude_n=0.0), "force_amplitude_n"),
        (dict(force_amplitude_n=math.nan), "force_amplitude_n"),
        (dict(force_frequency_hz=-5.0), "force_frequency_hz"),
        (dict(force_frequency_hz=math.inf), "force_frequency_hz"),
        (dict(steps_per_period=4), "steps_per_period"),
        (dict(steps_per_period=64.0), "steps_per_period"),
        (dict(error_estimate=1), "error_estimate"),
        (dict(steps_per_period=15, error_estimate=True), "error_estimate"),
        (dict(max_periods=1), "max_periods"),
        (dict(rtol=0.0), "rtol"),
        (dict(rtol=1.5), "rtol"),
        (dict(absorber="tip"), "absorber"),
        (dict(absorber=Absorber(6.0, 5.0, 0.1, 7.0)), "absorber.station_m"),
    ],
)
def test_invalid_inputs_name_the_field(kwargs: dict, field: str) -> None:
    args = dict(force_amplitude_n=F0, force_frequency_hz=F_HZ)
    args.update(kwargs)
    with pytest.raises(ParameterError, match=field.replace(".", r"\.")):
        run_shake(_lag_beam_model(), **args)  # type: ignore[arg-type]


# ------------------------------------------------------------- steady states never faked
def test_outputs_root_moment_is_the_loads_root_lag_moment() -> None:
    """The march reads ``root_lag_moment_blade_nm`` from the simulation's outputs; it is
    `solver.loads.root_lag_moment` (``-f_E[v'_1]``, the moment checked against ``F L``
    above) of the state, to round-off (1e-9 relative), over 40 forced steps."""
    model = _lag_beam_model().with_changes(absorber=Absorber(6.0, 5.0, 0.1, 6.0))
    sim = RotorSimulation(
        model,
        time_step_s=1.0 / (64 * F_HZ),
        settings=shake_settings(F0),
        applied_force=tip_force(model, F0, F_HZ),
    )
    out = None
    for _ in range(40):
        out = sim.step(out=out)
        expected = root_lag_moment(sim.system, sim.state.q)
        assert out.root_lag_moment_blade_nm == pytest.approx(expected, rel=1e-9, abs=1e-9)
    assert out is not None and abs(out.root_lag_moment_blade_nm) > 100.0


def test_periods_to_settle() -> None:
    """A change decaying by 0.9 per period needs log(rtol / c) / log(0.9) more periods, c
    its envelope (the largest of the last 5, so 4 periods more than from the last change:
    conservative); a flat or growing one never settles (inf); fewer than 15 periods cannot
    tell (NaN)."""
    decaying = [0.5 * 0.9**k for k in range(20)]
    expected = math.log(1e-4 / decaying[-1]) / math.log(0.9) + 4.0
    assert periods_to_settle(decaying, 1e-4) == pytest.approx(expected, rel=1e-9)
    assert periods_to_settle([0.6, 1.1, 1.4] * 6, 1e-4) == math.inf
    assert math.isnan(periods_to_settle(decaying[:14], 1e-4))
    assert periods_to_settle([1e-5] * 20, 1e-4) == 0.0


@pytest.mark.slow
def test_an_undamped_absorber_tuned_to_the_forcing_is_shot_at_the_default_step() -> None:
    """Fig. 12's zeta_a = 0 point (6 kg, 5 Hz at the tip of the shipped blade): the march
    never settles and the shooting's Newton iterations contract slowly at the default step
    (`solver.shake.SHOOTING_MAX_ITERATIONS`); the periodic state is found, not an error."""
    result = run_shake(
        load_preset("uniform-blade"), force_amplitude_n=F0, force_frequency_hz=F_HZ,
        absorber=Absorber(6.0, 5.0, 0.0, 6.0),
    )  # fmt: skip
    assert result.method == "shooting" and result.steady
    assert result.moment_ratio < 0.01  # the undamped absorber's antiresonance


def test_undamped_blade_steady_state_by_shooting() -> None:
    """Issue 7, item 6: without structural damping the bare blade's free vibration never
    decays (the march alone gave a ratio of 0.49 after 400 periods and called it a result).
    The march now sees after 16 periods that it will not settle and shoots for the periodic
    state; the absorber run (its damper damps the blade) settles by marching.

    Reference: the closed-form steady state of the undamped Euler-Bernoulli beam
    (tests/reference/absorber_beam.py, ``table1_lag_beam(zeta=0)``), ratio 0.381. Tolerance
    1 %: the same model differences as the damped case (module docstring), measured -0.65 %
    on the ratio, +0.23 % baseline, -0.42 % moment, -0.32 % stroke. Through `shake_command`
    (its keys are what the CLI shows)."""
    beam = table1_lag_beam(zeta=0.0)
    bare = absorber_response(beam, None, F0, F_HZ)
    ref = absorber_response(beam, RefAbsorber(6.0, 5.0, 0.1, 6.0), F0, F_HZ)
    data = shake_command(
        _lag_beam_model(),
        force_amplitude=F0,
        force_frequency=F_HZ,
        absorber_mass=6.0,
        absorber_frequency=5.0,
        absorber_damping=0.1,
        changes={"damping.ratio": 0.0},
    )
    assert data["baseline_method"] == "shooting" and data["method"] == "march"
    assert data["steady"] and data["baseline_steady"]
    assert data["baseline_periods"] < 40  # decided early, not after 400 periods
    assert data["baseline_period_defect"] <= 1e-8 and data["period_defect"] is None
    assert data["baseline_harmonic_change"] < 1e-9  # a true periodic state of the march
    assert data["harmonic_change"] <= 1e-4
    ratio_ref = ref.root_moment_amp / bare.root_moment_amp
    assert ratio_ref == pytest.approx(0.381, abs=5e-4)
    assert _rel(data["moment_ratio"], ratio_ref) < 0.01
    assert _rel(data["baseline_root_lag_moment_amplitude"], bare.root_moment_amp) < 0.01
    assert _rel(data["root_lag_moment_amplitude"], ref.root_moment_amp) < 0.01
    assert _rel(data["absorber_stroke_peak_to_peak"], ref.stroke_p2p) < 0.01
    assert len(data["notes"]) == 1
    assert data["notes"][0].startswith("baseline (blade without absorber): the march would not")
    assert "found by shooting" in data["notes"][0]


def test_shooting_agrees_with_a_settled_march() -> None:
    """Where the march settles (1 % damping, 6 kg absorber; rtol 1e-6, 50 periods) shooting
    from the state after 3 periods finds the same steady state: amplitude, phase and stroke
    within 1e-5 (the march's own error at rtol 1e-6 is about 1e-6, measured 7e-7)."""
    model = _lag_beam_model().with_changes(absorber=Absorber(6.0, 5.0, 0.1, 6.0))
    march = steady_response(model, F0, F_HZ, rtol=1e-6)
    shot = steady_response(model, F0, F_HZ, max_periods=3)
    assert march.method == "march" and march.steady and march.shooting is None
    assert shot.method == "shooting" and shot.steady and shot.periods == 3
    assert shot.shooting is not None and shot.shooting.converged
    assert _rel(shot.amplitude, march.amplitude) < 1e-5
    assert abs(shot.phase - march.phase) < 1e-5
    assert shot.stroke_p2p is not None and march.stroke_p2p is not None
    assert _rel(shot.stroke_p2p, march.stroke_p2p) < 1e-5


def test_no_steady_state_raises() -> None:
    """When neither the march nor shooting gives a steady state, run_shake refuses with
    NotSteadyError naming the run and what was tried. Here rtol 1e-15 is below what any
    period can show (round-off): shooting converges but its check fails, the march goes on
    to max_periods without settling."""
    with pytest.raises(NotSteadyError) as caught:
        run_shake(
            _lag_beam_model(),
            force_amplitude_n=F0,
            force_frequency_hz=F_HZ,
            absorber=Absorber(6.0, 5.0, 0.1, 6.0),
            steps_per_period=16,
            max_periods=20,
            rtol=1e-15,
        )
    error = caught.value
    assert isinstance(error, RuntimeError)
    assert error.run == "baseline" and error.periods == 20 and error.rtol == 1e-15
    assert error.shooting_message is not None and "more than 1e-15" in error.shooting_message
    text = str(error)
    assert text.startswith("the baseline (blade without absorber) run reached no steady state")
    assert "20 forcing periods of time marching" in text
    assert "shooting for the periodic state failed" in text
    assert "No result is given" in text
