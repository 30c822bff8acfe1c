"""Tangents kept by azimuth sector (`solver.newmark`, "tangents kept by phase"; the air loads).

1. The compiled iterations and the Python ones (``compiled=False``, the reference path) take
   the same kept inverses, drop the same ones and agree to round-off over three revolutions
   from the undeformed blade (a transient, so kept inverses are both taken and dropped):
   ``1e-12 max|q|``, as `test_compiled_step` for a single kept tangent.
2. A kept inverse that fails the ratio test changes nothing but the cost: the step into a
   sector whose kept inverse is bad (a twentieth of the current one, so its correction leaves
   95 % of the residual) is the step without it, bit for bit (``==``), and the bad one is gone.
3. The trimmed rotor flies a revolution with 72 sectors to the Newton tolerance: against
   full Newton to 1e-9 the hub root lag moment and the tip deflections within 1e-3 of their
   peak-to-peak and at most twice the error of one kept tangent, with no factorization, where
   one kept tangent is refreshed as often as docs/aeroelastic-rotor.md states (within 20 %:
   round-off moves the steps where a refresh falls). Full, modified and kept-tangent Newton
   fly the same rotor.
4. What forgets the kept inverses (a time-step change, `invalidate_tangent`), the settings'
   and the integrator's checks of the sector count and the slot.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from solver.flight import initial_controls
from solver.settings import StepSettings
from solver.simulation import Inputs, RotorSimulation
from tests.stated import DOCS, stated

PRESET = "stiff-inplane-1rev-absorber"
AIR = {"aerodynamics.enabled": True}
STEP_DEG = 2.0


def _rotor(compiled: bool = True, **settings) -> RotorSimulation:
    """The preset in the air at its flight state and the closed-form collective of its C_T
    (as the bench), one step flown from the undeformed blade."""
    sim = RotorSimulation.from_preset(PRESET, STEP_DEG, changes=AIR, **settings)
    sim.integrator.compiled = compiled
    flight = sim.model.flight
    x0 = initial_controls(sim.model, flight, 0.05, sim.inputs.rotor_speed_rad_s)
    sim.step(
        Inputs(
            collective_rad=float(x0[0]),
            advance_ratio=flight.advance_ratio,
            shaft_angle_rad=flight.shaft_angle_rad,
        )
    )
    return sim


def test_compiled_and_python_iterations_agree_with_kept_tangents() -> None:
    fast, slow = _rotor(), _rotor(compiled=False)
    assert fast.integrator.tangent_slots == 72
    for _ in range(3 * 180):
        a, b = fast.step(), slow.step()
        qa, qb = fast.state.q, slow.state.q
        assert np.max(np.abs(qa - qb)) <= 1e-12 * np.max(np.abs(qa))
        assert a.root_lag_moment_hub_nm == pytest.approx(b.root_lag_moment_hub_nm, rel=1e-9)
    f, s = fast.integrator, slow.integrator
    assert f.n_tangents_taken > 0 and f.n_tangents_dropped > 0
    assert (f.n_tangents_taken, f.n_tangents_dropped) == (s.n_tangents_taken, s.n_tangents_dropped)
    assert (f.n_factorizations, f.n_iterations) == (s.n_factorizations, s.n_iterations)


def _step_into_a_new_sector(sim: RotorSimulation) -> int:
    """Step ``sim`` until its next step begins a sector with a valid tangent; that sector."""
    ig = sim.integrator
    n = ig.tangent_slots
    for _ in range(200):
        psi = sim.system.azimuth(sim.time_s + sim.dt) % (2.0 * math.pi)
        slot = int(psi * n / (2.0 * math.pi)) % n
        if slot != ig.tangent_slot and ig.save().flags[0]:  # flags[0]: the tangent is valid
            return slot
        sim.step()
    raise AssertionError("no sector change with a valid tangent in 200 steps")


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "python"])
def test_a_failing_kept_tangent_changes_nothing_but_the_cost(compiled: bool) -> None:
    sim = _rotor(compiled)
    for _ in range(180):
        sim.step()
    slot = _step_into_a_new_sector(sim)
    snap = sim.snapshot()
    kept = list(snap.integrator.slot_tangents)
    bad = 0.05 * snap.integrator.S_inv
    without, with_bad = list(kept), list(kept)
    without[slot], with_bad[slot] = None, bad

    def run(slot_tangents: list) -> tuple[np.ndarray, float, tuple]:
        ig = dataclasses.replace(
            snap.integrator, slot_tangents=tuple(slot_tangents), slot_tries=(0, 0)
        )
        sim.restore(dataclasses.replace(snap, integrator=ig))
        taken, dropped = sim.integrator.n_tangents_taken, sim.integrator.n_tangents_dropped
        out = sim.step()
        counts = (
            sim.integrator.n_tangents_taken - taken,
            sim.integrator.n_tangents_dropped - dropped,
        )
        after = sim.snapshot().integrator
        return sim.state.q.copy(), out.root_lag_moment_hub_nm, (counts, after.slot_tangents[slot])

    q_plain, moment_plain, (counts_plain, _) = run(without)
    q_bad, moment_bad, (counts_bad, left) = run(with_bad)
    assert counts_plain == (0, 0)
    assert counts_bad == (1, 1)  # tried and dropped
    assert np.array_equal(q_bad, q_plain) and moment_bad == moment_plain
    assert left is None or left is not bad  # gone (or replaced by a fresh factorization)


def _revolution(sim: RotorSimulation) -> tuple[np.ndarray, int]:
    """Hub root lag moment and the four tip deflections of one revolution (180, 5), and the
    factorizations it took."""
    before = sim.integrator.n_factorizations
    rows = []
    for _ in range(180):
        out = sim.step()
        rows.append([out.root_lag_moment_hub_nm, *out.deflections[:, -1]])
    return np.array(rows), sim.integrator.n_factorizations - before


def test_kept_tangents_fly_the_trimmed_rotor_to_the_newton_tolerance() -> None:
    sectors = _rotor()
    assert sectors.trim().converged
    snap = sectors.snapshot()
    single = _rotor(tangents_per_revolution=0)
    single.restore(snap)  # its one kept tangent: the snapshot's
    assert single.integrator.tangent_slots == 0
    exact = _rotor(newton="full", stop_test="residual", tol_residual=1e-9)
    exact.restore(snap)
    with_sectors, f_sectors = _revolution(sectors)
    with_one, f_one = _revolution(single)
    reference, _ = _revolution(exact)
    span = np.ptp(reference, axis=0)
    error_sectors = np.max(np.abs(with_sectors - reference), axis=0) / span
    error_one = np.max(np.abs(with_one - reference), axis=0) / span
    assert np.all(error_sectors <= 1e-3)
    assert np.all(error_sectors <= 2.0 * error_one)
    assert f_sectors == 0
    doc = DOCS / "aeroelastic-rotor.md"
    (refreshes,) = stated(doc, "is refreshed (N) times a revolution on the trimmed rotor at 2 deg")
    assert STEP_DEG == 2.0 and abs(f_one - refreshes) <= 0.2 * refreshes, f_one
    sector_deg, slots = stated(
        doc, "one inverse per (N) deg sector (`StepSettings.tangents_per_revolution`, (N))"
    )
    n_dof, megabytes = stated(doc, "The kept inverses ((N) DOF: up to (N) MB)")
    assert (slots, sector_deg) == (StepSettings().tangents_per_revolution, 360.0 / slots)
    assert slots == sectors.integrator.tangent_slots and n_dof == sectors.system.n_dof
    kept = [a for a in sectors.snapshot().integrator.slot_tangents if a is not None]
    assert 0 < len(kept) <= slots
    assert all(a.shape == (n_dof, n_dof) and a.dtype == np.float64 for a in kept)
    assert megabytes.holds(slots * kept[0].nbytes / 1e6)


def test_every_newton_mode_flies_the_same_rotor() -> None:
    """Full, modified and kept-tangent Newton to 1e-9 give the same rotor to 1e-7 of the
    moment's peak-to-peak over 30 steps (the tangent evaluations also leave the inflow's
    forcing; full Newton once flew with a stale one)."""
    runs = []
    for newton in ("full", "modified", "reuse"):
        sim = _rotor(newton=newton, stop_test="residual", tol_residual=1e-9)
        runs.append(np.array([sim.step().root_lag_moment_hub_nm for _ in range(30)]))
    span = np.ptp(runs[2])
    assert np.max(np.abs(runs[0] - runs[2])) <= 1e-7 * span
    assert np.max(np.abs(runs[1] - runs[2])) <= 1e-7 * span


def test_what_forgets_the_kept_tangents_and_the_checks() -> None:
    sim = _rotor()
    for _ in range(200):
        sim.step()
    ig = sim.integrator
    assert any(t is not None for t in sim.snapshot().integrator.slot_tangents)
    ig.dt = ig.dt  # a time-step change
    assert all(t is None for t in sim.snapshot().integrator.slot_tangents)
    for _ in range(200):
        sim.step()
    assert any(t is not None for t in sim.snapshot().integrator.slot_tangents)
    ig.invalidate_tangent()
    assert all(t is None for t in sim.snapshot().integrator.slot_tangents)
    for bad in (-1, 3601, 1.5, True):
        with pytest.raises(ValueError, match="tangents_per_revolution"):
            StepSettings(tangents_per_revolution=bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="tangent_slots"):
        ig.tangent_slots = -1
    with pytest.raises(ValueError, match="tangent_slot must be in"):
        ig.tangent_slot = 72
    vacuum = RotorSimulation.from_preset(PRESET, STEP_DEG)
    assert vacuum.integrator.tangent_slots == 0  # kept by sector with the air loads only
