"""The force terms of `solver.terms`, each on its own, and their sum.

1. Every term's tangents ``M, C, K`` against central differences of the same term's residual
   kernel (a term alone: the generated sum with every other term switched off; the element
   terms' tangent kernels run in the element loop), at random moderate states of the
   configurations of ``test_system`` (rotation and pitch, free and sprung hinges with offsets
   and precone, absorber with ``y_a0 != 0``, modal structural damping), the "rich" blade of
   ``test_fast_paths`` (point masses), a full-rank C_s (the dense product) and the sprung
   hinged blade in the air (the aerodynamic term, hover; q_dot steps as small as the q ones
   there, its loads being nonlinear in the velocities; measured 3e-8). Steps and the
   per-column error measure are those of ``test_system`` (exact differences in q_ddot and
   q_dot for any step, ``h^2`` truncation in q); tolerance 1e-6 per column (measured worst:
   9e-9 inertia and point masses, 7e-9 absorber, 3e-9 elastic and structural damping, 1e-12
   hinges).
2. Every term's residual kernel equals the residual of its tangent kernel to 1e-12 of the
   term's largest entry (different kernels for the inertial terms: the generated force-only
   ones; measured 3e-17).
3. The applied term subtracts its force vector and has no tangent; a term switched off adds
   nothing.
4. ``_assembly_generated.py`` (the sum of the terms that `solver.system.BladeSystem`
   evaluates) is what `solver.terms._codegen` writes for `TERMS`. (It was checked against the
   hand-written assembly it replaced before that was removed: r, M, C, K to 1e-12 on the
   cases of 1, measured 2e-16; the tangents at the equilibrium of the bench blade the same
   to the bit. The assembled system keeps its own checks in ``test_system``,
   ``test_fast_paths`` and the references.)
5. The packing: what a term's ``pack`` returned is what `PackedTerms.array` reads back,
   every registered term fills its slots 0 .. n - 1, and the layout rejects a gap.
"""

from __future__ import annotations

import dataclasses
import pathlib

import numpy as np
import pytest

from solver.bench import bench_model
from solver.system import BladeSystem
from solver.terms import TERMS, _codegen
from solver.terms import _assembly_generated as assembly
from solver.terms._packing import (
    STEP_OMEGA,
    STEP_PITCH,
    STEP_PITCH_ACCEL,
    STEP_PITCH_RATE,
    STEP_TIME,
    PackedTerms,
    TermSetup,
    term_module,
)
from tests.solver.test_fast_paths import _rich_system
from tests.solver.test_system import EPS, FD_RTOL, SIZE, _column_errors, _system

FD_CASES = [
    "rotating-pitch",
    "hinges-free",
    "hinges-sprung",
    "absorber",
    "hinged-absorber-damped",
    "structural-damping",
    "rich",
    "dense-damping",
    "aerodynamics",
    "absorber-forward-stop",
    "absorber-rear-stop",
]
STOP_CASES = {"absorber-forward-stop": 1.0, "absorber-rear-stop": -1.0}
"""The absorber case with its stroke 4 mm beyond the forward (+) or rear (-) stop of a 3 cm
cavity, moving into it at 0.5 m/s (`solver.terms.end_stops`: damped, unclamped)."""


def _dense_damping() -> tuple[BladeSystem, float]:
    model = bench_model(300.0).with_changes(n_elements=4)
    n = BladeSystem(model, structural_damping=np.zeros((0, 0))).n_dof
    X = np.random.default_rng(11).standard_normal((n, n))
    return BladeSystem(model, structural_damping=X @ X.T), 0.0


def _case(name: str) -> tuple[BladeSystem, float]:
    if name == "rich":
        return _rich_system(), 0.0123
    if name == "dense-damping":
        return _dense_damping()
    if name == "aerodynamics":  # the sprung hinges with offsets, in the air (hover, no inflow)
        system, t = _system("hinges-sprung")
        model = system.model.with_changes(
            aerodynamics_enabled=True,
            aerodynamic_center_offset_m=0.03,
            aerodynamic_root_cutout_m=0.3,
        )
        aero = BladeSystem(model)
        aero.controls = system.controls
        return aero, t
    if name in STOP_CASES:
        system, t = _system("absorber")
        assert system.model.absorber is not None
        absorber = dataclasses.replace(system.model.absorber, stroke_limit_m=0.03)
        on_stop = BladeSystem(system.model.with_changes(absorber=absorber))
        on_stop.controls = system.controls
        return on_stop, t
    return _system(name)


def _packed(system: BladeSystem, t: float) -> PackedTerms:
    """The terms of ``system`` packed, with its inputs at time t in the step block."""
    setup = TermSetup(system.model, system.dofs, system.structural_damping)
    packed = PackedTerms(assembly.SEGMENTS, setup)
    packed.set_active("applied", False)  # as the system without an applied force
    step = packed.step
    step[STEP_TIME] = t
    step[STEP_PITCH], step[STEP_PITCH_RATE], step[STEP_PITCH_ACCEL] = system.pitch(t)
    step[STEP_OMEGA] = system.rotor_speed_rad_s
    return packed


def _term_functions(packed: PackedTerms, name: str, n: int):
    """The residual and the residual with tangents of term ``name`` alone: the generated sum
    with every other term switched off (an element term needs the element loop)."""
    active = {t: packed.is_active(t) for t in TERMS}

    def only_this() -> None:
        for t in TERMS:
            packed.set_active(t, t == name)

    def restore() -> None:
        for t, on in active.items():
            packed.set_active(t, on)

    def residual(q, qd, qdd) -> np.ndarray:
        r = np.zeros(n)
        only_this()
        assembly.residual(packed.floats, packed.ints, q, qd, qdd, r)
        restore()
        return r

    def tangent(q, qd, qdd):
        r, M, C, K = np.zeros(n), *(np.zeros((n, n)) for _ in range(3))
        only_this()
        assembly.residual_tangent(packed.floats, packed.ints, q, qd, qdd, r, M, C, K)
        restore()
        return r, M, C, K

    return residual, tangent


def _state(system: BladeSystem, seed: int, stop: float = 0.0):
    """Random moderate state (``test_system``'s sizes); ``stop`` +1 / -1: the stroke 4 mm
    beyond that stop of the cavity (`STOP_CASES`), moving into it at 0.5 m/s."""
    rng = np.random.default_rng(seed)
    s = np.array([SIZE[k] for k in system.dofs.kinds])
    q = s * rng.uniform(-1.0, 1.0, s.size)
    qd = 10.0 * s * rng.uniform(-1.0, 1.0, s.size)
    qdd = 100.0 * s * rng.uniform(-1.0, 1.0, s.size)
    if stop:
        ia = system.dofs.absorber_index
        q[ia] = stop * (system.model.absorber_stroke_limit_m + 0.004)
        qd[ia] = stop * 0.5
    return s, q, qd, qdd


def _active_terms(case: str) -> list[str]:
    system, t = _case(case)
    packed = _packed(system, t)
    return [name for name in TERMS if packed.is_active(name)]


@pytest.mark.parametrize("case", FD_CASES)
def test_each_term_tangent_matches_finite_differences_of_its_residual(case: str) -> None:
    system, t = _case(case)
    packed = _packed(system, t)
    n = system.n_dof
    s, q, qd, qdd = _state(system, FD_CASES.index(case) + 31, STOP_CASES.get(case, 0.0))
    checked = []
    for name in TERMS:
        if not packed.is_active(name) or name == "applied":
            continue
        residual, tangent = _term_functions(packed, name, n)
        r_tan, M, C, K = tangent(q, qd, qdd)
        r_plain = residual(q, qd, qdd)
        size_r = float(np.max(np.abs(r_tan)))
        if name == "end_stops" and case not in STOP_CASES:  # inside the cavity: no force
            assert not (np.any(r_tan) or np.any(r_plain) or np.any(M) or np.any(C) or np.any(K))
            continue
        assert size_r > 0.0, name
        assert float(np.max(np.abs(r_plain - r_tan))) <= 1e-12 * size_r, name
        for key, A in (("M", M), ("C", C), ("K", K)):
            fd, steps = np.zeros((n, n)), np.zeros(n)
            for j in range(n):
                # q_dot enters the air loads nonlinearly: steps like those in q there
                h_c = 1e-4 if name == "aerodynamics" else 10.0
                h = {"M": 100.0, "C": h_c, "K": 1e-4}[key] * s[j]
                steps[j] = h
                plus = [q.copy(), qd.copy(), qdd.copy()]
                minus = [q.copy(), qd.copy(), qdd.copy()]
                which = {"K": 0, "C": 1, "M": 2}[key]
                plus[which][j] += h
                minus[which][j] -= h
                fd[:, j] = (residual(*plus) - residual(*minus)) / (2.0 * h)
            error = float(np.max(_column_errors(fd, A, 100 * EPS * size_r / steps)))
            assert error < FD_RTOL, (name, key, error)
        checked.append(name)
    assert checked  # every case exercises some terms


def test_every_term_is_exercised_by_the_finite_difference_cases() -> None:
    exercised = {name for case in FD_CASES for name in _active_terms(case)}
    assert exercised == set(TERMS) - {"applied"}  # applied: its own test below


def test_applied_term_subtracts_its_force_and_has_no_tangent() -> None:
    system, t = _case("absorber")
    packed = _packed(system, t)
    n = system.n_dof
    force = np.random.default_rng(2).standard_normal(n)
    packed.array("applied", term_module("applied").FORCE)[:] = force
    residual, tangent = _term_functions(packed, "applied", n)
    _, q, qd, qdd = _state(system, 5)
    np.testing.assert_array_equal(residual(q, qd, qdd), -force)
    r, M, C, K = tangent(q, qd, qdd)
    np.testing.assert_array_equal(r, -force)
    assert not (np.any(M) or np.any(C) or np.any(K))
    r_all = np.zeros(n)
    assembly.residual(packed.floats, packed.ints, q, qd, qdd, r_all)  # switched off
    packed.set_active("applied", True)
    r_with = np.zeros(n)
    assembly.residual(packed.floats, packed.ints, q, qd, qdd, r_with)
    np.testing.assert_allclose(r_with, r_all - force, rtol=0, atol=1e-12 * np.max(np.abs(r_all)))


def test_generated_assembly_is_current() -> None:
    committed = pathlib.Path(_codegen.OUT_PATH).read_text()
    assert _codegen.generate_source() == committed, "run python -m solver.terms._codegen"
    assert assembly.SEGMENTS == ("_elements", *TERMS)


def test_packed_arrays_read_back_what_pack_returned() -> None:
    system, _ = _case("rich")
    setup = TermSetup(system.model, system.dofs, system.structural_damping)
    packed = PackedTerms(assembly.SEGMENTS, setup)
    for name in assembly.SEGMENTS:
        arrays = term_module(name).pack(setup)
        if arrays is None:
            assert not packed.is_active(name)
            continue
        assert sorted(arrays) == list(range(len(arrays)))
        for slot, a in arrays.items():
            back = packed.array(name, slot)
            assert back.shape == np.shape(a)
            np.testing.assert_array_equal(back, a)
            if back.size:
                assert np.shares_memory(back, packed.floats) or np.shares_memory(back, packed.ints)


def test_pack_must_fill_consecutive_slots(monkeypatch: pytest.MonkeyPatch) -> None:
    system, _ = _case("hinges-free")
    hinges = term_module("hinges")
    monkeypatch.setattr(hinges, "pack", lambda setup: {0: np.zeros(3), 2: np.zeros(3)})
    with pytest.raises(ValueError, match="must fill the slots"):
        PackedTerms(
            assembly.SEGMENTS, TermSetup(system.model, system.dofs, system.structural_damping)
        )
    monkeypatch.undo()
    packed = _packed(system, 0.0)
    with pytest.raises(ValueError, match="no data"):
        packed.set_active("point_masses", True)
