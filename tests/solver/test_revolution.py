"""Per-revolution harmonics of the step outputs (`solver.revolution`).

1. On synthetic outputs with known harmonics (a mean and 1..4/rev cosines with phases,
   sampled at the azimuths of 1 deg steps starting at psi = 1 deg), the summary gives them
   back to 1e-12, the peak-to-peak of the samples, and the change between two identical
   revolutions is 0 (inf for the first).
2. On a RotorSimulation of the 1/rev absorber blade under cyclic pitch (in vacuum: the
   pitch turns the blade frame, so the hub-frame moments carry 1/rev content), one summary per
   360 steps at the revolution's last time, equal to the harmonics of that revolution's
   recorded outputs with the phase referred to its first azimuth.
3. Bad arguments are refused (a step that does not divide 360 deg, too many harmonics).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from solver.harmonics import harmonic_content
from solver.revolution import RevolutionRecorder
from solver.simulation import Inputs, RotorSimulation


def _synthetic(psi: float) -> float:
    return 3.0 + sum((n + 1.0) * math.cos(n * psi + 0.3 * n) for n in range(1, 5))


def test_known_harmonics_are_recovered() -> None:
    rec = RevolutionRecorder.for_azimuth_step(1.0, channels=("root_lag_moment_hub_nm",))
    summaries = []
    for k in range(1, 721):
        psi = math.radians(k)
        out = SimpleNamespace(
            azimuth_rad=psi % (2 * math.pi),
            root_lag_moment_hub_nm=_synthetic(psi),
            time_s=k * 1e-3,
            inputs=SimpleNamespace(rotor_speed_rad_s=31.4),
        )
        s = rec.push(out)
        if s is not None:
            summaries.append(s)
    assert [s.revolution for s in summaries] == [0, 1]
    data = summaries[1].of("root_lag_moment_hub_nm")
    assert data["mean"] == pytest.approx(3.0, abs=1e-12)
    np.testing.assert_allclose(data["amplitude"], [2.0, 3.0, 4.0, 5.0], atol=1e-12)
    expected_phase = [(0.3 * n + math.pi) % (2 * math.pi) - math.pi for n in range(1, 5)]
    np.testing.assert_allclose(data["phase_rad"], expected_phase, atol=1e-12)
    samples = [_synthetic(math.radians(k)) for k in range(361, 721)]
    assert data["peak_to_peak"] == pytest.approx(max(samples) - min(samples), rel=1e-15)
    assert summaries[0].change == math.inf and summaries[1].change < 1e-12
    assert summaries[1].end_time_s == pytest.approx(0.72)


def test_summaries_of_a_simulation() -> None:
    """The recorder's summaries are the harmonics of each revolution's 360 recorded outputs,
    phases referred to the azimuth of its first step (harmonic_content directly, 1e-12)."""
    sim = RotorSimulation.from_preset("stiff-inplane-1rev-absorber", 1.0)
    rec = RevolutionRecorder.for_azimuth_step(1.0)
    controls = Inputs(collective_rad=math.radians(6.0), longitudinal_cyclic_rad=math.radians(3.0))
    summaries, rows, azimuths = [], [], []
    out = None
    for _ in range(3 * 360):
        out = sim.step(controls, out)
        rows.append([getattr(out, c) for c in rec.channels])
        azimuths.append(out.azimuth_rad)
        s = rec.push(out)
        if s is not None:
            summaries.append(s)
            assert s.end_time_s == out.time_s
    assert [s.revolution for s in summaries] == [0, 1, 2]
    for r, summary in enumerate(summaries):
        block = np.array(rows[360 * r : 360 * (r + 1)])
        direct = harmonic_content(block, 360, 4, psi0=azimuths[360 * r])
        np.testing.assert_allclose(summary.harmonics.coefficients, direct.coefficients, atol=1e-12)
    k = rec.channels.index("root_lag_moment_hub_nm")
    assert summaries[-1].harmonics.amplitude[1, k] > 0.0  # the cyclic pitch's 1/rev


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="whole number"):
        RevolutionRecorder.for_azimuth_step(7.0)
    with pytest.raises(ValueError, match="n_harmonics"):
        RevolutionRecorder(8, n_harmonics=4)
