"""The bridge double: a stand-in for a vehicle's own drivers, speaking only the topic contract.

``python -m uvms_bringup.bridge_double [options] [--ros-args ...]`` (``--help`` lists the
options) runs an independent simulator of the vehicle and arm (uvms_bringup.double_model: not the
plant's code path) in real time, on the wall clock (no /clock, use_sim_time false everywhere),
and behaves as two drivers would:

* ``odometry`` at ``--odometry-rate-hz``: the state sampled at its own instants, stamped with the
  sampling time, published ``--odometry-delay-s`` later (a DVL/EKF's latency);
* ``joint_states`` at ``--joint-states-rate-hz``: sampled at other instants (shifted by
  ``--joint-states-offset-s``), stamped with their own sampling time, effort = applied τ_q;
* Gaussian sensor noise on both (``--noise-*``, seeded by ``--seed``);
* the latest ``controller/wrench`` and ``controller/joint_effort`` are applied (zero-order hold,
  zero until the first command) ``--actuation-delay-s`` after they arrive, clipped to the box of
  double_model; a bad command message is refused with one line on stderr, the last good one held;
* ground truth ``plant/ee_pose`` at ``--ee-pose-rate-hz`` (0: none), stamped when sampled.

``--thruster-input force | pwm`` drives the vehicle per thruster instead, as a vehicle's ESC
driver would: ``controller/thrusters`` (std_msgs/Float64MultiArray, one value per thruster in
the description YAML's order) as forces [N] or as ESC PWM [us] mapped back to thrust by the
thrust curve (``--thrust-curve``, ThrustCurve.thrust: 0 N in the dead band), then to the body
wrench τ_v = B u by the double's own thruster matrix (double_model); controller/wrench is then
not read. ``--joint-effort-array`` reads the arm's command from ``controller/joint_effort_array``
(Float64MultiArray in joint order, the ros2_control form) instead of controller/joint_effort.

``--start-position-m X Y Z`` and ``--start-yaw-deg PSI`` put the vehicle elsewhere than the
scenario's initial state (map_ned position of the body origin [m], heading [deg]; the attitude
otherwise and the joints the scenario's), e.g. away from the start of its EE path.

The vehicle is held at its initial state (as by hand, before the loop takes over) until
the first command with a non-zero wrench arrives, which the controller's failsafe (zero wrench)
never sends; the sensors publish meanwhile. ``--no-hold`` integrates from the start instead.

The integrator steps at ``--rate-hz`` on absolute deadlines in its own thread (with
``--realtime-priority``, SCHED_FIFO when allowed for it, the executor's thread that takes the
commands and the middleware's threads: uvms_ros.scheduling); a late tick is caught up (several
steps at once) so that simulated time stays wall time, and counted as an overrun. Stamps are the
ROS system time of the sampling instant. Sampling instants fall on integrator ticks (the first
tick at or after each).

Faults for tests: ``--odometry-gap START DURATION`` publishes no odometry sampled in that window
[s after the start]; ``--nan-odometry-at T`` publishes one odometry with a NaN position (the first
sample at or after T). ``--duration-s`` ends the run (exit 0); SIGINT ends it too. At exit one
summary line goes to stdout (the ROS time of t = 0, ticks, overruns, messages published).

Start-up: DDS matches a new participant's writers with the readers already there, each end on
its own, sometimes only at a periodic discovery announcement: against this double, planner,
controller and recorder each first heard it 0 to 3.0 s after it started publishing (twelve
runs, NED and ENU alike), and what it published before was lost for them. ``--start-on-signal``
(uvms_bringup.double_rig) holds it, publishing nothing, until START_SIGNAL (SIGUSR1,
uvms_ros.process: sent once the readers report the double's topics matched) and until each of
its publishers has matched every subscription the graph lists for its topic (the writer's end);
its time 0 is then.

Messages cross the wire only through :func:`to_wire` and the ``*_from_wire`` functions (frames,
units, field layout). ``--frame-convention enu`` speaks REP-103 as mavros does: odometry of the
FLU body in an ENU world (``--world-frame``, ``--body-frame``, default odom and base_link), the
wrench read in FLU (msg_defs.convert.WireFrames); the nodes then need the same convention.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
import threading
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Final

import numpy as np
from builtin_interfaces.msg import Time

from msg_defs.convert import (
    CONVENTIONS,
    NED_WIRE,
    MessageError,
    WireFrames,
    array_from_msg,
    ee_pose_to_msg,
    joint_effort_from_msg,
    nanoseconds_to_stamp,
    state_to_messages,
    wrench_command_from_msg,
)
from msg_defs.topics import (
    EE_POSE,
    JOINT_EFFORT_ARRAY,
    JOINT_EFFORT_COMMAND,
    JOINT_STATES,
    ODOMETRY,
    THRUSTER_COMMAND,
    WRENCH_COMMAND,
)
from uvms_bringup.double_model import DoubleModel
from uvms_model.frames import quaternion_from_rotation_vector, quaternion_multiply
from uvms_model.state import UvmsState
from uvms_model.thrust_curve import (
    DEFAULT_CURVE,
    ThrustCurve,
    ThrustCurveError,
    load_thrust_curve,
    thrust_curve_path,
)

NODE_NAME: Final = "uvms_bridge_double"
NS: Final = 1_000_000_000
THRUSTER_INPUTS: Final = ("none", "force", "pwm")
PUBLISHED: Final = (ODOMETRY, JOINT_STATES, EE_POSE)  # the double's topics


@dataclass(frozen=True)
class Noise:
    """Standard deviations of the sensor noise (white, Gaussian)."""

    position_m: float = 0.0
    attitude_rad: float = 0.0
    velocity_m_s: float = 0.0
    angular_velocity_rad_s: float = 0.0
    joint_position_rad: float = 0.0
    joint_velocity_rad_s: float = 0.0


def build_parser() -> argparse.ArgumentParser:
    """The double's options (everything after ``--ros-args`` goes to ROS: remaps, namespace)."""
    parser = argparse.ArgumentParser(
        prog="python -m uvms_bringup.bridge_double",
        description=(
            "A vehicle+arm simulator that speaks only the topic contract, as a vehicle's drivers "
            "would: odometry and joint_states at their own rates, stamps and delay, with noise; "
            "applies controller/wrench and controller/joint_effort; publishes plant/ee_pose "
            "ground truth. Real time, wall clock."
        ),
        epilog="ROS arguments (remaps, namespace) follow --ros-args.",
    )
    add = parser.add_argument
    add("--scenario", default="paper_arc", help="initial state, current, payload (name or file)")
    add("--rate-hz", type=float, default=500.0, help="integration rate [Hz] (default 500)")
    add("--odometry-rate-hz", type=float, default=50.0, help="[Hz] (default 50)")
    add("--odometry-delay-s", type=float, default=0.02, help="sampling to publishing [s]")
    add("--joint-states-rate-hz", type=float, default=100.0, help="[Hz] (default 100)")
    add("--joint-states-offset-s", type=float, default=0.0037, help="sampling offset [s]")
    add("--joint-states-delay-s", type=float, default=0.0, help="sampling to publishing [s]")
    add("--ee-pose-rate-hz", type=float, default=100.0, help="ground truth rate [Hz], 0: none")
    add("--actuation-delay-s", type=float, default=0.0, help="command arrival to acting [s]")
    add("--no-disturbances", action="store_true", help="no current, no payload")
    add(
        "--no-hold",
        action="store_true",
        help="integrate from the start (default: hold the initial state until the first "
        "command with a non-zero wrench)",
    )
    add("--seed", type=int, default=0, help="noise seed")
    add("--noise-position-m", type=float, default=0.0)
    add("--noise-attitude-rad", type=float, default=0.0)
    add("--noise-velocity-m-s", type=float, default=0.0)
    add("--noise-angular-velocity-rad-s", type=float, default=0.0)
    add("--noise-joint-position-rad", type=float, default=0.0)
    add("--noise-joint-velocity-rad-s", type=float, default=0.0)
    add("--realtime-priority", type=int, default=0, help="SCHED_FIFO priority, 0: none")
    add("--duration-s", type=float, default=0.0, help="run length [s], 0: until SIGINT")
    add(
        "--odometry-gap",
        type=float,
        nargs=2,
        metavar=("START", "DURATION"),
        help="publish no odometry sampled in [START, START + DURATION) [s after the start]",
    )
    add("--nan-odometry-at", type=float, metavar="T", help="one NaN odometry at T [s]")
    add(
        "--thruster-input",
        choices=THRUSTER_INPUTS,
        default="none",
        help="none: apply controller/wrench; force, pwm: apply controller/thrusters as forces "
        "[N] or ESC PWM [us] per thruster (default none)",
    )
    add(
        "--thrust-curve",
        default=DEFAULT_CURVE,
        help="--thruster-input pwm: thrust-vs-PWM table, a file in config/description/ or a path",
    )
    add(
        "--joint-effort-array",
        action="store_true",
        help="apply controller/joint_effort_array (Float64MultiArray in joint order, as "
        "ros2_control's forward effort controllers take) instead of controller/joint_effort",
    )
    add(
        "--start-position-m",
        type=float,
        nargs=3,
        metavar=("X", "Y", "Z"),
        help="the vehicle's start in map_ned [m] (default: the scenario's)",
    )
    add("--start-yaw-deg", type=float, help="the vehicle's start heading [deg] (NED yaw)")
    add("--frame-convention", choices=CONVENTIONS, default="ned", help="frames on the wire")
    add(
        "--start-on-signal",
        action="store_true",
        help="publish nothing until SIGUSR1 and every subscription matched (module docstring)",
    )
    add("--world-frame", help="odometry frame_id (default: map_ned for ned, odom for enu)")
    add("--body-frame", help="body frame (default: base_link_fsd for ned, base_link for enu)")
    return parser


def checked_options(options: argparse.Namespace) -> str | None:
    """The one-line reason the options are unusable, or None."""
    for name in ("rate_hz", "odometry_rate_hz", "joint_states_rate_hz"):
        value = getattr(options, name)
        if not (math.isfinite(value) and value > 0):
            return f"--{name.replace('_', '-')}: {value} (must be > 0)"
    if not (math.isfinite(options.ee_pose_rate_hz) and options.ee_pose_rate_hz >= 0):
        return f"--ee-pose-rate-hz: {options.ee_pose_rate_hz} (must be >= 0)"
    start = [*(options.start_position_m or ()), options.start_yaw_deg or 0.0]
    if not all(math.isfinite(value) for value in start):
        return f"--start-position-m / --start-yaw-deg: {start} (must be finite)"
    for name in (
        "odometry_delay_s",
        "joint_states_offset_s",
        "joint_states_delay_s",
        "actuation_delay_s",
        "duration_s",
        *(f"noise_{key}" for key in Noise.__dataclass_fields__),
    ):
        value = getattr(options, name)
        if not (math.isfinite(value) and value >= 0):
            return f"--{name.replace('_', '-')}: {value} (must be finite and >= 0)"
    return None


# --- the message boundary ------------------------------------------------------------------------


def wire_frames_of(options: argparse.Namespace) -> WireFrames:
    """The double's frames on the wire (--frame-convention, --world-frame, --body-frame)."""
    enu = options.frame_convention == "enu"
    return WireFrames(
        options.frame_convention,
        options.world_frame or ("odom" if enu else NED_WIRE.world),
        options.body_frame or ("base_link" if enu else NED_WIRE.body),
    )


def to_wire(
    kind: str,
    sample: UvmsState,
    joint_names: Sequence[str],
    stamp: Time,
    effort: np.ndarray | None = None,
    frames: WireFrames = NED_WIRE,
) -> Any:
    """The message of ``kind`` (``odometry``, ``joint_states``) of a measured sample.

    ``frames``: the contract's (pose of base_link_fsd in map_ned, twist ν in FSD) or REP-103's."""
    odometry, joints = state_to_messages(sample, joint_names, stamp, effort, frames)
    return odometry if kind == ODOMETRY.name else joints


def wrench_from_wire(wrench: Any, frames: WireFrames = NED_WIRE) -> np.ndarray:
    """τ_v (6,) (FSD body wrench) [N, N m] of a ``controller/wrench`` message in ``frames``."""
    return wrench_command_from_msg(wrench, frames)


def thruster_wrench_from_wire(
    thrusters: Any, model: DoubleModel, curve: ThrustCurve | None
) -> np.ndarray:
    """τ_v = B u (6,) (FSD) [N, N m] of a ``controller/thrusters`` message: its values the
    forces u [N], or (``curve`` given) ESC PWM [us] through the curve's thrust(w), mapped by the
    model's own thrusters (DoubleModel.thruster_wrench)."""
    values = array_from_msg(thrusters, model.thruster_matrix.shape[1], THRUSTER_COMMAND.name)
    return model.thruster_wrench(values if curve is None else curve.thrust(values))


def joint_effort_from_wire(msg: Any, joint_names: Sequence[str], array: bool) -> np.ndarray:
    """τ_q (n,) [N m] of ``controller/joint_effort`` (by name) or, ``array``, of
    ``controller/joint_effort_array`` (Float64MultiArray in joint order)."""
    if array:
        return array_from_msg(msg, len(joint_names), JOINT_EFFORT_ARRAY.name)
    return joint_effort_from_msg(msg, joint_names)


def start_state(initial: UvmsState, options: argparse.Namespace) -> UvmsState:
    """The scenario's initial state with --start-position-m and --start-yaw-deg applied."""
    eta = initial.eta.copy()
    if options.start_position_m is not None:
        eta[:3] = options.start_position_m
    if options.start_yaw_deg is not None:
        eta[5] = math.radians(options.start_yaw_deg)
    return UvmsState.from_eta(eta, initial.q, initial.nu, initial.q_dot)


# --- sampling and noise --------------------------------------------------------------------------


def noisy_sample(model: DoubleModel, noise: Noise, rng: np.random.Generator) -> UvmsState:
    """The model's state with the sensor noise added (attitude noise as a small body rotation)."""
    n = model.n
    x, zeta = model.x, model.zeta
    rotation = rng.normal(0.0, noise.attitude_rad, 3)
    quat = quaternion_multiply(x[3:7], quaternion_from_rotation_vector(rotation))
    nu_noise = np.r_[
        rng.normal(0.0, noise.velocity_m_s, 3), rng.normal(0.0, noise.angular_velocity_rad_s, 3)
    ]
    return UvmsState(
        p=x[:3] + rng.normal(0.0, noise.position_m, 3),
        quat=quat / np.linalg.norm(quat),
        q=x[7:] + rng.normal(0.0, noise.joint_position_rad, n),
        nu=zeta[:6] + nu_noise,
        q_dot=zeta[6:] + rng.normal(0.0, noise.joint_velocity_rad_s, n),
    )


class Schedule:
    """Sampling instants k T + offset [ns since the start]: which tick samples, k counted."""

    def __init__(self, rate_hz: float, offset_s: float):
        self.period_ns = round(NS / rate_hz)
        self.next_ns = round(offset_s * NS)

    def due(self, t_ns: int) -> bool:
        """Whether the tick at t_ns takes a sample (then the next instant is set)."""
        if t_ns < self.next_ns:
            return False
        while self.next_ns <= t_ns:
            self.next_ns += self.period_ns
        return True


# --- the node ------------------------------------------------------------------------------------


class BridgeDouble:
    """The double's node, its integrator thread and its publishing (module docstring)."""

    def __init__(self, options: argparse.Namespace):
        from rclpy.node import Node

        from uvms_model.scenario import load_scenario, scenario_path
        from uvms_ros.endpoints import publisher, subscription

        scenario = load_scenario(scenario_path(options.scenario))
        quiet = options.no_disturbances
        self.model = DoubleModel.from_files(
            scenario.description.source,
            np.zeros(3) if quiet else np.asarray(scenario.current["velocity_ned_m_s"], float),
            0.0 if quiet else scenario.payload.mass_kg,
            0.0 if quiet else scenario.payload.volume_m3,
            scenario.description.tool_rotation,
        )
        start = start_state(scenario.initial_state, options)
        self.model.set_state(start.p, start.quat, start.q, start.nu, start.q_dot)
        self.curve: ThrustCurve | None = None
        if options.thruster_input != "none":
            self.model.driven_by_thrusters()
        if options.thruster_input == "pwm":
            self.curve = load_thrust_curve(thrust_curve_path(options.thrust_curve))
        self.options = options
        self.noise = Noise(
            **{key: getattr(options, f"noise_{key}") for key in Noise.__dataclass_fields__}
        )
        self.rng = np.random.default_rng(options.seed)
        self.frames = wire_frames_of(options)
        self.node = Node(NODE_NAME)
        self.publishers = {topic.name: publisher(self.node, topic) for topic in PUBLISHED}
        self._latest: dict[str, Any] = {}
        self._lock = threading.Lock()
        self._commands: deque[tuple[int, np.ndarray]] = deque()
        self._refusals = 0
        by_thrusters = options.thruster_input != "none"
        self._vehicle_topic = THRUSTER_COMMAND if by_thrusters else WRENCH_COMMAND
        self._joint_array = options.joint_effort_array
        self._joint_topic = JOINT_EFFORT_ARRAY if self._joint_array else JOINT_EFFORT_COMMAND
        for topic in (self._vehicle_topic, self._joint_topic):
            subscription(
                self.node, topic, lambda msg, name=topic.name: self._on_command(name, msg)
            )
        self.stop = threading.Event()
        self.ticks = self.overruns = 0
        self.started_ns: int | None = None  # the ROS time of t = 0 [ns]
        self.published = {name: 0 for name in self.publishers}
        self.error: str | None = None

    def _on_command(self, name: str, msg: Any) -> None:
        self._latest[name] = msg
        if len(self._latest) < 2:
            return
        vehicle = self._latest[self._vehicle_topic.name]
        joints = self._latest[self._joint_topic.name]
        try:
            if self._vehicle_topic is WRENCH_COMMAND:
                tau_v = wrench_from_wire(vehicle, self.frames)
            else:
                tau_v = thruster_wrench_from_wire(vehicle, self.model, self.curve)
            tau_q = joint_effort_from_wire(joints, self.model.joint_names, self._joint_array)
            tau = np.concatenate([tau_v, tau_q])
        except MessageError as error:
            self._refusals += 1
            if self._refusals == 1:
                print(
                    f"{NODE_NAME}: command refused (the last good one is held): {error}",
                    file=sys.stderr,
                )
            del self._latest[name]
            return
        with self._lock:
            self._commands.append((time.monotonic_ns(), tau))

    def _command(self, now_ns: int, current: np.ndarray) -> np.ndarray:
        """The newest command that has arrived at least the actuation delay before now_ns."""
        ready_ns = now_ns - round(self.options.actuation_delay_s * NS)
        with self._lock:
            while self._commands and self._commands[0][0] <= ready_ns:
                current = self._commands.popleft()[1]
        return current

    def unmatched(self) -> str | None:
        """The first of the double's topics whose publisher has not matched every subscription
        the graph lists (or has none listed), as one line; None: all matched."""
        for name, pub in self.publishers.items():
            listed = self.node.count_subscribers(name)
            matched = pub.get_subscription_count()
            if listed == 0 or matched < listed:
                return f"{name}: {matched} of {listed} subscriptions matched"
        return None

    def run(self) -> None:
        """The integrator loop on absolute deadlines (its own thread); sets ``stop`` at the end."""
        try:
            self._loop()
        except Exception as error:  # reported by main, one line
            self.error = f"{type(error).__name__}: {error}"
        finally:
            self.stop.set()

    def _loop(self) -> None:
        options, model = self.options, self.model
        dt_ns = round(NS / options.rate_hz)
        dt = dt_ns / NS
        odometry = Schedule(options.odometry_rate_hz, 0.0)
        joints = Schedule(options.joint_states_rate_hz, options.joint_states_offset_s)
        ee = Schedule(options.ee_pose_rate_hz, 0.0) if options.ee_pose_rate_hz > 0 else None
        gap = options.odometry_gap
        gap_ns = (round(gap[0] * NS), round((gap[0] + gap[1]) * NS)) if gap else None
        nan_ns = None if options.nan_odometry_at is None else round(options.nan_odometry_at * NS)
        end_ns = round(options.duration_s * NS) if options.duration_s > 0 else None
        delays = {
            ODOMETRY.name: round(options.odometry_delay_s * NS),
            JOINT_STATES.name: round(options.joint_states_delay_s * NS),
        }
        outbox: deque[tuple[int, str, Any]] = deque()
        tau = np.zeros(6 + model.n)
        holding = not options.no_hold
        mono0 = time.monotonic_ns()
        wall0 = self.started_ns = time.time_ns()
        t_ns = 0
        while not self.stop.is_set() and (end_ns is None or t_ns < end_ns):
            stamp = nanoseconds_to_stamp(wall0 + t_ns)
            if odometry.due(t_ns) and not (gap_ns and gap_ns[0] <= t_ns < gap_ns[1]):
                msg = to_wire(
                    ODOMETRY.name,
                    noisy_sample(model, self.noise, self.rng),
                    model.joint_names,
                    stamp,
                    frames=self.frames,
                )
                if nan_ns is not None and t_ns >= nan_ns:
                    msg.pose.pose.position.x = math.nan
                    nan_ns = None
                outbox.append((t_ns + delays[ODOMETRY.name], ODOMETRY.name, msg))
            if joints.due(t_ns):
                msg = to_wire(
                    JOINT_STATES.name,
                    noisy_sample(model, self.noise, self.rng),
                    model.joint_names,
                    stamp,
                    effort=model.saturate(tau)[6:],
                )
                outbox.append((t_ns + delays[JOINT_STATES.name], JOINT_STATES.name, msg))
            if ee is not None and ee.due(t_ns):
                p_ee, R_ee = model.ee_pose()
                outbox.append((t_ns, EE_POSE.name, ee_pose_to_msg(p_ee, R_ee, stamp)))
            self._send_due(outbox, t_ns)
            tau = self._command(mono0 + t_ns, tau)
            holding = holding and not np.any(tau[:6])
            if not holding:
                model.step(tau, dt)
            self.ticks += 1
            t_ns += dt_ns
            late_ns = time.monotonic_ns() - (mono0 + t_ns)
            if late_ns < 0:
                time.sleep(-late_ns / NS)
            elif late_ns > dt_ns:
                self.overruns += 1  # caught up by the next ticks without sleeping

    def _send_due(self, outbox: deque[tuple[int, str, Any]], t_ns: int) -> None:
        """Publish what is due by t_ns (the outbox is in due order for each topic)."""
        kept: deque[tuple[int, str, Any]] = deque()
        while outbox:
            due_ns, name, msg = outbox.popleft()
            if due_ns <= t_ns:
                self.publishers[name].publish(msg)
                self.published[name] += 1
            else:
                kept.append((due_ns, name, msg))
        outbox.extend(kept)

    def summary(self) -> str:
        counts = ", ".join(f"{name} {count}" for name, count in self.published.items())
        return (
            f"{NODE_NAME}: started at {self.started_ns} ns (ROS time), "
            f"{self.ticks} ticks at {self.options.rate_hz:g} Hz, "
            f"{self.overruns} overruns; published {counts}; {self._refusals} commands refused"
        )


def main(args: list[str] | None = None) -> int:
    """Run the double until --duration-s or SIGINT; exit 0, 2 on bad options, 1 on a failure."""
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.utilities import remove_ros_args

    from uvms_model.scenario import ScenarioError
    from uvms_ros.process import START_SIGNAL, on_request, shut_down_on_sigint
    from uvms_ros.scheduling import apply_scheduling

    argv = sys.argv if args is None else [sys.argv[0], *args]
    options = build_parser().parse_args(remove_ros_args(argv)[1:])
    reason = checked_options(options)
    if reason is not None:
        print(f"{NODE_NAME}: {reason}", file=sys.stderr)
        return 2
    shut_down_on_sigint()
    start = on_request(START_SIGNAL) if options.start_on_signal else None
    rclpy.init(args=argv)
    double: BridgeDouble | None = None
    try:
        double = BridgeDouble(options)
        executor = SingleThreadedExecutor()
        executor.add_node(double.node)
        for refusal in apply_scheduling(options.realtime_priority, ()):  # the thread inherits it
            print(f"{NODE_NAME}: {refusal}", file=sys.stderr)
        thread = threading.Thread(target=double.run, name="double", daemon=True)
        with contextlib.suppress(ExternalShutdownException):
            while start is not None and not (start.is_set() and double.unmatched() is None):
                executor.spin_once(timeout_sec=0.01)  # held (--start-on-signal)
            thread.start()
            while not double.stop.is_set() and rclpy.ok():
                executor.spin_once(timeout_sec=0.05)
        double.stop.set()
        if thread.ident is not None:  # not while held
            thread.join(timeout=2.0)
    except ThrustCurveError as error:
        print(f"{NODE_NAME}: --thrust-curve {options.thrust_curve}: {error}", file=sys.stderr)
        return 2
    except (ScenarioError, OSError) as error:
        print(f"{NODE_NAME}: --scenario {options.scenario}: {error}", file=sys.stderr)
        return 2
    finally:
        if double is not None:
            print(double.summary(), flush=True)
            double.node.destroy_node()
        with contextlib.suppress(Exception):
            rclpy.try_shutdown()
    if double is not None and double.error is not None:
        print(f"{NODE_NAME}: the integrator failed: {double.error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
