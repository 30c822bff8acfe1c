"""Verification ladder, rung 1: modes of the nonrotating uniform cantilever (Table 1, Table 2).

What is matched, and why
------------------------
The finite-element model is compared with independent closed forms of the Table 1 data
(``tests/reference``), never with itself:

- Bending without rotary inertia against the Euler-Bernoulli cantilever
  (`tests.reference.beam_closed_form`, ``1 + cos cosh = 0``): the section mass moments
  ``I_lag = int rho eta^2 = 0.2 kg m`` and ``I_flap = int rho zeta^2 = 0.05 kg m`` also act as
  rotary inertia of the bending motion (the FE model is a Rayleigh beam), so the Euler-Bernoulli
  comparison uses a variant with both set to ~0.
- Torsion 1T with the Table 1 values against ``(pi / 2L) sqrt(GJ / I_p)``: at 0 rpm the twist
  inertia is only the polar ``I_p = I_eta_eta + I_zeta_zeta = 0.25 kg m``.
- The preset as it is (rotary inertia in) against the exact Rayleigh-beam cantilever
  (`tests.reference.rayleigh_beam`, frequency equation checked against Chebyshev collocation).

The paper's Table 2 prints 1F = 2.22 Hz. The Euler-Bernoulli closed form for the Table 1 flap
stiffness (1.875e5 N m^2, 10 kg/m, 6 m) gives 2.128 Hz, and rotary inertia lowers it further (to
2.1278 Hz), so no consistent reading of Table 1 gives 2.22 Hz; 1F is matched against the closed
form of the Table 1 data, not the printed 2.22 Hz. The printed 2F = 13.2, 1L = 6.68 (6.680 in the
text), 2L = 41.8 Hz are, however, what the Table 1 data give with the rotary inertias *swapped*
(0.2 kg m in flap, 0.05 kg m in lag): see `test_paper_table2_digits_follow_swapped_rotary_inertia`.
The preset keeps the physical assignment (I_eta_eta = lagwise = 0.2 kg m).

Tolerances: 0.5 % for every frequency (the ladder's requirement); the measured errors with
10 elements are below 0.03 % for the modes compared (discretisation only).
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from solver.commands import modes_command
from solver.modes import compute_modes
from solver.params import BladeModel, StructuralDamping, load_preset
from tests.reference.beam_closed_form import cantilever_bending_frequencies, torsion_frequencies
from tests.reference.rayleigh_beam import rayleigh_cantilever_frequencies
from tests.stated import DOCS, stated

pytestmark = pytest.mark.numerics  # eigen solves: again under forced kernels (make test-portable)

TOL = 5e-3  # 0.5 %, relative
TWO_PI = 2.0 * math.pi
TINY_INERTIA = 1e-9  # kg m: rotary inertia "off" (r^2 = J / (m L^2) ~ 3e-12)


def _preset() -> BladeModel:
    # Damping is irrelevant for the frequencies; dropping it skips the modal-damping set-up.
    return load_preset("uniform-blade").with_changes(damping=StructuralDamping())


def _with_inertia(model: BladeModel, i_flap: float, i_lag: float) -> BladeModel:
    segment = dataclasses.replace(model.segments[0], i_flap_kg_m=i_flap, i_lag_kg_m=i_lag)
    return model.with_changes(segments=(segment,))


def _frequencies_hz(model: BladeModel, n_modes: int = 12) -> dict[str, float]:
    modes = compute_modes(model, 0.0, n_modes=n_modes, include_damping=False)
    return {m.label: m.frequency_hz for m in modes}


def _relative(value: float, reference: float) -> float:
    return value / reference - 1.0


@pytest.fixture(scope="module")
def table1() -> dict[str, float]:
    s = load_preset("uniform-blade").segments[0]
    return {
        "L": s.x_end_m - s.x_start_m,
        "m": s.mass_kg_m,
        "EI_flap": s.ei_flap_nm2,
        "EI_lag": s.ei_lag_nm2,
        "GJ": s.gj_nm2,
        "I_flap": s.i_flap_kg_m,
        "I_lag": s.i_lag_kg_m,
    }


def test_preset_holds_table1(table1: dict[str, float]) -> None:
    """The preset's numbers are those of the paper's Table 1 (typed in from the paper)."""
    assert table1 == {
        "L": 6.0,
        "m": 10.0,
        "EI_flap": 1.875e5,
        "EI_lag": 1.848e6,
        "GJ": 8.157e4,
        "I_flap": 0.05,
        "I_lag": 0.2,
    }


def test_bending_matches_euler_bernoulli_without_rotary_inertia(table1: dict[str, float]) -> None:
    """1F, 2F, 1L, 2L (and 3F) within 0.5 % of the Euler-Bernoulli closed form (measured with
    10 elements: <= 0.003 % for 1F/2F/1L/2L, 0.026 % for 3F)."""
    f = _frequencies_hz(_with_inertia(_preset(), TINY_INERTIA, TINY_INERTIA))
    L, m = table1["L"], table1["m"]
    flap = cantilever_bending_frequencies(table1["EI_flap"], m, L, 3) / TWO_PI
    lag = cantilever_bending_frequencies(table1["EI_lag"], m, L, 2) / TWO_PI
    reference = {"1F": flap[0], "2F": flap[1], "3F": flap[2], "1L": lag[0], "2L": lag[1]}
    for label, ref in reference.items():
        assert abs(_relative(f[label], ref)) < TOL, (label, f[label], ref)
    # the closed form itself is the 2.128 Hz of the docstring, not the paper's 2.22 Hz
    assert reference["1F"] == pytest.approx(2.128, abs=5e-4)


def test_torsion_1t_depends_on_polar_inertia_only(table1: dict[str, float]) -> None:
    """1T of the preset within 0.5 % of (pi / 2L) sqrt(GJ / I_p), I_p = 0.25 kg m; swapping
    I_flap and I_lag (same I_p) leaves 1T unchanged to 1e-9 (no bending-torsion coupling at
    0 rpm for a section without offsets)."""
    preset = _preset()
    f = _frequencies_hz(preset)
    i_p = table1["I_flap"] + table1["I_lag"]
    ref = torsion_frequencies(table1["GJ"], i_p, table1["L"], 1)[0] / TWO_PI
    assert abs(_relative(f["1T"], ref)) < TOL, (f["1T"], ref)
    swapped = _frequencies_hz(_with_inertia(preset, table1["I_lag"], table1["I_flap"]))
    assert swapped["1T"] == pytest.approx(f["1T"], rel=1e-9)


def test_preset_matches_rayleigh_beam(table1: dict[str, float]) -> None:
    """The preset as is (rotary inertia in) against the exact Rayleigh cantilever: flap with
    J = I_flap, lag with J = I_lag, within 0.5 % (measured <= 0.03 %)."""
    f = _frequencies_hz(_preset())
    L, m = table1["L"], table1["m"]
    flap = rayleigh_cantilever_frequencies(table1["EI_flap"], m, table1["I_flap"], L, 3) / TWO_PI
    lag = rayleigh_cantilever_frequencies(table1["EI_lag"], m, table1["I_lag"], L, 2) / TWO_PI
    reference = {"1F": flap[0], "2F": flap[1], "3F": flap[2], "1L": lag[0], "2L": lag[1]}
    for label, ref in reference.items():
        assert abs(_relative(f[label], ref)) < TOL, (label, f[label], ref)
    # rotary inertia is visible: 2L sits 0.9 % below Euler-Bernoulli, well outside the FE error
    eb_2l = cantilever_bending_frequencies(table1["EI_lag"], m, L, 2)[1] / TWO_PI
    assert _relative(f["2L"], eb_2l) < -8e-3


def test_paper_table2_digits_follow_swapped_rotary_inertia(table1: dict[str, float]) -> None:
    """Documented finding (the preset is *not* changed): with I_flap = 0.2, I_lag = 0.05 kg m,
    the exact Rayleigh frequencies round to the paper's printed 2F = 13.2, 1L = 6.680 (Sec. III
    text), 2L = 41.8 Hz; the physical assignment gives 13.3, 6.674, 41.5 Hz instead. 1F (2.22 Hz
    printed) is explained by neither (2.1278 / 2.1257 Hz). The FE model with the swapped
    inputs reproduces the swapped reference within 0.5 %."""
    L, m = table1["L"], table1["m"]

    def rayleigh(ei: float, j: float) -> list[float]:
        return list(rayleigh_cantilever_frequencies(ei, m, j, L, 2) / TWO_PI)

    phys_flap, phys_lag = rayleigh(table1["EI_flap"], 0.05), rayleigh(table1["EI_lag"], 0.2)
    swap_flap, swap_lag = rayleigh(table1["EI_flap"], 0.2), rayleigh(table1["EI_lag"], 0.05)
    # paper's Table 2 / Sec. III digits
    assert round(swap_flap[1], 1) == 13.2
    assert round(swap_lag[0], 3) == 6.680
    assert round(swap_lag[1], 1) == 41.8
    assert round(phys_flap[1], 1) == 13.3
    assert round(phys_lag[0], 3) == 6.674
    assert round(phys_lag[1], 1) == 41.5
    assert round(phys_flap[0], 2) != 2.22 and round(swap_flap[0], 2) != 2.22
    # as docs/solver-conventions.md states them (exact closed forms: to the digit)
    ours_2f, ours_2l, paper_2f, paper_2l, paper_1f, euler_1f = stated(
        DOCS / "solver-conventions.md",
        "uniform blade's 2F and 2L are (N) and (N) Hz, the exact Rayleigh-beam values; the"
        " paper's (N) and (N) Hz come out if the two mass moments are swapped"
        " (tests/solver/test_modes_nonrotating.py). Its 1F of (N) Hz matches neither"
        " (Euler-Bernoulli: (N) Hz)",
    )
    assert ours_2f.holds(phys_flap[1]) and ours_2l.holds(phys_lag[1])
    assert paper_2f.holds(swap_flap[1]) and paper_2l.holds(swap_lag[1])
    assert not paper_1f.holds(phys_flap[0]) and not paper_1f.holds(swap_flap[0])
    euler = cantilever_bending_frequencies(table1["EI_flap"], m, L, 1)[0] / TWO_PI
    assert euler_1f.holds(euler)
    f = _frequencies_hz(_with_inertia(_preset(), 0.2, 0.05))
    for label, ref in {"2F": swap_flap[1], "1L": swap_lag[0], "2L": swap_lag[1]}.items():
        assert abs(_relative(f[label], ref)) < TOL, (label, f[label], ref)


def test_mesh_convergence_monotone_from_above(table1: dict[str, float]) -> None:
    """5, 10, 20 elements: bending frequencies decrease monotonically toward the exact Rayleigh
    values and never fall below them (consistent-mass Ritz on nested meshes); the 20-element
    error is below 0.01 % and at least 4x smaller than the 10-element one for 3F and 2L."""
    L, m = table1["L"], table1["m"]
    flap = rayleigh_cantilever_frequencies(table1["EI_flap"], m, table1["I_flap"], L, 3) / TWO_PI
    lag = rayleigh_cantilever_frequencies(table1["EI_lag"], m, table1["I_lag"], L, 2) / TWO_PI
    exact = {"1F": flap[0], "2F": flap[1], "3F": flap[2], "1L": lag[0], "2L": lag[1]}
    runs = [_frequencies_hz(_preset().with_changes(n_elements=n)) for n in (5, 10, 20)]
    for label, ref in exact.items():
        f5, f10, f20 = (run[label] for run in runs)
        assert f5 >= f10 >= f20 >= ref * (1.0 - 1e-10), (label, f5, f10, f20, ref)
        assert _relative(f20, ref) < 1e-4, (label, f20, ref)
    for label in ("3F", "2L"):
        e10 = runs[1][label] - exact[label]
        e20 = runs[2][label] - exact[label]
        assert e20 < e10 / 4.0, (label, e10, e20)


def test_modes_command_labels_and_order() -> None:
    """`modes_command` at 0 rpm: labels in frequency order 1F 1L 2F 1T 3F 2L (Table 1 data:
    2.13, 6.67, 13.3, 23.8, 37.2, 41.5 Hz), ascending, per_rev None, damping ratios of the
    undamped modes zero and of 1L/2L the preset's 1 %."""
    out = modes_command("uniform-blade", rpm=0.0, count=8)
    assert out["preset"] == "uniform-blade"
    assert out["rotor_speed_rpm"] == 0.0
    assert out["n_elements"] == 10
    modes = out["modes"]
    assert len(modes) == 8
    assert [m["label"] for m in modes[:6]] == ["1F", "1L", "2F", "1T", "3F", "2L"]
    freqs = [m["frequency_hz"] for m in modes]
    assert freqs == sorted(freqs)
    assert all(m["per_rev"] is None for m in modes)
    ratios = {m["label"]: m["damping_ratio"] for m in modes}
    assert ratios["1L"] == pytest.approx(0.01, rel=1e-6)
    assert ratios["2L"] == pytest.approx(0.01, rel=1e-6)
    assert abs(ratios["1F"]) < 1e-9 and abs(ratios["1T"]) < 1e-9
