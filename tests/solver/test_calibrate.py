"""Verification of solver.calibrate (stiffness calibration to target frequencies).

References (independent of the code under test):

- Scaling law: for the nonrotating blade with no cg offset and no pretwist the lag DOFs see
  only the lag bending stiffness, ``K_lag = EI_lag K_1`` with M unchanged, so every lag
  frequency of the finite-element model scales exactly with ``sqrt(s)`` when EI_lag of all
  segments is multiplied by s. The factor that moves 1L from f0 to a target is therefore
  ``(target / f0)^2``, to round-off and the root tolerance (1e-9 asked here).
- Euler-Bernoulli closed form (tests/reference/beam_closed_form.py) for the uniform cantilever:
  the target is the closed-form 1L of the blade with 2.5 x EI_lag; the found factor must be 2.5
  to within twice the FE mesh error of 1L (1L is 6.6e-6 high with the 6 cubic elements used
  here, 8.6e-7 with 10; the factor is then 1.3e-5 low; 3e-5 asked).
- Wright et al. (1982) rotating cantilever (tests/reference/rotating_beam.py), lag with the
  centrifugal softening: target = rotating 1L of the blade with 1.5 x EI_lag at 300 rpm, rotary
  inertia off and EA = 1e10 N (the FE's stretching and lag-axial Coriolis coupling, O(1/EA),
  below 1e-5 then). The factor must be 1.5 to 1e-3 (the mesh/reference difference of the
  frequency, < 3e-4 in tests/solver/test_modes_rotating.py, times ds/s / df/f ~ 2.1).
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from solver.calibrate import (
    CalibrationError,
    FrequencyTarget,
    StiffnessVariable,
    calibrate_stiffness,
    calibrate_stiffnesses,
    scaled_model,
)
from solver.modes import compute_modes
from solver.params import StructuralDamping, load_preset
from tests.reference.beam_closed_form import cantilever_bending_frequencies
from tests.reference.rotating_beam import rotating_beam_frequencies

pytestmark = pytest.mark.numerics  # eigen solves: again under forced kernels (make test-portable)

# 6 elements keep the test fast; the scaling law holds on any mesh, and the 1L mesh error
# (6.6e-6 relative, nonrotating) stays below the closed-form and Wright tolerances.
BASE = load_preset("uniform-blade").with_changes(damping=StructuralDamping(), n_elements=6)
SEG = BASE.segments[0]
OMEGA_300RPM = 300.0 * 2.0 * math.pi / 60.0


def _freq(model, label: str, omega: float | None = None) -> float:
    modes = compute_modes(model, omega, 16, include_damping=False)
    return next(m.frequency_hz for m in modes if m.label == label)


def test_scale_factor_follows_sqrt_ei_law_nonrotating() -> None:
    """Nonrotating 1L: s = (target / f0)^2 to 1e-9 relative; frequency met to 1e-9."""
    f0 = _freq(BASE, "1L", 0.0)
    target = 8.0  # Hz, from 6.67
    result = calibrate_stiffness(BASE, mode_label="1L", target_hz=target, rotor_speed_rad_s=0.0)
    assert result.scale == pytest.approx((target / f0) ** 2, rel=1e-9)
    assert result.frequency_hz == pytest.approx(target, rel=1e-9)
    assert result.per_rev is None
    assert result.iterations > 0
    seg = result.model.segments[0]
    assert seg.ei_lag_nm2 == pytest.approx(SEG.ei_lag_nm2 * result.scale, rel=1e-15)
    assert seg.ei_flap_nm2 == SEG.ei_flap_nm2  # untouched fields
    # independent re-evaluation of the returned model
    assert _freq(result.model, "1L", 0.0) == pytest.approx(target, rel=1e-9)


def test_scale_factor_against_closed_form_cantilever() -> None:
    """Target = closed-form 1L with 2.5 EI_lag: the factor is 2.5 to 3e-5 (2 x FE mesh error)."""
    target = cantilever_bending_frequencies(2.5 * SEG.ei_lag_nm2, SEG.mass_kg_m, 6.0, 1)[0]
    target_hz = target / (2.0 * math.pi)
    # rotary inertia off so that Euler-Bernoulli applies
    beam = BASE.with_changes(
        segments=(dataclasses.replace(SEG, i_flap_kg_m=1e-9, i_lag_kg_m=1e-9),)
    )
    result = calibrate_stiffness(
        beam, mode_label="1L", target_hz=target_hz, rotor_speed_rad_s=0.0, bracket=(1.0, 4.0)
    )
    assert result.scale == pytest.approx(2.5, rel=3e-5)


def test_rotating_lag_against_wright_per_rev_target() -> None:
    """300 rpm, per-rev target from Wright's lag frequency of 1.5 EI_lag: factor 1.5 to 1e-3."""
    beam = BASE.with_changes(
        segments=(dataclasses.replace(SEG, ea_n=1e10, i_flap_kg_m=1e-9, i_lag_kg_m=1e-9),)
    )
    ref = rotating_beam_frequencies(
        1.5 * SEG.ei_lag_nm2, SEG.mass_kg_m, 6.0, OMEGA_300RPM, 1, direction="lag"
    )[0]
    result = calibrate_stiffness(
        beam,
        mode_label="1L",
        target_per_rev=ref / OMEGA_300RPM,
        rotor_speed_rad_s=OMEGA_300RPM,
    )
    assert result.scale == pytest.approx(1.5, rel=1e-3)
    assert result.per_rev == pytest.approx(ref / OMEGA_300RPM, rel=1e-9)
    assert result.model.rotor.rotor_speed_rad_s == OMEGA_300RPM


def test_segment_subset_only_changes_those_segments() -> None:
    """Calibrating GJ of the outer half: inner segment unchanged, 1T met to 1e-9."""
    two = BASE.with_changes(
        segments=(
            dataclasses.replace(SEG, x_end_m=3.0),
            dataclasses.replace(SEG, x_start_m=3.0),
        )
    )
    result = calibrate_stiffness(
        two, mode_label="1T", target_hz=22.0, field="gj_nm2", segments=[1], rotor_speed_rad_s=0.0
    )
    assert result.model.segments[0].gj_nm2 == SEG.gj_nm2
    assert result.model.segments[1].gj_nm2 == pytest.approx(SEG.gj_nm2 * result.scale, rel=1e-15)
    assert result.scale < 1.0  # 23.8 Hz -> 22 Hz needs a softer blade
    assert _freq(result.model, "1T", 0.0) == pytest.approx(22.0, rel=1e-9)


def test_multi_target_matches_scaling_law() -> None:
    """Two independent targets (1F with EI_flap, 1L with EI_lag), nonrotating: each factor is
    (target / f0)^2 by the sqrt(EI) law, to 1e-6 (least-squares tolerance)."""
    f0_flap, f0_lag = _freq(BASE, "1F", 0.0), _freq(BASE, "1L", 0.0)
    result = calibrate_stiffnesses(
        BASE,
        targets=[FrequencyTarget("1F", hz=2.5), FrequencyTarget("1L", hz=6.0)],
        variables=[StiffnessVariable("ei_flap_nm2"), StiffnessVariable("ei_lag_nm2")],
        rotor_speed_rad_s=0.0,
    )
    assert result.scales[0] == pytest.approx((2.5 / f0_flap) ** 2, rel=1e-6)
    assert result.scales[1] == pytest.approx((6.0 / f0_lag) ** 2, rel=1e-6)
    assert max(abs(e) for e in result.relative_errors.values()) < 1e-8
    assert result.frequencies_hz["1L"] == pytest.approx(6.0, rel=1e-8)


# ---------------------------------------------------------------------------------- bad input
def test_unknown_label_is_a_clear_error() -> None:
    with pytest.raises(CalibrationError, match=r"no mode labelled '7Q'.*1F"):
        calibrate_stiffness(BASE, mode_label="7Q", target_hz=5.0, rotor_speed_rad_s=0.0)


def test_unbracketed_target_names_the_end_frequencies() -> None:
    f_lo = math.sqrt(0.5) * _freq(BASE, "1L", 0.0)
    f_hi = math.sqrt(2.0) * _freq(BASE, "1L", 0.0)
    with pytest.raises(CalibrationError, match="not bracketed") as info:
        calibrate_stiffness(
            BASE, mode_label="1L", target_hz=50.0, bracket=(0.5, 2.0), rotor_speed_rad_s=0.0
        )
    text = str(info.value)
    assert f"{f_lo:.6g} Hz" in text and f"{f_hi:.6g} Hz" in text


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"target_hz": 5.0, "target_per_rev": 1.0}, "exactly one"),
        ({}, "exactly one"),
        ({"target_per_rev": 1.4, "rotor_speed_rad_s": 0.0}, "rotor speed > 0"),
        ({"target_hz": 5.0, "field": "mass_kg_m"}, "not a stiffness field"),
        ({"target_hz": 5.0, "segments": [3]}, "out of range"),
        ({"target_hz": 5.0, "segments": []}, "at least one segment"),
        ({"target_hz": 5.0, "bracket": (2.0, 1.0)}, "0 < low < high"),
        ({"target_hz": -1.0}, "finite and > 0"),
    ],
)
def test_bad_inputs(kwargs: dict, pattern: str) -> None:
    args = {"mode_label": "1L", "rotor_speed_rad_s": 0.0, **kwargs}
    with pytest.raises(CalibrationError, match=pattern):
        calibrate_stiffness(BASE, **args)


def test_scaled_model_rejects_bad_factor() -> None:
    with pytest.raises(CalibrationError, match="factor"):
        scaled_model(BASE, "ei_lag_nm2", 0.0)
    with pytest.raises(CalibrationError, match="repeated"):
        scaled_model(BASE, "ei_lag_nm2", 2.0, [0, 0])


def test_multi_target_bad_inputs() -> None:
    with pytest.raises(CalibrationError, match="repeated mode labels"):
        calibrate_stiffnesses(
            BASE,
            targets=[FrequencyTarget("1L", hz=6.0), FrequencyTarget("1L", hz=7.0)],
            variables=[StiffnessVariable("ei_lag_nm2")],
        )
    with pytest.raises(CalibrationError, match="at least one StiffnessVariable"):
        calibrate_stiffnesses(BASE, targets=[FrequencyTarget("1L", hz=6.0)], variables=[])
