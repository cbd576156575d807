"""Publishers and subscriptions of the contract's topics, with the contract's type and QoS.

Every endpoint of a node is made here from its msg_defs.topics.Topic, so no node can get a name,
type or QoS profile wrong. rclpy's default QoS event handlers (they log an incompatible QoS or
type) are left out: every endpoint of the graph takes its profile from the contract, so there is
nothing for them to catch, and each handler costs Python time in every wait of a
single-threaded executor, that is, several times per control step.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from typing import Any, Final

from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import HistoryPolicy, QoSProfile
from rclpy.subscription import Subscription

from msg_defs.topics import Topic
from uvms_model.config_reader import integer

INTERNALS_EVERY: Final = integer(
    "publish the node's internals every N control steps (1: every step, the article's runs; "
    "N > 1: a lighter step for campaigns; 0: never, no publisher): no node of the control loop "
    "reads them (msg_defs.topics.OPTIONAL)",
    read_only=True,
)
"""The ``internals_every`` parameter of the planner and the controller."""

MATCH_WATCH_PERIOD_S: Final = 0.05  # report_once_matched's check [s of wall time]


def publisher(node: Node, topic: Topic) -> Publisher:
    """A publisher of ``topic`` on ``node`` (with the deep history of Topic.publisher_qos)."""
    return node.create_publisher(
        topic.msg_type,
        topic.name,
        topic.publisher_qos,
        event_callbacks=PublisherEventCallbacks(use_default_callbacks=False),
    )


def optional_publisher(node: Node, topic: Topic, every: int) -> Publisher | None:
    """A publisher of an OPTIONAL topic published every ``every`` control steps; None for 0."""
    return publisher(node, topic) if every > 0 else None


def subscription(
    node: Node,
    topic: Topic,
    callback: Callable[[Any], None],
    *,
    latest: bool = False,
    flood_proof: bool = False,
) -> Subscription:
    """A subscription to ``topic`` on ``node``; ``latest``: a real-time input, the newest sample
    only (Topic.latest_qos); ``flood_proof``: the contract's profile with a keep-all history (a
    lockstep input that a flood of foreign messages must not push out of the queue, see
    :func:`flood_proof_qos`); else the contract's profile."""
    qos = topic.latest_qos if latest else flood_proof_qos(topic) if flood_proof else topic.qos
    return node.create_subscription(
        topic.msg_type,
        topic.name,
        callback,
        qos,
        event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False),
    )


def fewest_publishers(node: Node, topics: Iterable[Topic]) -> int:
    """The fewest publishers matched by ``node``'s subscriptions of ``topics`` (/clock included:
    rclpy's time source subscribes through the node), 0 without any: the reader's side of the
    match, which DDS makes apart from the writer's."""
    names = {node.resolve_topic_name(topic.name) for topic in topics}
    counts = [sub.get_publisher_count() for sub in node.subscriptions if sub.topic_name in names]
    return min(counts, default=0)


def report_once_matched(node: Node, topics: Sequence[Topic], report: Callable[[], None]) -> None:
    """Call ``report`` once each of ``node``'s subscriptions of ``topics`` has matched a
    publisher (:func:`fewest_publishers` >= 1), checked every MATCH_WATCH_PERIOD_S of wall time
    until then: a runner waiting for it need not wait for the next periodic report."""
    timer: Any = None

    def check() -> None:
        if fewest_publishers(node, topics) >= 1:
            timer.cancel()
            report()

    steady = Clock(clock_type=ClockType.STEADY_TIME)
    timer = node.create_timer(MATCH_WATCH_PERIOD_S, check, clock=steady)


def flood_proof_qos(topic: Topic) -> QoSProfile:
    """``topic``'s profile with a keep-all history: no sample leaves the reader's queue before the
    node took it, so a flood of foreign messages (another stamp, another publisher) delays a real
    one but never displaces it, as it does from a keep-last queue of the contract's depth. A
    reliable writer that outruns the reader is held back by the reader's acknowledgements."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL,
        depth=topic.qos.depth,
        reliability=topic.qos.reliability,
        durability=topic.qos.durability,
    )
