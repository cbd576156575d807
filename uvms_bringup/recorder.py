"""MCAP recorder node of the UVMS graph (ARCHITECTURE.md 5): the contract topics into a bag.

``uvms_recorder --ros-args -p output:=out/run/bag [-p topics:=[...]] [-p scenario:=paper_arc]
[-p parameters_file:=params.yaml]`` subscribes to every topic of msg_defs.TOPICS (or the listed
ones) as raw CDR bytes, each with its contract QoS (its reliability and durability; the keep-last
queue is deeper, RECORD_DEPTH, so that a recorder behind for a moment loses nothing), and writes
a rosbag2 folder (metadata.yaml, version 9) holding one MCAP file, with the ``mcap`` package's
Writer (:class:`BagWriter`).

What is stored:

* every message once, as received (serialized bytes untouched). Its bag timestamp (MCAP log and
  publish time) is the message's own stamp: ``header.stamp`` (all contract types but Clock) or
  ``clock`` (/clock), i.e. simulated time in a sim-time graph. No receive time is stored in the
  bag, so two lockstep runs give the same bag contents; the optional ``receive_times`` file
  (parameter) keeps the recorder's receive time of each message for timing analysis only.
* a repeat, a message whose bytes equal the previous message of its topic (the plant re-publishes
  the initial state until the first command arrives, and whoever answers it may answer twice), is
  recorded once; how many were dropped per topic goes into the ``recorder`` metadata entry.
* per topic (connection): the type, its type description hash and message definition, and the
  offered QoS profiles of the publishers known when the first message arrived (rosbag2 YAML
  format; the contract profile when the graph reports none).
* for Foxglove's 3D panel (uvms_bringup.visual): ``/robot_description`` (the URDF with visuals,
  once), ``/tf_static`` (a viewing frame above map_ned, once) and ``/tf`` (the link transforms of
  the recorded state by the model's kinematics, at 20 Hz of stamps), written by the recorder
  itself; config/foxglove/uvms_layout.json is a layout for these bags.
* rosbag2 ``custom_data`` (metadata.yaml and the MCAP ``rosbag2`` metadata record), all strings:
  ``scenario`` (the scenario YAML with ``extends`` resolved, loadable by load_scenario),
  ``scenario_file`` (the file as given), ``scenario_name``, ``parameters`` (the ROS parameter YAML
  of the run's nodes, from ``parameters_file`` as it reads on close, else this node's own
  parameters), ``git_revision`` (``<sha>[-dirty]`` of the source tree, or the ``git_revision``
  parameter) and ``recorder`` (YAML: namespace, topics, message and repeat counts).

Chunks: messages are gathered in MCAP chunks (zstd-compressed unless ``compression:=none``) that
are closed and flushed to the file every ``chunk_interval_s`` of wall time or ``chunk_kib`` of
data, so a killed recorder loses at most its last chunk (the file then lacks its summary and
metadata.yaml: uvms_analysis.salvage.recover_bag rebuilds them from the complete chunks).

Every signal that would end the process and that it can catch (STOP_SIGNALS: SIGINT, SIGTERM,
SIGHUP, SIGQUIT, SIGUSR1, ...) stops the recording: the recorder logs which one, keeps taking
messages until none has arrived for a short quiet period (the queues drain), closes the bag and
exits 0. Not caught: SIGKILL and SIGSTOP (they cannot be), the signals of a fault in the process
(SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGABRT, SIGSYS, SIGTRAP: its state cannot be trusted to write
on), and SIGPIPE and SIGXFSZ, which Python ignores (a write fails with an error instead). A bag
that cannot be written (a full disk) stops the recorder with one line and exit 1, the file left
as it is.
The node reports on /diagnostics (about 1 Hz, and at once when a topic gets its first message or
its matched publishers change): messages so far and, per topic, the publishers it is matched with
(``matched <topic>``), the messages received, repeats included (``received <topic>``), and the
newest stamp received [ns] (``last_stamp <topic>``, once there is one); a matched subscription
alone does not prove that the publisher sends to it (DDS matches the two ends separately), a
received message does. The runner uses them to start the graph in a safe order and, at the end
of a lockstep run, to stop planner and controller only once the recorder has their last step.
"""

from __future__ import annotations

import contextlib
import signal
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, Final

import yaml
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability
from rosbags.interfaces import QosTime as RosbagsTime
from rosbags.typesys import Stores, get_typestore

from msg_defs.topics import DIAGNOSTICS, TOPICS, type_name
from uvms_bringup.visual import VisualStream
from uvms_ros.security import refuse_security_request

NODE_NAME: Final = "uvms_recorder"

# custom_data keys (rosbag2 metadata, all values are strings)
SCENARIO_KEY: Final = "scenario"
SCENARIO_FILE_KEY: Final = "scenario_file"
SCENARIO_NAME_KEY: Final = "scenario_name"
PARAMETERS_KEY: Final = "parameters"
GIT_REVISION_KEY: Final = "git_revision"
RECORDER_KEY: Final = "recorder"

DEFAULT_CHUNK_KIB: Final = 512
DEFAULT_CHUNK_INTERVAL_S: Final = 1.0
# After SIGINT/SIGTERM: stop once no message arrived for QUIET_S, at the latest after DRAIN_MAX_S.
QUIET_S: Final = 0.3
DRAIN_MAX_S: Final = 5.0
STATUS_PERIOD_S: Final = 1.0
MATCH_CHECK_S: Final = 0.05
# Keep-last depth of the recorder's subscriptions: the contract's reliability and durability, but
# a deep queue, so that a recorder falling behind for a moment (the graph does not wait for it)
# loses nothing; /clock's contract depth of 1 would drop every message not taken at once.
RECORD_DEPTH: Final = 1000
# Signals that stop the recording, the bag closed (Ctrl-C, kill, a closed terminal, and every
# other one whose default action would end the recorder without metadata.yaml), where they exist.
STOP_SIGNALS: Final = tuple(
    getattr(signal, name)
    for name in (
        "SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT", "SIGUSR1", "SIGUSR2", "SIGALRM", "SIGVTALRM",
        "SIGPROF", "SIGXCPU", "SIGPWR", "SIGSTKFLT", "SIGIO",
    )
    if hasattr(signal, name)
)  # fmt: skip

_SOURCE_ROOT: Final = Path(__file__).resolve().parent.parent
_NANOSECONDS_PER_SECOND: Final = 1_000_000_000


class RecorderError(RuntimeError):
    """The recorder cannot start or write (bad parameter, existing output, disk error)."""


# --- what goes into the bag ----------------------------------------------------------------------


def message_stamp_ns(data: bytes | memoryview) -> int | None:
    """The stamp [ns] of a serialized contract message, None if it is too short to have one.

    Every contract type starts with a builtin_interfaces/Time (``header.stamp``, or ``clock`` of
    rosgraph_msgs/Clock), which CDR puts right after the 4-byte encapsulation header: int32 sec,
    uint32 nanosec, in the byte order the encapsulation names.
    """
    if len(data) < 12:
        return None
    order = "<" if data[1] == 1 else ">"
    sec, nanosec = struct.unpack_from(f"{order}iI", data, 4)
    return sec * _NANOSECONDS_PER_SECOND + nanosec


def git_revision(root: Path = _SOURCE_ROOT) -> str:
    """``<sha>`` of the git checkout at ``root`` (``-dirty`` appended if it has changes), else
    ``unknown`` (an installed package, or no git)."""
    try:
        sha = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        status = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return f"{sha}-dirty" if status else sha


def scenario_metadata(name_or_path: str) -> dict[str, str]:
    """custom_data entries of a scenario: the resolved YAML, the file as given, the name.

    Raises RecorderError when the scenario does not load.
    """
    from uvms_model.scenario import ScenarioError, load_scenario, scenario_path

    path = scenario_path(name_or_path)
    try:
        scenario = load_scenario(path)
        text = Path(path).read_text()
    except (ScenarioError, OSError) as error:
        raise RecorderError(f"parameter 'scenario': {error}") from None
    resolved = yaml.safe_dump(dict(scenario.raw), sort_keys=False)
    return {SCENARIO_KEY: resolved, SCENARIO_FILE_KEY: text, SCENARIO_NAME_KEY: scenario.name}


def _rosbags_time(duration_ns: int) -> RosbagsTime:
    sec, nsec = divmod(int(duration_ns), _NANOSECONDS_PER_SECOND)
    return RosbagsTime(sec, nsec)


def rosbags_qos(profile: QoSProfile) -> Qos:
    """The rosbags Qos (what rosbag2 writes as offered_qos_profiles) of an rclpy QoSProfile."""
    return Qos(
        history=QosHistory[profile.history.name],
        depth=int(profile.depth),
        reliability=QosReliability[profile.reliability.name],
        durability=QosDurability[profile.durability.name],
        deadline=_rosbags_time(profile.deadline.nanoseconds),
        lifespan=_rosbags_time(profile.lifespan.nanoseconds),
        liveliness=QosLiveliness[profile.liveliness.name],
        liveliness_lease_duration=_rosbags_time(profile.liveliness_lease_duration.nanoseconds),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


# --- the bag -------------------------------------------------------------------------------------


def qos_metadata(profiles: Sequence[Qos]) -> list[dict[str, Any]]:
    """Offered QoS profiles as rosbag2 version 9 writes them (metadata.yaml, MCAP channels)."""

    def duration(value: RosbagsTime) -> dict[str, int]:
        return {"sec": int(value.sec), "nsec": int(value.nsec)}

    return [
        {
            "history": qos.history.name.lower(),
            "depth": int(qos.depth),
            "reliability": qos.reliability.name.lower(),
            "durability": qos.durability.name.lower(),
            "deadline": duration(qos.deadline),
            "lifespan": duration(qos.lifespan),
            "liveliness": qos.liveliness.name.lower(),
            "liveliness_lease_duration": duration(qos.liveliness_lease_duration),
            "avoid_ros_namespace_conventions": bool(qos.avoid_ros_namespace_conventions),
        }
        for qos in profiles
    ]


@dataclass
class _Channel:
    """A topic of the bag: its MCAP channel and what metadata.yaml says of it."""

    channel_id: int
    msgtype: str
    type_hash: str
    offered_qos: list[dict[str, Any]]


class BagWriter:
    """One rosbag2 MCAP bag (version 9): channels by topic name, repeats dropped, counts kept.

    Written with the ``mcap`` package's public Writer; metadata.yaml (rosbag2 version 9) is
    written here on close. Chunks: a chunk is closed and the file flushed (``Writer.flush``) once
    its messages hold ``chunk_kib`` of data, or it is ``chunk_interval_s`` old
    (:meth:`close_chunk_if_old`, called by a timer), so a killed recorder loses at most its open
    chunk.

    ``open()`` creates the folder (it must not exist); :meth:`add_topic` registers a topic (its
    message definition from the Jazzy typestore, or given: a type the contract does not hold);
    ``write`` records a message unless it repeats the previous one of its topic;
    ``close(custom_data)`` writes the last chunk, the summary and metadata.yaml. Not
    thread-safe: call it from one thread.
    """

    def __init__(
        self,
        path: Path,
        *,
        compress: bool = True,
        chunk_kib: int = DEFAULT_CHUNK_KIB,
        chunk_interval_s: float = DEFAULT_CHUNK_INTERVAL_S,
    ):
        self.path = Path(path)
        self.file = self.path / f"{self.path.name}.mcap"
        self._compression = CompressionType.ZSTD if compress else CompressionType.NONE
        self._chunk_bytes, self._chunk_interval_s = chunk_kib * 1024, chunk_interval_s
        self._typestore = get_typestore(Stores.ROS2_JAZZY)
        self._stream: IO[bytes] | None = None
        self._writer: McapWriter | None = None
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, _Channel] = {}
        self._last: dict[str, bytes] = {}
        self.counts: dict[str, int] = {}
        self.repeats: dict[str, int] = {}
        self._stamps: tuple[int, int] | None = None  # (first, last) [ns]
        self._chunk_data = 0  # message bytes in the open chunk
        self._chunk_opened: float | None = None

    def open(self) -> None:
        """Create the bag folder and its MCAP file (RecorderError when it exists)."""
        if self.path.exists():
            raise RecorderError(
                f"cannot create the bag: {self.path} exists already, not overwriting."
            )
        try:
            self.path.mkdir(parents=True)
            self._stream = self.file.open("xb")
        except OSError as error:
            raise RecorderError(f"cannot create the bag: {error}") from None
        # Chunks are closed by flush() only (chunk_size: never by the writer itself).
        self._writer = McapWriter(self._stream, chunk_size=2**62, compression=self._compression)
        self._writer.start(profile="ros2", library=NODE_NAME)
        self._stream.flush()

    def has_topic(self, topic: str) -> bool:
        return topic in self._channels

    def add_topic(
        self,
        topic: str,
        msgtype: str,
        offered_qos: Sequence[Qos],
        *,
        msgdef: str | None = None,
        type_hash: str | None = None,
    ) -> None:
        """A channel for ``topic`` (absolute name) of ``msgtype`` (``pkg/msg/Type``).

        msgdef: the message definition text (ros2msg, dependencies included as rosbag2 writes
        them), with its type_hash (``RIHS01_...``); both default to the Jazzy typestore's.
        """
        assert self._writer is not None, "the bag is not open"
        if msgdef is None or type_hash is None:
            msgdef, _ = self._typestore.generate_msgdef(msgtype, ros_version=2)
            type_hash = self._typestore.hash_rihs01(msgtype)
        schema = self._schemas.get(msgtype)
        if schema is None:
            schema = self._writer.register_schema(msgtype, "ros2msg", msgdef.encode())
            self._schemas[msgtype] = schema
        offered = qos_metadata(offered_qos)
        channel = self._writer.register_channel(
            topic,
            "cdr",
            schema,
            {"offered_qos_profiles": yaml.safe_dump(offered, sort_keys=False).strip()},
        )
        self._channels[topic] = _Channel(channel, msgtype, type_hash, offered)
        self.counts[topic] = 0
        self.repeats[topic] = 0

    def write(self, topic: str, timestamp_ns: int, data: bytes) -> bool:
        """Record one message of an added topic; False (not recorded) when it is a repeat."""
        assert self._writer is not None, "the bag is not open"
        if self._last.get(topic) == data:
            self.repeats[topic] += 1
            return False
        self._last[topic] = data
        if self._chunk_opened is None:
            self._chunk_opened = time.monotonic()
        channel = self._channels[topic].channel_id
        self._writer.add_message(channel, timestamp_ns, data, timestamp_ns)
        self.counts[topic] += 1
        first, last = self._stamps or (timestamp_ns, timestamp_ns)
        self._stamps = (min(first, timestamp_ns), max(last, timestamp_ns))
        self._chunk_data += len(data)
        if self._chunk_data >= self._chunk_bytes:
            self.close_chunk()
        return True

    def close_chunk(self) -> None:
        """Close the open chunk and flush the file (what a killed recorder keeps)."""
        if self._writer is not None and self._chunk_opened is not None:
            self._chunk_opened, self._chunk_data = None, 0
            self._writer.flush()

    def close_chunk_if_old(self) -> None:
        """Close the open chunk when it is older than chunk_interval_s (called by a timer)."""
        opened = self._chunk_opened
        if opened is not None and time.monotonic() - opened >= self._chunk_interval_s:
            self.close_chunk()

    def close(self, custom_data: dict[str, str]) -> None:
        """Write the last chunk, the MCAP summary and metadata.yaml with ``custom_data``."""
        writer, stream = self._writer, self._stream
        if writer is None or stream is None:
            return
        self._writer = self._stream = None
        information = self._information(custom_data)
        try:
            writer.add_metadata(
                "rosbag2",
                {"serialized_metadata": yaml.safe_dump(information, sort_keys=False).strip()},
            )
            writer.finish()
        finally:
            stream.close()
        metadata = self.path / "metadata.yaml"
        staging = metadata.with_suffix(".yaml.tmp")
        try:
            staging.write_text(
                yaml.safe_dump({"rosbag2_bagfile_information": information}, sort_keys=False)
            )
            staging.replace(metadata)
        finally:
            staging.unlink(missing_ok=True)

    def abandon(self) -> None:
        """Close the file as it is, without summary or metadata.yaml (after a write error)."""
        stream, self._writer, self._stream = self._stream, None, None
        if stream is not None:
            with contextlib.suppress(OSError):
                stream.close()

    def _information(self, custom_data: dict[str, str]) -> dict[str, Any]:
        """The ``rosbag2_bagfile_information`` of metadata.yaml (version 9)."""
        first, last = self._stamps or (0, 0)
        total = sum(self.counts.values())
        span = {
            "starting_time": {"nanoseconds_since_epoch": first},
            "duration": {"nanoseconds": last - first},
        }
        return {
            "version": 9,
            "storage_identifier": "mcap",
            "relative_file_paths": [self.file.name],
            **span,
            "message_count": total,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": topic,
                        "type": channel.msgtype,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": channel.offered_qos,
                        "type_description_hash": channel.type_hash,
                    },
                    "message_count": self.counts[topic],
                }
                for topic, channel in self._channels.items()
            ],
            "compression_format": "",
            "compression_mode": "",
            "files": [{"path": self.file.name, **span, "message_count": total}],
            "custom_data": dict(custom_data) or None,
            "ros_distro": "jazzy",
        }


# --- the node ------------------------------------------------------------------------------------


def _descriptor(description: str, kind: int) -> ParameterDescriptor:
    return ParameterDescriptor(description=description, type=kind, read_only=True)


class RecorderNode(Node):
    """Records the contract topics into a rosbag2 MCAP bag until asked to stop."""

    def __init__(self, **kwargs: Any):
        super().__init__(NODE_NAME, **kwargs)
        string, strings = ParameterType.PARAMETER_STRING, ParameterType.PARAMETER_STRING_ARRAY
        declare = self.declare_parameter
        output = declare(
            "output", "", _descriptor("bag folder to create (must not exist)", string)
        )
        topics = declare(
            "topics",
            list(TOPICS),
            _descriptor("contract topics to record (default: all of msg_defs.TOPICS)", strings),
        )
        scenario = declare(
            "scenario", "", _descriptor("scenario file or name, stored in the bag", string)
        )
        parameters_file = declare(
            "parameters_file",
            "",
            _descriptor("ROS parameter YAML of the run's nodes, stored in the bag", string),
        )
        revision = declare(
            "git_revision", "", _descriptor("git revision to store (default: detected)", string)
        )
        compression = declare(
            "compression", "zstd", _descriptor("chunk compression: zstd or none", string)
        )
        chunk_kib = declare(
            "chunk_kib",
            DEFAULT_CHUNK_KIB,
            _descriptor("close an MCAP chunk at this size [KiB]", ParameterType.PARAMETER_INTEGER),
        )
        chunk_interval = declare(
            "chunk_interval_s",
            DEFAULT_CHUNK_INTERVAL_S,
            _descriptor(
                "close an MCAP chunk at this age [s of wall time]", ParameterType.PARAMETER_DOUBLE
            ),
        )
        receive_times = declare(
            "receive_times",
            "",
            _descriptor(
                "optional CSV file of (topic, stamp_ns, receive_ns monotonic, recorded) per "
                "message, for timing analysis",
                string,
            ),
        )

        self._output = Path(output.value)
        if not output.value:
            raise RecorderError("parameter 'output' (the bag folder) is required")
        unknown = [name for name in topics.value if name not in TOPICS]
        if unknown:
            raise RecorderError(
                f"parameter 'topics': {unknown} not in the contract (msg_defs.TOPICS: "
                f"{', '.join(TOPICS)})"
            )
        if compression.value not in ("zstd", "none"):
            raise RecorderError(
                f"parameter 'compression': {compression.value!r}, expected zstd or none"
            )
        if chunk_kib.value <= 0 or chunk_interval.value <= 0:
            raise RecorderError("parameters 'chunk_kib' and 'chunk_interval_s' must be positive")

        self._custom: dict[str, str] = {}
        if scenario.value:
            self._custom.update(scenario_metadata(scenario.value))
        self._visual = _visual_stream(scenario.value)
        self._parameters_file = Path(parameters_file.value) if parameters_file.value else None
        if self._parameters_file is not None:
            # Read now to fail early, and again on close: a runner may complete it meanwhile
            # (it asks the nodes for their parameters once they are up).
            try:
                self._custom[PARAMETERS_KEY] = self._parameters_file.read_text()
            except OSError as error:
                raise RecorderError(f"parameter 'parameters_file': {error}") from None
        else:
            self._custom[PARAMETERS_KEY] = yaml.safe_dump(
                {NODE_NAME: {"ros__parameters": self._own_parameters()}}, sort_keys=False
            )
        self._custom[GIT_REVISION_KEY] = revision.value or git_revision()

        self._bag = BagWriter(
            self._output,
            compress=compression.value == "zstd",
            chunk_kib=chunk_kib.value,
            chunk_interval_s=chunk_interval.value,
        )
        self._bag.open()
        self._receive_path = Path(receive_times.value) if receive_times.value else None
        self._receive_rows: list[tuple[str, int, int, int]] = []
        self.last_message_monotonic = time.monotonic()
        self._recorded_topics = [TOPICS[name] for name in topics.value]
        self._raw_subscriptions = {}
        for topic in self._recorded_topics:
            absolute = self.resolve_topic_name(topic.name)
            self._raw_subscriptions[absolute] = self.create_subscription(
                topic.msg_type,
                topic.name,
                lambda data, topic=topic, absolute=absolute: self._on_message(
                    topic, absolute, data
                ),
                _recording_qos(topic.qos),
                raw=True,
                # no default QoS-event handlers: each costs Python time in every wait (endpoints)
                event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False),
            )
        steady = _steady_clock()
        self._chunk_timer = self.create_timer(0.1, self._bag.close_chunk_if_old, clock=steady)
        self._status_publisher = self.create_publisher(
            DIAGNOSTICS.msg_type, DIAGNOSTICS.name, DIAGNOSTICS.qos
        )
        self._status_timer = self.create_timer(STATUS_PERIOD_S, self._publish_status, clock=steady)
        self._matched: list[int] = []
        self._received = dict.fromkeys(self._raw_subscriptions, 0)
        self._last_stamps: dict[str, int] = {}  # the newest stamp received per topic [ns]
        self._received_changed = False
        self._match_timer = self.create_timer(MATCH_CHECK_S, self._check_matches, clock=steady)
        self.get_logger().info(
            f"recording {len(self._recorded_topics)} topics into {self._output} "
            f"(git {self._custom[GIT_REVISION_KEY]})"
        )

    def drain(self) -> int:
        """Take and record every message already queued on the subscriptions; how many.

        A lockstep step brings some fourteen messages within a millisecond; rclpy's
        SingleThreadedExecutor hands over one callback per wait and rebuilds its wait set in
        Python before the next (about 0.1 ms each, bench/bench_rclpy_floor.py). Called after each
        wait, this takes the rest of the burst directly (the executor's own take), in order per
        topic. With the default QoS-event handlers left out too, the recorder of a paper_arc run
        used 8.2 s of CPU instead of 11.4 s (start-up included).
        """
        taken = 0
        for subscription in self._raw_subscriptions.values():
            while True:
                with subscription.handle:
                    message = subscription.handle.take_message(subscription.msg_type, True)
                if message is None:
                    break
                subscription.callback(message[0])
                taken += 1
        return taken

    def _own_parameters(self) -> dict[str, Any]:
        return {name: parameter.value for name, parameter in sorted(self._parameters.items())}

    def _on_message(self, topic: Any, absolute: str, data: bytes) -> None:
        received = time.monotonic_ns()
        self.last_message_monotonic = received / 1e9
        self._received[absolute] += 1
        if self._received[absolute] == 1:
            self._received_changed = True
        stamp = message_stamp_ns(data)
        if stamp is None:
            self.get_logger().warning(
                f"{absolute}: {len(data)}-byte message has no stamp; dropped"
            )
            return
        newest = self._last_stamps.get(absolute)
        if newest is None or stamp > newest:
            self._last_stamps[absolute] = stamp
        if not self._bag.has_topic(absolute):
            self._bag.add_topic(absolute, type_name(topic), self._offered_qos(topic, absolute))
        recorded = self._bag.write(absolute, stamp, bytes(data))
        if self._receive_path is not None:
            self._receive_rows.append((absolute, stamp, received, int(recorded)))
        self._record_visual(topic.name, stamp, data)

    def _record_visual(self, name: str, stamp: int, data: bytes) -> None:
        """The Foxglove topics (uvms_bringup.visual) that a recorded message brings."""
        for extra, extra_stamp, payload in self._visual.feed(name, stamp, bytes(data)):
            if not self._bag.has_topic(extra):
                topic = self._visual.topics[extra]
                self._bag.add_topic(
                    extra, topic.msgtype, [topic.qos], msgdef=topic.msgdef, type_hash=topic.rihs01
                )
            self._bag.write(extra, extra_stamp, payload)

    def _offered_qos(self, topic: Any, absolute: str) -> list[Qos]:
        offered: list[Qos] = []
        for info in self.get_publishers_info_by_topic(absolute):
            qos = rosbags_qos(info.qos_profile)
            if qos not in offered:
                offered.append(qos)
        return offered or [rosbags_qos(topic.qos)]

    def _check_matches(self) -> None:
        """Report at once when the matched publishers change or a topic gets its first message
        (the runner waits on both)."""
        matched = [s.get_publisher_count() for s in self._raw_subscriptions.values()]
        if matched != self._matched or self._received_changed:
            self._matched = matched
            self._received_changed = False
            self._publish_status()

    def _publish_status(self) -> None:
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        total = sum(self._bag.counts.values())
        values = [
            KeyValue(key="output", value=str(self._output)),
            KeyValue(key="messages", value=str(total)),
            KeyValue(key="repeats_dropped", value=str(sum(self._bag.repeats.values()))),
        ]
        values += [
            KeyValue(key=f"matched {name}", value=str(subscription.get_publisher_count()))
            for name, subscription in self._raw_subscriptions.items()
        ]
        values += [
            KeyValue(key=f"received {name}", value=str(count))
            for name, count in self._received.items()
        ]
        values += [
            KeyValue(key=f"last_stamp {name}", value=str(stamp))
            for name, stamp in self._last_stamps.items()
        ]
        status = DiagnosticStatus(
            level=DiagnosticStatus.OK,
            name=NODE_NAME,
            message=f"recording {len(self._recorded_topics)} topics, {total} messages",
            hardware_id="",
            values=values,
        )
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self._status_publisher.publish(array)

    def write_failed(self, error: OSError) -> str:
        """Leave the bag as it is after a write error; what to tell the user (one line)."""
        self._bag.abandon()
        total = sum(self._bag.counts.values())
        return (
            f"cannot write the bag {self._output}: {error}; recording stopped after {total} "
            "messages, the complete chunks are kept (no metadata.yaml: uvms analyse reads them)"
        )

    def close(self) -> None:
        """Close the bag (summary, metadata.yaml, custom_data) and write the receive times."""
        recorder = {
            "namespace": self.get_namespace(),
            "topics": [self.resolve_topic_name(t.name) for t in self._recorded_topics],
            "messages": dict(self._bag.counts),
            "repeats_dropped": dict(self._bag.repeats),
            "timestamps": "header.stamp (Clock: clock), simulated time in a sim-time graph",
        }
        self._custom[RECORDER_KEY] = yaml.safe_dump(recorder, sort_keys=False)
        if self._parameters_file is not None:
            with contextlib.suppress(OSError):  # gone since the start: keep what was read then
                self._custom[PARAMETERS_KEY] = self._parameters_file.read_text()
        self._bag.close(self._custom)
        if self._receive_path is not None:
            lines = ["topic,stamp_ns,receive_ns,recorded"]
            lines += [f"{t},{s},{r},{k}" for t, s, r, k in self._receive_rows]
            self._receive_path.write_text("\n".join(lines) + "\n")
        total = sum(self._bag.counts.values())
        self.get_logger().info(f"closed {self._output}: {total} messages")


def _visual_stream(scenario: str) -> VisualStream:
    """The Foxglove stream of the scenario's description (the default one without a scenario)."""
    from uvms_model.description import load_description
    from uvms_model.scenario import load_scenario, scenario_path

    description = (
        load_scenario(scenario_path(scenario)).description if scenario else load_description()
    )
    return VisualStream(description)


def _recording_qos(contract: QoSProfile) -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=max(contract.depth, RECORD_DEPTH),
        reliability=contract.reliability,
        durability=contract.durability,
    )


def _steady_clock() -> Any:
    from rclpy.clock import Clock, ClockType

    return Clock(clock_type=ClockType.STEADY_TIME)


def main(args: list[str] | None = None) -> None:
    """Run the recorder until a signal of STOP_SIGNALS, then close the bag and exit 0.

    Exit 1 on an error, with one line on stderr: a bad parameter, or a bag that cannot be written
    (a full disk: the file is left as it is, its complete chunks readable with
    uvms_analysis.salvage)."""
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    refuse_security_request(NODE_NAME)  # not available: one line, exit 2
    stop = threading.Event()
    stopped_by: list[str] = []  # the signals received, by name

    def on_stop_signal(signum: int, _frame: object) -> None:
        stopped_by.append(signal.Signals(signum).name)
        stop.set()

    for signum in STOP_SIGNALS:
        signal.signal(signum, on_stop_signal)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node: RecorderNode | None = None
    code = 0
    broken = False
    try:
        node = RecorderNode()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.1)
            node.drain()  # the rest of a step's burst, without an executor wait for each
        # Drain: take what is still queued until the topics fall quiet.
        stopped = time.monotonic()
        node.get_logger().info(
            f"stopping on {stopped_by[0]}: closing the bag once the queues drain"
        )
        while time.monotonic() - stopped < DRAIN_MAX_S:
            executor.spin_once(timeout_sec=0.05)
            node.drain()
            if time.monotonic() - max(stopped, node.last_message_monotonic) >= QUIET_S:
                break
    except RecorderError as error:
        print(f"{NODE_NAME}: {error}", file=sys.stderr)
        code = 1
    except OSError as error:  # the bag cannot be written (a full disk): stop recording
        assert node is not None
        print(f"{NODE_NAME}: {node.write_failed(error)}", file=sys.stderr)
        code, broken = 1, True
    except ExternalShutdownException:
        pass
    finally:
        if node is not None:
            if not broken:
                try:
                    node.close()
                except OSError as error:
                    print(f"{NODE_NAME}: cannot close the bag: {error}", file=sys.stderr)
                    code = 1
            node.destroy_node()
        rclpy.try_shutdown()
    sys.exit(code)


if __name__ == "__main__":
    main()
