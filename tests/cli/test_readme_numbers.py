"""The numbers the README states, checked against the commands that give them (issue 20).

Each figure is read from the README as printed (`tests.stated`): a change that moves one fails
until the text is updated. Figures that depend on the machine (wall times, step times) are
stated with the machine named and not checked here (`rotor-sim bench` gives one's own). The
README's other figures are checked where they are computed: the tuner's in
tests/node/test_absorber_tuner.py, the Fig. 20 offset's here.

The two design searches take about two minutes each; instead of repeating them, their stated
optima are flown (every state trimmed) and checked: the worst moment and excursion as stated,
and every neighbour 0.5 % away in frequency or 5 % in damping worse or outside the cavity (a
constrained local optimum, as the search reports it). That the search finds such optima is
tests/cli/test_design.py's (against the tuned-mass damper's twin and Den Hartog).
"""

from __future__ import annotations

import math

import pytest

from solver.commands import design_command, trim_command
from solver.params import load_preset
from solver.simulation import RotorSimulation
from tests.stated import README, stated


def test_the_azimuth_step_in_time() -> None:
    (step_ms,) = stated(README, "At 1 deg and 300 rpm a step is (N) ms of simulated time")
    sim = RotorSimulation.from_preset("stiff-inplane-baseline", azimuth_step_deg=1.0)
    assert sim.model.rotor.rotor_speed_rad_s == pytest.approx(300.0 * math.pi / 30.0)
    assert step_ms.holds(1e3 * sim.dt)


@pytest.mark.slow
def test_the_baseline_trim_and_the_static_offset() -> None:
    """The revolutions of the baseline trim (within one: a trim stops on the first revolution
    that meets its tolerances, which round-off may move by one) and Fig. 20's static offset of
    the 1/rev absorber at 6.6 Hz, 1 % damping, in % chord."""
    (revolutions,) = stated(README, "The baseline trims in (N) revolutions at 1 deg steps")
    baseline = trim_command("stiff-inplane-baseline")
    assert baseline["converged"]
    assert abs(baseline["revolutions"] - revolutions) <= 1
    (percent,) = stated(README, "Fig. 20's static offset ((N) % chord against 10-15 %)")
    preset = "stiff-inplane-1rev-absorber"
    tuned = trim_command(preset, absorber_frequency=6.6, absorber_damping=0.01)
    assert tuned["converged"]
    chord = load_preset(preset).rotor.chord_m
    assert percent.holds(-100.0 * tuned["absorber_offset_mean"] / chord)


def _flown(preset: str, harmonic: int, limit: float, flights: list[str], f: float, z: float):
    """The design (f Hz, z) flown in every state: (worst moment N m, worst excursion m)."""
    # a 1 x 1 grid is the centre of its ranges: arithmetic in frequency, geometric in damping
    data = design_command(
        preset, harmonic, limit, flight=tuple(flights) or None,
        frequency_range=(f - 0.01, f + 0.01),
        damping_range=(z / 1.01, z * 1.01), grid="1x1", max_evaluations=0, workers=0,
    )  # fmt: skip
    [design] = data["designs"]
    assert design["absorber_frequency_hz"] == pytest.approx(f, rel=1e-9)
    assert design["absorber_damping"] == pytest.approx(z, rel=1e-9)
    assert design["worst_moment_nm"] is not None, data["notes"]
    return design["worst_moment_nm"], design["worst_excursion_m"]


DESIGNS: list[tuple[str, int, float, list[str], str]] = [
    ("stiff-inplane-1rev-absorber", 1, 0.10, [],
     "on the 1/rev preset with a 10 cm cavity (N) Hz, (N) % damping, (N) N m worst case (at mu"
     " 0.10, excursion (N) cm: the limit active)"),
    ("stiff-inplane-2rev-absorber", 2, 0.05, ["mu=0.15,ct=0.006", "mu=0.2,ct=0.008"],
     "on the 2/rev preset with 5 cm (N) Hz, (N) %, (N) N m (at mu 0.15; excursion (N) cm at mu"
     " 0.2, the limit inactive)"),
]  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize(("preset", "harmonic", "limit", "flights", "sentence"), DESIGNS)
def test_the_stated_design_optima(
    preset: str, harmonic: int, limit: float, flights: list[str], sentence: str
) -> None:
    """The optimum as printed (its frequency rounded to 0.5 mHz, its damping to 0.005 %), flown
    from cold trims: the moment and excursion within 1 % of the stated ones, the search's
    (which trims warm, from its neighbours: a trim repeats its n/rev moment only to its
    periodicity, measured 0.5 % on the 29 N m 2/rev), and its four neighbours."""
    f_hz, z_percent, moment_nm, excursion_cm = stated(README, sentence)
    z = z_percent / 100.0
    moment, excursion = _flown(preset, harmonic, limit, flights, f_hz, z)
    assert moment_nm.holds(moment, rel=0.01), moment
    assert excursion_cm.holds(100.0 * excursion, rel=0.01), excursion
    assert excursion <= limit
    for df, dz in ((1.005, 1.0), (0.995, 1.0), (1.0, 1.05), (1.0, 0.95)):
        m, e = _flown(preset, harmonic, limit, flights, f_hz * df, z * dz)
        assert m > moment or e > limit, (df, dz, m, e)
