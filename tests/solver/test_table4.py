"""Paper Table 4: rotating frequencies (/rev) of the Sec. IV blades at 300 rpm.

Reference: the paper's Table 4 (values below, copied from the paper), and the blade data of
Table 3 / Sec. IV-A / Fig. 17 for the preset checks. The presets were calibrated to Table 4
(solver/presets/_derive_section4.py, solver.calibrate), so this test guards that the shipped
presets reproduce it: every entry within 3 % (the requirement), and, for the undamped natural
frequencies the fit used, within 0.2 % (the calibration is exact; the presets round the
stiffnesses to 5 digits: measured <= 1e-4). With damping (the CLI path: |lambda| of the damped
system, 1 % structural and 5 % absorber damping) the coupled 1L of the 1/rev-absorber blade
moves by -0.3 % (1.535/rev), so the damped case is held to the 3 % requirement only.

The absorber columns use the Table 4 absorber, sqrt(2) Omega (1/rev) and sqrt(5) Omega (2/rev)
nonrotating, in place of the presets' operating absorber (6.6 and 10.5 Hz). Mode identity:
with the absorber the first lag mode and the absorber mode share kinetic energy; the 1L
compared is the mode with most of its kinetic energy in blade lag, and the absorber mode ``A``
is checked to be absorber-dominated and reported (not listed in Table 4).
"""

from __future__ import annotations

import math

import pytest

from solver.modes import Mode, compute_modes
from solver.params import load_preset
from solver.reproduce.section4 import table4_model

RPM = 300.0
OMEGA = RPM * 2.0 * math.pi / 60.0  # rad/s

TABLE4 = {
    "stiff-inplane-baseline": {
        "1F": 1.13, "2F": 3.65, "3F": 8.05, "1L": 1.54, "2L": 10.2, "1T": 4.70,
    },
    "stiff-inplane-1rev-absorber": {
        "1F": 1.13, "2F": 3.59, "3F": 8.24, "1L": 1.54, "2L": 9.12, "1T": 4.70,
    },
    "stiff-inplane-2rev-absorber": {
        "1F": 1.13, "2F": 3.59, "3F": 8.24, "1L": 1.45, "2L": 10.2, "1T": 4.70,
    },
}  # fmt: skip
"""Paper Table 4 (/rev)."""


def _by_label(modes: list[Mode]) -> dict[str, Mode]:
    return {m.label: m for m in modes}


@pytest.mark.parametrize("name", list(TABLE4))
@pytest.mark.parametrize("include_damping", [True, False])
def test_table4_frequencies(name: str, include_damping: bool) -> None:
    """All six Table 4 entries within 3 % (required); undamped also within 0.2 % (calibrated).

    include_damping=True is the path of ``rotor-sim modes NAME --rpm 300`` (|lambda| of the
    damped system); False the undamped natural frequencies the presets were fitted to."""
    modes = _by_label(compute_modes(table4_model(name), OMEGA, 16, include_damping=include_damping))
    for label, paper in TABLE4[name].items():
        ours = modes[label].per_rev
        assert ours is not None
        assert ours == pytest.approx(paper, rel=0.03), (name, label, ours, paper)
        if not include_damping:
            assert ours == pytest.approx(paper, rel=2e-3), (name, label, ours, paper)
    assert modes["1L"].energy_fractions["L"] > 0.5
    assert modes["1T"].energy_fractions["T"] > 0.99


def test_baseline_at_its_own_speed() -> None:
    """The preset carries 300 rpm: compute_modes without a speed gives the same Table 4 column
    (what ``rotor-sim modes stiff-inplane-baseline`` shows), to 3 %."""
    model = load_preset("stiff-inplane-baseline")
    assert model.rotor.rotor_speed_rad_s == pytest.approx(OMEGA, rel=1e-12)
    modes = _by_label(compute_modes(model, None, 12))
    for label, paper in TABLE4["stiff-inplane-baseline"].items():
        assert modes[label].per_rev == pytest.approx(paper, rel=0.03)


@pytest.mark.parametrize(
    ("name", "below_1l"),
    [("stiff-inplane-1rev-absorber", True), ("stiff-inplane-2rev-absorber", False)],
)
def test_absorber_mode_identity(name: str, below_1l: bool) -> None:
    """The absorber mode is absorber-dominated, distinct from 1L, on the side of 1L where its
    uncoupled rotating frequency sqrt(omega_a^2 - Omega^2) (1 or 2/rev) lies: below 1L = 1.54
    for the 1/rev absorber, above 1L = 1.45 for the 2/rev one."""
    modes = _by_label(compute_modes(table4_model(name), OMEGA, 16, include_damping=False))
    absorber, lag = modes["A"], modes["1L"]
    assert absorber.energy_fractions["A"] > 0.5
    assert lag.energy_fractions["A"] < 0.5
    assert absorber.per_rev is not None and lag.per_rev is not None
    assert (absorber.per_rev < lag.per_rev) is below_1l


def test_presets_match_section4_data() -> None:
    """Blade data of Table 3 / Sec. IV-A / Fig. 17 / Sec. IV-B, exactly (to 1e-12)."""
    for name in TABLE4:
        model = load_preset(name)
        assert model.rotor.radius_m == 6.0 and model.rotor.n_blades == 4
        assert model.rotor.chord_m == 0.4
        assert model.hinges.root_offset_m == 0.0
        assert all(not h.is_dof for h in (model.hinges.flap, model.hinges.lag, model.hinges.pitch))
        assert all(s.pretwist_rad == 0.0 for s in model.segments)
        absorber_kg = model.absorber.mass_kg if model.absorber else 0.0
        assert model.blade_mass_kg + absorber_kg == pytest.approx(60.0, rel=1e-12)
        assert model.damping.modes == ("1L", "2L") and model.damping.ratio == 0.01
    baseline = load_preset("stiff-inplane-baseline")
    assert baseline.absorber is None
    for x, m in [(1.0, 9.0), (4.5, 14.0), (5.1, 9.0), (5.7, 14.0)]:
        assert baseline.segment_at(x).mass_kg_m == m
    for name, f_a0 in [("stiff-inplane-1rev-absorber", 6.6), ("stiff-inplane-2rev-absorber", 10.5)]:
        model = load_preset(name)
        assert all(s.mass_kg_m == 9.0 for s in model.segments)
        a = model.absorber
        assert a is not None
        assert (a.mass_kg, a.station_m, a.initial_offset_m) == (6.0, 6.0, 0.0)
        assert (a.natural_frequency_hz, a.damping_ratio) == (f_a0, 0.05)
