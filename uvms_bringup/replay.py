"""Live replay of a recorded bag on the ROS graph, with /clock (the role of ``ros2 bag play
--clock``): ``uvms replay BAG [--rate R] [--topics T ...] [--wait S]``.

Each recorded message of the replayed contract topics (msg_defs.topics; default every one in the
bag) is published again as the serialized bytes the recorder stored, on its contract name (relative
names resolve in this node's namespace, so a remap or namespace moves them), with the contract's
type and QoS. Before the messages of a stamp t_k [ns], ``/clock`` is published with t_k: in a
lockstep bag every message of a step carries that stamp (ARCHITECTURE.md 4 and 5, the bag
timestamp is the message's own stamp), so a planner or controller with ``use_sim_time`` sees the
recorded time line. The recorded ``/clock`` itself is never replayed (its ticks would come twice).

Pacing: the message of stamp t is published at wall time (t - t_first) / R after the start, R > 0
(5: five times faster than recorded). ``--topics odometry joint_states`` replays the measured
state only, so that a live planner and controller answer it as they did the plant; unlike the
lockstep plant, the replay does not wait for their answers, so a node slower than R times the
control rate drops states (its keep-last queue overflows) and answers fewer stamps. Volatile
readers that join late miss what was sent before: ``--wait S`` waits (up to S seconds of wall
time) until every replayed topic and /clock has a matched subscriber before the first message.
The first /clock tick is then held until the readers acknowledged it (at most ACK_TIMEOUT_S): it
shows that the readers' end is up too (DDS matches the two ends separately; the other topics of a
reader process are discovered along with its /clock). At the end the replay waits until the
readers acknowledged everything on every topic (at most TAIL_TIMEOUT_S): a reader that lost
datagrams of a burst (the full UDP receive buffer of a busy process: 4 to 109 datagrams of a 2 s
bag's 603 messages at rate 5, on a test's listener) gets them again from the reliable writer only
once a heartbeat asks it what it lacks, which Fast DDS sends every few seconds; a replay that
ended on the last /clock tick's acknowledgement took them with it (115 of 201 odometry heard).

Progress (simulated time, done %) goes to stderr about once per second of wall time, and a last
line with the counts. SIGINT and SIGTERM stop the replay between two messages: exit 0, no
traceback. A missing or foreign bag, a topic outside the contract or not in the bag, a recorded
type other than the contract's: ReplayError (or uvms_analysis.bag.BagError), one line.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, Final

import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rosbags.rosbag2 import Reader
from rosbags.rosbag2.errors import ReaderError

from msg_defs.convert import clock_msg, nanoseconds_to_stamp
from msg_defs.topics import CLOCK, TOPICS, type_name
from uvms_analysis.bag import BagError, custom_data, recorded_namespace
from uvms_ros.endpoints import publisher

NODE_NAME: Final = "uvms_replay"
PROGRESS_PERIOD_S: Final = 1.0
"""Wall time [s] between two progress lines."""
ACK_TIMEOUT_S: Final = 2.0
"""How long [s] the first /clock tick waits for the readers' acknowledgement."""
TAIL_TIMEOUT_S: Final = 10.0
"""How long [s] the end of the replay waits, at most, for the readers' acknowledgement of
everything published (a lost message is sent again after the writer's next heartbeat)."""
_POLL_S: Final = 0.05  # longest sleep between two checks for a shutdown (SIGINT, SIGTERM)
_NS: Final = 1_000_000_000


class ReplayError(ValueError):
    """The replay cannot start; the text is the whole message for the user."""


@dataclass(frozen=True)
class ReplayPlan:
    """What a replay publishes: the bag, the contract topics with their message counts, and the
    stamps [ns] of the first and last replayed message."""

    bag: Path
    counts: dict[str, int]
    recorded_names: dict[str, str]
    first_ns: int
    last_ns: int

    @property
    def topics(self) -> tuple[str, ...]:
        return tuple(self.counts)

    @property
    def messages(self) -> int:
        return sum(self.counts.values())


def contract_topics(requested: Sequence[str]) -> list[str]:
    """Contract names of ``requested`` (``odometry`` or ``/odometry``); /clock is left out.

    Raises ReplayError naming the topics that are not in the contract.
    """
    names: list[str] = []
    unknown: list[str] = []
    for name in requested:
        for candidate in (name, name.lstrip("/"), "/" + name.lstrip("/")):
            if candidate in TOPICS:
                if candidate != CLOCK.name and candidate not in names:
                    names.append(candidate)
                break
        else:
            unknown.append(name)
    if unknown:
        raise ReplayError(
            f"not a topic of the contract: {', '.join(unknown)} (topics: "
            f"{', '.join(name for name in TOPICS if name != CLOCK.name)})"
        )
    return names


def plan_replay(bag: str | Path, topics: Sequence[str] | None = None) -> ReplayPlan:
    """The replay of ``topics`` (contract names; default: every contract topic in the bag).

    Raises BagError (no bag, not a bag, unreadable) or ReplayError (a topic not in the bag, a
    recorded type that is not the contract's, nothing to replay).
    """
    path = Path(bag)
    namespace = recorded_namespace(custom_data(path))  # BagError for a missing or foreign folder
    wanted = contract_topics(topics) if topics else None
    counts: dict[str, int] = {}
    recorded_names: dict[str, str] = {}
    try:
        with Reader(path) as reader:
            for connection in reader.connections:
                name = _contract_name(connection.topic, namespace)
                if name is None or name == CLOCK.name:
                    continue
                if wanted is not None and name not in wanted:
                    continue
                expected = type_name(TOPICS[name])
                if connection.msgtype != expected:
                    raise ReplayError(
                        f"{path}: {connection.topic} holds {connection.msgtype}, the contract "
                        f"says {expected}"
                    )
                counts[name] = counts.get(name, 0) + connection.msgcount
                recorded_names[name] = connection.topic
            first_ns, last_ns = reader.start_time, reader.end_time
    except ReaderError as error:
        raise BagError(f"{path}: cannot read the bag: {error}") from None
    if wanted is not None:
        missing = [name for name in wanted if not counts.get(name)]
        if missing:
            raise ReplayError(f"{path}: no messages on {', '.join(missing)} in the bag")
        counts = {name: counts[name] for name in wanted}
    if not any(counts.values()):
        raise ReplayError(f"{path}: no messages on any topic of the contract")
    return ReplayPlan(path, counts, recorded_names, first_ns, max(first_ns, last_ns - 1))


def _contract_name(recorded: str, namespace: str) -> str | None:
    if recorded in TOPICS:  # absolute contract names (/clock, /diagnostics)
        return recorded
    if recorded.startswith(namespace) and recorded[len(namespace) :] in TOPICS:
        return recorded[len(namespace) :]
    return None


def bag_messages(plan: ReplayPlan) -> Iterator[tuple[str, int, bytes]]:
    """(contract name, stamp [ns], serialized bytes) of the replayed messages, in stamp order."""
    contract_of = {recorded: name for name, recorded in plan.recorded_names.items()}
    try:
        with Reader(plan.bag) as reader:
            connections = [c for c in reader.connections if c.topic in contract_of]
            for connection, stamp, raw in reader.messages(connections=connections):
                yield contract_of[connection.topic], stamp, bytes(raw)
    except ReaderError as error:
        raise BagError(f"{plan.bag}: cannot read the bag: {error}") from None


class BagPlayer(Node):
    """Publishes the recorded bytes of a bag's topics and /clock, paced by the recorded stamps."""

    def __init__(self, plan: ReplayPlan, rate: float, stream: IO[str], **kwargs: Any):
        super().__init__(NODE_NAME, **kwargs)  # kwargs: context (tests)
        self._plan, self._rate, self._stream = plan, rate, stream
        self._clock_pub = publisher(self, CLOCK)
        self._topic_pubs = {name: publisher(self, TOPICS[name]) for name in plan.topics}
        self.published = dict.fromkeys(plan.topics, 0)
        self.ticks = 0

    def _ok(self) -> bool:
        return self.context.ok()

    def _sleep_until(self, deadline: float) -> bool:
        """Sleep until the monotonic ``deadline``; False when the context shut down first."""
        while self._ok():
            left = deadline - time.monotonic()
            if left <= 0:
                return True
            time.sleep(min(left, _POLL_S))
        return False

    def wait_for_subscribers(self, timeout_s: float) -> list[str]:
        """Wait until every replayed topic and /clock has a subscriber; the topics without one."""
        deadline = time.monotonic() + timeout_s
        endpoints = {CLOCK.name: self._clock_pub, **self._topic_pubs}
        while True:
            lonely = [name for name, pub in endpoints.items() if pub.get_subscription_count() == 0]
            if not lonely or time.monotonic() >= deadline or not self._ok():
                return lonely
            self._sleep_until(min(deadline, time.monotonic() + _POLL_S))

    def play(self, messages: Iterator[tuple[str, int, bytes]]) -> bool:
        """Publish ``messages`` on time; True when all went out, False when interrupted."""
        plan = self._plan
        span_ns = max(1, plan.last_ns - plan.first_ns)
        start = time.monotonic()
        next_report = start + PROGRESS_PERIOD_S
        first_ns: int | None = None
        clock_ns: int | None = None
        for name, stamp_ns, data in messages:
            if first_ns is None:
                first_ns = stamp_ns
            if not self._sleep_until(start + (stamp_ns - first_ns) / _NS / self._rate):
                return False
            if stamp_ns != clock_ns:
                clock_ns = stamp_ns
                self._clock_pub.publish(clock_msg(nanoseconds_to_stamp(stamp_ns)))
                self.ticks += 1
                if self.ticks == 1:
                    _wait_for_acks(self._clock_pub, ACK_TIMEOUT_S)
            self._topic_pubs[name].publish(data)
            self.published[name] += 1
            now = time.monotonic()
            if now >= next_report:
                next_report = now + PROGRESS_PERIOD_S
                done = 100.0 * (stamp_ns - plan.first_ns) / span_ns
                print(
                    f"uvms replay: t = {stamp_ns / _NS:.2f} s ({done:.0f} %)",
                    file=self._stream,
                    flush=True,
                )
        deadline = time.monotonic() + TAIL_TIMEOUT_S
        for pub in (self._clock_pub, *self._topic_pubs.values()):
            _wait_for_acks(pub, max(0.0, deadline - time.monotonic()))
        return True


def _wait_for_acks(pub: Any, timeout_s: float) -> None:
    """Wait (``timeout_s`` [s] at most) until the matched readers acknowledged what ``pub`` sent.

    Without a matched reader there is nothing to wait for (and the wait would last the timeout).
    /clock, keep-last 1, asks for an acknowledgement with every message (Fast DDS); a deeper
    queue is acknowledged after the writer's periodic heartbeat (measured: 1.5 s).
    """
    if pub.get_subscription_count() > 0:
        pub.wait_for_all_acked(Duration(nanoseconds=round(timeout_s * 1e9)))


def replay(
    bag: str | Path,
    rate: float = 1.0,
    topics: Sequence[str] | None = None,
    wait_s: float = 0.0,
    stream: IO[str] | None = None,
    args: list[str] | None = None,
) -> int:
    """Replay ``bag`` on the ROS graph of the environment (ROS_DOMAIN_ID); the exit code.

    0: every message published, or stopped by SIGINT/SIGTERM; 1: the bag cannot be replayed (the
    one-line reason on ``stream``, default stderr). ``rate``: finite and > 0, else ValueError.
    """
    stream = stream or sys.stderr
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"rate must be finite and > 0, got {rate}")
    try:
        plan = plan_replay(bag, topics)
    except (BagError, ReplayError) as error:
        print(f"uvms replay: {error}", file=stream)
        return 1
    print(
        f"uvms replay: {plan.messages} messages on {', '.join(plan.topics)} and /clock, "
        f"t = {plan.first_ns / _NS:.2f} .. {plan.last_ns / _NS:.2f} s, rate {rate:g}",
        file=stream,
        flush=True,
    )
    rclpy.init(args=args)
    player = None
    exit_code = 0
    started: float | None = None
    finished = False
    try:
        player = BagPlayer(plan, rate, stream)
        if wait_s > 0:
            lonely = player.wait_for_subscribers(wait_s)
            if lonely:
                print(
                    f"uvms replay: no subscriber after {wait_s:g} s on {', '.join(lonely)}; "
                    "starting anyway",
                    file=stream,
                    flush=True,
                )
        started = time.monotonic()
        finished = player.play(bag_messages(plan))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except BagError as error:  # a chunk of the bag that cannot be read
        print(f"uvms replay: {error}", file=stream)
        exit_code = 1
    except Exception:
        if rclpy.ok():
            raise
        # SIGINT/SIGTERM shut the context down under a publish: a clean stop.
    finally:
        if player is not None:
            if started is not None:
                _summary(player, plan, finished, time.monotonic() - started, stream)
            player.destroy_node()
        rclpy.try_shutdown()
    return exit_code


def _summary(
    player: BagPlayer, plan: ReplayPlan, finished: bool, wall_s: float, stream: IO[str]
) -> None:
    what = "replayed" if finished else "stopped after"
    print(
        f"uvms replay: {what} {sum(player.published.values())} of {plan.messages} messages "
        f"and {player.ticks} /clock ticks in {wall_s:.2f} s of wall time",
        file=stream,
        flush=True,
    )
