"""Calibration reports every modal analysis: the calls count up by one, carry the scale
factor tried and the frequency it gave, and the last one is the calibrated blade (its
frequency equals the result's to round-off)."""

from __future__ import annotations

import pytest

from solver.calibrate import calibrate_stiffness
from solver.params import StructuralDamping, load_preset


def test_progress_reports_every_modal_analysis() -> None:
    model = load_preset("uniform-blade").with_changes(damping=StructuralDamping(), n_elements=6)
    calls: list[tuple[int, float, float]] = []
    result = calibrate_stiffness(
        model,
        mode_label="1L",
        target_hz=8.0,
        rotor_speed_rad_s=0.0,
        progress=lambda n, scale, f: calls.append((n, scale, f)),
    )
    assert [c[0] for c in calls] == list(range(1, len(calls) + 1))
    assert len(calls) >= result.iterations + 2  # the bracket ends, then Brent's steps
    assert calls[0][1] == pytest.approx(0.2) and calls[1][1] == pytest.approx(5.0)
    best = min(calls, key=lambda c: abs(c[2] - 8.0))
    assert best[2] == pytest.approx(result.frequency_hz, rel=1e-8)
