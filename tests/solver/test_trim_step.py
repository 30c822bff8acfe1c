"""The trimmed loads do not depend on the azimuth step (issue 8, item 3): the staggered
Pitt-Peters coupling (`solver.aero.coupling`: the inflow advanced after each step from its
loads) and the time integration together change the trimmed periodic loads of the 1/rev
absorber rotor by less than 1 % when the step is halved from 1 deg to 0.5 deg.

Both trims are run to tolerances ten times tighter than the default (C_T within 1e-6, tilts
within 0.001 deg, periodic to 2e-4), so that the comparison sees the step, not where inside
the default tolerances each trim stopped: at the default ones the 2/rev moment alone moves
by up to 3 % between two trims of the same rotor (its sensitivity to the tip-path plane;
benchmarks/README.md). Measured: 1/rev 2608.9 and 2609.1 N m (0.01 %), 2/rev 335.0 and 333.5
N m (0.5 %), stroke 0.1197 and 0.1196 m.
"""

from __future__ import annotations

import math

import pytest

from solver.simulation import RotorSimulation

PRESET = "stiff-inplane-1rev-absorber"


def _trimmed_loads(azimuth_step_deg: float) -> dict[str, float]:
    sim = RotorSimulation.from_preset(
        PRESET, azimuth_step_deg, changes={"aerodynamics.enabled": True}
    )
    result = sim.trim(
        periodic_rtol=2e-4, thrust_tolerance=1e-6, tilt_tolerance_rad=math.radians(0.001)
    )
    assert result.converged, result.message
    data = result.to_json()
    h = data["root_lag_moment_harmonics"]
    return {
        "1/rev root lag": h["1"],
        "2/rev root lag": h["2"],
        "stroke p-p": data["absorber_stroke_peak_to_peak"],
        "offset mean": data["absorber_offset_mean"],
        "tip lag mean": data["tip_lag_moment_mean"],
    }


@pytest.mark.slow
def test_halving_the_azimuth_step_changes_the_trimmed_loads_by_less_than_one_percent() -> None:
    coarse, fine = _trimmed_loads(1.0), _trimmed_loads(0.5)
    for key in coarse:
        assert abs(coarse[key] - fine[key]) <= 0.01 * abs(fine[key]), (key, coarse[key], fine[key])
