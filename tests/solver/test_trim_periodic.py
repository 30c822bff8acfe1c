"""A trim reports the loads the rotor keeps flying (issue 16, item 1).

Each Sec. IV preset (the 1/rev absorber also at 1 % damping, Figs. 19-21), trimmed with the
defaults at 1 deg, in the revolutions docs/aeroelastic-rotor.md states (within two: round-off
moves the revolution that first meets the tests), then flown on at the trimmed controls as
the docs state: every n/rev harmonic (n = 1..4) of the hub-frame root lag moment stays within
max(0.5 % of the reported value, 1 N m), and the absorber's mean position and peak-to-peak
stroke within 0.5 %. Before the per-quantity periodicity test and the revolution flown from
where the flight ended, the baseline's 2/rev was reported 3 % off what it settled at (11
times this tolerance).
"""

from __future__ import annotations

import numpy as np
import pytest

from solver.params import load_preset
from solver.revolution import RevolutionRecorder
from solver.simulation import NO_CHANGE, RotorSimulation
from tests.stated import DOCS, stated

CASES = [
    ("stiff-inplane-baseline", {}),
    ("stiff-inplane-1rev-absorber", {}),
    ("stiff-inplane-1rev-absorber", {"absorber.damping_ratio": 0.01}),
    ("stiff-inplane-2rev-absorber", {}),
]
STATED = (
    "(N) revolutions for the 1/rev absorber at 1 % damping, (N) at 5 %, (N) for the baseline"
    " blade and (N) for the 2/rev absorber"
)
"""docs/aeroelastic-rotor.md's revolution counts of the cases, in the order 2, 1, 0, 3."""
FLOWN_ON = (
    "flown on (N) revolutions at the trimmed controls, the (N)/rev to (N)/rev of the root lag"
    " moment stay within (N) % (or (N) N m) of the reported values, the absorber's mean and"
    " stroke within (N) %"
)


def _quantities(summary, channels) -> np.ndarray:
    h, lag = summary.harmonics, channels.index("root_lag_moment_hub_nm")
    values = [h.amplitude[n, lag] for n in range(1, 5)]
    if "stroke_m" in channels:
        stroke = channels.index("stroke_m")
        values += [h.mean[stroke], h.peak_to_peak[stroke]]
    return np.array(values)


@pytest.mark.slow
@pytest.mark.parametrize(("preset", "changes"), CASES)
def test_the_trimmed_loads_are_those_the_rotor_keeps_flying(preset: str, changes: dict) -> None:
    sim = RotorSimulation.from_preset(
        preset, 1.0, changes={"aerodynamics.enabled": True, **changes}
    )
    result = sim.trim()
    assert result.converged, result.message
    assert result.summary is not None
    doc = DOCS / "aeroelastic-rotor.md"
    counts = stated(doc, STATED)
    absorber = load_preset("stiff-inplane-1rev-absorber").absorber
    assert absorber is not None and absorber.damping_ratio == 0.05  # "at 5 %"
    revolutions, n_low, n_high, percent, floor_nm, percent_absorber = stated(doc, FLOWN_ON)
    assert (n_low, n_high) == (1, 4) and percent == percent_absorber
    stated_count = counts[[2, 1, 0, 3].index(CASES.index((preset, changes)))]
    assert abs(result.trim.revolutions - stated_count) <= 2, result.message
    channels = result.summary.channels
    reported = _quantities(result.summary, channels)
    recorder = RevolutionRecorder(360, channels=channels)
    flown: list[np.ndarray] = []

    def record(out) -> None:
        done = recorder.push(out)
        if done is not None:
            flown.append(_quantities(done, channels))

    sim.run(int(revolutions) * 360, NO_CHANGE, record)
    assert len(flown) == revolutions
    floor = np.array([floor_nm] * 4 + [0.0, 0.0])[: reported.size]
    tolerance = np.maximum(percent / 100.0 * np.abs(reported), floor)
    worst = np.max(np.abs(np.array(flown) - reported), axis=0) / tolerance
    assert np.all(worst <= 1.0), (preset, changes, worst)
