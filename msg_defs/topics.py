"""Every topic of the UVMS graph, defined once: name, type, QoS, frame ids (ARCHITECTURE.md 3).

Names are relative (``odometry``, ``planner/vehicle_reference``), so a namespace or a remap moves
the whole graph; only ``/clock`` and ``/diagnostics`` are absolute, as ROS tools expect them.

Frames (on the wire the model's own frames are used, not REP-103 ENU/FLU; the suffixes say so):

* ``map_ned`` (WORLD_FRAME): the world frame, x north, y east, z down [m].
* ``base_link_fsd`` (BODY_FRAME): the vehicle body, x forward, y starboard, z down, origin at the
  body origin of the description.

There is no end-effector frame id. ``plant/ee_pose`` is a PoseStamped in ``map_ned`` (a pose has no
child frame), and ``planner/ee_reference`` carries x_d as the pose and ẋ_d = [ṗ_d; ω_d] as the
twist, both vectors in ``map_ned`` axes (ṗ_d is the velocity of the EE point, not of the point at
the origin of ``map_ned``), so its child_frame_id is ``map_ned`` too. An ``ee_ned`` frame would
name a frame that no TF tree holds and whose orientation would contradict the pose R_d.

QoS: state, references, commands and internals are reliable, keep-last 10, volatile: in lockstep
every message is one step and none may be lost; a late joiner needs no history (the plant
re-publishes the initial state). ``/clock`` is reliable, keep-last 1, volatile: only the latest
time matters, and a reliable publisher also serves rclpy's and rclcpp's best-effort clock
subscriptions. ``/diagnostics`` uses the ROS default (reliable, keep-last 10, volatile).

The classification for a real vehicle: a bridge publishes BRIDGE_PUBLISHES (``odometry``,
``joint_states``) and consumes BRIDGE_SUBSCRIBES (``controller/wrench``,
``controller/joint_effort``); the SIM_ONLY topics (``/clock`` and ``plant/*``) exist only in
simulation, and nothing that must run against a real vehicle may depend on them.

OPTIONAL (the ground truth ``plant/ee_pose`` and ``plant/disturbance``, the planner's and the
controller's internals) is what the control loop does not read: a node publishes it every
``every`` control steps (the plant's ``ground_truth_every``, the planner's and the controller's
``internals_every``; :func:`published_at`), 1 (every step, the default: the article's runs) or
more for a lighter step (campaigns), 0 not at all (no publisher).

HARDWARE_COMMANDS (``controller/thrusters``, ``controller/joint_effort_array``) are optional
outputs of the controller for hardware drivers, std_msgs/Float64MultiArray (no header, no stamp):
they are not in TOPICS, the registry that the recorder and the analysis read (the recorder logs a
message at its stamp), and they carry nothing ``controller/wrench`` and
``controller/joint_effort`` do not. Reliable, keep-last 1 on both ends (``newest_only``): a
driver never gets a command from before a stall, re-sent or queued, whose age it cannot tell.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Final

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

WORLD_FRAME: Final = "map_ned"
BODY_FRAME: Final = "base_link_fsd"

# Keep-last depth of the state, reference, command and internals topics.
STREAM_DEPTH: Final = 10

# Keep-last depth of every publisher's history (Topic.publisher_qos). A reliable writer forgets a
# sample that a slow reader has not acknowledged yet once `depth` newer ones are written: with the
# stream depth of 10 a recorder starved of CPU for some 100 ms (two runs at a time on 2 cores)
# lost 5 to 19 whole steps of every topic. Readers keep the contract's depth: a late controller
# wants the newest state, not a backlog (the recorder reads with its own, deeper, queue).
PUBLISHER_DEPTH: Final = 1000


@dataclass(frozen=True)
class Topic:
    """One topic of the contract.

    name: relative topic name (absolute only for /clock and /diagnostics); msg_type: the Python
    message class; qos: the profile every publisher and subscriber uses (shared: do not mutate it);
    frame_id: the header.frame_id every message carries, None where there is no frame (joint
    arrays, time, diagnostics); description: the payload with units and frames; rate_hint: how
    often it is published; child_frame_id: Odometry's child_frame_id (None for other types).
    """

    name: str
    msg_type: type
    qos: QoSProfile = field(compare=False)
    frame_id: str | None
    description: str
    rate_hint: str
    child_frame_id: str | None = None
    newest_only: bool = False

    @property
    def publisher_qos(self) -> QoSProfile:
        """The profile of a publisher: ``qos`` with a PUBLISHER_DEPTH-deep history (keep-last 1
        for a ``newest_only`` topic)."""
        return QoSProfile(
            history=self.qos.history,
            depth=self.qos.depth if self.newest_only else max(self.qos.depth, PUBLISHER_DEPTH),
            reliability=self.qos.reliability,
            durability=self.qos.durability,
        )

    @property
    def latest_qos(self) -> QoSProfile:
        """The profile of a real-time input: the newest sample only (keep-last 1), best effort.

        In real time a late state is worth nothing, so no backlog may build up in a node that
        falls behind; best effort matches reliable and best-effort publishers alike (drivers
        often publish sensor data best effort).
        """
        return QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=1,
            reliability=ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.VOLATILE,
        )


def _stream_qos() -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=STREAM_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


def _newest_only_qos() -> QoSProfile:
    """Reliable (reliable and best-effort subscriptions match), keep-last 1, volatile: /clock
    and the unstamped command arrays, where only the newest sample is worth anything."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


def _diagnostics_qos() -> QoSProfile:
    return QoSProfile(depth=10)


_EVERY_STEP: Final = "once per control step (lockstep: stamped t_k of the step)"

CLOCK: Final = Topic(
    name="/clock",
    msg_type=Clock,
    qos=_newest_only_qos(),
    frame_id=None,
    description="simulated time t_k [s] (plant -> all, sim time only)",
    rate_hint="once per plant step",
)
ODOMETRY: Final = Topic(
    name="odometry",
    msg_type=Odometry,
    qos=_stream_qos(),
    frame_id=WORLD_FRAME,
    child_frame_id=BODY_FRAME,
    description=(
        "measured vehicle pose (p [m], R_B^I as quaternion xyzw) of base_link_fsd in map_ned; "
        "twist = body velocity ν = [u v w p q r] [m/s, rad/s] in base_link_fsd "
        "(plant or bridge -> planner, controller)"
    ),
    rate_hint=_EVERY_STEP,
)
JOINT_STATES: Final = Topic(
    name="joint_states",
    msg_type=JointState,
    qos=_stream_qos(),
    frame_id=None,
    description=(
        "measured arm joints by name: position q [rad], velocity q̇ [rad/s], effort = applied "
        "τ_q [N m] or empty (plant or bridge -> planner, controller)"
    ),
    rate_hint=_EVERY_STEP,
)
VEHICLE_REFERENCE: Final = Topic(
    name="planner/vehicle_reference",
    msg_type=Odometry,
    qos=_stream_qos(),
    frame_id=WORLD_FRAME,
    child_frame_id=BODY_FRAME,
    description=(
        "reference vehicle pose η_r (p_r [m], quat_r xyzw) in map_ned; twist = reference body "
        "velocity ν_r [m/s, rad/s] in base_link_fsd (planner -> controller)"
    ),
    rate_hint=_EVERY_STEP,
)
JOINT_REFERENCE: Final = Topic(
    name="planner/joint_reference",
    msg_type=JointState,
    qos=_stream_qos(),
    frame_id=None,
    description=(
        "reference arm joints by name: position q_r [rad], velocity q̇_r [rad/s], effort empty "
        "(planner -> controller)"
    ),
    rate_hint=_EVERY_STEP,
)
EE_REFERENCE: Final = Topic(
    name="planner/ee_reference",
    msg_type=Odometry,
    qos=_stream_qos(),
    frame_id=WORLD_FRAME,
    child_frame_id=WORLD_FRAME,
    description=(
        "desired EE pose x_d (p_d [m], R_d as quaternion xyzw) in map_ned; twist = ẋ_d = "
        "[ṗ_d [m/s]; ω_d [rad/s]] of the EE, both in map_ned axes (planner -> controller)"
    ),
    rate_hint=_EVERY_STEP,
)
WRENCH_COMMAND: Final = Topic(
    name="controller/wrench",
    msg_type=WrenchStamped,
    qos=_stream_qos(),
    frame_id=BODY_FRAME,
    description=(
        "body wrench command τ_v = [X Y Z [N]; K M N [N m]] about the body origin, in "
        "base_link_fsd (controller -> plant or bridge)"
    ),
    rate_hint=_EVERY_STEP,
)
JOINT_EFFORT_COMMAND: Final = Topic(
    name="controller/joint_effort",
    msg_type=JointState,
    qos=_stream_qos(),
    frame_id=None,
    description=(
        "joint torque command τ_q [N m] by joint name in effort; position and velocity empty "
        "(controller -> plant or bridge)"
    ),
    rate_hint=_EVERY_STEP,
)
EE_POSE: Final = Topic(
    name="plant/ee_pose",
    msg_type=PoseStamped,
    qos=_stream_qos(),
    frame_id=WORLD_FRAME,
    description="ground-truth EE pose (p_ee [m], R_ee as quaternion xyzw) in map_ned (analysis)",
    rate_hint=_EVERY_STEP,
)
DISTURBANCE: Final = Topic(
    name="plant/disturbance",
    msg_type=WrenchStamped,
    qos=_stream_qos(),
    frame_id=BODY_FRAME,
    description=(
        "ground-truth disturbance wrench on the vehicle (current, payload) [N, N m] about the "
        "body origin, in base_link_fsd (analysis)"
    ),
    rate_hint=_EVERY_STEP,
)
THRUSTERS: Final = Topic(
    name="plant/thrusters",
    msg_type=JointState,
    qos=_stream_qos(),
    frame_id=None,
    description=(
        "per-thruster force u [N] after allocation and saturation, by thruster name in effort; "
        "position and velocity empty (analysis)"
    ),
    rate_hint=_EVERY_STEP,
)
DIAGNOSTICS: Final = Topic(
    name="/diagnostics",
    msg_type=DiagnosticArray,
    qos=_diagnostics_qos(),
    frame_id=None,
    description="node health: OK / WARN / ERROR / STALE with reasons (every node)",
    rate_hint="about 1 Hz, and on every change of level",
)
PLANNER_INTERNALS: Final = Topic(
    name="planner/internals",
    msg_type=JointState,
    qos=_stream_qos(),
    frame_id=None,
    description=(
        "named values of the planner (fuzzy memberships, rule activations, α_JL, α_VA, β, "
        "secondary-task errors): value names in name, values in position (SI units)"
    ),
    rate_hint=_EVERY_STEP,
)
CONTROLLER_INTERNALS: Final = Topic(
    name="controller/internals",
    msg_type=JointState,
    qos=_stream_qos(),
    frame_id=None,
    description=(
        "named values of the controller (sliding variable s, tracking errors, saturation flags): "
        "value names in name, values in position (SI units)"
    ),
    rate_hint=_EVERY_STEP,
)
THRUSTER_COMMAND: Final = Topic(
    name="controller/thrusters",
    msg_type=Float64MultiArray,
    qos=_newest_only_qos(),
    frame_id=None,
    description=(
        "per-thruster command in the description's thruster order: τ_v allocated with saturation "
        "(uvms_model.thrusters), forces u [N] (thruster_output: force) or ESC PWM [us] through "
        "the thrust curve (thruster_output: pwm, neutral 1500 us) (controller, or uvms_allocator "
        "from controller/wrench, -> thruster driver)"
    ),
    rate_hint="with controller/wrench",
    newest_only=True,
)
JOINT_EFFORT_ARRAY: Final = Topic(
    name="controller/joint_effort_array",
    msg_type=Float64MultiArray,
    qos=_newest_only_qos(),
    frame_id=None,
    description=(
        "joint torque command τ_q [N m] in the description's joint order, for ros2_control's "
        "forward effort controllers (controller -> arm driver)"
    ),
    rate_hint="with controller/joint_effort",
    newest_only=True,
)

HARDWARE_COMMANDS: Final[Mapping[str, Topic]] = MappingProxyType(
    {topic.name: topic for topic in (THRUSTER_COMMAND, JOINT_EFFORT_ARRAY)}
)
"""The controller's optional unstamped outputs for hardware drivers (module docstring)."""

TOPICS: Final[Mapping[str, Topic]] = MappingProxyType(
    {
        topic.name: topic
        for topic in (
            CLOCK,
            ODOMETRY,
            JOINT_STATES,
            VEHICLE_REFERENCE,
            JOINT_REFERENCE,
            EE_REFERENCE,
            WRENCH_COMMAND,
            JOINT_EFFORT_COMMAND,
            EE_POSE,
            DISTURBANCE,
            THRUSTERS,
            DIAGNOSTICS,
            PLANNER_INTERNALS,
            CONTROLLER_INTERNALS,
        )
    }
)
"""Every topic of the graph by name (the registry the nodes, the recorder and the analysis use)."""

BRIDGE_PUBLISHES: Final = frozenset({ODOMETRY.name, JOINT_STATES.name})
"""What a real vehicle bridge publishes in place of the plant."""
BRIDGE_SUBSCRIBES: Final = frozenset({WRENCH_COMMAND.name, JOINT_EFFORT_COMMAND.name})
"""What a real vehicle bridge consumes in place of the plant."""
BRIDGE_TOPICS: Final = BRIDGE_PUBLISHES | BRIDGE_SUBSCRIBES
"""The whole interface between the graph and a vehicle, simulated or real."""
SIM_ONLY: Final = frozenset({CLOCK.name, EE_POSE.name, DISTURBANCE.name, THRUSTERS.name})
"""Topics that exist only in simulation (a real vehicle has no ground truth and no sim time)."""
GROUND_TRUTH: Final = (EE_POSE, DISTURBANCE)
"""The plant's ground truth (its ``ground_truth_every``)."""
INTERNALS: Final = (PLANNER_INTERNALS, CONTROLLER_INTERNALS)
"""The planner's and the controller's internals (their ``internals_every``)."""
OPTIONAL: Final = frozenset(topic.name for topic in (*GROUND_TRUTH, *INTERNALS))
"""The topics no node of the control loop reads (module docstring)."""


def published_at(k: int, every: int) -> bool:
    """Whether an OPTIONAL topic published every ``every`` control steps (0: never) has a message
    at step k (k = t_k / control period, from 0): k = 0, every, 2 every, ..."""
    return every > 0 and k % every == 0


def last_published_step(steps: int, every: int) -> int | None:
    """The last of steps 0 .. ``steps`` at which such a topic is published (None: never)."""
    return None if every <= 0 else steps - steps % every


def type_name(topic: Topic) -> str:
    """The ROS 2 type name of the topic's messages, e.g. ``"nav_msgs/msg/Odometry"``."""
    package = topic.msg_type.__module__.split(".", 1)[0]
    return f"{package}/msg/{topic.msg_type.__name__}"
