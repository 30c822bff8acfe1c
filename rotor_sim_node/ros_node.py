"""The rotor_sim ROS 2 node: one `RotorSimulation` stepped on a timer, inputs and outputs as
topics. Run it with ``python -m rotor_sim_node.ros_node --ros-args -p name:=value ...``.

The node owns no physics: every step is ``RotorSimulation.step(Inputs(...), out=...)``, the
start-up trim is ``RotorSimulation.trim()``, the per-revolution harmonics come from
``solver.revolution.RevolutionRecorder``.

Parameters (``-p name:=value``; read-only ones need a restart)
---------------------------------------------------------------
=================  ======  ==========================================================  =========
name               type    meaning                                                     read-only
=================  ======  ==========================================================  =========
preset             string  preset name or TOML path (default stiff-inplane-1rev-absorber) yes
azimuth_step_deg   double  azimuth step (deg), (0, 30]; with air loads 360/step whole   yes
air_loads          bool    aerodynamics on (true, default) or the blade in vacuum      yes
control_mode       string  ``trim``: trim to the preset's [flight] at start (and to a    no
                           FlightState with trim_enabled), then hold the controls;
                           ``external``: pitch from ``pitch_controls``. trim needs
                           air_loads
real_time_factor   double  1.0 paced to the wall clock, k: k times faster, 0: as fast   no
                           as possible; [0, 1000]
publish_every      int     publish the per-step topics every n-th step, n >= 1         no
duration_s         double  simulated seconds to fly after the start-up trim, then stop  no
                           (the process exits 0); 0: until stopped
recording          string  NAME.mcap: one MCAP file (its directory created if missing); yes
                           NAME (no .mcap): a rosbag2 bag directory, new or empty
                           (NAME_0.mcap + metadata.yaml); empty: no recording
lockstep           bool    true: no stepping on the timer, only through the ``advance``  yes
                           service (below); false (default): the timer steps
rerun              string  Rerun stream (`rotor_sim_node.rerun_stream`): ``none``        yes
                           (default), ``save`` (an .rrd file), ``connect`` (a running
                           viewer), ``serve`` (a web viewer on 127.0.0.1 only)
rerun_target       string  save: the .rrd path; connect: the viewer URL ('' default)    yes
rerun_web_port     int     serve: web viewer port (9090; 0: a free one)                yes
rerun_grpc_port    int     serve: the stream's port (9876; 0: a free one)              yes
=================  ======  ==========================================================  =========

Topics (relative names move with ``-r __ns:=/x``; ``/clock`` and ``/diagnostics`` are global)
--------------------------------------------------------------------------------------------
=================  ===============================  ============================  ======  =======
topic              type                             units                         rate    QoS
=================  ===============================  ============================  ======  =======
pitch_controls     rotor_sim_msgs/PitchControl      rad (used in external mode)   in      command
flight_state       rotor_sim_msgs/FlightState       -, rad, rad/s, kg/m^3         in      command
absorber_command   rotor_sim_msgs/AbsorberCommand   Hz or N/m, -                  in      command
rotor_loads        rotor_sim_msgs/RotorLoads        N m, N (blade, hub frames)    step/n  stream
absorber_state     rotor_sim_msgs/AbsorberState     m, m/s, N/m, - (if absorber)  step/n  stream
blade_deflection   rotor_sim_msgs/BladeDeflection   m, rad at the beam nodes      step/n  stream
root_wrench        geometry_msgs/WrenchStamped      N, N m, hub frame             step/n  stream
load_harmonics     rotor_sim_msgs/LoadHarmonics     N m, rad (blade, 1..4/rev)    1/rev   stream
trim_state         rotor_sim_msgs/TrimState         rad, -                        trim    latched
/clock             rosgraph_msgs/Clock              simulation time               step/n  stream
/diagnostics       diagnostic_msgs/DiagnosticArray  us, -, counts                 1 Hz    stream
=================  ===============================  ============================  ======  =======

Rates: *in* as sent (applied at the next step); *step/n* every ``publish_every``-th azimuth
step (at 1 deg and 300 rpm, 1800 steps per simulated second); *1/rev* once per completed
revolution; *trim* one per trim revolution, then the final state, and one at each return to
the last good flight (`FlightSession.recover`) (1 Hz: wall clock).

QoS: *command* = reliable, keep last 10, volatile: a command is not lost on a healthy link and a
late subscriber does not get stale commands. *stream* = reliable, keep last 10, volatile: a
reliable writer matches both reliable and best-effort readers (``ros2 topic echo``, Foxglove,
PlotJuggler, rosbag2, a sensor-data subscriber), and keep-last never blocks the step (a
slow reader loses the oldest samples). The sensor-data profile (best effort) was not chosen
for the publishers because a reliable subscriber (the default of most tools) would not match
it. *latched* = reliable, keep last 1, transient local: a late subscriber gets the last trim.

Every header is stamped with the simulation time (s since the start of the simulation). The
root wrench's torque is RotorLoads' hub-frame moment vector (torque.x = torsion, torque.y =
-flap (flap is about -y), torque.z = lag); its force is the blade-frame root force turned into
the hub frame by the same rotation.

Bad input: a message with a NaN, infinite, out-of-range or inconsistent field is refused
(`solver.simulation.Inputs` validation, or the simulation's own check at the step), counted
in /diagnostics with the field and reason of the last one, logged (throttled), and the node
steps on with the last good inputs. A step that fails (``StepFailedError``) is rolled back
and tried again cut into 2, 4, then 8 Newmark substeps (``RotorSimulation.step(...,
substeps=n)``; the inflow coupling still advances once per azimuth step); a step done that
way is counted (``retried_steps``) and logged. If every try fails the state stays as it was:
the node drops the new inputs of that step if any and steps again with the previous ones;
without new inputs it reports the failure in /diagnostics (ERROR) and tries again at the
next tick. (`rotor_sim_node.flight_session` holds these rules.)

Recording (``recording:=run.mcap``)
-----------------------------------
An MCAP file in rosbag2's format (profile ``ros2``, ``ros2msg`` schemas as rosbag2 writes
them, CDR; `rotor_sim_node.mcap_recorder`) with every topic the node publishes (the outputs
above, ``/clock``, ``/diagnostics``, ``trim_state`` including the start-up trim) and the
inputs it accepted, each on its resolved topic name (``/rotor_loads``, ``/x/rotor_loads`` under
``-r __ns:=/x``). Every record's log time (and publish time) is the simulation time in ns:
for an output, its header stamp (``/clock``: its clock); for an input, the simulation time at
which it was received (it applies from the next step). Inputs: a message is recorded as
received when the node accepts it; refused messages (NaN, out of range, inconsistent, a pitch
command in trim mode) are not recorded, they are counted in /diagnostics. (A message that
passes the checks at reception but is then refused by the simulation's own check at the step,
e.g. the tip speed, is in the recording and counted as refused.) So the recording holds the
inputs that drove the run, in order, for replay. For ``rotor-sim replay --resimulate``
(`rotor_sim_node.resimulate`) the file also carries the run's description as MCAP metadata
``rotor_sim`` (the model as preset TOML, the azimuth step, the control mode at start, the
namespace, the version) and every change of ``control_mode`` as a
``rcl_interfaces/ParameterEvent`` on ``/parameter_events``, stamped like an input.

The step does not wait for the file: each output is serialized once and published as those
bytes; the same bytes are batched and handed, once per tick, through a queue and a feeder
thread to a writer process (`rotor_sim_node.recording`) that builds the MCAP file and flushes
it every 0.5 s (wall clock), each flush leaving a complete MCAP file without summary. If the
node is killed (SIGKILL) the writer process still gets all but the last tick's batch, writes
the summary and exits; if both are killed, the file reads (rosbags' AnyReader, mcap) up to the
last flush. SIGINT, SIGTERM and the end of ``duration_s`` close it with its summary (the end
of ``duration_s`` closes it: raising ``duration_s`` afterwards flies on unrecorded).
/diagnostics reports the file, the messages recorded, the queue and a writer error if any.

Lockstep (``lockstep:=true``)
-----------------------------
For deterministic co-simulation the node steps only when asked: the service ``advance``
(``rotor_sim_msgs/srv/Advance``, relative name: ``/x/advance`` under ``-r __ns:=/x``) takes
``steps`` azimuth steps (1 to ``Advance.Request.MAX_STEPS``) and answers when they are done
with the simulation time, the step count and the last RotorLoads and AbsorberState. The inputs
in force are those received before the request: before stepping, the node takes every command
already delivered to its subscriptions (pitch_controls, flight_state, absorber_command; a
FlightState with trim_enabled in trim mode trims first), and nothing that arrives during the
request applies until the next one. The per-step topics, /clock and the recording go on as
usual (``publish_every`` applies); ``real_time_factor`` is ignored. A request of 0 or more than
MAX_STEPS steps, or one made while the node does not run in lockstep or has finished
(``duration_s``), is refused (``success`` false, ``message`` says why, no step taken); a
request cut short by the end of ``duration_s`` or by failing steps answers ``success`` false
with the steps it took. The same commands and requests, in the same order, to a fresh node
give identical responses. A minimal client (the node started with ``-p lockstep:=true``)::

    import rclpy
    from rclpy.node import Node
    from rotor_sim_msgs.msg import PitchControl
    from rotor_sim_msgs.srv import Advance

    rclpy.init()
    node = Node("cosim_client")
    pitch = node.create_publisher(PitchControl, "pitch_controls", 10)
    advance = node.create_client(Advance, "advance")
    advance.wait_for_service()
    pitch.publish(PitchControl(collective_rad=0.1))  # in force for the next request
    future = advance.call_async(Advance.Request(steps=90))
    while not future.done():  # faster than rclpy.spin_until_future_complete (see below)
        rclpy.spin_once(node, timeout_sec=0.1)
    reply = future.result()
    print(reply.success, reply.time_s, reply.loads.root_flap_moment_hub_nm)
    rclpy.shutdown()

(Publish a command only once the node's subscription matched it, e.g. wait until
``pitch.get_subscription_count() > 0``, or it may be lost. Jazzy's
``rclpy.spin_until_future_complete`` busy-loops over tasks while it waits, far slower than
the plain ``spin_once`` loop above: benchmarks/README.md, "The node".)
"""

from __future__ import annotations

import os

# The solver's matrices are about 100 x 100: one BLAS thread (a multithreaded BLAS only adds
# hand-offs). Set before numpy is imported by anything below.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import math
import signal
import sys
import time
from dataclasses import dataclass
from typing import Any

import rclpy
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import (
    ParameterDescriptor,
    ParameterEvent,
    ParameterType,
    SetParametersResult,
)
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from rclpy.serialization import serialize_message
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock as ClockMsg
from rotor_sim_msgs.msg import (
    AbsorberCommand,
    AbsorberState,
    BladeDeflection,
    FlightState,
    LoadHarmonics,
    PitchControl,
    RotorLoads,
    TrimState,
)
from rotor_sim_msgs.srv import Advance

from rotor_sim_node import conversions as cv
from rotor_sim_node.flight_session import CONTROL_MODES, FlightSession, StepResult, whole_steps
from rotor_sim_node.interfaces import type_name_of
from rotor_sim_node.qos import COMMAND_QOS, LATCHED_QOS, STREAM_QOS
from rotor_sim_node.recording import BackgroundRecorder, recording_path_problem
from rotor_sim_node.rerun_stream import (
    open_rerun_stream,
    rerun_mode_problem,
    rerun_port_problem,
    rerun_target_problem,
)
from rotor_sim_node.resimulate import METADATA_NAME as RUN_METADATA
from rotor_sim_node.resimulate import PARAMETER_EVENTS, run_metadata
from rotor_sim_node.ros_params import descriptor
from solver.overrides import apply_changes
from solver.params import Flight, load_preset
from solver.simulation import (
    Outputs,
)

try:  # diagnostic_msgs is a separate wheel (ros-jazzy-diagnostic-msgs)
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
except ImportError:  # pragma: no cover - depends on the environment
    DiagnosticArray = DiagnosticStatus = KeyValue = None

try:
    from threadpoolctl import threadpool_limits
except ImportError:  # the environment variable above does it
    threadpool_limits = None

NODE_NAME = "rotor_sim"
TICK_S = 0.005
"""Stepping timer period (s, steady clock)."""
TICK_BUDGET_S = 0.02
"""Longest a tick steps before it returns to the executor (s), so that commands get in."""
OVERRUN_LAG_S = 0.02
"""A paced run behind the wall clock by more than this (s) after a tick is an overrun: the
node counts it and re-anchors its schedule (it does not race to catch up)."""
LOG_THROTTLE_S = 2.0


@dataclass
class _Window:
    """Statistics over one diagnostics period."""

    wall_start: float
    sim_start: float
    steps: int = 0
    step_time_sum_s: float = 0.0
    step_time_max_s: float = 0.0
    iterations_sum: int = 0
    iterations_max: int = 0


PARAMETERS: dict[str, tuple[Any, ParameterDescriptor]] = {
    "preset": (
        "stiff-inplane-1rev-absorber",
        descriptor(
            "Preset name (rotor-sim presets) or path to a TOML file",
            ParameterType.PARAMETER_STRING,
            read_only=True,
        ),
    ),
    "air_loads": (
        True,
        descriptor(
            "Aerodynamic loads and Pitt-Peters inflow on (false: the blade in vacuum)",
            ParameterType.PARAMETER_BOOL,
            read_only=True,
        ),
    ),
    "azimuth_step_deg": (
        1.0,
        descriptor(
            "Azimuth step (deg)",
            ParameterType.PARAMETER_DOUBLE,
            read_only=True,
            floating=(0.0, 30.0),
            constraints="> 0; with air loads 360 / step a whole number",
        ),
    ),
    "control_mode": (
        "trim",
        descriptor(
            "trim: trim to the flight state at start, then hold; external: pitch from the "
            "pitch_controls topic",
            ParameterType.PARAMETER_STRING,
            constraints="trim or external; trim needs air_loads",
        ),
    ),
    "real_time_factor": (
        1.0,
        descriptor(
            "1.0: paced to the wall clock; k: k times faster; 0: as fast as possible",
            ParameterType.PARAMETER_DOUBLE,
            floating=(0.0, 1000.0),
        ),
    ),
    "publish_every": (
        1,
        descriptor(
            "Publish the per-step topics every n-th step",
            ParameterType.PARAMETER_INTEGER,
            integer=(1, 1_000_000),
        ),
    ),
    "duration_s": (
        0.0,
        descriptor(
            "Simulated seconds to fly after the start-up trim, then stop; 0: until stopped",
            ParameterType.PARAMETER_DOUBLE,
            floating=(0.0, 1.0e9),
        ),
    ),
    "recording": (
        "",
        descriptor(
            "MCAP file to record the node's topics to (rosbag2 format); empty: no recording",
            ParameterType.PARAMETER_STRING,
            read_only=True,
            constraints="NAME.mcap (a file whose directory exists or can be created) or NAME "
            "(a new or empty rosbag2 bag directory)",
        ),
    ),
    "rerun": (
        "none",
        descriptor(
            "Rerun stream: none, save (an .rrd file), connect (a running viewer), serve (a web "
            "viewer on 127.0.0.1)",
            ParameterType.PARAMETER_STRING,
            read_only=True,
            constraints="none, save, connect or serve",
        ),
    ),
    "rerun_target": (
        "",
        descriptor(
            "save: the .rrd path; connect: the viewer URL ('' for the default); serve: ''",
            ParameterType.PARAMETER_STRING,
            read_only=True,
        ),
    ),
    "rerun_web_port": (
        9090,
        descriptor(
            "serve: the web viewer's port on 127.0.0.1 (0: a free one)",
            ParameterType.PARAMETER_INTEGER,
            read_only=True,
            integer=(0, 65535),
        ),
    ),
    "rerun_grpc_port": (
        9876,
        descriptor(
            "serve: the port the web viewer reads the stream from on 127.0.0.1 (0: a free one)",
            ParameterType.PARAMETER_INTEGER,
            read_only=True,
            integer=(0, 65535),
        ),
    ),
    "lockstep": (
        False,
        descriptor(
            "true: step only through the advance service (rotor_sim_msgs/srv/Advance), not "
            "on the timer; false: step on the timer",
            ParameterType.PARAMETER_BOOL,
            read_only=True,
        ),
    ),
}
MAX_FAILED_IN_A_ROW = 3
"""An advance request stops after this many failed steps in a row."""


def _ns(time_s: float) -> int:
    """Simulation time in ns, as `conversions.set_stamp` stamps it."""
    return round(time_s * 1e9)


class RotorSimNode(Node):
    """The rotor_sim node (module docstring). Keyword arguments go to `rclpy.node.Node`
    (``context``, ``cli_args``, ``parameter_overrides``, ``namespace``).

    Raises `rclpy.exceptions.InvalidParameterValueException` for a parameter refused at
    start, ValueError for a combination that does not fit (e.g. trim without air loads).
    """

    def __init__(self, node_name: str = NODE_NAME, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self._ready = False
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)
        for name, (default, described) in PARAMETERS.items():
            self.declare_parameter(name, default, described)
        p = {name: self.get_parameter(name).value for name in PARAMETERS}
        reason = self._combination_problem(p)
        if reason:
            raise ValueError(reason)
        self._rtf: float = p["real_time_factor"]
        self._publish_every: int = p["publish_every"]
        self._duration_s: float = p["duration_s"]
        self._lockstep: bool = bool(p["lockstep"])

        if threadpool_limits is not None:  # pragma: no cover - not installed here
            threadpool_limits(limits=1)
        model = apply_changes(
            load_preset(p["preset"]), {"aerodynamics.enabled": bool(p["air_loads"])}
        )
        self.session = FlightSession(model, float(p["azimuth_step_deg"]), p["control_mode"])
        self.sim = self.session.sim
        self.counters = self.session.counters
        self.incompatible_publishers: dict[str, int] = {}
        """Per command topic, publishers seen whose QoS cannot match the subscription."""
        self.finished = False
        self.recording: BackgroundRecorder | None = None
        self._topic_types: dict[int, tuple[str, str]] = {}

        self._output_messages = cv.OutputMessages(self.session.has_absorber, self.session.solidity)
        # No QoS event handlers on the publishers: each is an entity of the wait set that
        # every executor spin pays for (the node's idle spin 377 -> 237 us, the lockstep
        # latency with it); their only use would be a log line for a subscriber asking a QoS
        # these reliable, volatile publishers cannot offer (`ros2 topic info -v` shows it).
        quiet = PublisherEventCallbacks(use_default_callbacks=False)
        self._pub_loads = self.create_publisher(
            RotorLoads, "rotor_loads", STREAM_QOS, event_callbacks=quiet
        )
        self._pub_absorber = self.create_publisher(
            AbsorberState, "absorber_state", STREAM_QOS, event_callbacks=quiet
        )
        self._pub_deflection = self.create_publisher(
            BladeDeflection, "blade_deflection", STREAM_QOS, event_callbacks=quiet
        )
        self._pub_wrench = self.create_publisher(
            WrenchStamped, "root_wrench", STREAM_QOS, event_callbacks=quiet
        )
        self._pub_harmonics = self.create_publisher(
            LoadHarmonics, "load_harmonics", STREAM_QOS, event_callbacks=quiet
        )
        self._pub_trim = self.create_publisher(
            TrimState, "trim_state", LATCHED_QOS, event_callbacks=quiet
        )
        self._pub_clock = self.create_publisher(
            ClockMsg, "/clock", STREAM_QOS, event_callbacks=quiet
        )
        self._step_publishers = {
            "rotor_loads": self._pub_loads,
            "absorber_state": self._pub_absorber,
            "blade_deflection": self._pub_deflection,
            "root_wrench": self._pub_wrench,
            "clock": self._pub_clock,
        }
        self._pub_diagnostics = (
            None
            if DiagnosticArray is None
            else self.create_publisher(
                DiagnosticArray, "/diagnostics", STREAM_QOS, event_callbacks=quiet
            )
        )
        if self._pub_diagnostics is None:  # pragma: no cover - depends on the environment
            self.get_logger().warning(
                "diagnostic_msgs is not installed (pip install ros-jazzy-diagnostic-msgs): "
                "/diagnostics is not published"
            )
        # the subscriptions keep one event handler, the warning a user needs: a publisher
        # whose QoS cannot match (e.g. best effort to these reliable ones)
        self._sub_pitch = self.create_subscription(
            PitchControl, "pitch_controls", self._on_pitch, COMMAND_QOS,
            event_callbacks=self._qos_warning("pitch_controls"),
        )  # fmt: skip
        self._sub_flight = self.create_subscription(
            FlightState, "flight_state", self._on_flight, COMMAND_QOS,
            event_callbacks=self._qos_warning("flight_state"),
        )  # fmt: skip
        self._sub_absorber = self.create_subscription(
            AbsorberCommand, "absorber_command", self._on_absorber, COMMAND_QOS,
            event_callbacks=self._qos_warning("absorber_command"),
        )  # fmt: skip
        if p["recording"]:
            self._start_recording(p["recording"])
        self.rerun = open_rerun_stream(
            self.sim, p["rerun"], p["rerun_target"],
            web_port=p["rerun_web_port"], grpc_port=p["rerun_grpc_port"],
        )  # fmt: skip
        if self.rerun is not None:
            where = self.rerun.web_url or self.rerun.url or self.rerun.path
            self.get_logger().info(f"Rerun ({p['rerun']}): {where}")

        if self.session.mode == "trim":
            self._trim(self.session.flight)
            if self.recording is not None:
                self.recording.hand_over()
        self._run_start_s = self.sim.time_s
        self._run_start_wall = time.monotonic()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._anchor()
        self._window = _Window(time.monotonic(), self.sim.time_s)
        self._ready = True
        self._advance_service = self.create_service(Advance, "advance", self._on_advance)
        self._step_timer = (
            None if self._lockstep else self.create_timer(TICK_S, self._tick, clock=steady)
        )
        self._diagnostics_timer = self.create_timer(1.0, self._publish_diagnostics, clock=steady)
        self.get_logger().info(
            f"stepping {model.name} at {p['azimuth_step_deg']:g} deg "
            f"(dt {1e3 * self.sim.dt:.3f} ms), air loads {'on' if p['air_loads'] else 'off'}, "
            f"control_mode {self.session.mode}, "
            + (
                "lockstep (advance service)"
                if self._lockstep
                else f"real_time_factor {self._rtf:g}"
            )
            + (f", recording to {self.recording.path}" if self.recording else "")
        )

    def _qos_warning(self, topic: str) -> SubscriptionEventCallbacks:
        """Event callbacks of a command subscription: only the incompatible-QoS warning."""

        def warn(event: Any) -> None:
            self.incompatible_publishers[topic] = self.incompatible_publishers.get(topic, 0) + 1
            self.get_logger().warning(
                f"{topic}: a publisher offers a QoS this subscription (reliable, volatile) "
                f"cannot take (policy {event.last_policy_kind}); its messages are not received",
                throttle_duration_sec=LOG_THROTTLE_S,
            )

        return SubscriptionEventCallbacks(incompatible_qos=warn, use_default_callbacks=False)

    # --- recording -------------------------------------------------------------------------
    def _start_recording(self, path: str) -> None:
        try:
            session = self.session
            run = run_metadata(
                session.model, session.azimuth_step_deg, session.mode, self.get_namespace()
            )
            endpoints: list[Any] = [*self.publishers, self._sub_pitch, self._sub_flight]
            endpoints.append(self._sub_absorber)
            qos = {e.topic_name: e.qos_profile for e in endpoints}  # as rosbag2 records it
            self.recording = BackgroundRecorder(path, metadata={RUN_METADATA: run}, qos=qos)
        except OSError as error:
            raise ValueError(f"recording: cannot write {path!r}: {error}") from error
        for publisher in self.publishers:
            self._topic_types[id(publisher)] = (
                publisher.topic_name,
                type_name_of(publisher.msg_type),
            )

    def _send(self, publisher: Publisher, msg: Any, time_s: float) -> None:
        """Publish ``msg``; when recording, serialize it once, publish the bytes and queue them
        for the file stamped with ``time_s`` (simulation time, s)."""
        recording = self.recording
        if recording is None or recording.closed:
            publisher.publish(msg)
            return
        data = serialize_message(msg)
        publisher.publish(data)
        topic, type_name = self._topic_types[id(publisher)]
        recording.put_serialized(topic, type_name, data, _ns(time_s))

    def _record_input(self, subscription: Any, msg: Any) -> None:
        recording = self.recording
        if recording is not None and not recording.closed:
            recording.put_message(subscription.topic_name, msg, _ns(self.sim.time_s))

    def _record_parameter(self, param: Parameter) -> None:
        """A parameter change that resimulation replays, as a /parameter_events message."""
        recording = self.recording
        if recording is None or recording.closed:
            return
        event = ParameterEvent(node=self.get_fully_qualified_name())
        cv.set_stamp(event, self.sim.time_s)
        event.changed_parameters = [param.to_parameter_msg()]
        recording.put_message(PARAMETER_EVENTS, event, _ns(self.sim.time_s))

    def close_recording(self) -> None:
        """Write the rest of the recording and its summary (idempotent)."""
        recording = self.recording
        if recording is None or recording.closed:
            return
        recording.close()
        if recording.error:
            self.get_logger().error(f"recording {recording.path}: {recording.error}")
        else:
            self.get_logger().info(f"recorded {recording.written} messages to {recording.path}")

    def close_rerun(self) -> None:
        """Send the rest of the Rerun stream and end it (idempotent; stops a served viewer)."""
        rerun = getattr(self, "rerun", None)
        if rerun is not None:
            rerun.close()

    def destroy_node(self) -> None:
        self.close_recording()
        self.close_rerun()
        super().destroy_node()

    # --- parameters ------------------------------------------------------------------------
    def _value(self, name: str, changed: dict[str, Any]) -> Any:
        if name in changed:
            return changed[name]
        if self.has_parameter(name):
            return self.get_parameter(name).value
        return PARAMETERS[name][0]

    def _problem(self, name: str, value: Any) -> str:
        """Why ``value`` is refused for parameter ``name`` ('' if fine)."""
        if name == "preset":
            if not isinstance(value, str) or not value:
                return "preset: give a preset name or a TOML path"
            try:
                load_preset(value)
            except Exception as error:  # a bad name or file: say why
                return f"preset: {error}"
        elif name == "azimuth_step_deg":
            if not (isinstance(value, float) and math.isfinite(value) and 0.0 < value <= 30.0):
                return f"azimuth_step_deg: must be in (0, 30] deg, got {value!r}"
        elif name == "control_mode":
            if value not in CONTROL_MODES:
                return f"control_mode: must be 'trim' or 'external', got {value!r}"
        elif name == "real_time_factor":
            if not (isinstance(value, float) and math.isfinite(value) and value >= 0.0):
                return f"real_time_factor: must be >= 0 (0: as fast as possible), got {value!r}"
        elif name == "publish_every":
            if not (isinstance(value, int) and value >= 1):
                return f"publish_every: must be an integer >= 1, got {value!r}"
        elif name == "duration_s":
            if not (isinstance(value, float) and math.isfinite(value) and value >= 0.0):
                return f"duration_s: must be >= 0 (0: until stopped), got {value!r}"
        elif name == "recording":
            return recording_path_problem(value)
        elif name == "rerun":
            return rerun_mode_problem(value)
        elif name in ("rerun_web_port", "rerun_grpc_port"):
            return rerun_port_problem(name, value)
        return ""

    def _combination_problem(self, p: dict[str, Any]) -> str:
        problem = rerun_target_problem(p["rerun"], p["rerun_target"])
        if problem:
            return problem
        if p["control_mode"] == "trim" and not p["air_loads"]:
            return "control_mode: trim needs the air loads on (air_loads is false); use external"
        if p["air_loads"] and not whole_steps(float(p["azimuth_step_deg"])):
            return (
                f"azimuth_step_deg: with air loads 360 deg must be a whole number of steps, "
                f"got {p['azimuth_step_deg']!r}"
            )
        return ""

    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        changed = {param.name: param.value for param in parameters}
        for name, value in changed.items():
            if name not in PARAMETERS:
                continue
            reason = self._problem(name, value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        if self._ready:  # at start, __init__ checks the combination once all are declared
            p = {n: self._value(n, changed) for n in PARAMETERS}
            reason = self._combination_problem(p)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _after_set_parameters(self, parameters: list[Parameter]) -> None:
        if not self._ready:
            return
        for param in parameters:
            if param.name == "control_mode":
                self.session.set_control_mode(param.value)
                self._record_parameter(param)
            elif param.name == "real_time_factor":
                self._rtf = float(param.value)
                self._anchor()
            elif param.name == "publish_every":
                self._publish_every = int(param.value)
            elif param.name == "duration_s":
                self._duration_s = float(param.value)
                if self.finished and not self._done():
                    self.finished = False
                    self._anchor()

    # --- inputs ----------------------------------------------------------------------------
    def _take(self, subscription: Any, topic: str, msg: Any) -> None:
        """A command from ``topic``: taken by the session (and recorded) or refused (logged)."""
        problem = self.session.take(topic, msg)
        if problem:
            self.get_logger().warning(problem, throttle_duration_sec=LOG_THROTTLE_S)
        else:
            self._record_input(subscription, msg)

    def _on_pitch(self, msg: PitchControl) -> None:
        self._take(self._sub_pitch, "pitch_controls", msg)

    def _on_flight(self, msg: FlightState) -> None:
        self._take(self._sub_flight, "flight_state", msg)

    def _on_absorber(self, msg: AbsorberCommand) -> None:
        self._take(self._sub_absorber, "absorber_command", msg)

    # --- stepping --------------------------------------------------------------------------
    def _anchor(self) -> None:
        self._anchor_wall = time.monotonic()
        self._anchor_sim = self.sim.time_s

    def _done(self) -> bool:
        return self._duration_s > 0.0 and (
            self.sim.time_s - self._run_start_s >= self._duration_s - 0.5 * self.sim.dt
        )

    def _trim(self, flight: Flight, requested: bool = False) -> None:
        """Trim to ``flight`` (the air loads on), publishing TrimState every revolution;
        ``requested``: the trim the session has pending (after one step with the pending
        commands)."""
        messages = self._output_messages

        def progress(p: Any) -> None:
            time_s = self.sim.time_s
            msg = messages.trim_progress(time_s, p, flight)
            self._send(self._pub_trim, msg, time_s)
            if self.rerun is not None:
                controls = (msg.collective_rad, msg.lateral_cyclic_rad, msg.longitudinal_cyclic_rad)
                measured = (msg.thrust_coefficient, msg.beta_1c_rad, msg.beta_1s_rad)
                self.rerun.log_trim(controls, measured, False)

        self.get_logger().info(
            f"trimming to mu {flight.advance_ratio:g}, C_T {flight.thrust_coefficient:g}, "
            f"beta_1c {math.degrees(flight.beta_1c_rad):g} deg, "
            f"beta_1s {math.degrees(flight.beta_1s_rad):g} deg"
        )
        session = self.session
        result = (
            session.run_requested_trim(self._handle_step, progress)
            if requested
            else session.trim(flight, progress)
        )
        if result is None:
            self.get_logger().warning(
                "trim request dropped: the step refused its flight state "
                f"({self.counters.last_rejection})"
            )
            return
        time_s = self.sim.time_s
        controls, status = session.trim_outcome(result)
        final = messages.trim_result(time_s, result, flight, controls, status)
        self._send(self._pub_trim, final, time_s)
        if self.rerun is not None:
            self.rerun.log_trim(controls, result.trim.measured, result.converged)
        theta = ", ".join(f"{math.degrees(v):.3f}" for v in controls)
        if result.converged:
            self.get_logger().info(f"{result.message}: controls ({theta}) deg, holding them")
        elif result.on_target:
            self.get_logger().warning(f"{status}; controls ({theta}) deg")
        else:
            self.get_logger().error(f"NOT trimmed: {status}; controls ({theta}) deg")

    def _run_requested_trim(self) -> None:
        flight = self.session.pending_trim
        assert flight is not None
        self._trim(flight, requested=True)

    def _step_once(self) -> bool:
        """One step with the pending inputs; False if it failed (nothing changed)."""
        started = time.perf_counter()
        result = self.session.step()
        elapsed = time.perf_counter() - started
        self._handle_step(result, elapsed)
        return result.out is not None

    def _handle_step(self, result: StepResult, elapsed_s: float = 0.0) -> None:
        """Log, time and publish one step's result."""
        out = result.out
        if result.recovered:  # rare and important: every one is logged and published
            self.get_logger().error(result.problem)
            session, time_s = self.session, self.sim.time_s
            msg = self._output_messages.returned(
                time_s, session.controls_rad, session.flight, result.problem
            )
            self._send(self._pub_trim, msg, time_s)
        elif result.problem:  # one call site per severity (rclpy's throttling wants that)
            log = self.get_logger()
            if out is None and self.counters.failed_steps:
                log.error(result.problem, throttle_duration_sec=LOG_THROTTLE_S)
            else:
                log.warning(result.problem, throttle_duration_sec=LOG_THROTTLE_S)
        if out is None:
            return
        w = self._window
        w.steps += 1
        w.step_time_sum_s += elapsed_s
        w.step_time_max_s = max(w.step_time_max_s, elapsed_s)
        w.iterations_sum += out.newton_iterations
        w.iterations_max = max(w.iterations_max, out.newton_iterations)
        summary = result.summary
        if summary is not None:
            harmonics = self._output_messages.harmonics(summary)
            self._send(self._pub_harmonics, harmonics, summary.end_time_s)
            if self.rerun is not None:
                self.rerun.log_revolution(summary)
        if self.counters.steps % self._publish_every == 0:
            self._publish(out)
            if self.rerun is not None:
                self.rerun.log_step(out)

    def _publish(self, out: Outputs) -> None:
        t = out.time_s
        for topic, msg in self._output_messages.per_step(out):
            self._send(self._step_publishers[topic], msg, t)

    def _tick(self) -> None:
        try:
            self._tick_steps()
        finally:
            if self.recording is not None:
                self.recording.hand_over()  # one batch per tick to the writer

    def _tick_steps(self) -> None:
        if self.finished:
            return
        if self.session.pending_trim is not None:
            self._run_requested_trim()
            self._anchor()
        now = time.monotonic()
        end = now + TICK_BUDGET_S
        rtf = self._rtf
        target = self._anchor_sim + rtf * (now - self._anchor_wall) if rtf > 0 else math.inf
        half = 0.5 * self.sim.dt
        while self.sim.time_s + half <= target:
            if self._done():
                self._finish()
                return
            if not self._step_once() and self.counters.stalled:
                break
            if time.monotonic() >= end:
                break
        if self._done():
            self._finish()
            return
        if rtf > 0:
            behind_s = (target - self.sim.time_s) / rtf
            if behind_s > OVERRUN_LAG_S:
                self.counters.overruns += 1
                self._anchor()

    # --- lockstep --------------------------------------------------------------------------
    def _take_delivered_commands(self) -> None:
        """Run the callbacks of every command already delivered to the subscriptions (the
        executor may not have taken them yet), so that they are in force for the request."""
        for sub in (self._sub_pitch, self._sub_flight, self._sub_absorber):
            while True:
                with sub.handle:
                    taken = sub.handle.take_message(sub.msg_type, sub.raw)
                if taken is None:
                    break
                sub.callback(taken[0])

    def _on_advance(self, request: Any, response: Any) -> Any:
        """The ``advance`` service (lockstep): take ``request.steps`` steps, then answer."""
        try:
            response.success, response.message = self._advance(int(request.steps))
        finally:
            if self.recording is not None:
                self.recording.hand_over()
            if self.rerun is not None:
                self.rerun.flush()
        response.time_s = self.sim.time_s
        response.step_count = self.counters.steps
        out = self.session.last_outputs
        if out is not None:
            cv.fill_rotor_loads(response.loads, out)
            if self.session.has_absorber:
                cv.fill_absorber_state(response.absorber, out)
        return response

    def _advance(self, steps: int) -> tuple[bool, str]:
        limit = Advance.Request.MAX_STEPS
        if not 1 <= steps <= limit:
            reason = f"steps must be in [1, {limit}], got {steps}; no step taken"
        elif not self._lockstep:
            reason = "lockstep is false: the node steps on its timer; no step taken"
        elif self.finished:
            reason = f"finished (duration_s {self._duration_s:g} s flown); no step taken"
        else:
            reason = ""
        if reason:
            self.get_logger().warning(
                f"advance refused: {reason}", throttle_duration_sec=LOG_THROTTLE_S
            )
            return False, reason
        self._take_delivered_commands()
        if self.session.pending_trim is not None:
            self._run_requested_trim()
        taken = failed = 0
        while taken < steps:
            if self._done():
                self._finish()
                return False, (
                    f"stopped after {taken} of {steps} steps: duration_s "
                    f"{self._duration_s:g} s flown"
                )
            if self._step_once():
                taken += 1
                failed = 0
                continue
            failed += 1
            if self.counters.stalled or failed >= MAX_FAILED_IN_A_ROW:
                return False, (
                    f"stopped after {taken} of {steps} steps: step failed "
                    f"({self.counters.last_failure or self.counters.last_rejection})"
                )
        if self._done():
            self._finish()
        return True, ""

    def run_summary(self) -> list[str]:
        """What the run did, for the terminal: trim, the last revolution's loads, the pace,
        the files and how to open them."""
        session, sim = self.session, self.sim
        after = " after the start-up trim" if self._run_start_s > 0.0 else ""
        lines = [
            f"rotor_sim: flew {sim.time_s - self._run_start_s:.3f} s of simulated time{after} "
            f"({session.model.name}, {session.azimuth_step_deg:g} deg steps, "
            f"control_mode {session.mode}, {self.counters.steps} steps; simulation clock "
            f"{self._run_start_s:.3f} -> {sim.time_s:.3f} s)"
        ]
        trim = session.last_trim
        if trim is not None:
            theta = ", ".join(f"{math.degrees(v):.3f}" for v in trim.trim.controls_rad)
            c_t, b1c, b1s = trim.trim.measured
            lines.append(
                f"  trim: {trim.message}; controls (theta0, theta1c, theta1s) ({theta}) deg; "
                f"C_T {c_t:.5f}, beta_1c {math.degrees(b1c):.3f} deg, "
                f"beta_1s {math.degrees(b1s):.3f} deg"
            )
        rev = session.last_revolution
        if rev is None:
            lines.append("  no complete revolution flown after the trim")
        else:
            h = rev.harmonics
            lag = rev.channels.index("root_lag_moment_hub_nm")
            lines.append(
                f"  last revolution (#{rev.revolution} of the simulation clock, ending at "
                f"t = {rev.end_time_s:.3f} s): "
                f"root lag moment (hub) 1/rev {h.amplitude[1, lag]:.1f} N m, "
                f"2/rev {h.amplitude[2, lag]:.1f} N m, mean {h.mean[lag]:.1f} N m"
            )
            if session.has_absorber:
                stroke = rev.channels.index("stroke_m")
                tip = rev.channels.index("tip_lag_moment_nm")
                lines.append(
                    f"  absorber: stroke {1e3 * h.peak_to_peak[stroke]:.2f} mm peak to peak, "
                    f"offset mean {1e3 * h.mean[stroke]:.2f} mm (+ toward the leading edge); "
                    f"tip lag moment mean {h.mean[tip]:.1f} N m"
                )
        wall = time.monotonic() - self._run_start_wall
        if wall > 0:
            flown = sim.time_s - self._run_start_s
            lines.append(
                f"  pace: achieved real-time factor {flown / wall:.2f} over {wall:.2f} s of "
                f"wall time (real_time_factor {self._rtf:g}; 0 = as fast as possible), "
                f"{self.counters.overruns} overruns"
            )
        recording = self.recording
        if recording is not None:
            lines.append(
                f"  recording: {recording.path} ({recording.written or recording.given} "
                "messages); replay with `rotor-sim replay FILE --publish`, check with "
                "`rotor-sim replay FILE --resimulate`, or open in Foxglove / PlotJuggler"
            )
        rerun = self.rerun
        if rerun is not None:
            if rerun.path is not None:
                lines.append(f"  rerun: {rerun.path}; open with `.venv/bin/rerun {rerun.path}`")
            elif rerun.web_url:
                lines.append(f"  rerun: served at {rerun.web_url}")
        return lines

    def _finish(self) -> None:
        self.finished = True
        self.get_logger().info(
            f"flew {self.sim.time_s - self._run_start_s:.3f} s of simulated time "
            f"(duration_s {self._duration_s:g}); stopped"
        )
        self._publish_diagnostics()
        self.close_recording()
        if self.rerun is not None and self.rerun.mode == "save":
            self.rerun.close()  # the file complete; a viewer stays up until the node ends

    # --- diagnostics -----------------------------------------------------------------------
    def _on_stop_fraction(self) -> str:
        """The fraction of the last completed revolution the absorber spent beyond its end
        stops (-); '' without absorber or before a revolution completed."""
        fraction = self.session.last_on_stop_fraction
        if not self.session.has_absorber or math.isnan(fraction):
            return ""
        return f"{fraction:.3f}"

    def diagnostics_values(self) -> dict[str, str]:
        """The /diagnostics key-value pairs over the window since the last publication."""
        w, c = self._window, self.counters
        wall = max(time.monotonic() - w.wall_start, 1e-9)
        n = max(w.steps, 1)
        values = {
            "simulation_time_s": f"{self.sim.time_s:.6f}",
            "steps": str(c.steps),
            "step_time_mean_us": f"{1e6 * w.step_time_sum_s / n:.1f}",
            "step_time_max_us": f"{1e6 * w.step_time_max_s:.1f}",
            "achieved_real_time_factor": f"{(self.sim.time_s - w.sim_start) / wall:.3f}",
            "real_time_factor_requested": f"{self._rtf:g}",
            "overruns": str(c.overruns),
            "newton_iterations_mean": f"{w.iterations_sum / n:.2f}",
            "newton_iterations_max": str(w.iterations_max),
            "rejected_inputs": str(sum(c.rejected.values())),
            **{f"rejected_{topic}": str(k) for topic, k in c.rejected.items()},
            "last_rejected_input": c.last_rejection,
            "ignored_pitch_controls": str(c.ignored_pitch),
            "failed_steps": str(c.failed_steps),
            "last_failed_step": c.last_failure,
            "retried_steps": str(c.retried_steps),
            "last_retried_step": c.last_retry,
            "absorber_on_stop_fraction": self._on_stop_fraction(),
            "returns_to_good_flight": str(c.recoveries),
            "last_return_to_good_flight": c.last_recovery,
            "incompatible_qos_publishers": ", ".join(
                f"{topic} {n}" for topic, n in sorted(self.incompatible_publishers.items())
            ),
            "control_mode": self.session.mode,
            "trim": c.trim_message,
            "finished": str(self.finished).lower(),
        }
        recording = self.recording
        if recording is not None:
            values["recording_file"] = str(recording.path)
            values["recording_messages"] = str(recording.given)
            values["recording_messages_sent_to_writer"] = str(recording.sent)
            values["recording_queue"] = str(recording.backlog)
            values["recording_closed"] = str(recording.closed).lower()
            values["recording_error"] = recording.error
        return values

    def _publish_diagnostics(self) -> None:
        values = self.diagnostics_values()
        self._window = _Window(time.monotonic(), self.sim.time_s)
        if self._pub_diagnostics is None:  # pragma: no cover
            return
        c = self.counters
        status = DiagnosticStatus()
        status.name = f"{self.get_name()}: stepping"
        status.hardware_id = self.sim.model.name
        if c.stalled:
            status.level = DiagnosticStatus.ERROR
            status.message = "step failing; the simulation is not advancing"
        elif c.trim_converged is False:
            status.level = DiagnosticStatus.WARN
            status.message = f"not trimmed: {c.trim_message}"
        elif self.recording is not None and self.recording.error:
            status.level = DiagnosticStatus.WARN
            status.message = f"recording failed: {self.recording.error}"
        elif c.failed_steps or sum(c.rejected.values()) or c.overruns or c.recoveries:
            status.level = DiagnosticStatus.WARN
            status.message = (
                f"{sum(c.rejected.values())} inputs refused, {c.failed_steps} failed steps, "
                f"{c.recoveries} returns to the last good flight, {c.overruns} overruns"
            )
        else:
            status.level = DiagnosticStatus.OK
            status.message = "finished" if self.finished else "stepping"
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        array_msg = DiagnosticArray()
        cv.set_stamp(array_msg.header, self.sim.time_s)
        array_msg.status = [status]
        self._send(self._pub_diagnostics, array_msg, self.sim.time_s)
        if self.recording is not None:
            self.recording.hand_over()


def main(argv: list[str] | None = None) -> int:
    """Run the node until SIGINT/SIGTERM (exit 0) or the end of ``duration_s`` (exit 0); a
    parameter refused at start exits 2 with the reason."""
    from rclpy.exceptions import ParameterException

    args = sys.argv if argv is None else argv
    # rclpy's own handlers shut the context down from inside the signal, so a step in
    # progress would publish on a dead context; ours only ask the loop below to stop.
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop_requested: list[int] = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda received, _frame: stop_requested.append(received))
    try:
        node = RotorSimNode()
    except (ParameterException, ValueError) as error:  # refused, or of the wrong type
        print(f"rotor-sim-node: {error}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok() and not node.finished and not stop_requested:
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()  # closes the recording
        rclpy.try_shutdown()
    print("\n".join(node.run_summary()), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
