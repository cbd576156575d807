"""Lockstep: one answer per stamp, repeated for a repeated stamp, never adopting a wild stamp.

In lockstep (ARCHITECTURE.md 4) the plant publishes the state of step k stamped t_k and waits for
the answers stamped t_k; before the first command it re-publishes step 0, and a node answers a
stamp it has answered already with the same messages (no second update of its core). The next
stamp is t_k + dt; a stamp more than ``max_ahead_ns`` past the last answered one, or past the
node's clock (with use_sim_time, the plant's /clock, published before each state), is refused (a
forged or foreign message: adopting it would make the node ignore every true state after it), and
an older one is dropped. No ROS here: keys are integer nanoseconds of the stamps.
"""

from __future__ import annotations

from enum import Enum
from typing import Any


class Verdict(Enum):
    """What to do with the input of a stamp."""

    NEW = "new"  # compute and publish the answer
    REPEAT = "repeat"  # publish the cached answer again
    OLD = "old"  # older than the last answered stamp: drop (counted)
    AHEAD = "ahead"  # too far ahead of the last answered stamp: refuse (counted)


class AnswerCache:
    """The answered stamp and its messages; :meth:`classify` sorts each new input's stamp."""

    def __init__(self, max_ahead_ns: int):
        if max_ahead_ns <= 0:
            raise ValueError(f"max_ahead_ns must be positive, got {max_ahead_ns}")
        self.max_ahead_ns = max_ahead_ns
        self.key: int | None = None
        self.answer: tuple[Any, ...] = ()
        self.repeated = 0
        self.old = 0
        self.ahead = 0

    def classify(self, key: int, now_ns: int | None = None) -> Verdict:
        """The verdict on a stamp (and its count for REPEAT, OLD and AHEAD); ``now_ns`` is the
        node's clock, None where it says nothing (sim time before the first /clock)."""
        if self.too_far_ahead(key, now_ns):
            return Verdict.AHEAD
        if self.key is None:
            return Verdict.NEW
        if key == self.key:
            self.repeated += 1
            return Verdict.REPEAT
        if self.older(key):
            return Verdict.OLD
        return Verdict.NEW

    def older(self, key: int) -> bool:
        """Whether a stamp is older than the last answered one, counted if so (a node may ask
        this too of each message as it arrives: it will never be answered)."""
        old = self.key is not None and key < self.key
        self.old += old
        return old

    def too_far_ahead(self, key: int, now_ns: int | None = None) -> bool:
        """Whether a stamp is too far ahead (of ``now_ns`` or of the last answer), counted if so.

        A node asks this of each message as it arrives, before joining it with the others of its
        stamp: a wild stamp whose partners never come would otherwise wait in the join unseen.
        """
        far = (now_ns is not None and key > now_ns + self.max_ahead_ns) or (
            self.key is not None and key - self.key > self.max_ahead_ns
        )
        self.ahead += far
        return far

    def store(self, key: int, answer: tuple[Any, ...]) -> None:
        """The answer published for ``key``."""
        self.key, self.answer = key, answer

    def reset(self) -> None:
        """Forget the answered stamp (a backward jump of /clock: a new run)."""
        self.key, self.answer = None, ()


def ahead_reason(key: int) -> str:
    """The one-line reason given for refusing a message stamped ``key`` [ns] as too far ahead."""
    return f"stamp t = {key / 1e9:.3f} s is ahead of the run's time"
