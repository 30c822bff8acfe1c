"""`RotorSimulation`: inputs, outputs at the time level, snapshots, failed steps.

1. Snapshot and restore: 100 steps with inputs changing at every step (pitch, rotor speed,
   absorber retuning) are repeated from the snapshot with the same inputs and give the same
   outputs bit for bit (==, not a tolerance), also when the run in between went elsewhere.
2. Every `Inputs` field is refused for NaN, +-inf and a value beyond its range, with an
   `InputError` naming the field (also through `step` for the model-dependent checks: an
   absorber field on a blade without absorber, a supersonic tip, 0 rad/s in azimuth
   stepping); the state and the inputs in force are untouched (snapshot arrays equal).
3. Outputs at the time level: with the collective changed between steps, the equations of
   motion hold at t_{n+1} with step n's inputs (scaled residual below the tolerance) and not
   with the previous ones, and step n's loads equal the slow reference `solver.loads.
   root_loads` (Python, tangent-path elastic force) evaluated at the new state with step n's
   controls, to 1e-10 relative.
4. A failed step (a non-finite applied force) raises `StepFailedError` with time, iterations
   and residual, leaves the state and the inputs in force as they were, and stepping goes on.
5. Rotor speed: the azimuth is continuous through a change and dt = dpsi / Omega after it;
   the absorber retuning sets k_a = m_a (2 pi f)^2 and c_a = 2 zeta sqrt(k_a m_a).
6. ``out=``: the caller's Outputs is filled in place (same arrays) with the values a fresh
   Outputs gets.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from solver.loads import root_loads
from solver.newmark import State, _scaled_inf_norm
from solver.params import load_preset
from solver.simulation import (
    INPUT_LIMITS,
    NO_CHANGE,
    InputError,
    Inputs,
    Outputs,
    RotorSimulation,
    StepFailedError,
)

PRESET = "stiff-inplane-1rev-absorber"
OMEGA = 2.0 * math.pi * 300.0 / 60.0


@pytest.fixture(scope="module")
def model():
    return load_preset(PRESET)


def _inputs(k: int) -> Inputs:
    """A different input at every step: pitch, speed, absorber."""
    return Inputs(
        collective_rad=math.radians(6.0 + 0.5 * math.sin(0.3 * k)),
        lateral_cyclic_rad=math.radians(0.2 * k / 100.0),
        longitudinal_cyclic_rad=-math.radians(0.1 * k / 100.0),
        rotor_speed_rad_s=OMEGA * (1.0 + 0.002 * math.sin(0.1 * k)),
        absorber_natural_frequency_hz=7.0 + 0.01 * math.cos(0.2 * k),
        absorber_damping_ratio=0.05 + 0.01 * math.sin(0.05 * k),
    )


def _record(out: Outputs) -> tuple:
    """Every output value, arrays as bytes (exact comparison)."""
    values = []
    for f in dataclasses.fields(Outputs):
        v = getattr(out, f.name)
        values.append(v.tobytes() if isinstance(v, np.ndarray) else v)
    return tuple(values)


def _state_bytes(sim: RotorSimulation) -> tuple:
    """The state: q, q_dot, q_ddot, the weights and the generalized-alpha acceleration (the
    rows of `Scratch.vectors` that are not the Newton iterate), time, azimuth, inputs."""
    snap = sim.snapshot()
    return (
        snap.integrator.vectors[[0, 1, 2, 8, 9, 10]].tobytes(),
        snap.integrator.t,
        snap.azimuth_origin,
        snap.inputs,
    )


def test_snapshot_restore_reproduces_100_steps_bit_for_bit(model) -> None:
    sim = RotorSimulation(model, 2.0)
    sim.run(20, inputs=_inputs)  # some history: a stale tangent, contraction estimates
    snap = sim.snapshot()
    first = [_record(sim.step(_inputs(k))) for k in range(100)]
    sim.run(30, inputs=Inputs(collective_rad=0.2, rotor_speed_rad_s=0.9 * OMEGA))  # elsewhere
    sim.restore(snap)
    again = [_record(sim.step(_inputs(k))) for k in range(100)]
    assert again == first
    assert len({r[0] for r in first}) == 100  # the times advanced


def test_a_snapshot_shifted_by_a_revolution_flies_the_same_revolution_later(model) -> None:
    """`Snapshot.shifted`: time and azimuth origin move together, so at constant inputs the
    flight from the shifted state is the same at the same azimuths, one period later (to the
    round-off of psi_0 + Omega (t - t_0) with both times larger: 1e-9 relative)."""
    sim = RotorSimulation(model, 2.0)
    sim.run(20, inputs=Inputs(collective_rad=0.1))
    snap = sim.snapshot()
    period = 2.0 * math.pi / sim.inputs.rotor_speed_rad_s
    first = [dataclasses.replace(sim.step(NO_CHANGE)) for _ in range(30)]
    sim.restore(snap.shifted(period))
    for out in first:
        again = sim.step(NO_CHANGE)
        assert again.time_s == pytest.approx(out.time_s + period, rel=1e-12)
        assert math.remainder(again.azimuth_rad - out.azimuth_rad, 2.0 * math.pi) == pytest.approx(
            0.0, abs=1e-9
        )
        assert again.root_lag_moment_hub_nm == pytest.approx(out.root_lag_moment_hub_nm, rel=1e-9)
        np.testing.assert_allclose(again.deflections, out.deflections, rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("name", list(INPUT_LIMITS))
def test_every_input_refused_for_nan_inf_and_out_of_range(model, name: str) -> None:
    sim = RotorSimulation(model, 2.0)
    sim.step(_inputs(0))
    before = _state_bytes(sim)
    low, high = INPUT_LIMITS[name]
    for bad in (math.nan, math.inf, -math.inf, high * 1.01 + 1.0, low - 0.01 * abs(low) - 1.0):
        with pytest.raises(InputError) as caught:
            sim.step(Inputs(**{name: bad}))
        assert caught.value.field == name and name in str(caught.value)
    with pytest.raises(InputError, match=name):
        Inputs(**{name: "7"})  # type: ignore[arg-type]
    assert _state_bytes(sim) == before


def test_model_dependent_inputs_refused_with_state_untouched(model) -> None:
    sim = RotorSimulation(model, 2.0)
    before = _state_bytes(sim)
    supersonic = 1.01 * 340.3 / model.rotor.radius_m
    with pytest.raises(InputError, match=r"rotor_speed_rad_s.*speed of sound"):
        sim.step(Inputs(rotor_speed_rad_s=supersonic, collective_rad=0.1))
    with pytest.raises(InputError, match=r"rotor_speed_rad_s.*azimuth"):
        sim.step(Inputs(rotor_speed_rad_s=0.0))
    with pytest.raises(InputError, match="not both"):
        Inputs(absorber_natural_frequency_hz=7.0, absorber_stiffness_n_m=1e4)
    assert _state_bytes(sim) == before
    bare = RotorSimulation(model.with_changes(absorber=None), 2.0)
    with pytest.raises(InputError, match=r"absorber_damping_ratio.*no absorber"):
        bare.step(Inputs(absorber_damping_ratio=0.1))


def test_outputs_use_the_inputs_of_their_step(model) -> None:
    sim = RotorSimulation(model, 2.0)
    sim.run(10, inputs=Inputs(collective_rad=math.radians(4.0), lateral_cyclic_rad=0.02))
    system = sim.system
    n = system.n_dof
    r = np.zeros(n)
    tol = sim.settings.tol_residual
    r_scale = sim.settings.residual_weights(system)
    for k, collective_deg in enumerate((9.0, 2.0, 12.0)):
        previous = sim.inputs
        out = sim.step(Inputs(collective_rad=math.radians(collective_deg)))
        st = sim.state
        assert out.inputs.collective_rad == math.radians(collective_deg)
        system.evaluate(st.t, st.q, st.q_dot, st.q_ddot, r, None, None, None)
        assert _scaled_inf_norm(r, r_scale) <= 10.0 * tol, k  # the contraction test's margin
        ref = root_loads(system, st.q, st.t)  # the controls of this step are in the system
        got = (out.root_lag_moment_hub_nm, out.root_flap_moment_hub_nm, out.tip_lag_moment_nm)
        want = (ref.lag_moment_hub, ref.flap_moment_hub, ref.tip_lag_moment)
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(out.root_axial_force_n, ref.axial_force, rtol=1e-12)
        force = (out.root_radial_force_hub_n, out.root_inplane_force_hub_n)
        np.testing.assert_allclose(force, (ref.radial_force_hub, ref.inplane_force_hub), rtol=1e-10)
        assert out.root_vertical_force_hub_n == pytest.approx(ref.vertical_force_hub, rel=1e-9)
        # with the previous step's collective the same state is far from equilibrium
        system.controls = dataclasses.replace(
            system.controls, collective_rad=previous.collective_rad
        )
        system.evaluate(st.t, st.q, st.q_dot, st.q_ddot, r, None, None, None)
        assert _scaled_inf_norm(r, r_scale) > 100.0 * tol
        system.controls = dataclasses.replace(
            system.controls, collective_rad=math.radians(collective_deg)
        )


def test_failed_step_leaves_the_state_and_inputs_untouched(model) -> None:
    poison = {"on": False}

    def force(t: float, out: np.ndarray) -> None:
        if poison["on"]:
            out[0] += math.nan

    sim = RotorSimulation(model, 2.0, applied_force=force)
    sim.run(5)
    before = _state_bytes(sim)
    poison["on"] = True
    with pytest.raises(StepFailedError) as caught:
        sim.step(Inputs(collective_rad=0.1, rotor_speed_rad_s=1.05 * OMEGA))
    err = caught.value
    assert err.time_s == pytest.approx(sim.time_s + math.radians(2.0) / (1.05 * OMEGA))
    assert err.iterations >= 0 and not math.isfinite(err.residual_norm)
    assert _state_bytes(sim) == before
    poison["on"] = False
    out = sim.step(Inputs(collective_rad=0.1))
    assert math.isfinite(out.root_lag_moment_hub_nm) and out.inputs.collective_rad == 0.1


def test_rotor_speed_and_absorber_retuning(model) -> None:
    sim = RotorSimulation(model, 1.0)
    sim.run(10)
    psi = sim.azimuth_rad
    t = sim.time_s
    out = sim.step(Inputs(rotor_speed_rad_s=0.8 * OMEGA, absorber_natural_frequency_hz=8.0))
    dpsi = math.radians(1.0)
    assert sim.dt == pytest.approx(dpsi / (0.8 * OMEGA), rel=1e-15)
    assert sim.azimuth_rad == pytest.approx(psi + dpsi, rel=1e-12)
    assert sim.time_s == pytest.approx(t + dpsi / (0.8 * OMEGA), rel=1e-12)
    m_a = model.absorber.mass_kg
    k_a = m_a * (2.0 * math.pi * 8.0) ** 2
    assert out.spring_stiffness_n_m == pytest.approx(k_a, rel=1e-15)
    assert sim.system.absorber_stiffness_n_m == pytest.approx(k_a, rel=1e-15)
    zeta = model.absorber.damping_ratio
    assert sim.system.absorber_damping_ns_m == pytest.approx(2 * zeta * math.sqrt(k_a * m_a))
    out = sim.step(Inputs(absorber_stiffness_n_m=1.0e4))
    assert out.inputs.absorber_natural_frequency_hz == pytest.approx(
        math.sqrt(1.0e4 / m_a) / (2 * math.pi), rel=1e-15
    )


def test_out_buffer_is_filled_in_place(model) -> None:
    a = RotorSimulation(model, 2.0)
    b = RotorSimulation(model, 2.0)
    buffer = b.step(_inputs(0))
    arrays = (buffer.lag_m, buffer.flap_m)
    a.step(_inputs(0))
    for k in range(1, 6):
        fresh = a.step(_inputs(k))
        filled = b.step(_inputs(k), out=buffer)
        assert filled is buffer and (filled.lag_m, filled.flap_m) == arrays
        assert _record(filled) == _record(fresh)


def test_rotor_at_rest_needs_a_time_step() -> None:
    uniform = load_preset("uniform-blade")
    with pytest.raises(ValueError, match="time_step_s"):
        RotorSimulation(uniform)
    sim = RotorSimulation(uniform, time_step_s=1e-3)
    out = sim.step()
    assert out.time_s == pytest.approx(1e-3) and out.azimuth_rad == 0.0


def test_set_state_continues_like_the_run_it_came_from(model) -> None:
    """A state put back with set_state (fresh tangent) steps to the same outputs as the
    original run to the Newton tolerance (not bit for bit: the kept tangent differs)."""
    sim = RotorSimulation(model, 2.0)
    sim.run(10, inputs=_inputs)
    st = sim.state
    saved = State.from_arrays(st.t, st.q, st.q_dot, st.q_ddot)
    sim.step(Inputs(collective_rad=0.1))
    first = sim.step().root_lag_moment_hub_nm
    sim.run(5, inputs=Inputs(collective_rad=0.0))
    sim.step(Inputs(collective_rad=0.0))
    sim.set_state(saved)
    assert sim.time_s == saved.t
    sim.step(Inputs(collective_rad=0.1))
    again = sim.step().root_lag_moment_hub_nm
    assert again == pytest.approx(first, rel=1e-3, abs=1e-3)
    with pytest.raises(ValueError, match="finite"):
        sim.set_state(State.from_arrays(0.0, saved.q * np.nan, saved.q_dot, saved.q_ddot))


def test_stepping_into_a_buffer_allocates_no_arrays() -> None:
    """200 steps into a caller's Outputs (no tangent refresh among them): Python keeps less
    than 1 kB and never holds two n-vectors' worth more at once (a copy of the state, or
    fresh output arrays, would; tracemalloc)."""
    import tracemalloc

    from solver.bench import bench_model, bench_simulation

    sim = bench_simulation(bench_model(300.0))
    out = sim.step()
    for _ in range(30):
        sim.step(out=out)
    factorizations = sim.integrator.n_factorizations
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    tracemalloc.reset_peak()
    for _ in range(200):
        sim.step(out=out)
    current, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert sim.integrator.n_factorizations == factorizations
    assert current - base < 1024
    assert peak - base < 2 * 8 * sim.system.n_dof
