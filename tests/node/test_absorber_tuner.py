"""The absorber tuner (rotor_sim_node.absorber_tuner): its search without ROS, its parameters,
and the tuner closing the loop through a rotor_sim node in an in-process graph.

The search is checked against functions with a known minimum. The closed loop is checked
against a direct offline scan of the same plant (`held_scan`: the rotor trimmed as the node
trims it at start, the controls then held, each frequency flown for 40 revolutions, twice the
tuner's settling, and the last 4 averaged), and loosely against the optimum of rotors trimmed
at each tuning (the paper's way, Sec. IV-B; the node holds its controls instead, so the two
optima differ a little). Plant: stiff-inplane-1rev-absorber, air loads on, 5 deg azimuth step
(72 steps per revolution; its 1/rev moments are within 1.2 % of 1 deg's at 6.6 Hz, 1 %:
1723.6 against 1703.9 N m, blade frame), 1 % absorber damping.
"""

from __future__ import annotations

import itertools
import math
import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from rclpy.context import Context
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from rotor_sim_node.absorber_tuner import (
    HOLDING,
    SEARCHING,
    AbsorberTunerNode,
    CompassSearch,
    SearchSettings,
    TunerCore,
)
from rotor_sim_node.ros_node import RotorSimNode
from solver.revolution import RevolutionRecorder
from solver.simulation import NO_CHANGE, Inputs, RotorSimulation, Snapshot
from tests.node.ros_helpers import spin_until
from tests.reference.section4_cases import squared_parabola_minimum
from tests.stated import DOCS, README, stated

pytestmark = pytest.mark.ros

from rotor_sim_msgs.msg import FlightState  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
PRESET = "stiff-inplane-1rev-absorber"
STEP_DEG = 5.0
DAMPING = 0.01
RPM = 300.0
AIR = {"aerodynamics.enabled": True}


# --- the search without ROS -------------------------------------------------------------------
def v_shape(optimum_hz: float, floor_nm: float = 1500.0, slope: float = 4000.0):
    """|a + b (f - f*)| of a complex moment linear in f: a rounded V (N m)."""
    return lambda f: math.hypot(floor_nm, slope * (f - optimum_hz))


def run_search(search: CompassSearch, objective: Callable[[float], float]) -> int:
    count = 0
    while search.pending_hz is not None:
        search.tell(objective(search.pending_hz))
        count += 1
        assert count < 200
    return count


@pytest.mark.parametrize("optimum_hz", [6.137, 6.5, 6.737, 7.05])
def test_compass_search_ends_within_its_last_step_of_the_minimum(optimum_hz: float) -> None:
    search = CompassSearch(6.0, 7.2, 0.2, 0.025, start_hz=6.0)
    evaluations = run_search(search, v_shape(optimum_hz))
    assert search.converged and search.best_hz is not None
    assert abs(search.best_hz - optimum_hz) <= 0.025 + 1e-12, search.best_hz
    assert search.step_hz < 0.025
    assert evaluations <= 25


def test_compass_search_stays_in_its_bounds_and_ends_at_the_nearer_one() -> None:
    probes: list[float] = []

    def objective(f: float) -> float:
        probes.append(f)
        return v_shape(8.0)(f)

    search = CompassSearch(6.0, 7.2, 0.2, 0.025, start_hz=6.9)
    run_search(search, objective)
    assert all(6.0 <= f <= 7.2 for f in probes)
    assert search.best_hz == pytest.approx(7.2)


def settings(**changes: Any) -> SearchSettings:
    return SearchSettings(**{"start_frequency_hz": 6.0, **changes})


class Plant:
    """A synthetic rotor: J(f) after ``lag`` revolutions of a retune, garbage (1e9 N m) before
    it, so that a tuner measuring too early is misled."""

    def __init__(self, objective: Callable[[float], float], lag: int) -> None:
        self.objective, self.lag = objective, lag
        self.frequency_hz = 6.6
        self.since = 0
        self.revolution = -1

    def command(self, frequency_hz: float | None) -> None:
        if frequency_hz is not None:
            self.frequency_hz, self.since = frequency_hz, 0

    def fly(self, core: TunerCore, revolutions: int, omega: float = 31.4159) -> None:
        for _ in range(revolutions):
            self.revolution += 1
            self.since += 1
            moment = self.objective(self.frequency_hz) if self.since > self.lag else 1e9
            self.command(core.on_revolution(self.revolution, moment, omega))


def test_core_measures_only_after_settling_and_converges() -> None:
    s = settings(settle_revolutions=6, average_revolutions=2)
    core = TunerCore(s)
    plant = Plant(v_shape(6.737), lag=s.settle_revolutions)
    plant.fly(core, 1)
    assert core.state == SEARCHING and plant.frequency_hz == 6.0
    plant.fly(core, 600)
    assert core.state == HOLDING and core.best_hz is not None
    assert abs(core.best_hz - 6.737) <= 0.025
    assert all(e.moment_nm < 1e6 for e in core.evaluations)  # never a settling revolution
    gaps = {b.revolution - a.revolution for a, b in itertools.pairwise(core.evaluations)}
    assert gaps == {s.settle_revolutions + s.average_revolutions}
    assert plant.frequency_hz == core.best_hz
    assert core.hold_reference_nm == pytest.approx(1500.0, rel=0.01)


def test_core_restarts_when_the_held_moment_jumps() -> None:
    core = TunerCore(settings(settle_revolutions=3, average_revolutions=2))
    plant = Plant(v_shape(6.7), lag=3)
    plant.fly(core, 400)
    assert core.state == HOLDING and not core.restarts
    plant.objective = v_shape(6.3)  # the flight state moved, unannounced
    plant.fly(core, 4)
    assert core.restarts and "held 1/rev moment moved" in core.restarts[0][1]
    plant.fly(core, 400)
    assert core.state == HOLDING and abs(core.best_hz - 6.3) <= 0.025  # type: ignore[operator]


def test_core_restart_scales_with_the_rotor_speed_and_floors_the_bound() -> None:
    core = TunerCore(settings(min_frequency_hz=5.0))
    core.on_revolution(0, 3000.0, 2.0 * math.pi * 5.0)  # Omega / 2 pi = 5 Hz
    assert core.search is not None and core.search.low_hz == pytest.approx(5.25)  # 1.05 x
    core.search.best_hz = 6.6
    frequency = core.restart("flight_state changed", 2.0 * math.pi * 5.0 * 280.0 / 300.0)
    assert frequency == pytest.approx(6.6 * 280.0 / 300.0)
    unscaled = TunerCore(settings(scale_with_rotor_speed=False))
    unscaled.on_revolution(0, 3000.0, 31.4)
    assert unscaled.restart("flight_state changed", 29.0) == pytest.approx(6.0)


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"max_frequency_hz": 5.9}, "max_frequency_hz"),
        ({"start_frequency_hz": 7.5}, "start_frequency_hz"),
        ({"min_step_hz": 0.3}, "min_step_hz"),
        ({"initial_step_hz": 2.0}, "initial_step_hz"),
        ({"settle_revolutions": 0}, "settle_revolutions"),
        ({"damping_ratio": -0.1}, "damping_ratio"),
        ({"restart_threshold": math.nan}, "restart_threshold"),
    ],
)
def test_settings_that_do_not_fit_name_the_field(changes: dict[str, Any], field: str) -> None:
    problem = settings(**changes).problem()
    assert problem.startswith(f"{field}:"), problem
    with pytest.raises(ValueError, match=field):
        TunerCore(settings(**changes))


# --- the node's parameters --------------------------------------------------------------------
def make_tuner(context: Context, **params: Any) -> AbsorberTunerNode:
    return AbsorberTunerNode(
        context=context, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()]
    )


def test_parameters_are_validated_at_start_and_at_run_time(ros_context: Context) -> None:
    with pytest.raises(ValueError, match="start_frequency_hz"):
        make_tuner(ros_context, start_frequency_hz=8.0)
    with pytest.raises(InvalidParameterValueException):
        make_tuner(ros_context, settle_revolutions=0)
    tuner = make_tuner(ros_context)
    [result] = tuner.set_parameters([Parameter("min_step_hz", value=0.5)])
    assert not result.successful and result.reason.startswith("min_step_hz:")
    [result] = tuner.set_parameters([Parameter("lockstep", value=True)])
    assert not result.successful and "read-only" in result.reason
    [result] = tuner.set_parameters([Parameter("settle_revolutions", value=30)])
    assert result.successful and tuner.core.settings.settle_revolutions == 30
    tuner.destroy_node()


def test_a_flight_state_the_node_would_refuse_does_not_restart(ros_context: Context) -> None:
    tuner = make_tuner(ros_context)
    tuner.core.on_revolution(0, 3000.0, 31.4)
    assert tuner.core.state == SEARCHING
    good = {"advance_ratio": 0.2, "rotor_speed_rad_s": 31.4, "air_density_kg_m3": 1.225}
    tuner._on_flight(FlightState(**{**good, "advance_ratio": math.nan}))
    assert not tuner.core.restarts
    tuner._on_flight(FlightState(**good))
    tuner._on_flight(FlightState(**good))  # the same again: no change
    assert [reason for _, reason in tuner.core.restarts] == ["flight_state changed"]
    tuner.destroy_node()


# --- the closed loop --------------------------------------------------------------------------
def rotor() -> RotorSimulation:
    """The plant as the node builds it (the preset, air loads on, `STEP_DEG`)."""
    return RotorSimulation.from_preset(PRESET, STEP_DEG, changes=AIR)


def one_per_rev(summary: Any) -> float:
    """The 1/rev amplitude (N m) of a one-channel `RevolutionSummary`."""
    return float(summary.harmonics.amplitude[1, 0])


def fly_held(sim: RotorSimulation, start: Snapshot, frequency_hz: float) -> float:
    """The 1/rev root lag moment (N m, blade frame) from ``start`` with the absorber at
    ``frequency_hz``: 40 revolutions to settle, the mean amplitude of the next 4."""
    sim.restore(start)
    recorder = RevolutionRecorder.for_azimuth_step(STEP_DEG, channels=("root_lag_moment_blade_nm",))
    inputs = Inputs(absorber_natural_frequency_hz=frequency_hz, absorber_damping_ratio=DAMPING)
    amplitudes: list[float] = []
    out = None
    while len(amplitudes) < 44:
        out = sim.step(inputs, out)
        inputs = NO_CHANGE
        summary = recorder.push(out)
        if summary is not None:
            amplitudes.append(one_per_rev(summary))
    return sum(amplitudes[-4:]) / 4.0


def held_scan(sim: RotorSimulation, start: Snapshot, frequencies: list[float]) -> dict[str, Any]:
    """The held-controls optimum: the scan, its best point and the vertex of the parabola
    through the squared moments of the best three (Hz, N m)."""
    moments = [fly_held(sim, start, f) for f in frequencies]
    return {
        "moments": moments,
        "best_nm": min(moments),
        "optimum_hz": squared_parabola_minimum(frequencies, moments),
    }


def trimmed_optimum(frequencies: list[float]) -> float:
    """The optimum of rotors trimmed at each tuning (Hz; blade-frame 1/rev moment of the
    revolution after the trim)."""
    moments = []
    for f in frequencies:
        sim = RotorSimulation.from_preset(
            PRESET,
            STEP_DEG,
            changes={
                **AIR,
                "absorber.natural_frequency_hz": f,
                "absorber.damping_ratio": DAMPING,
            },
        )
        assert sim.trim().converged
        recorder = RevolutionRecorder.for_azimuth_step(
            STEP_DEG, channels=("root_lag_moment_blade_nm",)
        )
        summary = None
        out = None
        while summary is None:
            out = sim.step(NO_CHANGE, out)
            summary = recorder.push(out)
        moments.append(one_per_rev(summary))
    return squared_parabola_minimum(frequencies, moments)


@pytest.fixture(scope="module")
def reference() -> dict[str, Any]:
    """The offline optimum at the node's start: the preset trimmed (6.6 Hz, 5 %, as the node
    trims it), then the controls held."""
    sim = rotor()
    assert sim.trim().converged
    start = sim.snapshot()
    recorder = RevolutionRecorder.for_azimuth_step(STEP_DEG, channels=("root_lag_moment_blade_nm",))
    summary = None
    out = None
    while summary is None:
        out = sim.step(NO_CHANGE, out)
        summary = recorder.push(out)
    scan = held_scan(sim, start, [6.6, 6.65, 6.7, 6.75, 6.8])
    return {**scan, "sim": sim, "start": start, "trimmed_nm": one_per_rev(summary)}


NODE = {
    "preset": PRESET,
    "azimuth_step_deg": STEP_DEG,
    "air_loads": True,
    "control_mode": "trim",
    "publish_every": 1_000_000,  # the tuner needs only load_harmonics
}


def make_sim_node(context: Context, **params: Any) -> RotorSimNode:
    values = {**NODE, **params}
    return RotorSimNode(
        context=context, parameter_overrides=[Parameter(k, value=v) for k, v in values.items()]
    )


def held(tuner: AbsorberTunerNode, convergences: int = 1) -> Callable[[], bool]:
    """True once the tuner has converged ``convergences`` times and measured the held J."""
    core = tuner.core
    return lambda: (
        core.state == HOLDING
        and len(core.converged_at) >= convergences
        and not math.isnan(core.hold_reference_nm)
    )


@pytest.fixture
def graph(ros_context: Context, executor: SingleThreadedExecutor) -> Iterator[list[Node]]:
    nodes: list[Node] = []
    yield nodes
    for node in reversed(nodes):
        executor.remove_node(node)
        node.destroy_node()


def check_converged(
    tuner: AbsorberTunerNode,
    scan: dict[str, Any],
    best_tolerance: float,
    frequency_tolerance_hz: float = 0.05,
) -> None:
    """The tuner's optimum against a direct scan of the same plant."""
    core = tuner.core
    assert core.best_hz is not None
    assert abs(core.best_hz - scan["optimum_hz"]) <= frequency_tolerance_hz, (core.best_hz, scan)
    assert core.best_nm <= (1.0 + best_tolerance) * scan["best_nm"], (core.best_nm, scan)


@pytest.mark.slow
def test_tuner_drives_a_lockstep_node_to_the_optimum_and_follows_a_rotor_speed_change(
    ros_context: Context,
    executor: SingleThreadedExecutor,
    graph: list[Node],
    reference: dict[str, Any],
) -> None:
    """Measured: from 6.0 Hz (3130.9 N m) to 6.725 Hz (1573.0 N m, -50 %) in 16 evaluations,
    converged at revolution 384 (the README's figures, checked here); the offline held scan's
    optimum 6.727 Hz, the trimmed rotors' 6.727 Hz. Then 300 -> 280 rpm: the restart at
    6.725 x 280/300 = 6.277 Hz, converged at 6.227 Hz (1272.7 N m; the scan of the node's
    state: about 6.25 Hz) in one run, 6.252 Hz (1331.1 N m; scan 6.264 Hz) in another. The
    two differ because the pilot's FlightState is not synchronised with the tuner's requests:
    the node retrims with the tuner's restart command in force or not, and its held controls
    differ. The reference is therefore the
    node's own state after the retrim.

    Tolerances: the frequency within 0.05 Hz of the scan's vertex (the search's last step
    is 0.025 Hz, and the minimum is flat: 6.70, 6.725 and 6.75 Hz within 0.5 %); the moment
    within 1 % of the scan's best point and of the offline flight at the tuner's frequency
    (the settled 4-revolution mean repeats to about 0.1 %); the trimmed optimum within
    0.1 Hz (held and retrimmed controls differ).
    """
    sim_node = make_sim_node(ros_context, lockstep=True)
    tuner = make_tuner(ros_context, lockstep=True, start_frequency_hz=6.0, damping_ratio=DAMPING)
    graph.extend([sim_node, tuner])
    executor.add_node(sim_node)
    executor.add_node(tuner)
    assert spin_until(executor, held(tuner), 120.0), tuner.diagnostics_values()

    core = tuner.core
    best_300 = core.best_hz
    assert best_300 is not None
    assert tuner.steps_per_revolution == 72
    # the revolution before the first command: the node's trim, as offline (same code, steps)
    assert core.initial_moment_nm == pytest.approx(reference["trimmed_nm"], rel=1e-9)
    first = core.evaluations[0]
    assert first.frequency_hz == 6.0
    check_converged(tuner, reference, best_tolerance=0.01)
    assert core.best_nm < 0.55 * first.moment_nm  # about half the detuned moment
    # the tuner's measurement against the offline flight at its frequency
    offline = fly_held(reference["sim"], reference["start"], best_300)
    assert core.hold_reference_nm == pytest.approx(offline, rel=0.01)
    trimmed_optimum_hz = trimmed_optimum([6.6, 6.7, 6.8])
    assert abs(best_300 - trimmed_optimum_hz) <= 0.1
    assert sim_node.sim.inputs.absorber_natural_frequency_hz == pytest.approx(best_300)
    assert sim_node.sim.inputs.absorber_damping_ratio == DAMPING
    # the README's figures of this run, as printed (other BLAS kernels move the moments by
    # 1e-11; the search's steps and counts are exact)
    start_nm, best_hz, best_nm, change, evaluations, revolution = stated(
        README,
        "from 6.0 Hz and (N) N m to (N) Hz and (N) N m ((N) %) in (N) evaluations"
        " (converged at revolution (N))",
    )
    assert start_nm.holds(first.moment_nm) and best_nm.holds(core.best_nm)
    assert best_hz.holds(best_300) and change.holds(100.0 * (core.best_nm / first.moment_nm - 1))
    assert (len(core.evaluations), core.converged_at[0]) == (evaluations, revolution)
    (scanned,) = stated(
        README, "a direct offline scan of the same plant puts the optimum at (N) Hz"
    )
    assert scanned.holds(reference["optimum_hz"])
    # and docs/absorber-tuner.md's table of the same run
    doc = DOCS / "absorber-tuner.md"
    (trimmed,) = stated(
        doc, "| the node as trimmed (the preset's 6.6 Hz, 5 %) | 6.6 Hz | (N) N m |"
    )
    (detuned,) = stated(doc, "| first evaluation, detuned, 1 % | 6.0 Hz | (N) N m |")
    (paper,) = stated(doc, "(an evaluation on the way) | 6.6 Hz | (N) N m |")
    evaluations, revolution, best_hz, best_nm = stated(
        doc, "| converged ((N) evaluations, at revolution (N)) | (N) Hz | (N) N m |"
    )
    assert trimmed.holds(core.initial_moment_nm) and detuned.holds(first.moment_nm)
    at_paper = next(e for e in core.evaluations if abs(e.frequency_hz - 6.6) < 1e-9)
    assert paper.holds(at_paper.moment_nm)
    assert (len(core.evaluations), core.converged_at[0]) == (evaluations, revolution)
    assert best_hz.holds(best_300) and best_nm.holds(core.best_nm)
    from_detuned, from_preset, from_paper = stated(
        doc, "So (N) % from the detuned start, (N) % from the preset's 5 % absorber and (N) % from"
    )
    for figure, before in ((from_detuned, detuned), (from_preset, trimmed), (from_paper, paper)):
        assert figure.holds(100.0 * (best_nm / before - 1.0)), (figure, best_nm, before)
    scan_hz, found_hz, found_nm, scan_nm, trimmed_hz = stated(
        doc,
        "has its optimum at (N) Hz; the tuner found (N) Hz and measured (N) N m there against the"
        " scan's best point's (N) N m. Rotors trimmed at each tuning instead (the paper's Fig. 18"
        " way) have theirs at (N) Hz.",
    )
    assert scan_hz.holds(reference["optimum_hz"]) and found_hz.holds(best_300)
    assert found_nm.holds(core.best_nm) and scan_nm.holds(reference["best_nm"])
    assert trimmed_hz.holds(trimmed_optimum_hz)

    # the rotor slows down: the node retrims, the tuner restarts from the scaled frequency
    client = Node("pilot", context=ros_context)
    graph.append(client)
    executor.add_node(client)
    pilot = client.create_publisher(FlightState, "flight_state", 10)
    assert spin_until(executor, lambda: pilot.get_subscription_count() >= 2)
    omega = RPM * 280.0 / 300.0 * math.pi / 30.0
    pilot.publish(
        FlightState(
            advance_ratio=0.15,
            shaft_angle_rad=math.radians(-1.0),
            rotor_speed_rad_s=omega,
            air_density_kg_m3=1.225,
            trim_enabled=True,
            thrust_coefficient_target=0.006,
        )
    )
    assert spin_until(executor, held(tuner, 2), 120.0), tuner.diagnostics_values()
    assert [reason for _, reason in core.restarts] == ["flight_state changed"]
    after = [e for e in core.evaluations if e.revolution > core.restarts[0][0]]
    assert after[0].frequency_hz == pytest.approx(best_300 * 280.0 / 300.0)
    assert sim_node.sim.inputs.rotor_speed_rad_s == pytest.approx(omega)
    # the reference: the node's own state now (its retrim, its held controls), scanned offline
    sim = rotor()
    scan = held_scan(sim, sim_node.sim.snapshot(), [6.15, 6.2, 6.25, 6.3, 6.35])
    check_converged(tuner, scan, best_tolerance=0.01)
    assert core.best_hz is not None and core.best_hz < best_300 - 0.3


@pytest.mark.slow
def test_tuner_works_beside_a_free_running_node(
    ros_context: Context,
    executor: SingleThreadedExecutor,
    graph: list[Node],
    reference: dict[str, Any],
) -> None:
    """The node steps on its own timer as fast as it can (real_time_factor 0); the tuner only
    listens and commands. Its measured best moment within 1 % of the scan's; the frequency
    within 0.1 Hz, not the lockstep run's 0.05: with 1 % absorber damping a retune's
    transient decays only to about a fifth in the 20 settling revolutions, and free running
    a command lands at any phase of a revolution (lockstep: at its start, as in the scan), so
    the measurements carry a phase-dependent part and the search may stop a step or two from
    the scan's minimum (6.80 against 6.73 Hz seen once on a loaded machine)."""
    sim_node = make_sim_node(ros_context, real_time_factor=0.0)
    tuner = make_tuner(ros_context, start_frequency_hz=6.4, damping_ratio=DAMPING)
    graph.extend([sim_node, tuner])
    executor.add_node(sim_node)
    executor.add_node(tuner)
    assert spin_until(executor, held(tuner), 120.0), tuner.diagnostics_values()
    check_converged(tuner, reference, best_tolerance=0.01, frequency_tolerance_hz=0.1)
    assert tuner.core.best_nm < 0.8 * tuner.core.evaluations[0].moment_nm


def lockstep_run(context: Context, executor: SingleThreadedExecutor, namespace: str) -> Any:
    """A short lockstep run under ``namespace``: the tuner's evaluations after 60 revolutions."""
    sim_node = RotorSimNode(
        context=context,
        namespace=namespace,
        parameter_overrides=[Parameter(k, value=v) for k, v in {**NODE, "lockstep": True}.items()],
    )
    tuner = AbsorberTunerNode(
        context=context,
        namespace=namespace,
        parameter_overrides=[
            Parameter(k, value=v)
            for k, v in {
                "lockstep": True,
                "settle_revolutions": 4,
                "average_revolutions": 2,
                "max_revolutions": 60,
            }.items()
        ],
    )
    executor.add_node(sim_node)
    executor.add_node(tuner)
    try:
        assert spin_until(executor, lambda: tuner.finished, 60.0), tuner.diagnostics_values()
        return list(tuner.core.evaluations), sim_node.counters.steps
    finally:
        for node in (tuner, sim_node):
            executor.remove_node(node)
            node.destroy_node()


@pytest.mark.slow
def test_a_lockstep_run_repeats_exactly(
    ros_context: Context, executor: SingleThreadedExecutor
) -> None:
    """Two fresh node-tuner pairs give the same evaluations bit for bit (the tuner sends the
    next request only once the last revolution's harmonics are in)."""
    first = lockstep_run(ros_context, executor, "/run_a")
    second = lockstep_run(ros_context, executor, "/run_b")
    evaluations, steps = first
    assert len(evaluations) == 9  # revolutions 0-59: begun at 0, one every 4 + 2 after it
    assert steps == 2 + 70 + 59 * 72  # two probes, the alignment, one revolution a request
    assert first == second
    assert len({e.moment_nm for e in evaluations}) == len(evaluations)


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (["-p", "min_frequency_hz:=7.5"], "max_frequency_hz"),
        (["-p", "settle_revolutions:=0"], "settle_revolutions"),
        (["-p", "start_frequency_hz:=6"], "start_frequency_hz"),  # an integer for a double
    ],
)
def test_the_command_exits_2_naming_a_refused_parameter(args: list[str], field: str) -> None:
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "OFF"}
    env.setdefault("ROS_LOG_DIR", str(REPO / "build" / "ros_log"))
    done = subprocess.run(
        [sys.executable, "-m", "rotor_sim_node.absorber_tuner", "--ros-args", *args],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2, done.stderr
    assert field in done.stderr, done.stderr
